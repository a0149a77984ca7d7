//! The validation cases of foam-case/validation (issue 17 §1) through `scripts/validate`, as a
//! user runs them, against references the script computes itself (independently of erodem's
//! Rust code; docs/validation.md):
//! - settling: demPimpleFoam with one 100 µm sphere settling from rest in a quiescent fluid
//!   (CFDEMcoupling's settlingTestMPI set-up), Schiller-Naumann and Haider-Levenspiel drag,
//!   against the ODE of each law's own balance: the velocity at 0.1 s (six relaxation times)
//!   within 1 % of the ODE's, the largest difference over the 40 writes within 1 % of the
//!   terminal velocity (measured 0.25 %: the fluid the particle drags along in two-way coupling,
//!   4 mm cells, and the DEM step's lag dt/2tau = 3e-4);
//! - clumpSettling: Table 1's Ar 2 clump settling broadside in water, Haider-Levenspiel and
//!   Ganser (isometric and projected-area K1), against the balance with virtual mass: 2 %
//!   (measured 0.4-0.5 %, the water it drags along in 8 mm cells), and no spin (the model puts
//!   no torque on a body that does not spin, so it keeps its orientation);
//! - elbowPressureDrop: the coarse elbow's steady water flow at 4 m/s (simpleFoam in a copy of
//!   foam-case/elbow) against Haaland's smooth-pipe friction and Rennels & Hudson's bend loss:
//!   5 % (measured 0.4 % below);
//! - pipe: the elbow's straight pipe, periodic, fully developed at 4 m/s, against Haaland's
//!   smooth-pipe friction: 5 % (the correlations' 3 % spread and the wall functions' few %);
//! - packedBedReduced: CFDEMcoupling's ErgunTestMPI set-up with 2,500 spheres in a cylinder of
//!   radius 6.925 mm (the full case, 10,000 spheres, runs from scripts/validate packedBed): the
//!   pressure drop at 0.002-0.02 m/s against min(Ergun with the bed's own voidage and height,
//!   the buoyant weight per area), 10-15 %, and the minimum fluidisation velocity, 20 %.
//!
//! Entries that fail and are known to (KNOWN_FAILURES: each a finding written up in
//! docs/validation.md) are allowed to fail, and only those; one of them that holds fails the
//! test too, so that the list and the docs are updated when the cause is fixed.

mod common;

/// (case, quantity, why): entries that fail their reference, each a finding of
/// docs/validation.md.
const KNOWN_FAILURES: &[(&str, &str, &str)] = &[
    // 0.56-0.60 of Ergun: the cell velocities in the bed do not carry the flux (the
    // pressure-gradient force's reaction is a cell-centred source), so the drag is low; the
    // fluidised point (0.02 m/s, against the weight) holds.
    ("packedBedReduced", "pressureDrop@0.002", "fixed-bed drag from decoupled cell velocities"),
    ("packedBedReduced", "pressureDrop@0.005", "fixed-bed drag from decoupled cell velocities"),
    ("packedBedReduced", "pressureDrop@0.01", "fixed-bed drag from decoupled cell velocities"),
    ("packedBedReduced", "minimumFluidisationVelocity", "fixed-bed drag from decoupled cell velocities"),
    // 5.8 % below Haaland: realizable k-epsilon with standard wall functions (y+ 48); standard
    // k-epsilon gives 1.4 % below on the same mesh.
    ("pipe", "pressureGradient@4", "realizable k-epsilon's wall friction"),
];

use std::process::Command;

