//! The main job, short: `foam-case/elbow/Allrun` end to end on the coarse elbow with particles
//! (issue 6, sections 4 and 7). A temporary copy of the case is meshed, the steady flow is
//! solved briefly, and demPimpleFoam runs 20 fluid steps of 5e-4 s with 500 DEM sub-steps each:
//! 44 Ar = 2 clumps start near the bend's outer wall moving into it, and more are injected at the
//! inlet. The checks are on what the run wrote, read back with erodem's own OpenFOAM reader:
//! - erosion on the `bend` patch finite, >= 0 everywhere and above zero somewhere;
//! - no NaN or infinity in any field the run wrote (fluid, coupling, erosion);
//! - volume balance: sum over cells of (1 - alpha_f) V equals the volume of the particles in
//!   the mesh (the particles.csv rows of that time times the clump volume);
//! - momentum balance: the engine's per-step balance line (force on the fluid from the returned
//!   K_sl, S_exp and U, against minus the sum of the fluid forces on the particles);
//! - the Table 3 statistics of summary.json: particles injected, wall collisions counted.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use erodem::foam::{read_field, ScalarField, VectorField};
use erodem::math::Vec3;
use erodem::mesh::Mesh;
use erodem::particles::ClumpTemplate;

/// demProperties of the run: the paper's particles and materials, subSteps 500 (DEM dt 1e-6 s
/// in fluid steps of 5e-4 s), a small feed at the inlet, and 44 clumps near the bend's outer
/// wall (bend angle 15-45 degrees, 6 mm inside the wall, moving along the bend at 4 m/s and
/// towards the outer wall at 1.5 m/s, so they hit it within about 4 ms).
fn dem_properties() -> String {
    let (d, r_bend) = (0.034, 0.136);
    let mut initial = String::new();
    for k in 0..11 {
        let theta = (15.0 + 3.0 * k as f64).to_radians();
        let rho = r_bend + 0.5 * d - 0.006;
        for y in [-0.006, -0.002, 0.002, 0.006] {
            // Bend placement (docs/elbow-case.md): centre of curvature (0, 0, R), axis +y.
            let (x, z) = (rho * theta.sin(), r_bend - rho * theta.cos());
            let along = Vec3::new(theta.cos(), 0.0, theta.sin());
            let outward = Vec3::new(theta.sin(), 0.0, -theta.cos());
            let v = along * 4.0 + outward * 1.5;
            initial.push_str(&format!(
                "    {{ position ({x:.9} {y} {z:.9}); velocity ({:.9} {:.9} {:.9}); axis (0 1 0); }}\n",
                v.x, v.y, v.z
            ));
        }
    }
    format!(
        r#"FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}
engine dem;
timeStep 1e-6;
endTime 0.01;
gravity (0 0 -9.81);
coupling {{ subSteps 500; weightUpdate fluidStep; }}
particles {{ shape cylinder; aspectRatio 2; diameter 1e-3; density 3000; shearModulus 1e8; poissonsRatio 0.25; }}
wall {{ patches (inletPipe bend outletPipe); shearModulus 2.5e10; poissonsRatio 0.32; density 7800; }}
interactions
{{
    particleParticle {{ restitution 0.5; friction 0.6; rollingFriction 0.05; }}
    particleWall {{ restitution 0.5; friction 0.4; rollingFriction 0.05; }}
}}
erosion {{ wearCoefficient 3e-3; hardness 1.275e9; }}
injection {{ patch inlet; massFlowRate 0.02; velocity fluid; seed 7; }}
outlets (outlet);
fluid {{ forces {{ drag HaiderLevenspiel; }} }}
initialParticles
(
{initial});
"#
    )
}

fn scalar(case: &Path, time: &str, name: &str) -> ScalarField {
    read_field(&case.join(time).join(name)).unwrap_or_else(|e| panic!("{time}/{name}: {e}"))
}

fn vector(case: &Path, time: &str, name: &str) -> VectorField {
    read_field(&case.join(time).join(name)).unwrap_or_else(|e| panic!("{time}/{name}: {e}"))
}

