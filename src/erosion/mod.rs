//! Wall erosion and contact-energy accounting per wall face (PHYSICS.md "Erosion and contact
//! energy"; paper §2.4, Eq. 25-27).
//!
//! The contact code reports one [`WallContactSample`] per particle-wall contact per DEM step;
//! [`WallErosion`] accumulates them per polyMesh wall face over the whole run (never reset), and
//! [`profile`] bins the totals along the bend angle and around the circumference.

pub mod archard;
pub mod bend;
pub mod finnie;
pub mod output;
pub mod profile;
pub mod summary;
pub mod totals;

pub use archard::ArchardWear;
pub use bend::{BendError, BendGeometry, BendWedge};
pub use finnie::FinnieErosion;
pub use output::{write_time, BendSource, ErosionOutputError, OutputOptions, WrittenTime};
pub use profile::{AngleProfile, ErosionProfiles, ProfileBin, ProfileOptions};
pub use summary::{write_summary, RunStatistics, RunSummary, StokesReport};
pub use totals::{Impact, WallContactSample, WallErosion, WallFaceIndex};
