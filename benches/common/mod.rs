//! Shared by the benchmarks: the shipped elbow's mesh, generated at bench time; environment
//! knobs, checksums, CPU time and thread pools; the timing of `CoupledDem::step`
//! (`benches/coupled_engine.rs`, `benches/elbow_workload.rs`); the real-workload deck
//! ([`elbow_deck`]).
#![allow(dead_code)]

pub mod elbow_deck;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use erodem::coupled::{CoupledDem, CoupledEngine, CouplingFields, FluidState};
use erodem::dem::statistics::TimeSplit;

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

/// The environment variable `name` as a count, `default` when unset or not a number.
pub fn env(name: &str, default: usize) -> usize {
    std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// The environment variable `name` as a comma-separated list, `default` when unset.
pub fn env_list(name: &str, default: &str) -> Vec<String> {
    std::env::var(name).unwrap_or_else(|_| default.to_string()).split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()
}

/// FNV-1a over the bits of `values`, continuing from `h` (start with [`FNV_START`]).
pub fn checksum<'a>(values: impl Iterator<Item = &'a f64>, mut h: u64) -> u64 {
    for v in values {
        for b in v.to_bits().to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

/// The FNV-1a offset basis.
pub const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

/// CPU time of this process (s), all threads.
pub fn cpu_seconds() -> f64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_PROCESS_CPUTIME_ID)");
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// A rayon pool of `threads` threads.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

/// The 1-, 5- and 15-minute load averages of the machine (`/proc/loadavg`), as text.
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg").map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" ")).unwrap_or_else(|_| "n/a".into())
}

/// What [`time_coupled`] measured over its timed fluid steps.
pub struct CoupledTiming {
    /// Wall-clock and process CPU seconds of the timed steps.
    pub wall: f64,
    pub cpu: f64,
    /// The pipeline's stages over the timed steps (s).
    pub split: TimeSplit,
    /// The engine's deposit over the timed steps (s, `CoupledDem::deposit_seconds`).
    pub deposit: f64,
    /// Sum over the timed fluid steps of clumps x fluid step / 1e-6 s: the clump-steps the
    /// exact path takes for the same simulated time.
    pub effective_clump_steps: f64,
    /// Sub-steps taken (all clumps advanced together) over the timed steps.
    pub sub_steps: u64,
    /// Body-seconds advanced at the DEM step and on the multi-rate coarse step over the timed
    /// steps (s), and the coarse steps ended early (woken).
    pub fine_body_time: f64,
    pub coarse_body_time: f64,
    pub woken: u64,
    /// Clumps after the untimed step and after the last timed one.
    pub bodies: (usize, usize),
    /// FNV-1a of the bits of the returned alpha_f, K_sl and S_exp and of the bodies' positions
    /// and velocities after the last step: equal checksums, bit-identical results.
    pub checksum: u64,
}

/// One untimed fluid step `state(0)` (priming: forces, first weights), then `steps` timed
/// ones `state(1)`, ..., `state(steps)`.
pub fn time_coupled<'a>(e: &mut CoupledDem, steps: usize, state: impl Fn(usize) -> FluidState<'a>, out: &mut CouplingFields) -> CoupledTiming {
    e.step(&state(0), out).unwrap_or_else(|err| panic!("{err}"));
    let st0 = e.run().world.stats.clone();
    let (split0, deposit0, steps0) = (st0.seconds, e.deposit_seconds(), st0.steps);
    let bodies0 = e.n_particles();
    let mut effective = 0.0;
    let (t0, cpu0) = (Instant::now(), cpu_seconds());
    for k in 1..=steps {
        let s = state(k);
        e.step(&s, out).unwrap_or_else(|err| panic!("{err}"));
        effective += e.n_particles() as f64 * s.dt / 1e-6;
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu0;
    let b = &e.run().world.bodies;
    let h = checksum(out.alpha.iter().chain(&out.ksl).chain(&out.sexp), FNV_START);
    let h = checksum(b.position.iter().chain(&b.velocity).flat_map(|v| v.iter()), h);
    let s = e.run().world.stats.seconds;
    let split = TimeSplit {
        neighbour: s.neighbour - split0.neighbour,
        particle_contacts: s.particle_contacts - split0.particle_contacts,
        wall_contacts: s.wall_contacts - split0.wall_contacts,
        integration: s.integration - split0.integration,
        fluid: s.fluid - split0.fluid,
        sphere_positions: s.sphere_positions - split0.sphere_positions,
        bookkeeping: s.bookkeeping - split0.bookkeeping,
        multi_rate: s.multi_rate - split0.multi_rate,
    };
    CoupledTiming {
        wall,
        cpu,
        split,
        deposit: e.deposit_seconds() - deposit0,
        effective_clump_steps: effective,
        sub_steps: e.run().world.stats.steps - steps0,
        fine_body_time: e.run().world.stats.fine_body_time - st0.fine_body_time,
        coarse_body_time: e.run().world.stats.coarse_body_time - st0.coarse_body_time,
        woken: e.run().world.stats.woken - st0.woken,
        bodies: (bodies0, e.n_particles()),
        checksum: h,
    }
}

impl CoupledTiming {
    /// The split of the wall time in %: the pipeline's stages (fluid forces = sampling + force
    /// models), the engine's deposit (cell weights + sources + matching) and the rest of the
    /// engine (fields update, finish, balances).
    pub fn split_text(&self) -> String {
        let s = &self.split;
        let pc = |x: f64| x / self.wall * 100.0;
        format!(
            "neighbour {:.0}, particle contacts {:.0}, walls {:.0}, integration {:.0}, sphere positions {:.0}, fluid forces {:.0}, pipeline other {:.0}, multi-rate {:.0}, deposit {:.0}, engine other {:.0}",
            pc(s.neighbour),
            pc(s.particle_contacts),
            pc(s.wall_contacts),
            pc(s.integration),
            pc(s.sphere_positions),
            pc(s.fluid),
            pc(s.bookkeeping),
            pc(s.multi_rate),
            pc(self.deposit),
            pc(self.wall - s.total() - self.deposit),
        )
    }
}