/// Every value of a field (internal and patch values) is finite.
fn assert_finite<T: erodem::foam::FieldValue>(name: &str, f: &erodem::foam::Field<T>, n_cells: usize, finite: impl Fn(&T) -> bool) {
    let internal = f.internal.values(n_cells).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(internal.iter().all(&finite), "{name}: non-finite internal value");
    for p in &f.boundary {
        if let Some(erodem::foam::FieldData::Nonuniform(v)) = &p.value {
            assert!(v.iter().all(&finite), "{name}: non-finite value on patch {}", p.name);
        }
    }
}

#[test]
fn coupled_elbow_runs_and_balances() {
    let Some(_of) = common::openfoam("coupled elbow run (Allrun)") else { return };
    let root = common::repo_root();
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("elbow");
    common::copy_shipped("foam-case/elbow", &case);
    let props = dir.path().join("demProperties.test");
    std::fs::write(&props, dem_properties()).unwrap();

    let started = Instant::now();
    let lib: PathBuf = common::test_profile_cdylib();
    let out = Command::new(case.join("Allrun"))
        .args(["--steady-iterations", "60", "--end-time", "0.01", "--writes", "2", "--dem-properties"])
        .arg(&props)
        .env("ERODEM_ROOT", &root)
        .env("ERODEM_LIB", &lib)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .expect("run Allrun");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let log = std::fs::read_to_string(case.join("log.demPimpleFoam")).unwrap_or_default();
    assert!(
        out.status.success(),
        "Allrun failed:\n{stdout}\n{stderr}\nlast lines of log.demPimpleFoam:\n{}",
        log.lines().rev().take(40).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join("\n")
    );
    eprintln!("{stdout}\nAllrun: {:.1} s", started.elapsed().as_secs_f64());

    let mesh = Mesh::read(&case).unwrap();
    let n = mesh.n_cells();
    let time = "0.01";

    // No NaN anywhere in what the run wrote.
    for name in ["p", "k", "epsilon", "nut", "alpha", "Ksl", "erosionRate", "erosionDepth", "En", "Et", "impacts"] {
        let f = scalar(&case, time, name);
        assert_finite(name, &f, n, |v| v.is_finite());
    }
    for name in ["U", "Sexp"] {
        let f = vector(&case, time, name);
        assert_finite(name, &f, n, |v| v.iter().all(|c| c.is_finite()));
    }

    // Erosion on the bend: finite, never negative, above zero somewhere.
    let rate = scalar(&case, time, "erosionRate");
    let bend = rate.patch("bend").and_then(|p| p.value.clone()).expect("erosionRate has bend values");
    let faces = mesh.patches()[mesh.patch_index("bend").unwrap()].n_faces;
    let bend = bend.values(faces).unwrap();
    let max = bend.iter().cloned().fold(0.0, f64::max);
    assert!(bend.iter().all(|v| v.is_finite() && *v >= 0.0), "bend erosion rate negative or not finite");
    assert!(max > 0.0, "no erosion on the bend after the clumps hit its outer wall");
    eprintln!("bend: max erosion rate {max:.4e} kg/(m2 s), {} of {faces} faces eroded", bend.iter().filter(|v| **v > 0.0).count());

    // Volume balance: the solid volume in alpha_f against the particles in the mesh at 0.01 s.
    let alpha = scalar(&case, time, "alpha").internal.values(n).unwrap();
    let solid: f64 = alpha.iter().zip(mesh.cell_volumes()).map(|(a, v)| (1.0 - a) * v).sum();
    let csv = std::fs::read_to_string(case.join("postProcessing/dem/particles.csv")).unwrap();
    let rows = csv.lines().skip(1).filter(|l| l.split(',').next().and_then(|t| t.parse::<f64>().ok()).is_some_and(|t| (t - 0.01).abs() < 1e-9)).count();
    let clump = ClumpTemplate::cylinder(1e-3, 2.0, ClumpTemplate::default_sphere_count(2.0)).unwrap();
    let particles = rows as f64 * clump.mass_properties.volume;
    assert!(rows > 0, "no particles in the pipe at 0.01 s");
    // alpha is written with writePrecision 10: each (1 - alpha) carries up to 5e-11 absolute, and
    // the solid sits in a few hundred cells, so 1e-6 relative is far above the writing error and
    // far below the volume of one sub-sphere (1/143 of a clump among ~90 clumps: 8e-5).
    let rel = (solid - particles).abs() / particles;
    eprintln!("volume balance: solid from alpha {solid:.9e} m3, {rows} clumps {particles:.9e} m3, relative {rel:.2e}");
    assert!(rel < 1e-6, "solid volume in alpha_f {solid:e} m3 differs from the particles' {particles:e} m3 by {rel:e}");

    // Momentum and volume balance of every fluid step, as the engine logged them from the
    // fields it returned (in memory, before OpenFOAM writes them at 10 digits). Tolerance 1e-10:
    // round-off of sums over ~100 clumps x 143 sub-spheres x 29 weighted points; the engine's
    // own tests measure 1e-14 (tests/dem_engine.rs).
    let error = |line: &str, key: &str| -> f64 {
        let at = line.find(key).unwrap_or_else(|| panic!("no `{key}` in `{line}`")) + key.len();
        line[at..].split([';', ' ']).find(|t| !t.is_empty()).unwrap().parse().unwrap()
    };
    let balances: Vec<&str> = log.lines().filter(|l| l.starts_with("erodem: balance")).collect();
    assert_eq!(balances.len(), 20, "one balance line per fluid step expected");
    let momentum = balances.iter().map(|l| error(l, "momentum error ")).fold(0.0, f64::max);
    let volume = balances.iter().map(|l| error(l, "volume error ")).fold(0.0, f64::max);
    eprintln!("largest momentum error {momentum:.2e}, volume error {volume:.2e} over {} steps", balances.len());
    assert!(momentum < 1e-10, "momentum balance broken: {momentum:e}");
    assert!(volume < 1e-10, "volume balance broken: {volume:e}");
    let moving = balances.iter().filter(|l| !l.contains("on particles (0.000000e0 0.000000e0 0.000000e0)")).count();
    assert!(moving > 0, "the particles never exchanged momentum with the fluid");

    // Table 3 statistics, and the Stokes number.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.join("postProcessing/erosion").join(time).join("summary.json")).unwrap()).unwrap();
    let st = &summary; // summary.json keeps the statistics at the top level (docs/erosion.md)
    assert!(st["injected"].as_u64().unwrap() > 0, "no particle injected: {st}");
    assert!(st["particle_wall_collisions"].as_u64().unwrap() >= 1, "no wall collision counted: {st}");
    // St = rho_p d² U / (18 mu D) (PHYSICS.md) from the case's inputs, with d the cylinder's
    // diameter (1 mm, the paper's choice for its cylinders; the engine reports which d it
    // took): rho_p 3000 kg/m³ (demProperties above), U 4 m/s (the inlet's fixedValue), mu
    // 1.003e-3 Pa s (PHYSICS.md; the case's rho nu = 998.2 x 1.004809e-6), D 34 mm: 19.55.
    // Tolerance 2 %: the engine's U is the area-weighted velocity of the cells next to the
    // inlet, not the face value 4 m/s; with the boundary layer developing from the uniform
    // inlet profile it came out 3.985 m/s (-0.4 %, St 19.47) in this run.
    let stokes = &st["stokes"];
    assert_eq!(stokes["diameter_kind"], "cylinder_diameter", "{stokes}");
    assert_eq!(stokes["diameter"].as_f64(), Some(1e-3), "{stokes}");
    let expected = 3000.0 * 1e-3 * 1e-3 * 4.0 / (18.0 * 1.003e-3 * 0.034);
    let st_number = stokes["stokes_number"].as_f64().expect("summary.json has the Stokes number");
    eprintln!("St {st_number:.4} (U {} m/s), independent {expected:.4} (U 4 m/s)", stokes["velocity"]);
    assert!((st_number / expected - 1.0).abs() < 0.02, "St {st_number} against {expected:.4}: {stokes}");
    assert!(stdout.contains("bend: maximum erosion rate"), "Allrun did not report the bend's erosion:\n{stdout}");
    assert!(log.lines().any(|l| l.starts_with("erodem:") && l.contains("DEM") && l.contains("exchange")), "no time split in the log");
}
