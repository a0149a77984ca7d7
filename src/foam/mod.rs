//! Reading and writing OpenFOAM case files: dictionaries, fields and polyMesh.
//!
//! nom is an implementation detail of this module: callers use the `read_*` / `parse_*`
//! functions and get a [`FoamError`] that names the file, line and column. See
//! `docs/foam-files.md` for what is supported.

mod dictionary;
mod error;
mod field;
mod header;
mod lexer;
mod list;
mod parser;
pub mod polymesh;
mod polymesh_read;
mod source;
mod time;
mod writer;

pub use dictionary::{Dictionary, Entry, EntryValue, FoamWarning, Token};
pub use error::FoamError;
pub use field::{
    read_field, read_vol_scalar_field, read_vol_vector_field, Field, FieldData, FieldValue, PatchField, ScalarField, VectorField,
};
pub use header::{FoamHeader, Format};
pub use parser::{parse_dictionary, read_dictionary};
pub use polymesh::{BoundaryPatch, FaceList, PolyMeshData};
pub use polymesh_read::{poly_mesh_dir, read_labels, read_poly_mesh};
pub use source::read_bytes;
pub use time::{latest_time, time_dirs, TimeDir};
pub use writer::{dictionary_to_string, format_scalar, write_dictionary};
