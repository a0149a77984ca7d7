//! The run summary of one output time (paper Table 3 plus run facts):
//! `CASE/postProcessing/erosion/<time>/summary.json`. Keys and units: `docs/erosion.md`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::output::ErosionOutputError;
use super::ErosionProfiles;
use crate::coupling::{stokes_number, StokesDiameter};

/// The run's Stokes number St = rho_p d² U / (18 mu D) (PHYSICS.md; paper §3.2) with its inputs,
/// the diameter named.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StokesReport {
    /// St (dimensionless).
    pub stokes_number: f64,
    /// Which diameter d is: `volume_equivalent` or `cylinder_diameter`.
    pub diameter_kind: String,
    /// d (m).
    pub diameter: f64,
    /// Particle density rho_p (kg/m³).
    pub particle_density: f64,
    /// Flow velocity U (m/s), the bulk inlet velocity.
    pub velocity: f64,
    /// Fluid dynamic viscosity mu (Pa s).
    pub viscosity: f64,
    /// Pipe diameter D (m).
    pub pipe_diameter: f64,
}

impl StokesReport {
    /// St from its inputs ([`stokes_number`]).
    pub fn new(particle_density: f64, d: StokesDiameter, velocity: f64, viscosity: f64, pipe_diameter: f64) -> Self {
        let diameter_kind = match d {
            StokesDiameter::VolumeEquivalent(_) => "volume_equivalent",
            StokesDiameter::CylinderDiameter(_) => "cylinder_diameter",
        };
        Self {
            stokes_number: stokes_number(particle_density, d, velocity, viscosity, pipe_diameter),
            diameter_kind: diameter_kind.into(),
            diameter: d.value(),
            particle_density,
            velocity,
            viscosity,
            pipe_diameter,
        }
    }
}

/// Counts and averages of a run, from its start to the output time (paper Table 3). The engine
/// fills them; [`write_summary`] writes them with lambda from the profiles.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RunStatistics {
    /// Particles (clumps) that crossed the bend's outlet section (theta = bend angle) (-).
    pub particles_through_elbow: u64,
    /// Particle-particle collisions: contacts begun between two bodies (-).
    pub particle_particle_collisions: u64,
    /// Particle-wall collisions: contacts begun between a body and the wall (-).
    pub particle_wall_collisions: u64,
    /// Mean magnitude of the drag force on a particle, averaged over particles and fluid steps (N).
    pub mean_drag_force: f64,
    /// The same mean over the particles whose centre is in the bend (between its inlet and
    /// outlet planes, `BendGeometry::wedge`) (N); 0 when none was or without a bend.
    #[serde(default)]
    pub mean_drag_force_bend: f64,
    /// Particles injected (-).
    pub injected: u64,
    /// Particles removed through outlet patches (-).
    pub left_through_outlets: u64,
    /// Particles that left the mesh elsewhere (a reported error each) (-).
    pub lost: u64,
    /// Simulated time since the start of the accumulation (s).
    pub simulated_time: f64,
    /// The run's Stokes number, `None` when not computed.
    pub stokes: Option<StokesReport>,
    /// Particle-wall contact samples (sub-sphere contacts × DEM steps) on wall faces outside
    /// the erosion patches (`erosion.patches`): not accumulated in any face's totals (-).
    #[serde(default)]
    pub untracked_wall_samples: u64,
}

/// The contents of `summary.json`: the statistics' keys at the top level, plus `time` and the
/// profile results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// The output time's folder name.
    pub time: String,
    #[serde(flatten)]
    pub statistics: RunStatistics,
    /// lambda = (inner-wall maximum erosion rate) / (bend maximum) (paper §3.2); `None` without
    /// profiles or before anything eroded.
    pub lambda: Option<f64>,
    /// Maximum erosion rate over the bend patch (kg m⁻² s⁻¹), `None` without profiles.
    pub bend_max_erosion_rate: Option<f64>,
}

impl RunSummary {
    /// The summary of `statistics` at `time`, lambda and the maximum from `profiles`
    /// (whose field 0 is the erosion rate, as [`super::output::write_time`] computes them).
    pub fn new(time: &str, statistics: &RunStatistics, profiles: Option<&ErosionProfiles>) -> Self {
        let bend_max_erosion_rate =
            profiles.map(|p| p.bend.bins.iter().filter_map(|b| b.max.first().copied()).fold(0.0, f64::max));
        Self {
            time: time.to_string(),
            statistics: statistics.clone(),
            lambda: profiles.and_then(|p| p.lambda),
            bend_max_erosion_rate,
        }
    }
}

/// Writes `CASE/postProcessing/erosion/<time_name>/summary.json` (pretty-printed) and returns its
/// path. `profiles` as returned by [`super::output::write_time`] (`WrittenTime::profiles`).
pub fn write_summary(
    case: &Path,
    time_name: &str,
    statistics: &RunStatistics,
    profiles: Option<&ErosionProfiles>,
) -> Result<PathBuf, ErosionOutputError> {
    if time_name.is_empty() || time_name.contains(['/', '\\']) || time_name == "." || time_name == ".." {
        return Err(ErosionOutputError::TimeName(time_name.to_string()));
    }
    let dir = case.join("postProcessing").join("erosion").join(time_name);
    std::fs::create_dir_all(&dir).map_err(|source| ErosionOutputError::Io { action: "create", path: dir.clone(), source })?;
    let path = dir.join("summary.json");
    let mut text = serde_json::to_string_pretty(&RunSummary::new(time_name, statistics, profiles))?;
    text.push('\n');
    std::fs::write(&path, text).map_err(|source| ErosionOutputError::Io { action: "write", path: path.clone(), source })?;
    Ok(path)
}