#[test]
fn validation_cases_hold() {
    let test = "validation_cases_hold";
    let Some(_foam) = common::openfoam(test) else { return };
    // scripts/validate runs with the Python of $ERODEM_DEPS/venv (scripts/install makes it).
    let deps = std::env::var_os("ERODEM_DEPS")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::PathBuf::from(std::env::var_os("HOME").unwrap_or_default()).join(".local/share/erodem"));
    let py = deps.join("venv/bin/python");
    if !py.exists() {
        common::missing(test, &format!("no post-processing venv at {}", py.display()), "run scripts/install");
        return;
    }
    // The cases as shipped, in a folder of their own (never what a run left in the checkout).
    let dir = tempfile::tempdir().unwrap();
    common::copy_shipped("foam-case/validation", dir.path());
    let lib = common::test_profile_cdylib();
    // What CI runs: everything but the full packedBed (10,000 spheres, minutes).
    let out = Command::new(common::repo_root().join("scripts/validate"))
        .args(["settling", "clumpSettling", "elbowPressureDrop", "pipe", "packedBedReduced"])
        .arg("--root")
        .arg(dir.path())
        .env("ERODEM_LIB", &lib)
        .env("ERODEM_ROOT", common::repo_root())
        .env("WM_PROJECT_DIR", common::WM_PROJECT_DIR)
        .output()
        .expect("scripts/validate");
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    println!("{log}");
    let summary: Vec<serde_json::Value> = serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    let names: Vec<&str> = summary.iter().map(|e| e["quantity"].as_str().unwrap()).collect();
    let expected = [
        ("settling", &["SchillerNaumann", "HaiderLevenspiel"][..], &["terminalVelocity", "velocityHistoryMaxError"][..]),
        ("clumpSettling", &["HaiderLevenspiel", "Ganser", "GanserProjectedArea"][..], &["terminalVelocity", "velocityHistoryMaxError", "maxAngularSpeed"][..]),
    ];
    assert!(summary.iter().any(|e| e["case"] == "elbowPressureDrop" && e["quantity"] == "pressureDrop@4"), "elbow pressure drop missing: {names:?}");
    assert!(summary.iter().any(|e| e["case"] == "pipe" && e["quantity"] == "pressureGradient@4"), "pipe pressure gradient missing: {names:?}");
    for q in ["pressureDrop@0.002", "pressureDrop@0.005", "pressureDrop@0.01", "pressureDrop@0.02", "minimumFluidisationVelocity"] {
        assert!(summary.iter().any(|e| e["case"] == "packedBedReduced" && e["quantity"] == q), "packedBedReduced {q} missing: {names:?}");
    }
    for (case, laws, quantities) in expected {
        for law in laws {
            for q in quantities {
                let name = format!("{q}@{law}");
                assert!(summary.iter().any(|e| e["case"] == case && e["quantity"] == name.as_str()), "{case} {name} missing: {names:?}");
            }
        }
    }
    for e in &summary {
        for key in ["case", "quantity", "unit", "measured", "reference", "tolerance", "holds"] {
            assert!(e.get(key).is_some(), "entry without {key}: {e}");
        }
        let (m, r, tol) = (e["measured"].as_f64().unwrap(), e["reference"].as_f64().unwrap(), e["tolerance"].as_f64().unwrap());
        let scale = if r != 0.0 { r.abs() } else { 1.0 };
        let holds = (m - r).abs() <= tol * scale;
        assert_eq!(e["holds"] == true, holds, "holds as written: {e}");
        let known = KNOWN_FAILURES.iter().find(|(c, q, _)| e["case"] == *c && e["quantity"] == *q);
        match (holds, known) {
            (true, Some(_)) => panic!("{e} holds now: remove it from KNOWN_FAILURES and update docs/validation.md"),
            (false, None) => panic!("{e} fails:\n{log}"),
            (false, Some((_, _, why))) => println!("known failure ({why}): {e}"),
            (true, None) => {}
        }
    }
    let failing = summary.iter().filter(|e| e["holds"] == false).count();
    assert_eq!(out.status.success(), failing == 0, "scripts/validate's exit code against {failing} failing entries:\n{log}");
    // The Schiller-Naumann terminal velocity (its balance solved by bisection outside erodem):
    // 0.13734 m/s; the
    // run at 0.1 s within 1 % of it.
    let v = summary.iter().find(|e| e["quantity"] == "terminalVelocity@SchillerNaumann").unwrap()["measured"].as_f64().unwrap();
    assert!((v / 0.13734 - 1.0).abs() < 0.01, "terminal velocity {v}");
    for fig in ["settling.png", "clumpSettling.png", "elbowPressureDrop.png", "pipe.png", "packedBedReduced.png"] {
        assert!(dir.path().join(fig).is_file(), "no figure {fig}");
    }
}
