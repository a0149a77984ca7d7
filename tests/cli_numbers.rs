//! Every numeric argument of every `erodem` subcommand takes the numbers OpenFOAM and scripts
//! print: exponents (`1e+02`, `5.0E-3`, `-7.84e-21` as writeCellCentres writes them), a leading
//! `+`, and negative values, which reach the subcommand's own range check (a message naming
//! the argument) instead of clap's "unexpected argument". Run through the binary on the
//! committed cavity mesh (tests/corpus) and the elbow's committed coarse mesh
//! (foam-case/elbow/fallback/coarse), so no OpenFOAM is needed.

mod common;

use std::path::Path;
use std::process::Command;

/// Runs `erodem ARGS`: (success, stdout, stderr).
fn erodem(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_erodem")).args(args).output().expect("erodem runs");
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// stdout of a run that must succeed.
fn ok(args: &[&str]) -> String {
    let (success, stdout, stderr) = erodem(args);
    assert!(success, "erodem {args:?} failed: {stderr}");
    stdout
}

/// stderr of a run that must fail with a message holding `names` (never clap's "unexpected
/// argument": the value was taken as a number).
fn refused(args: &[&str], names: &str) -> String {
    let (success, _, stderr) = erodem(args);
    assert!(!success, "erodem {args:?} must fail");
    assert!(!stderr.contains("unexpected argument"), "erodem {args:?}: the number was not taken as a value: {stderr}");
    assert!(stderr.contains(names), "erodem {args:?}: `{names}` not in: {stderr}");
    stderr
}

/// The committed cavity case (its mesh, 0/ and system/; no later time) in a temporary folder,
/// with `constant/NAME` holding `body` after a FoamFile header.
fn cavity_with(name: &str, body: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    common::copy_shipped("tests/corpus/cavity-ascii", dir.path());
    std::fs::remove_dir_all(dir.path().join("0.5")).unwrap();
    let header = format!("FoamFile {{ version 2.0; format ascii; class dictionary; object {name}; }}\n");
    std::fs::write(dir.path().join("constant").join(name), header + body).unwrap();
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn locate_takes_exponents_signs_and_negative_coordinates() {
    let cavity = common::repo_root().join("tests/corpus/cavity-ascii");
    let cavity = s(&cavity);
    // The cavity's cells are 5 mm squares numbered i + 20 j (tests/cli_locate.rs).
    assert_eq!(ok(&["locate", cavity, "2.5e-03", "+2.5e-3", "5.0E-3"]).trim(), "0");
    assert_eq!(ok(&["locate", cavity, "9.75e-02", "2.5e-03", "5e-03"]).trim(), "19");
    // x = -7.84e-21 lies outside the x = 0 wall (location is exact).
    assert_eq!(ok(&["locate", cavity, "-7.84e-21", "2.5e-3", "5e-3"]).trim(), "outside");

    // The elbow's inlet leg runs along -x around y = z = 0: negative coordinates in every form.
    let elbow = common::repo_root().join("foam-case/elbow/fallback/coarse");
    let elbow = s(&elbow);
    let plain = ok(&["locate", elbow, "-0.25", "-0.0021", "-0.0013"]);
    let cell: usize = plain.trim().parse().unwrap_or_else(|_| panic!("a cell id, got {plain}"));
    assert!(cell < 29_920, "{cell}");
    assert_eq!(ok(&["locate", elbow, "-2.5e-01", "-2.1e-03", "-1.3E-3"]), plain, "the same point in exponent form");
    let on_axis = ok(&["locate", elbow, "-2.5e-01", "-7.84e-21", "-1.3e-03"]);
    assert!(on_axis.trim().parse::<usize>().is_ok_and(|c| c < 29_920), "a cell id, got {on_axis}");
    refused(&["locate", elbow, "-0.25", "-1e-3x", "0"], "invalid value '-1e-3x'");
}

#[test]
fn drag_takes_exponents_and_names_negative_values() {
    fn with<'a>(extra: &[&'a str]) -> Vec<&'a str> {
        [&["drag", "--model", "Ganser"][..], extra].concat()
    }
    assert_eq!(ok(&with(&["--re", "1e+02", "--phi", "8.32e-01", "--alpha", "9.5E-1"])), ok(&with(&["--re", "100", "--phi", "0.832", "--alpha", "0.95"])));
    refused(&with(&["--re", "-1e-03", "--phi", "0.8"]), "Reynolds");
    refused(&with(&["--re", "100", "--phi", "-8e-1"]), "-0.8");
    refused(&with(&["--re", "100", "--phi", "0.8", "--alpha", "-5e-1"]), "--alpha");
    refused(&with(&["--re", "100", "--phi", "0.8", "--dn-over-dv", "-1e+00"]), "d_n/d_v");
}

#[test]
fn clump_takes_exponents_and_names_negative_values() {
    assert_eq!(
        ok(&["clump", "--aspect-ratio", "2e0", "--diameter", "1.0E-3", "--density", "3e+03", "--spheres", "+143"]),
        ok(&["clump", "--aspect-ratio", "2", "--diameter", "0.001", "--density", "3000", "--spheres", "143"])
    );
    refused(&["clump", "--aspect-ratio", "-2e0"], "aspect ratio");
    refused(&["clump", "--aspect-ratio", "2", "--diameter", "-1e-3"], "diameter");
    refused(&["clump", "--aspect-ratio", "2", "--density", "-3e+03"], "--density");
    refused(&["clump", "--aspect-ratio", "2", "--spheres", "-5"], "invalid value '-5' for '--spheres");
}

#[test]
fn dem_takes_exponents_and_names_negative_values() {
    let dir = cavity_with(
        "demProperties",
        "timeStep 1e-6; endTime 1e-5; gravity (0 0 0);
particles { shape sphere; diameter 1e-3; density 3000; }
initialParticles ( { position (0.05 0.05 0.005); velocity (-0.1 0 0); } );
output { interval 5e-6; }
",
    );
    let case = s(dir.path());
    ok(&["dem", case, "--end-time", "2e-05", "--threads", "+1"]);
    assert!(dir.path().join("2e-5").is_dir(), "no output at --end-time 2e-05");
    refused(&["dem", case, "--end-time", "-2e-05"], "--end-time must be a time > 0 s");
    refused(&["dem", case, "--start-time", "-1e-05"], "--start-time -1e-05: no DEM state at that time");
    refused(&["dem", case, "--threads", "-1"], "invalid value '-1' for '--threads");
    // A saved time written with an exponent resumes.
    ok(&["dem", case, "--start-time", "1.0e-05", "--end-time", "3E-5", "--threads", "1"]);
    assert!(dir.path().join("3e-5").is_dir(), "no output at --end-time 3E-5");
}

#[test]
fn run_takes_exponents_and_names_negative_values() {
    let dir = cavity_with("transportProperties", "nu 0.01;\n");
    let case = s(dir.path());
    refused(&["run", case, "--fluid", "rust", "--end-time", "-5e-03"], "--end-time must be a time after the start time");
    refused(&["run", case, "--fluid", "rust", "--threads", "-2"], "invalid value '-2' for '--threads");
    ok(&["run", case, "--fluid", "rust", "--end-time", "5e-03", "--threads", "1"]);
    assert!(dir.path().join("0.005").is_dir(), "no output at --end-time 5e-03");
}
