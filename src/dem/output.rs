//! Files a DEM run writes under `CASE/postProcessing/dem/` at each output time:
//! `particles.csv` (appended), `particles_<k>.vtp` with the series `particles.pvd`, and
//! `statistics.json` (rewritten); the erosion totals go through the erosion module's writer
//! ([`write_erosion`], shared by `erodem dem` and the coupled engine).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::build::DemRun;
use super::engine::DemWorld;
use super::DemError;
use crate::math::Vec3;
use crate::output::pvd::PvdSeries;
use crate::output::vtk::{write_vtp_file, Encoding, PointArray, PointValues};

/// Header of `particles.csv`: time (s), stable id, centre (m), velocity (m/s), world-frame
/// angular velocity (rad/s).
pub const CSV_HEADER: &str = "time,id,x,y,z,vx,vy,vz,wx,wy,wz";

/// The writer of a run's output.
pub struct DemOutput {
    dir: PathBuf,
    csv: BufWriter<File>,
    pvd: PvdSeries,
    written: usize,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> DemError + '_ {
    move |source| DemError::Io { path: path.display().to_string(), source }
}

impl DemOutput {
    /// Creates `CASE/postProcessing/dem/` and `particles.csv` with its header (an existing file
    /// is replaced).
    pub fn create(case: &Path) -> Result<Self, DemError> {
        let dir = case.join("postProcessing").join("dem");
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let path = dir.join("particles.csv");
        let mut csv = BufWriter::new(File::create(&path).map_err(io(&path))?);
        writeln!(csv, "{CSV_HEADER}").map_err(io(&path))?;
        Ok(Self { dir, csv, pvd: PvdSeries::new(), written: 0 })
    }

    /// Continues the output of a run resumed at `time` (s, the restored `DemWorld::time`):
    /// `particles.csv` keeps its header and the rows up to `time` (rows of later times, from a
    /// run that went past it, are dropped) and is appended to; the `particles.pvd` series keeps
    /// its entries up to `time` and continues its file numbering. Missing files start afresh.
    pub fn resume(case: &Path, time: f64) -> Result<Self, DemError> {
        let dir = case.join("postProcessing").join("dem");
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let path = dir.join("particles.csv");
        let mut kept = format!("{CSV_HEADER}\n");
        if let Ok(text) = std::fs::read_to_string(&path) {
            for line in text.lines().skip(1) {
                let t = line.split(',').next().and_then(|t| t.parse::<f64>().ok());
                if t.is_some_and(|t| t <= time) {
                    kept.push_str(line);
                    kept.push('\n');
                }
            }
        }
        std::fs::write(&path, kept).map_err(io(&path))?;
        let csv = BufWriter::new(std::fs::OpenOptions::new().append(true).open(&path).map_err(io(&path))?);
        let mut pvd = PvdSeries::new();
        let mut written = 0;
        if let Ok(text) = std::fs::read_to_string(dir.join("particles.pvd")) {
            for (t, file) in text.lines().filter_map(pvd_entry) {
                if t <= time {
                    // Names are particles_<k>.vtp: continue after the highest k kept.
                    let k = file.strip_prefix("particles_").and_then(|f| f.strip_suffix(".vtp")).and_then(|k| k.parse::<usize>().ok());
                    written = written.max(k.map_or(0, |k| k + 1));
                    pvd.push(t, file);
                }
            }
        }
        written = written.max(pvd.entries.len());
        Ok(Self { dir, csv, pvd, written })
    }

    /// The output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes the state of `w` at its current time.
    pub fn write(&mut self, w: &DemWorld) -> Result<(), DemError> {
        let b = &w.bodies;
        let n = b.len();
        let omega: Vec<Vec3> = (0..n).map(|i| b.angular_velocity_world(i)).collect();
        let csv_path = self.dir.join("particles.csv");
        for i in 0..n {
            let (x, v, o) = (b.position[i], b.velocity[i], omega[i]);
            writeln!(self.csv, "{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}", w.time, b.ids[i], x.x, x.y, x.z, v.x, v.y, v.z, o.x, o.y, o.z)
                .map_err(io(&csv_path))?;
        }
        self.csv.flush().map_err(io(&csv_path))?;

        let radius: Vec<f64> = (0..n).map(|i| w.templates[b.template[i] as usize].clump.bounding_radius).collect();
        let name = format!("particles_{}.vtp", self.written);
        let arrays = [
            PointArray { name: "id", values: PointValues::Ids(&b.ids) },
            PointArray { name: "velocity", values: PointValues::Vectors(&b.velocity) },
            PointArray { name: "angularVelocity", values: PointValues::Vectors(&omega) },
            PointArray { name: "radius", values: PointValues::Scalars(&radius) },
        ];
        write_vtp_file(&self.dir.join(&name), &b.position, &arrays, Encoding::Base64)?;
        self.pvd.push(w.time, name);
        self.pvd.write(&self.dir.join("particles.pvd"))?;

        let stats = self.dir.join("statistics.json");
        std::fs::write(&stats, w.stats.to_json() + "\n").map_err(io(&stats))?;
        self.written += 1;
        Ok(())
    }
}

