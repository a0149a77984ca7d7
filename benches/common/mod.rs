//! Shared by the benchmarks: the shipped elbow's mesh, generated at bench time.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The elbow case meshed at `resolution` (`coarse` or `paper`) in a temporary folder: its
/// `system/` copied with its switch files written, `makeBlockMeshDict.py` and blockMesh run. `None` (with a SKIPPED line)
/// when OpenFOAM's blockMesh is not installed.
pub fn elbow_mesh(resolution: &str) -> Option<tempfile::TempDir> {
    if !Path::new("/usr/bin/blockMesh").exists() {
        println!("SKIPPED: OpenFOAM's blockMesh is not installed (scripts/install)");
        return None;
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().expect("temporary folder");
    let case = dir.path();
    std::fs::create_dir_all(case.join("system")).unwrap();
    // The whole system folder: controlDict includes its siblings.
    for entry in std::fs::read_dir(repo.join("foam-case/elbow/system")).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_file() {
            std::fs::copy(entry.path(), case.join("system").join(entry.file_name())).unwrap();
        }
    }
    // The switch files (controlDict, fvSchemes, fvSolution) are not tracked: Allrun writes
    // them with caseFunctions' write_switch, as here (the steady set-up).
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(". '{}' && write_switch simple", repo.join("foam-case/elbow/caseFunctions").display()))
        .current_dir(case)
        .output()
        .expect("bash");
    assert!(out.status.success(), "write_switch simple: {}", String::from_utf8_lossy(&out.stderr));
    let ok = Command::new("python3")
        .arg(repo.join("foam-case/elbow/makeBlockMeshDict.py"))
        .arg(resolution)
        .arg("--output")
        .arg(case.join("system/blockMeshDict"))
        .status()
        .expect("python3");
    assert!(ok.success(), "makeBlockMeshDict.py {resolution} failed");
    let out = Command::new("blockMesh")
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .expect("blockMesh");
    assert!(out.status.success(), "blockMesh failed:\n{}", String::from_utf8_lossy(&out.stdout));
    Some(dir)
}

/// `ERODEM_BENCH_CASE` if set (a meshed case to use as is), else the elbow at `resolution`;
/// the temporary folder, if any, must be kept alive while the case is used.
pub fn case_or_elbow(resolution: &str) -> (Option<tempfile::TempDir>, PathBuf) {
    if let Some(case) = std::env::var_os("ERODEM_BENCH_CASE") {
        return (None, PathBuf::from(case));
    }
    let dir = elbow_mesh(resolution).expect("the benchmark needs OpenFOAM's blockMesh (scripts/install)");
    let case = dir.path().to_path_buf();
    (Some(dir), case)
}

/// A small deterministic generator for jitter and paths (xorshift64*), the same as the tests'.
pub struct XorShift(pub u64);

impl XorShift {
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [-1, 1).
    pub fn signed(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }
}

/// Up to `n` centres (x, y, z) [m] on a square lattice of `spacing` filling the elbow's inlet
/// leg (axis along +x, x from -0.505 m towards the bend at 0) within `r_max` of the axis,
/// row by row in x and, within a cross-section, in (y, z) order: the starting positions of
/// the benches' clumps in flight.
pub fn inlet_leg_lattice(n: usize, spacing: f64, r_max: f64) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(n);
    let m = (r_max / spacing).floor() as i32;
    let mut x = -0.505;
    while x < -0.003 && out.len() < n {
        for j in -m..=m {
            for k in -m..=m {
                let (y, z) = (j as f64 * spacing, k as f64 * spacing);
                if y * y + z * z <= r_max * r_max && out.len() < n {
                    out.push((x, y, z));
                }
            }
        }
        x += spacing;
    }
    out
}
