//! Parallel coupled runs end to end (issue 16 §1-§2): the shipped elbow through
//! `foam-case/elbow/Allrun --np 2` and `--np 3` against the serial `Allrun` with the same
//! options, a parallel run restarted from its own first write (on 2 ranks, and re-decomposed
//! on 3), and the errors of a bad set-up. The in-process, bitwise comparison of the replicated
//! engine with the serial one is tests/parallel_engine.rs; here the fluid is OpenFOAM's,
//! decomposed, so the runs agree within the fluid solvers' tolerances, not bitwise.
//!
//! The three Allrun runs are made once (serial, then 2 ranks, then 3; never at the same time:
//! the machine may have 2 cores) and shared by the tests; every test that starts mpirun holds
//! [`MPI`], and every mpirun has a timeout (a hung rank fails the test instead of hanging it).
//! The whole file: 45 s on the 2-core machine, 112 s with it loaded by other jobs (after the
//! build and coupling-lib/Allwmake), before the two decomposed-particle tests, which add an
//! Allrun and two 12 ms mpiruns (about 45 s, 58 s and 74 s on the machine loaded by two other
//! jobs).
//! The runs get no LD_LIBRARY_PATH: cargo test's (target/release, target/release/deps) once
//! put whatever liberodem.so lay there before the one Allwmake installed next to
//! demPimpleFoam, whose rpath was then a RUNPATH (it yields to LD_LIBRARY_PATH): a stale one
//! failed the runs with "liberodem.so implements erodem ABI version 3". coupling-lib now links
//! with a DT_RPATH (--disable-new-dtags, Make/options); the runs here do without it anyway.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

use erodem::foam::{read_field, ScalarField};
use erodem::math::Vec3;

/// The options of every Allrun here: 8 fluid steps of 5e-4 s (500 DEM sub-steps each) from a
/// 10-iteration steady start, written at 0.002 and 0.004 s; the default feed (0.05 kg/s of
/// Ar 2 cylinders) injects about 42 clumps by the end. Short on purpose: the clumps are still
/// in the inlet leg (no wall contact), which is what makes a tight comparison possible.
const ALLRUN: &[&str] = &["--end-time", "0.004", "--steady-iterations", "10", "--writes", "2"];
const WRITES: [&str; 2] = ["0.002", "0.004"];
const END: &str = "0.004";
/// Seconds before a hung Allrun or mpirun is killed (each takes well under a minute here).
const TIMEOUT: &str = "300";

/// The erosion fields the engine writes into a time folder (rank 0 in parallel) and its
/// restart state: reconstructPar must leave them as they are.
const ENGINE_FILES: &[&str] =
    &["erosionRate", "erosionDepth", "En", "Et", "impacts", "impactErosionRate", "uniform/erodem/dem.state", "uniform/erodem/engine"];

/// One test at a time starts MPI runs.
static MPI: Mutex<()> = Mutex::new(());

struct Runs {
    _dir: tempfile::TempDir,
    serial: PathBuf,
    np2: PathBuf,
    np3: PathBuf,
    /// Allrun's standard output of the 2- and 3-rank runs.
    stdout: BTreeMap<usize, String>,
    solver: PathBuf,
}

/// The serial, 2-rank and 3-rank Allrun runs (made by the first test that asks).
fn runs() -> Option<&'static Runs> {
    static RUNS: OnceLock<Option<Runs>> = OnceLock::new();
    RUNS.get_or_init(|| {
        common::openfoam("parallel elbow runs (Allrun --np)")?;
        if Command::new("mpirun").arg("--version").output().is_err() {
            common::missing("parallel elbow runs", "no mpirun on PATH", "run scripts/install (Debian's openfoam depends on Open MPI)");
            return None;
        }
        let _mpi = MPI.lock().unwrap_or_else(|e| e.into_inner());
        let solver = common::coupling_lib::build_coupling_lib();
        let dir = tempfile::tempdir().unwrap();
        // ERODEM_PARALLEL_ELBOW_DIR=FOLDER keeps the three runs there to look at afterwards,
        // and takes them from there when a previous test run finished them (FOLDER/<name>/done).
        let keep = std::env::var_os("ERODEM_PARALLEL_ELBOW_DIR").map(PathBuf::from);
        let base = keep.clone().unwrap_or_else(|| dir.path().to_path_buf());
        let mut stdout = BTreeMap::new();
        let mut case = |name: &str, np: usize| {
            let case = base.join(name);
            if keep.is_some() && case.join("done").is_file() {
                eprintln!("{name}: the run kept in {} (ERODEM_PARALLEL_ELBOW_DIR)", case.display());
                stdout.insert(np, std::fs::read_to_string(case.join("done")).unwrap());
                return case;
            }
            if case.exists() {
                std::fs::remove_dir_all(&case).unwrap();
            }
            common::copy_shipped("foam-case/elbow", &case);
            let started = Instant::now();
            let np_args: Vec<String> = if np > 1 { vec!["--np".into(), np.to_string()] } else { vec![] };
            let out = Command::new("timeout")
                .arg(TIMEOUT)
                .arg(case.join("Allrun"))
                .args(ALLRUN)
                .args(&np_args)
                .env("ERODEM_ROOT", common::repo_root())
                .env("ERODEM_LIB", common::test_profile_cdylib())
                .env("WM_PROJECT_DIR", common::WM_PROJECT_DIR)
                .env_remove("LD_LIBRARY_PATH")
                .output()
                .expect("run Allrun");
            let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
            let log = std::fs::read_to_string(case.join("log.demPimpleFoam")).unwrap_or_default();
            assert!(out.status.success(), "Allrun {ALLRUN:?} {np_args:?} failed ({}):\n{text}\nlog.demPimpleFoam ends:\n{}", out.status, tail(&log, 40));
            eprintln!("Allrun {np_args:?}: {:.1} s", started.elapsed().as_secs_f64());
            stdout.insert(np, String::from_utf8_lossy(&out.stdout).into_owned());
            std::fs::write(case.join("done"), &stdout[&np]).unwrap();
            case
        };
        let serial = case("serial", 1);
        let np2 = case("np2", 2);
        let np3 = case("np3", 3);
        Some(Runs { _dir: dir, serial, np2, np3, stdout, solver })
    })
    .as_ref()
}

