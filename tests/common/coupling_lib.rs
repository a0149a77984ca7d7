//! coupling-lib (liberodemCoupling.so, demPimpleFoam) built for the tests that run the coupled
//! solver.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

/// Builds coupling-lib with its Allwmake around the test-profile `liberodem.so`, which reuses
/// what `cargo test` compiled (Allwmake's default, a release build, would compile everything
/// again and take minutes on a fresh machine).
pub fn build_coupling_lib() -> PathBuf {
    // Once per test binary: the tests here run in parallel threads and share platform/.
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT.get_or_init(build_once).clone()
}

fn build_once() -> PathBuf {
    let root = super::repo_root();
    let started = Instant::now();
    let lib = super::test_profile_cdylib();
    let out = Command::new(root.join("coupling-lib/Allwmake"))
        .arg("--lib")
        .arg(&lib)
        .output()
        .expect("run coupling-lib/Allwmake");
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "coupling-lib/Allwmake failed:\n{log}");
    eprintln!("coupling-lib/Allwmake: {:.1} s\n{log}", started.elapsed().as_secs_f64());
    let solver = root.join("coupling-lib/platform/bin/demPimpleFoam");
    assert!(solver.is_file(), "Allwmake did not produce {}", solver.display());
    solver
}

