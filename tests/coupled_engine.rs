//! One real coupled run (issue 6 §7 in small): demPimpleFoam with `engine dem;` on the coarse
//! elbow, from a short simpleFoam start, with clumps placed in the bend flying into its outer
//! wall. Checks that it runs, that the engine writes particles, erosion fields and its restart
//! state, that the bend erodes (finite, above zero) and that no field holds a NaN, and that a
//! restart from the first write continues the particles and their erosion sums. (The fluid
//! side of an OpenFOAM restart is not bit-exact: U, U_0 and p are read back at writePrecision
//! digits, so the restarted run's erosion is compared within 10 %, not bitwise;
//! the bit-exact particle restart is tests/dem_engine_restart.rs.)

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use common::elbow_flow::{bend_case, bend_values};

/// Runs `solver` in `case`; panics with the log on failure. Returns the log.
fn run_solver(solver: &Path, case: &Path) -> String {
    let out = Command::new(solver).arg("-case").arg(case).env("WM_PROJECT_DIR", common::WM_PROJECT_DIR).output().unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "demPimpleFoam failed:\n{log}");
    log
}

#[test]
fn dem_pimple_foam_runs_clumps_into_the_bend() {
    let Some(foam) = common::openfoam("dem_pimple_foam_runs_clumps_into_the_bend") else { return };
    let solver = common::coupling_lib::build_coupling_lib();
    let case = bend_case(&foam);
    let dir = case.path();

    let started = Instant::now();
    let log = run_solver(&solver, dir);
    let seconds = started.elapsed().as_secs_f64();
    let lines: Vec<&str> = log.lines().filter(|l| l.starts_with("erodem: t = ")).collect();
    assert_eq!(lines.len(), 10, "one engine line per fluid step:\n{log}");
    assert!(lines[9].contains("particles 7,"), "{}", lines[9]);
    assert!(log.contains("starting fresh with 7 particle(s)"), "{log}");
    // The elbow case's forces have the pressure-gradient force on: the solver takes the
    // pressure term -alpha grad p from the engine (docs/coupling.md "Pressure").
    assert!(log.contains("erodem: pressure term -alpha grad(p)"), "{log}");

    for t in ["0.0005", "0.001"] {
        let time = dir.join(t);
        for f in ["erosionRate", "erosionDepth", "En", "Et", "impacts", "uniform/erodem/dem.state", "uniform/erodem/engine", "alpha", "Ksl", "Sexp", "U"] {
            assert!(time.join(f).is_file(), "{t}/{f} missing");
        }
        for f in ["alpha", "Ksl", "Sexp", "U", "p", "erosionRate", "En"] {
            let text = std::fs::read_to_string(time.join(f)).unwrap();
            assert!(!text.contains("nan") && !text.contains("inf"), "{t}/{f} holds a NaN or inf");
        }
        assert!(dir.join("postProcessing/erosion").join(t).join("summary.json").is_file());
    }
    let rate = bend_values(&dir.join("0.001/erosionRate"));
    let (sum, max) = (rate.iter().sum::<f64>(), rate.iter().copied().fold(0.0, f64::max));
    assert!(rate.iter().all(|v| v.is_finite() && *v >= 0.0) && max > 0.0, "bend erosion rate: max {max:e}");
    let csv = std::fs::read_to_string(dir.join("postProcessing/dem/particles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 7, "header + 7 bodies at each of the 2 writes");
    // Volume balance on the coupled run: the alpha_f demPimpleFoam wrote at 0.001 s (10
    // significant digits, so about 1e-10 per cell of 1 - alpha ~ 0.05: 1e-7 relative allowed)
    // holds the 7 clumps' volume.
    let mesh = erodem::mesh::Mesh::read(dir).unwrap();
    let alpha = erodem::foam::read_vol_scalar_field(&dir.join("0.001/alpha")).unwrap().internal.values(mesh.n_cells()).unwrap();
    let solid: f64 = alpha.iter().zip(mesh.cell_volumes()).map(|(a, v)| (1.0 - a) * v).sum();
    let config = erodem::dem::DemConfig::read(dir).unwrap();
    let clump = erodem::dem::particle_template(&config).unwrap().1.volume;
    let volume_error = ((solid - 7.0 * clump) / (7.0 * clump)).abs();
    assert!(volume_error < 1e-7, "solid {solid:e} vs 7 clumps {:e}", 7.0 * clump);

    // Restart from the first write: the erosion sums go on from the restored ones.
    let restart = tempfile::tempdir().unwrap();
    for entry in ["0", "constant", "system", "caseFunctions", "0.0005"] {
        let from = dir.join(entry);
        if from.is_dir() {
            common::copy_tree(&from, &restart.path().join(entry));
        } else {
            std::fs::copy(&from, restart.path().join(entry)).unwrap();
        }
    }
    let control = restart.path().join("system/controlDict");
    let text = std::fs::read_to_string(&control).unwrap() + "\nstartFrom latestTime;\n";
    std::fs::write(&control, text).unwrap();
    let log2 = run_solver(&solver, restart.path());
    assert!(log2.contains("erodem: restarted from"), "{log2}");
    assert!(log2.contains("particles 7,"), "{log2}");
    let again: f64 = bend_values(&restart.path().join("0.001/erosionRate")).iter().sum();
    eprintln!(
        "demPimpleFoam, coarse elbow, 10 steps of 1e-4 s x 20 sub-steps, 7 clumps: {seconds:.1} s; bend erosion rate sum {sum:.4e}, max {max:.4e} kg/m2/s; volume balance from the written alpha {volume_error:.1e}; restarted from 0.0005: {again:.4e}"
    );
    assert!((again - sum).abs() <= 0.1 * sum, "restarted run's bend erosion {again:e} vs {sum:e}");
}
