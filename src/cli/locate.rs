//! `erodem locate CASE X Y Z`: the cell holding a point, or `outside`.

use super::CliError;
use crate::math::vec3;
use crate::mesh::Mesh;
use std::path::{Path, PathBuf};

/// Arguments of `erodem locate`.
#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// OpenFOAM case folder (its mesh is read from constant/polyMesh).
    pub case: PathBuf,
    /// x coordinate of the point (m).
    #[arg(allow_hyphen_values = true)]
    pub x: f64,
    /// y coordinate of the point (m).
    #[arg(allow_hyphen_values = true)]
    pub y: f64,
    /// z coordinate of the point (m).
    #[arg(allow_hyphen_values = true)]
    pub z: f64,
}

/// Prints the cell id (0-based, OpenFOAM's numbering) or `outside`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let mesh = load(&args.case)?;
    match mesh.locate(&vec3(args.x, args.y, args.z)) {
        Some(c) => println!("{c}"),
        None => println!("outside"),
    }
    Ok(())
}

/// Reads a case's mesh for a subcommand; the error is cut to its first line, which names the
/// file (and line) at fault.
pub(super) fn load(case: &Path) -> Result<Mesh, CliError> {
    Mesh::read(case).map_err(|e| {
        let msg = e.to_string();
        CliError::new(msg.lines().next().unwrap_or("cannot read the mesh").to_string())
    })
}
