//! demPimpleFoam with no particles reproduces Debian's pimpleFoam (issue 6, section 3).
//!
//! Builds coupling-lib with its Allwmake (idempotent: under a second when up to date), runs
//! `/usr/bin/pimpleFoam` and `demPimpleFoam` (engine `particleFree`: alpha_f = 1, K_sl = 0,
//! S_exp = 0) on the pitzDaily RAS tutorial for the same time steps, and compares every field
//! file both write. With alpha_f = 1 every added term is a multiplication by exactly 1.0 or an
//! addition of exactly 0.0, so the files are expected byte-identical; the assertion allows
//! round-off (relative 1e-12 of each field's largest magnitude) and the test prints which held.

mod common;

use std::path::Path;
use std::time::Instant;

/// Relative tolerance on each value, scaled by the largest magnitude in the file: a few ulps
/// accumulated over the steps, far below any solver tolerance (1e-7 for p in this case).
const ROUND_OFF: f64 = 1e-12;

/// Sets the controlDict entries `key value;` (whole line) of `case`.
fn set_control(case: &Path, entries: &[(&str, &str)]) {
    let path = case.join("system/controlDict");
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (key, value) in entries {
        let line = text.lines().find(|l| l.split_whitespace().next() == Some(key)).unwrap_or_else(|| panic!("no {key}"));
        text = text.replace(line, &format!("{key} {value};"));
    }
    std::fs::write(&path, text).unwrap();
}

/// Time directories (other than 0) written in `case`.
fn written_times(case: &Path) -> Vec<String> {
    let mut times: Vec<String> = std::fs::read_dir(case)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n != "0" && n.parse::<f64>().is_ok())
        .collect();
    times.sort_by(|a, b| a.parse::<f64>().unwrap().total_cmp(&b.parse::<f64>().unwrap()));
    times
}

/// Largest difference between two OpenFOAM field files relative to the largest magnitude,
/// comparing token by token (numbers numerically, everything else exactly).
fn relative_difference(a: &str, b: &str, what: &str) -> f64 {
    let split = |s: &str| -> Vec<String> {
        s.replace(['(', ')', ';'], " ").split_whitespace().map(str::to_string).collect()
    };
    let (ta, tb) = (split(a), split(b));
    assert_eq!(ta.len(), tb.len(), "{what}: different structure");
    let (mut max_diff, mut max_mag) = (0.0f64, 0.0f64);
    for (x, y) in ta.iter().zip(&tb) {
        match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(u), Ok(v)) => {
                max_diff = max_diff.max((u - v).abs());
                max_mag = max_mag.max(u.abs());
            }
            _ => assert_eq!(x, y, "{what}: different text"),
        }
    }
    if max_mag == 0.0 { max_diff } else { max_diff / max_mag }
}

