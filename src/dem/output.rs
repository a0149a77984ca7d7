//! Files a DEM run writes under `CASE/postProcessing/dem/` at each output time:
//! `particles.csv` (appended), `particles_<k>.vtp` with the series `particles.pvd`, and
//! `statistics.json` (rewritten); the erosion totals go through the erosion module's writer.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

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
