//! The full coupled case without OpenFOAM's fluid: `erodem run --fluid rust` with `engine dem;`
//! on the coarse elbow (the run of tests/coupled_engine.rs, with the Rust fluid in place of
//! demPimpleFoam): from a short simpleFoam start (OpenFOAM only prepares the mesh and the start
//! field), 10 fluid steps of 1e-4 s with 7 cylinder clumps placed in the bend flying into its
//! outer wall, 20 DEM sub-steps per fluid step. Checks the files of both writes, that the bend
//! erodes (finite, above zero), that no field holds a NaN, and that the α_f the Rust run wrote
//! holds the 7 clumps' volume.

mod common;

use std::process::Command;

use common::elbow_flow::{bend_case, bend_values};

#[test]
fn rust_fluid_runs_clumps_into_the_bend() {
    let Some(foam) = common::openfoam("fluid_run_elbow") else { return };
    let case = bend_case(&foam);
    let dir = case.path();

    let out = Command::new(env!("CARGO_BIN_EXE_erodem")).args(["run", dir.to_str().unwrap(), "--fluid", "rust"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    println!("{}", String::from_utf8_lossy(&out.stdout));
    assert!(err.contains("10 steps") && err.contains("realizable k-epsilon"), "{err}");
    for t in ["0.0005", "0.001"] {
        let time = dir.join(t);
        for f in ["erosionRate", "erosionDepth", "En", "Et", "impacts", "uniform/erodem/dem.state", "alpha", "U", "p", "k", "epsilon", "nut"] {
            assert!(time.join(f).is_file(), "{t}/{f} missing: {err}");
        }
        for f in ["alpha", "U", "p", "k", "epsilon", "nut", "erosionRate", "En"] {
            let text = std::fs::read_to_string(time.join(f)).unwrap();
            assert!(!text.contains("nan") && !text.contains("inf"), "{t}/{f} holds a NaN or inf");
        }
        assert!(dir.join("postProcessing/erosion").join(t).join("summary.json").is_file());
    }
    let rate = bend_values(&dir.join("0.001/erosionRate"));
    let max = rate.iter().copied().fold(0.0, f64::max);
    assert!(rate.iter().all(|v| v.is_finite() && *v >= 0.0) && max > 0.0, "bend erosion rate: max {max:e}");
    // Volume balance: the α_f written at 0.001 s (our writer keeps 17 digits) holds the 7 clumps.
    let mesh = erodem::mesh::Mesh::read(dir).unwrap();
    let alpha = erodem::foam::read_vol_scalar_field(&dir.join("0.001/alpha")).unwrap().internal.values(mesh.n_cells()).unwrap();
    let solid: f64 = alpha.iter().zip(mesh.cell_volumes()).map(|(a, v)| (1.0 - a) * v).sum();
    let config = erodem::dem::DemConfig::read(dir).unwrap();
    let clump = erodem::dem::particle_template(&config).unwrap().1.volume;
    let volume_error = ((solid - 7.0 * clump) / (7.0 * clump)).abs();
    println!("bend erosion rate max {max:e}; solid volume error {volume_error:e}");
    assert!(volume_error < 1e-9, "solid {solid:e} vs 7 clumps {:e}", 7.0 * clump);
}