#[test]
fn dem_pimple_foam_without_particles_reproduces_pimple_foam() {
    let Some(foam) = common::openfoam("dem_pimple_foam_without_particles_reproduces_pimple_foam") else { return };
    let solver = common::coupling_lib::build_coupling_lib();

    let base = foam.tutorial("incompressible/pimpleFoam/RAS/pitzDaily");
    // About 20 adaptive steps (maxCo 5 from deltaT 1e-4), written every 5 steps at full precision.
    set_control(base.path(), &[
        ("endTime", "0.002"),
        ("writeControl", "timeStep"),
        ("writeInterval", "5"),
        ("writePrecision", "17"),
    ]);
    let transport = base.path().join("constant/transportProperties");
    let mut text = std::fs::read_to_string(&transport).unwrap();
    text.push_str("\nrho             [1 -3 0 0 0 0 0] 998.2;\n");
    std::fs::write(&transport, text).unwrap();
    std::fs::write(
        base.path().join("constant/demProperties"),
        "FoamFile { version 2.0; format ascii; class dictionary; object demProperties; }\nengine particleFree;\n",
    )
    .unwrap();
    foam.run(base.path(), "blockMesh", &[]);

    let reference = tempfile::tempdir().unwrap();
    let coupled = tempfile::tempdir().unwrap();
    common::copy_tree(base.path(), reference.path());
    common::copy_tree(base.path(), coupled.path());

    let t = Instant::now();
    let log_ref = foam.run(reference.path(), "pimpleFoam", &[]);
    let t_ref = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let log_dem = foam.run(coupled.path(), solver.to_str().unwrap(), &[]);
    let t_dem = t.elapsed().as_secs_f64();

    let steps = log_ref.lines().filter(|l| l.starts_with("Time = ")).count();
    assert!(steps >= 10, "pimpleFoam took only {steps} steps");
    assert_eq!(log_dem.lines().filter(|l| l.starts_with("Time = ")).count(), steps, "same number of steps");
    assert_eq!(
        log_dem.lines().filter(|l| l.starts_with("erodem: t = ") && l.contains(" s, particles 0, wall s: fluid")).count(),
        steps,
        "one engine step and one split line per fluid step"
    );

    let times = written_times(reference.path());
    assert!(times.len() >= 2, "expected several write times, got {times:?}");
    assert_eq!(written_times(coupled.path()), times, "same write times");
    let mut identical = true;
    for time in &times {
        for field in ["U", "p", "phi", "k", "epsilon", "nut"] {
            let a = std::fs::read_to_string(reference.path().join(time).join(field)).unwrap();
            let b = std::fs::read_to_string(coupled.path().join(time).join(field)).unwrap();
            let what = format!("{time}/{field}");
            let rel = relative_difference(&a, &b, &what);
            assert!(rel <= ROUND_OFF, "{what}: demPimpleFoam differs from pimpleFoam by {rel:e} (relative)");
            identical &= a == b;
        }
        // The particle-free engine's void fraction was written and is 1 everywhere.
        let alpha = std::fs::read_to_string(coupled.path().join(time).join("alpha")).unwrap();
        assert!(alpha.contains("internalField   uniform 1;"), "{time}/alpha is not uniform 1");
    }
    eprintln!(
        "pitzDaily, {steps} steps, write times {times:?}: pimpleFoam {t_ref:.1} s, demPimpleFoam {t_dem:.1} s; \
         U, p, phi, k, epsilon, nut {}",
        if identical { "byte-identical".to_string() } else { format!("equal within {ROUND_OFF:e} (not byte-identical)") }
    );
}

#[test]
fn dem_pimple_foam_stops_with_the_engines_message_when_demproperties_is_missing() {
    let Some(foam) = common::openfoam("dem_pimple_foam_stops_with_the_engines_message_when_demproperties_is_missing") else { return };
    let solver = common::coupling_lib::build_coupling_lib();
    let case = foam.tutorial("incompressible/pimpleFoam/RAS/pitzDaily");
    let transport = case.path().join("constant/transportProperties");
    let mut text = std::fs::read_to_string(&transport).unwrap();
    text.push_str("\nrho             [1 -3 0 0 0 0 0] 998.2;\n");
    std::fs::write(&transport, text).unwrap();
    foam.run(case.path(), "blockMesh", &[]);
    let (ok, log) = foam.run_logged(&solver, case.path(), &[]);
    assert!(!ok, "demPimpleFoam ran without constant/demProperties:\n{log}");
    assert!(log.contains("erodem_engine_new failed with ERODEM_ERR_CASE"), "{log}");
    assert!(log.contains("demProperties: not found"), "Rust's message reaches the FatalError:\n{log}");
}

#[test]
fn dem_pimple_foam_refuses_a_turbulence_model_whose_stress_it_would_drop() {
    let Some(foam) = common::openfoam("dem_pimple_foam_refuses_a_turbulence_model_whose_stress_it_would_drop") else { return };
    let solver = common::coupling_lib::build_coupling_lib();
    let case = foam.tutorial("incompressible/pimpleFoam/RAS/pitzDaily");
    let turbulence = case.path().join("constant/turbulenceProperties");
    let text = std::fs::read_to_string(&turbulence).unwrap().replace("kEpsilon;", "ShihQuadraticKE;");
    std::fs::write(&turbulence, text).unwrap();
    foam.run(case.path(), "blockMesh", &[]);
    let (ok, log) = foam.run_logged(&solver, case.path(), &[]);
    assert!(!ok, "demPimpleFoam ran ShihQuadraticKE (nonlinear stress):\n{log}");
    assert!(log.contains("turbulence model ShihQuadraticKE has a stress that is not linear-viscous"), "{log}");
}
