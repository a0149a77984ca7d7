//! `erodem run CASE --fluid rust` on the turbulent channel (`tests/fluid_turbulent/channel`):
//! it writes the time folders OpenFOAM reads (checked with foamDictionary), the same fields as
//! the library run, drives a `particleFree` engine from `constant/demProperties`, and refuses
//! unsupported boundary conditions naming the patch and the supported types.

mod common;

use std::process::Command;

fn erodem(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_erodem")).args(args).output().expect("erodem runs")
}

/// Appends water's density to the case's transportProperties.
fn add_rho(case: &std::path::Path) {
    let path = case.join("constant/transportProperties");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text + "rho [1 -3 0 0 0 0 0] 998.2;\n").unwrap();
}

#[test]
fn run_writes_time_folders_openfoam_reads() {
    let Some(of) = common::openfoam("fluid_run_cli") else { return };
    let case = of.repo_case("tests/fluid_turbulent/channel");
    of.run(case.path(), "blockMesh", &[]);
    let dir = case.path().to_str().unwrap();
    let out = erodem(&["run", dir, "--fluid", "rust", "--end-time", "0.05", "--threads", "1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("10 steps") && err.contains("realizable k-epsilon"), "{err}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("s wall per simulated second"));
    for f in ["U", "p", "phi", "k", "epsilon", "nut"] {
        let path = case.path().join("0.05").join(f);
        assert!(path.is_file(), "{f} not written");
        // foamDictionary parses the whole file: a malformed list or patch entry fails here.
        let text = of.run(case.path(), "foamDictionary", &["-entry", "boundaryField.walls.type", path.to_str().unwrap()]);
        assert!(!text.trim().is_empty());
    }
    let nut_path = case.path().join("0.05/nut");
    let nut_wall = of.run(case.path(), "foamDictionary", &["-entry", "boundaryField.walls.type", "-value", nut_path.to_str().unwrap()]);
    assert_eq!(nut_wall.trim(), "nutkWallFunction");
    // The same run through the library gives the same fields (the CLI adds nothing to the physics).
    let lib = of.repo_case("tests/fluid_turbulent/channel");
    of.run(lib.path(), "blockMesh", &[]);
    let mut fc = erodem::fluid::FluidCase::read(lib.path()).unwrap();
    fc.solver.settings.end_time = 0.05;
    fc.run(|_| {}).unwrap();
    let a = std::fs::read_to_string(case.path().join("0.05/k")).unwrap();
    let b = std::fs::read_to_string(lib.path().join("0.05/k")).unwrap();
    assert_eq!(a, b);

    // A particle engine from constant/demProperties, stepped each fluid step (the coupled run
    // needs the density in transportProperties).
    add_rho(case.path());
    std::fs::write(
        case.path().join("constant/demProperties"),
        "FoamFile { version 2.0; format ascii; class dictionary; object demProperties; }\nengine particleFree;\n",
    )
    .unwrap();
    let out = erodem(&["run", dir, "--fluid", "rust", "--end-time", "0.06"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("particles from constant/demProperties"), "{err}");
}

/// The coupled loop with the `dem` engine: 1 mm spheres injected at the inlet with the fluid's
/// velocity, 500 DEM sub-steps per fluid step. The engine's void fraction reaches the fluid
/// (alpha < 1 in the inlet cells) and its output lands in the time folder. (The channel is 2D:
/// spheres that drift through the empty front and back are counted as lost, as the DEM says.)
#[test]
fn run_drives_the_dem_engine() {
    let Some(of) = common::openfoam("fluid_run_cli dem") else { return };
    let case = of.repo_case("tests/fluid_turbulent/channel");
    of.run(case.path(), "blockMesh", &[]);
    std::fs::write(
        case.path().join("constant/demProperties"),
        "FoamFile { version 2.0; format ascii; class dictionary; object demProperties; }
engine dem;
timeStep 1e-5;
endTime 1;
particles { shape sphere; diameter 1e-3; density 2500; }
injection { patch inlet; massFlowRate 0.01; velocity fluid; seed 3; }
outlets (outlet);
fluid { type openfoam; }
coupling { subSteps 500; }
output { interval 0.01; }
",
    )
    .unwrap();
    // The channel's transportProperties has no `rho` (the fluid alone does not need it): with
    // particles that is refused, naming the file and the key, instead of running with 1 kg/m³.
    let out = erodem(&["run", case.path().to_str().unwrap(), "--fluid", "rust", "--end-time", "0.03"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "ran without rho: {err}");
    assert!(err.contains("constant/transportProperties") && err.contains("no `rho`"), "{err}");
    assert!(!case.path().join("0.01").exists(), "nothing written before the refusal");
    add_rho(case.path());
    let out = erodem(&["run", case.path().to_str().unwrap(), "--fluid", "rust", "--end-time", "0.03"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let alpha = erodem::foam::read_vol_scalar_field(&case.path().join("0.03/alpha")).unwrap();
    let alpha = alpha.internal.values(640).unwrap();
    let min = alpha.iter().cloned().fold(1.0, f64::min);
    assert!(min < 0.999 && min > 0.5, "min alpha {min}");
    for f in ["erosionRate", "impacts", "U", "k"] {
        assert!(case.path().join("0.03").join(f).is_file(), "{f} not written: {err}");
    }
}

#[test]
fn unsupported_boundary_condition_is_refused_with_the_list() {
    let Some(of) = common::openfoam("fluid_run_cli errors") else { return };
    let case = of.repo_case("tests/fluid_turbulent/channel");
    of.run(case.path(), "blockMesh", &[]);
    let u = case.path().join("0/U");
    let text = std::fs::read_to_string(&u).unwrap().replace("walls  { type noSlip; }", "walls  { type slip; }");
    std::fs::write(&u, text).unwrap();
    let out = erodem(&["run", case.path().to_str().unwrap(), "--fluid", "rust"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("patch `walls`") && err.contains("`slip`") && err.contains("inletOutlet"), "{err}");
    let out = erodem(&["run", case.path().to_str().unwrap(), "--fluid", "openfoam"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("demPimpleFoam"));
}