fn tail(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// `timeout TIMEOUT mpirun -np N demPimpleFoam -parallel -case CASE` with the environment Open
/// MPI needs as root; (succeeded, stdout + stderr).
fn mpirun(solver: &Path, case: &Path, np: usize) -> (bool, String) {
    let started = Instant::now();
    let out = Command::new("timeout")
        .args([TIMEOUT, "mpirun", "-np", &np.to_string(), "--oversubscribe"])
        .arg(solver)
        .arg("-parallel")
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", common::WM_PROJECT_DIR)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .expect("mpirun");
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    // timeout's status 124: the run hung (the one thing these tests must never see).
    assert_ne!(out.status.code(), Some(124), "mpirun -np {np} in {} hung (killed after {TIMEOUT} s):\n{}", case.display(), tail(&log, 40));
    eprintln!("mpirun -np {np} {}: {:.1} s", case.display(), started.elapsed().as_secs_f64());
    (out.status.success(), log)
}

/// Copies a finished run (its whole folder) to `to`.
fn copy_case(from: &Path, to: &Path) {
    let status = Command::new("cp").arg("-a").arg(from).arg(to).status().unwrap();
    assert!(status.success(), "cp -a {} {}", from.display(), to.display());
}

/// A body's state in postProcessing/dem/particles.csv.
#[derive(Clone, Copy, Debug)]
struct Body {
    x: Vec3,
    v: Vec3,
}

/// The bodies of postProcessing/dem/particles.csv at time `t`, by id.
fn particles(case: &Path, t: &str) -> BTreeMap<u64, Body> {
    let path = case.join("postProcessing/dem/particles.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..8], &["time", "id", "x", "y", "z", "vx", "vy", "vz"], "{}: header", path.display());
    let t: f64 = t.parse().unwrap();
    let mut out = BTreeMap::new();
    for line in text.lines().skip(1) {
        let v: Vec<&str> = line.split(',').collect();
        let f = |k: usize| v[k].parse::<f64>().unwrap_or_else(|e| panic!("{}: `{line}`: {e}", path.display()));
        if (f(0) - t).abs() > 1e-9 * t {
            continue;
        }
        let id: u64 = v[1].parse().unwrap();
        let old = out.insert(id, Body { x: Vec3::new(f(2), f(3), f(4)), v: Vec3::new(f(5), f(6), f(7)) });
        assert!(old.is_none(), "{}: id {id} twice at t = {t}", path.display());
    }
    out
}

/// Largest |dx| and |dv| between two runs' bodies at one time, after checking they hold the
/// same ids.
fn differences(what: &str, a: &BTreeMap<u64, Body>, b: &BTreeMap<u64, Body>) -> (f64, f64) {
    assert!(!a.is_empty(), "{what}: no particles");
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "{what}: not the same particle ids");
    let mut d = (0.0f64, 0.0f64);
    for (id, p) in a {
        let q = &b[id];
        d.0 = d.0.max((p.x - q.x).norm());
        d.1 = d.1.max((p.v - q.v).norm());
    }
    d
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

/// The particle counts of a run at its end: summary.json's and statistics.json's.
fn counts(case: &Path) -> Vec<(String, serde_json::Value)> {
    counts_at(case, END)
}

/// [`counts`] of a run that ends at `end`.
fn counts_at(case: &Path, end: &str) -> Vec<(String, serde_json::Value)> {
    let summary = json(&case.join("postProcessing/erosion").join(end).join("summary.json"));
    let stats = json(&case.join("postProcessing/dem/statistics.json"));
    let mut out = Vec::new();
    for k in ["injected", "particles_through_elbow", "left_through_outlets", "lost", "particle_wall_collisions", "particle_particle_collisions"] {
        out.push((format!("summary.{k}"), summary[k].clone()));
    }
    for k in ["particles", "injected", "left_through_outlets", "lost", "non_finite", "steps"] {
        out.push((format!("statistics.{k}"), stats[k].clone()));
    }
    assert!(out.iter().all(|(_, v)| v.is_u64()), "{}: missing counts {out:?}", case.display());
    out
}

/// Largest |U_a - U_b| over the cells and largest |p_a - p_b| of two runs at `t`.
fn fluid_differences(a: &Path, b: &Path, t: &str, n: usize) -> (f64, f64) {
    let u = |c: &Path| read_field::<Vec3>(&c.join(t).join("U")).unwrap().internal.values(n).unwrap();
    let p = |c: &Path| read_field::<f64>(&c.join(t).join("p")).unwrap().internal.values(n).unwrap();
    let du = u(a).iter().zip(u(b)).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
    let dp = p(a).iter().zip(p(b)).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    (du, dp)
}

/// Tolerances of a parallel run against the serial one, from the solvers' tolerances (see
/// [`parallel_runs_match_the_serial_one`]): position (m), velocity (m/s).
const TOL_DX: f64 = 1e-5;
const TOL_DV: f64 = 2e-3;

/// 2 and 3 ranks against the serial run. The decomposed fluid is not the serial one bit for
/// bit: its pressure solve (deflatedPCG, fvSolution.pimple: absolute tolerance 1e-7 on the
/// normalised residual, relTol 0.05 then 0 in the final corrector) converges to the same
/// tolerance along another path (the DIC preconditioner and the coarse space are cut at the
/// processor faces), and U, k, epsilon (smoothSolver symGaussSeidel, tolerance 1e-7, relTol
/// 0.1) sweep each processor's cells separately. The fluid difference is measured below; the
/// particles feel it through drag with a response time rho_p d^2 / (18 mu) = 3000 x 1e-6 /
/// (18 x 1.003e-3) = 0.17 s, far longer than the 4 ms run, so |dv| stays below the fluid's
/// |dU| and |dx| below |dv| x 4 ms. Measured at 0.004 s: fluid max |dU| 1.8e-4 m/s (2 ranks),
/// 3.0e-4 m/s (3 ranks), max |dp| 7.5e-3 m2/s2 (kinematic, of a 7.6 m2/s2 drop: the solves'
/// tolerance); particles max |dv| 6.5e-5 and 1.3e-4 m/s, max |dx| 1.9e-7 and 3.9e-7 m. The
/// tolerances: TOL_DV 2e-3 m/s, 15 times the largest |dv| measured and 0.05 % of the 4 m/s
/// flow; TOL_DX 1e-5 m, 1 % of the clump's diameter and about TOL_DV x 4 ms. A bug in the gathering of the fluid fields (a rank's cells
/// in another's place) puts clumps in cells whose velocity differs by O(1 m/s): far above both.
#[test]
fn parallel_runs_match_the_serial_one() {
    let Some(r) = runs() else { return };
    let mesh = erodem::mesh::Mesh::read(&r.serial).unwrap();
    let n = mesh.n_cells();
    let serial_counts = counts(&r.serial);
    for (np, case) in [(2, &r.np2), (3, &r.np3)] {
        let log = std::fs::read_to_string(case.join("log.demPimpleFoam")).unwrap();
        assert!(log.contains(&format!("erodem: parallel run on {np} ranks")), "np {np}: {}", tail(&log, 20));
        let steps: Vec<&str> = log.lines().filter(|l| l.starts_with("erodem: t = ")).collect();
        assert_eq!(steps.len(), 8, "np {np}: one progress line per fluid step");
        assert!(steps.iter().all(|l| l.contains(&format!("ranks {np} (wait "))), "np {np}: {steps:?}");
        // Allrun's summary of the run found its last progress line in the merged output of
        // the ranks.
        let stdout = &r.stdout[&np];
        assert!(stdout.contains(&format!("demPimpleFoam on {np} ranks: 8 fluid steps")), "{stdout}");
        assert!(stdout.contains("last step: erodem: t = 4.000000e-03 s"), "np {np}: Allrun missed the last step:\n{stdout}");
        for f in ["log.decomposePar", "log.reconstructPar", "system/decomposeParDict"] {
            assert!(case.join(f).is_file(), "np {np}: no {f}");
        }
        for k in 0..np {
            for f in ["U", "U_0"] {
                assert!(case.join(format!("processor{k}/{END}/{f}")).is_file(), "np {np}: processor{k} has no {END}/{f}");
            }
        }
        let run: serde_json::Value = json(&case.join("erodem-run.json"));
        assert_eq!(run["ranks"], np, "erodem-run.json");

        // What rank 0 wrote and reconstructPar must keep, next to the reconstructed fluid.
        for t in WRITES {
            for f in ENGINE_FILES.iter().chain(&["U", "U_0", "p", "alpha", "Ksl", "Sexp"]) {
                assert!(case.join(t).join(f).is_file(), "np {np}: {t}/{f} missing after reconstructPar");
            }
            assert!(case.join("postProcessing/erosion").join(t).join("summary.json").is_file(), "np {np}: no summary.json at {t}");
            // The erosion fields hold the same values as the serial run's (none eroded yet).
            for f in ["erosionRate", "erosionDepth", "En", "Et", "impacts"] {
                let a: ScalarField = read_field(&case.join(t).join(f)).unwrap();
                let b: ScalarField = read_field(&r.serial.join(t).join(f)).unwrap();
                assert_eq!(a.internal, b.internal, "np {np}: {t}/{f} differs from the serial run's");
                for (pa, pb) in a.boundary.iter().zip(&b.boundary) {
                    // (name, type, value): the rest of a patch entry names its file
                    assert_eq!((&pa.name, &pa.kind, &pa.value), (&pb.name, &pb.kind, &pb.value), "np {np}: {t}/{f} differs from the serial run's on {}", pa.name);
                }
                assert_eq!(a.boundary.len(), b.boundary.len(), "np {np}: {t}/{f}: patches");
            }
        }
        assert_eq!(counts(case), serial_counts, "np {np}: particle counts differ from the serial run's");

        let (du, dp) = fluid_differences(case, &r.serial, END, n);
        for t in WRITES {
            let (a, b) = (particles(case, t), particles(&r.serial, t));
            let (dx, dv) = differences(&format!("np {np} at {t}"), &a, &b);
            eprintln!("np {np} vs serial at {t} s: {} particles, max |dx| {dx:.2e} m, max |dv| {dv:.2e} m/s", a.len());
            assert!(dx < TOL_DX && dv < TOL_DV, "np {np} at {t}: max |dx| {dx:e} m, |dv| {dv:e} m/s against the serial run");
        }
        eprintln!("np {np} vs serial at {END} s: fluid max |dU| {du:.2e} m/s, max |dp| {dp:.2e} m2/s2 (kinematic)");
        // The fluid itself: the same flow within the solvers' tolerances (a mis-mapped field
        // would differ by O(1 m/s)); 1e-2 m/s is 0.25 % of the 4 m/s inlet.
        assert!(du < 1e-2, "np {np}: fluid U differs from the serial run's by {du:e} m/s");
    }
}

/// A copy of a finished run with its last write removed (root and processor folders) and
/// `startFrom latestTime`, so that it restarts from its first write.
fn restart_copy(from: &Path, to: &Path) {
    copy_case(from, to);
    // The restart's fluid needs U's old time level (demPimpleFoam writes it with U).
    assert!(to.join(WRITES[0]).join("U_0").is_file(), "{}: no {}/U_0", from.display(), WRITES[0]);
    for entry in std::fs::read_dir(to).unwrap() {
        let dir = entry.unwrap().path();
        if dir.file_name().unwrap().to_string_lossy().starts_with("processor") {
            std::fs::remove_dir_all(dir.join(END)).unwrap();
        }
    }
    std::fs::remove_dir_all(to.join(END)).unwrap();
    let control = to.join("system/controlDict");
    let text = std::fs::read_to_string(&control).unwrap() + "\nstartFrom latestTime;\n";
    std::fs::write(&control, text).unwrap();
}

/// Checks a restarted run's log and compares its end with the continuous 2-rank run's;
/// returns (max |dx|, max |dv|) at the end.
fn check_restart(what: &str, case: &Path, continuous: &Path, np: usize, log: &str) -> (f64, f64) {
    let first = WRITES[0];
    let at_restart = particles(continuous, first).len();
    // The whole line: the engine writes each log line in one piece (crate::output::log_line),
    // so under mpirun it is not split around the solver's own lines.
    let line = format!(
        "erodem: restarted from {}: {at_restart} particle(s) at t = 2e-3 s, erosion accumulated since 0e0 s",
        case.join(first).join("uniform/erodem").display()
    );
    assert!(log.lines().any(|l| l == line), "{what}: no line `{line}` in the log:\n{}", tail(log, 60));
    if np > 1 {
        assert!(log.contains(&format!("erodem: parallel run on {np} ranks")), "{what}");
    }
    let steps: Vec<&str> = log.lines().filter(|l| l.starts_with("erodem: t = ")).collect();
    assert_eq!(steps.len(), 4, "{what}: the 4 fluid steps after {first} s:\n{steps:?}");
    assert!(steps[3].starts_with("erodem: t = 4.000000e-03 s"), "{what}: {}", steps[3]);
    // particles.csv: the rows before the restart are the continuous run's, bit for bit (the
    // engine keeps them and appends).
    let (dx, dv) = differences(&format!("{what} at {first}"), &particles(case, first), &particles(continuous, first));
    assert!(dx == 0.0 && dv == 0.0, "{what}: the rows at {first} changed: {dx:e} {dv:e}");
    assert_eq!(counts(case), counts(continuous), "{what}: particle counts at the end differ from the continuous run's");
    differences(&format!("{what} at {END}"), &particles(case, END), &particles(continuous, END))
}

/// Restart tolerances against the continuous run: position (m), velocity (m/s); see
/// [`parallel_run_restarts_from_its_own_write`].
const TOL_RESTART_DX: f64 = 1e-9;
const TOL_RESTART_DV: f64 = 1e-6;

/// A 2-rank run restarted from its first write (0.002 s) on 2 ranks, and re-decomposed for 3
/// ranks and restarted on 3, against the serial run restarted the same way. Any rank count can
/// restart a run because the particles are replicated and their state is one file set in the
/// undecomposed case (`<case>/<time>/uniform/erodem`, written by rank 0); the fluid is
/// decomposePar's business (`-latestTime` decomposes the restart time for 3 ranks). So N = 3
/// from a 2-rank run works, and is checked here.
///
/// Not bitwise against the continuous run, but close: the particles restart from their exact
/// state (the rows of particles.csv up to the restart are the continuous run's, bit for bit),
/// the fluid from U, p, phi, alpha, Ksl, Sexp and U's old time level U_0 written at
/// writePrecision 10 (each value rounded by up to 5e-11 relative: 2e-10 m/s of the 4 m/s flow).
/// Measured at 0.004 s (2 ms after the restart), on the same rank count as the run: max |dx|
/// 1.4e-12 m, max |dv| 8e-10 m/s, serial and 2 ranks alike; hence TOL_RESTART_DX 1e-9 m and
/// TOL_RESTART_DV 1e-6 m/s (an iteration more or less of a solve after the perturbed start
/// stays below them, a step with another fluid state does not). Before demPimpleFoam wrote
/// U_0, the first step after a restart had DU/Dt without its dU/dt part, so another
/// virtual-mass force (on by default): 1.4e-5 m and 7.8e-3 m/s, serial and parallel alike.
/// On 3 ranks from the 2-rank run the fluid is decomposed otherwise after the restart, so that
/// restart is held to the decomposition's TOL_DX, TOL_DV against the continuous 2-rank run
/// (measured 3.1e-8 m, 4.8e-5 m/s); and every parallel restart against the serial restart
/// (measured 2.0e-7 m, 7.8e-5 m/s).
#[test]
fn parallel_run_restarts_from_its_own_write() {
    let Some(r) = runs() else { return };
    let _mpi = MPI.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();

    // The serial run restarted: the reference for what a restart changes.
    let serial = dir.path().join("restart1");
    restart_copy(&r.serial, &serial);
    let started = Instant::now();
    let out = Command::new("timeout")
        .arg(TIMEOUT)
        .arg(&r.solver)
        .arg("-case")
        .arg(&serial)
        .env("WM_PROJECT_DIR", common::WM_PROJECT_DIR)
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "serial restart failed:\n{}", tail(&log, 40));
    eprintln!("serial restart: {:.1} s", started.elapsed().as_secs_f64());
    let (dx, dv) = check_restart("serial restart", &serial, &r.serial, 1, &log);
    eprintln!("serial restart from 0.002 s vs the continuous serial run at {END} s: max |dx| {dx:.2e} m, max |dv| {dv:.2e} m/s");
    assert!(dx < TOL_RESTART_DX && dv < TOL_RESTART_DV, "serial restart: |dx| {dx:e} m, |dv| {dv:e} m/s");

    // The same 2 ranks.
    let case = dir.path().join("restart2");
    restart_copy(&r.np2, &case);
    let (ok, log) = mpirun(&r.solver, &case, 2);
    assert!(ok, "restart on 2 ranks failed:\n{}", tail(&log, 40));
    let restarts = [(2, case.clone()), (3, dir.path().join("restart3"))];
    check_parallel_restart(&restarts[0].1, 2, &log, r, &serial);

    // 3 ranks from the 2-rank run: decompose the restart time again.
    let case = &restarts[1].1;
    restart_copy(&r.np2, case);
    for entry in std::fs::read_dir(case).unwrap() {
        let dir = entry.unwrap().path();
        if dir.file_name().unwrap().to_string_lossy().starts_with("processor") {
            std::fs::remove_dir_all(dir).unwrap();
        }
    }
    let dict = case.join("system/decomposeParDict");
    let text = std::fs::read_to_string(&dict).unwrap();
    assert!(text.contains("numberOfSubdomains 2;") && text.contains("(2 1 1)"), "{text}");
    std::fs::write(&dict, text.replace("numberOfSubdomains 2;", "numberOfSubdomains 3;").replace("(2 1 1)", "(3 1 1)")).unwrap();
    let foam = common::openfoam("parallel_run_restarts_from_its_own_write").unwrap();
    foam.run(case, "decomposePar", &["-latestTime"]);
    let (ok, log) = mpirun(&r.solver, case, 3);
    assert!(ok, "restart on 3 ranks of a 2-rank run failed:\n{}", tail(&log, 40));
    check_parallel_restart(case, 3, &log, r, &serial);
}

/// A parallel restart of the 2-rank run on `np` ranks: against the continuous 2-rank run
/// (TOL_RESTART_*) and the serial restart (TOL_*).
fn check_parallel_restart(case: &Path, np: usize, log: &str, r: &Runs, serial_restart: &Path) {
    let what = format!("restart on {np} ranks");
    let (dx, dv) = check_restart(&what, case, &r.np2, np, log);
    eprintln!("{what} from the 2-rank run's 0.002 s vs the continuous 2-rank run at {END} s: max |dx| {dx:.2e} m, max |dv| {dv:.2e} m/s");
    let (tol_dx, tol_dv) = if np == 2 { (TOL_RESTART_DX, TOL_RESTART_DV) } else { (TOL_DX, TOL_DV) };
    assert!(dx < tol_dx && dv < tol_dv, "{what}: |dx| {dx:e} m, |dv| {dv:e} m/s against the continuous run");
    let (dx, dv) = differences(&format!("{what} vs the serial restart"), &particles(case, END), &particles(serial_restart, END));
    eprintln!("{what} vs the serial restart at {END} s: max |dx| {dx:.2e} m, max |dv| {dv:.2e} m/s");
    assert!(dx < TOL_DX && dv < TOL_DV, "{what}: |dx| {dx:e} m, |dv| {dv:e} m/s against the serial restart");
}

/// A bad set-up fails at once with a message that says what is wrong, on every rank, and
/// never hangs (every mpirun has a timeout; status 124 fails the test).
#[test]
fn bad_parallel_set_ups_fail_clearly() {
    let Some(r) = runs() else { return };
    let _mpi = MPI.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();

    // Decomposed for 2, run on 3: OpenFOAM's own check fires before the engine is made.
    let case = dir.path().join("ranks");
    copy_case(&r.np2, &case);
    let (ok, log) = mpirun(&r.solver, &case, 3);
    assert!(!ok, "3 ranks on a case decomposed for 2 ran:\n{}", tail(&log, 30));
    assert!(log.contains("number of processor directories = 2 is not equal to the number of processors = 3"), "{}", tail(&log, 30));

    // No undecomposed mesh at the root: the engine (every rank reads it) names the path.
    let case = dir.path().join("mesh");
    copy_case(&r.np2, &case);
    std::fs::remove_dir_all(case.join("constant/polyMesh")).unwrap();
    let (ok, log) = mpirun(&r.solver, &case, 2);
    assert!(!ok, "a parallel run without constant/polyMesh at the root ran:\n{}", tail(&log, 30));
    let message = format!("{}: no undecomposed mesh", case.join("constant/polyMesh").display());
    for rank in 0..2 {
        assert!(log.contains(&format!("[{rank}] erodem_engine_new_parallel failed with ERODEM_ERR_CASE")), "rank {rank}:\n{}", tail(&log, 40));
    }
    assert!(log.contains(&message), "no `{message}`:\n{}", tail(&log, 40));
}

/// Allrun of the shipped elbow in `case` (fresh) with [`ALLRUN`] and `extra`; the caller holds
/// [`MPI`].
fn allrun(case: &Path, extra: &[&str]) -> String {
    common::copy_shipped("foam-case/elbow", case);
    let out = Command::new("timeout")
        .arg(TIMEOUT)
        .arg(case.join("Allrun"))
        .args(ALLRUN)
        .args(extra)
        .env("ERODEM_ROOT", common::repo_root())
        .env("ERODEM_LIB", common::test_profile_cdylib())
        .env("WM_PROJECT_DIR", common::WM_PROJECT_DIR)
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .expect("run Allrun");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(case.join("log.demPimpleFoam")).unwrap_or_default();
    assert!(out.status.success(), "Allrun {ALLRUN:?} {extra:?} failed ({}):\n{text}\nlog.demPimpleFoam ends:\n{}", out.status, tail(&log, 40));
    text
}

/// The decomposed particles (`Allrun --np 2 --particles decomposed`: `parallel { particles
/// decomposed; }`, docs/parallel.md) on 2 real MPI ranks against the replicated mode on the
/// same 2 ranks (the shared `--np 2` run): the elbow of [`ALLRUN`] (about 42 clumps injected at
/// the inlet by 4 ms), both with Allrun's own demProperties (`weightUpdate fluidStep`). The
/// same fluid decomposition and solvers; the particle step differs only by the deposits' sums
/// grouped by rank (round-off in alpha_f, K_sl, S_exp of 1e-16 relative), which the fluid's
/// converged solves carry into U and p below their tolerance, and the particles follow the
/// fluid with a relaxation time of 0.17 s (see [`TOL_DX`]). So: the same ids and counts
/// exactly; positions and velocities within the tolerances of a parallel run against the
/// serial one, which bound a difference of the fluid up to the solvers' tolerance.
#[test]
fn decomposed_particles_on_two_ranks_match_the_replicated_mode() {
    let Some(r) = runs() else { return };
    let _mpi = MPI.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let (rep, dec) = (&r.np2, &dir.path().join("decomposed"));
    let started = Instant::now();
    let out = allrun(dec, &["--np", "2", "--particles", "decomposed"]);
    eprintln!("Allrun --np 2 --particles decomposed: {:.1} s", started.elapsed().as_secs_f64());
    assert!(out.contains("particles decomposed over 2 ranks"), "Allrun says the mode: {out}");
    let props = std::fs::read_to_string(dec.join("constant/demProperties")).unwrap();
    assert!(props.contains("weightUpdate    fluidStep;") && props.contains("particles       decomposed;"), "Allrun's demProperties with the decomposed mode: {props}");
    assert!(!std::fs::read_to_string(rep.join("constant/demProperties")).unwrap().contains("parallel"), "the replicated run writes no `parallel` entry");
    assert_eq!(json(&dec.join("erodem-run.json"))["particles"], "decomposed");
    assert_eq!(json(&rep.join("erodem-run.json"))["particles"], "replicated");
    let log = std::fs::read_to_string(dec.join("log.demPimpleFoam")).unwrap();
    assert!(log.contains("erodem: parallel run on 2 ranks"), "{}", tail(&log, 20));
    assert!(log.contains("erodem: particles decomposed over 2 ranks") && log.contains("rank 0 injects"), "the decomposed mode: {}", tail(&log, 20));
    assert!(!log.contains("every rank advances all particles"), "the start-up lines name the decomposed mode only: {}", tail(&log, 20));
    let log = std::fs::read_to_string(rep.join("log.demPimpleFoam")).unwrap();
    assert!(!log.contains("particles decomposed") && log.contains("erodem: particles replicated on 2 ranks"), "the replicated mode: {}", tail(&log, 20));
    assert_eq!(counts(dec), counts(rep), "particle counts of the decomposed mode against the replicated one");
    for t in WRITES {
        let (a, b) = (particles(dec, t), particles(rep, t));
        let (dx, dv) = differences(&format!("decomposed vs replicated at {t}"), &a, &b);
        eprintln!("decomposed vs replicated, 2 ranks, at {t} s: {} particles, max |dx| {dx:.2e} m, max |dv| {dv:.2e} m/s", a.len());
        assert!(dx < TOL_DX && dv < TOL_DV, "at {t}: max |dx| {dx:e} m, |dv| {dv:e} m/s against the replicated mode");
        // Both write the serial restart state.
        assert!(dec.join(t).join("uniform/erodem/dem.state").is_file(), "{t}: no restart state");
    }
    let mesh = erodem::mesh::Mesh::read(rep).unwrap();
    let (du, dp) = fluid_differences(dec, rep, END, mesh.n_cells());
    eprintln!("decomposed vs replicated at {END} s: fluid max |dU| {du:.2e} m/s, max |dp| {dp:.2e} m2/s2");
    assert!(du < 1e-2, "fluid U differs by {du:e} m/s");
}

/// The migration run's end, write interval and demProperties edits (see
/// [`decomposed_particles_migrate_across_a_cut_of_the_inlet_leg_as_in_the_replicated_mode`]).
const MIGRATION_END: &str = "0.012";
const MIGRATION_WRITES: [&str; 3] = ["0.004", "0.008", "0.012"];
const MIGRATION_PROPS: [(&str, &str); 4] =
    [("timeStep        1e-6;", "timeStep        2e-6;"), ("subSteps        500;", "subSteps        250;"), ("endTime         0.004;", "endTime         0.012;"), ("massFlowRate    0.05;", "massFlowRate    0.02;")];

/// A copy of the finished 2-rank run `from` ready to run again from 0 on the decomposition
/// `rank` (per cell; decomposePar's `manual` method), with `mode` particles and the edits of
/// [`MIGRATION_PROPS`], to [`MIGRATION_END`]: the later time folders, the output and the
/// processor folders removed.
fn redecomposed_copy(foam: &common::OpenFoam, from: &Path, to: &Path, rank: &[usize], mode: &str) {
    copy_case(from, to);
    for entry in std::fs::read_dir(to).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("processor") || WRITES.contains(&name.as_str()) || name == "postProcessing" {
            std::fs::remove_dir_all(&path).unwrap();
        }
    }
    let list: String = rank.iter().map(|r| format!("{r}\n")).collect();
    std::fs::write(to.join("constant/cellDecomposition"), format!("FoamFile {{ version 2.0; format ascii; class labelList; object cellDecomposition; }}\n{}\n(\n{list})\n", rank.len())).unwrap();
    std::fs::write(
        to.join("system/decomposeParDict"),
        "FoamFile { version 2.0; format ascii; class dictionary; object decomposeParDict; }\nnumberOfSubdomains 2;\nmethod manual;\nmanualCoeffs { dataFile \"cellDecomposition\"; }\n",
    )
    .unwrap();
    foam.run(to, "decomposePar", &["-force"]);
    let props = to.join("constant/demProperties");
    let mut text = std::fs::read_to_string(&props).unwrap();
    assert!(!text.contains("parallel"), "{}: Allrun's replicated demProperties", props.display());
    for (old, new) in MIGRATION_PROPS {
        assert!(text.contains(old), "{}: no `{old}`", props.display());
        text = text.replace(old, new);
    }
    std::fs::write(&props, format!("{text}\nparallel {{ particles {mode}; }}\n")).unwrap();
    let control = to.join("system/controlDict");
    let text = std::fs::read_to_string(&control).unwrap() + &format!("\nendTime {MIGRATION_END};\nwriteInterval {};\n", MIGRATION_WRITES[0]);
    std::fs::write(&control, text).unwrap();
}