/// The erosion output of one output time: fields in `CASE/<time_name>/`, `faces.csv`, the
/// profiles (when the mesh has a `bend` patch) and `summary.json` under
/// `postProcessing/erosion/<time_name>/`. `duration` is the accumulation time T (s) of the
/// rates. Profile warnings are printed once per run, prefixed by `prefix`.
pub fn write_erosion(run: &mut DemRun, case: &Path, time_name: &str, duration: f64, prefix: &str) -> Result<(), DemError> {
    let w = &run.world;
    let options = crate::erosion::OutputOptions::default();
    let written = crate::erosion::write_time(case, time_name, &run.mesh, &w.face_index, &w.erosion, duration, run.config.wall.material.density, &options)?;
    if !run.erosion_warned {
        for m in &written.warnings {
            crate::output::log_line(format_args!("{prefix}: erosion profiles: {m}"));
        }
        run.erosion_warned = true;
    }
    let mut stats = w.stats.run_statistics();
    stats.simulated_time = duration;
    stats.stokes = stokes_report(run);
    stats.untracked_wall_samples = w.erosion.untracked_samples;
    if w.erosion.untracked_samples > run.untracked_reported {
        crate::output::log_line(format_args!("{prefix}: {}", untracked_note(w.erosion.untracked_samples)));
        run.untracked_reported = w.erosion.untracked_samples;
    }
    crate::erosion::write_summary(case, time_name, &stats, written.profiles.as_ref())?;
    Ok(())
}

/// The log line for `samples` > 0 particle-wall contact samples on untracked wall faces.
pub fn untracked_note(samples: u64) -> String {
    format!(
        "{samples} particle-wall contact sample(s) so far on wall faces outside `erosion.patches`: not in any face's erosion totals (summary.json `untracked_wall_samples`)"
    )
}

/// The run's Stokes number St = rho_p d² U / (18 mu D) (PHYSICS.md, paper §3.2): d is the
/// cylinder diameter for clumps (the paper's d) and the sphere diameter for spheres, U and mu
/// from [`DemRun::stokes_flow`], D = 2 x the pipe radius of the bend geometry. `None` without a
/// bend or a flow velocity.
fn stokes_report(run: &DemRun) -> Option<crate::erosion::StokesReport> {
    let bend = run.world.bend.as_ref()?;
    let (u, mu) = run.stokes_flow?;
    if !(u.is_finite() && u > 0.0 && mu.is_finite() && mu > 0.0) {
        return None;
    }
    let p = &run.config.particles;
    let d = match p.shape {
        super::ShapeKind::Sphere => crate::coupling::StokesDiameter::VolumeEquivalent(p.diameter),
        super::ShapeKind::Cylinder => crate::coupling::StokesDiameter::CylinderDiameter(p.diameter),
    };
    Some(crate::erosion::StokesReport::new(p.material.density, d, u, mu, 2.0 * bend.pipe_radius))
}

/// (time, file) of a `<DataSet timestep="..." ... file="..."/>` line of a series written by
/// [`PvdSeries::write`].
fn pvd_entry(line: &str) -> Option<(f64, String)> {
    let attr = |name: &str| {
        let start = line.find(&format!("{name}=\""))? + name.len() + 2;
        let len = line[start..].find('"')?;
        Some(&line[start..start + len])
    };
    if !line.trim_start().starts_with("<DataSet") {
        return None;
    }
    Some((attr("timestep")?.parse().ok()?, attr("file")?.to_string()))
}