/// The last `erodem: particles N (ranks a/b), migrations so far M` line of a decomposed run's
/// log: (N, [a, b], M).
fn last_rank_counts(log: &str) -> (u64, Vec<u64>, u64) {
    let line = log.lines().rev().find(|l| l.starts_with("erodem: particles ") && l.contains("migrations so far")).unwrap_or_else(|| panic!("no rank counts line: {}", tail(log, 20)));
    let num = |t: &str| t.trim_matches(|c: char| !c.is_ascii_digit()).parse::<u64>().unwrap_or_else(|e| panic!("`{line}`: {e}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    let ranks: Vec<u64> = words[4].trim_end_matches("),").split('/').map(num).collect();
    (num(words[2]), ranks, num(words.last().unwrap()))
}

/// Clumps migrating on real MPI ranks: the elbow of [`ALLRUN`] decomposed (`manual`) with
/// its cut across the inlet leg at the downstream face of the first cell layer (rank 0 that
/// layer, the inlet patch's cells, so that it injects; rank 1 the rest). The coarse mesh's first
/// layer is 29.5 mm long, which the clumps, injected at the fluid's velocity (up to 4 m/s),
/// cross after 7 ms or more: so the run goes to 12 ms, with a DEM step of 2e-6 s (250
/// sub-steps; a fifth of the clumps' Rayleigh time of 9e-6 s, and a drift of 8e-6 m per step,
/// within the ghost rule's skin/2 of 5e-5 m) and 0.02 kg/s (about 50 clumps) to keep it short.
/// `--particles decomposed` against `replicated` on the same decomposition. Checked: migrations happened (the engine's count, summed over the
/// ranks, from rank 0's log), each id once at each write (`particles`), injected = in the
/// domain + out + lost at the end, and the decomposed run against the replicated run within
/// the tolerances of a parallel run against the serial one ([`TOL_DX`], [`TOL_DV`]): the
/// particle states of the two modes differ only through the fluid, whose fields now differ
/// by the round-off of the deposits grouped by rank (1e-16 relative: rank 1's bodies deposit
/// into rank 0's cells and back), which the converged solves carry into U and p below the
/// solvers' tolerance; that is the difference those tolerances bound (measured values are
/// printed).
#[test]
fn decomposed_particles_migrate_across_a_cut_of_the_inlet_leg_as_in_the_replicated_mode() {
    let Some(foam) = common::openfoam("decomposed_particles_migrate_across_a_cut_of_the_inlet_leg_as_in_the_replicated_mode") else { return };
    let Some(r) = runs() else { return };
    let _mpi = MPI.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let mesh = erodem::mesh::Mesh::read(&r.np2).unwrap();
    let inlet = &mesh.patches()[mesh.patch_index("inlet").unwrap()];
    let xs: Vec<f64> = inlet.faces().map(|f| mesh.face_centres()[f].x).collect();
    let (x_in, x_max) = (xs.iter().copied().fold(f64::INFINITY, f64::min), xs.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    assert!(x_max - x_in < 1e-9, "the inlet is a plane of constant x ({x_in} to {x_max})");
    let first = mesh.cell_centres().iter().map(|c| c.x).fold(f64::INFINITY, f64::min);
    let cut = x_in + 2.0 * (first - x_in);
    let rank: Vec<usize> = mesh.cell_centres().iter().map(|c| usize::from(c.x >= cut)).collect();
    let on_0 = rank.iter().filter(|&&k| k == 0).count();
    eprintln!("cut at x = {cut:.4} m (inlet at {x_in:.4} m): rank 0 {on_0} cells, rank 1 {}", rank.len() - on_0);
    assert!(on_0 > 0 && inlet.faces().all(|f| rank[mesh.owner()[f] as usize] == 0), "rank 0 owns the inlet's cells");
    let mut cases = Vec::new();
    for mode in ["replicated", "decomposed"] {
        let case = dir.path().join(mode);
        redecomposed_copy(&foam, &r.np2, &case, &rank, mode);
        let (ok, log) = mpirun(&r.solver, &case, 2);
        assert!(ok, "mpirun -np 2, particles {mode}, the cut at the inlet:\n{}", tail(&log, 40));
        std::fs::write(case.join("log.demPimpleFoam"), &log).unwrap();
        cases.push((case, log));
    }
    let ((rep, _), (dec, log)) = (&cases[0], &cases[1]);
    let (total, by_rank, migrations) = last_rank_counts(log);
    let stats = json(&dec.join("postProcessing/dem/statistics.json"));
    let get = |k: &str| stats[k].as_u64().unwrap_or_else(|| panic!("statistics.json: no {k}"));
    eprintln!(
        "decomposed, cut at the inlet: {migrations} migrations; at the end {total} particles (ranks {by_rank:?}), injected {}, left {}, lost {}",
        get("injected"),
        get("left_through_outlets"),
        get("lost")
    );
    assert!(migrations >= 10, "clumps cross the cut: {migrations} migrations");
    assert!(by_rank[1] > 0, "rank 1 owns clumps at the end: {by_rank:?}");
    assert_eq!(total, get("particles"), "the ranks' bodies are the written particle count");
    assert_eq!(get("injected"), get("particles") + get("left_through_outlets") + get("lost"), "injected = in the domain + out + lost");
    assert_eq!(counts_at(dec, MIGRATION_END), counts_at(rep, MIGRATION_END), "particle counts of the decomposed mode against the replicated one");
    for t in MIGRATION_WRITES {
        let (a, b) = (particles(dec, t), particles(rep, t));
        let (dx, dv) = differences(&format!("cut at the inlet, decomposed vs replicated at {t}"), &a, &b);
        let downstream = a.values().filter(|p| p.x.x >= cut).count();
        eprintln!("cut at the inlet, decomposed vs replicated at {t} s: {} particles ({downstream} past the cut), max |dx| {dx:.2e} m, max |dv| {dv:.2e} m/s", a.len());
        assert!(dx < TOL_DX && dv < TOL_DV, "at {t}: max |dx| {dx:e} m, |dv| {dv:e} m/s against the replicated mode");
    }
    let (du, dp) = fluid_differences_decomposed(dec, rep, MIGRATION_END);
    eprintln!("cut at the inlet, decomposed vs replicated at {MIGRATION_END} s: fluid max |dU| {du:.2e} m/s, max |dp| {dp:.2e} m2/s2 (processor fields)");
    assert!(du < 1e-2, "fluid U differs by {du:e} m/s");
}

/// [`fluid_differences`] of two runs not reconstructed, over their processor folders (the same
/// decomposition).
fn fluid_differences_decomposed(a: &Path, b: &Path, t: &str) -> (f64, f64) {
    let mut d = (0.0f64, 0.0f64);
    for k in 0..2 {
        let p = format!("processor{k}");
        let n = erodem::foam::read_labels(&a.join(&p).join("constant/polyMesh/cellProcAddressing")).unwrap().len();
        let (du, dp) = fluid_differences(&a.join(&p), &b.join(&p), t, n);
        d = (d.0.max(du), d.1.max(dp));
    }
    d
}
