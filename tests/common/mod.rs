//! Shared helpers for integration tests that run Debian's OpenFOAM for real.
//!
//! `openfoam()` returns `None` (and prints a loud SKIPPED line) where OpenFOAM is not installed,
//! so `cargo test` works on a bare machine; under CI (`CI` set) or with
//! `ERODEM_REQUIRE_OPENFOAM=1` a missing OpenFOAM fails the test instead.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

mod check_mesh;
pub mod coupling_lib;
pub mod elbow_flow;
pub mod fields;
pub mod transient_elbow;
#[allow(unused_imports)] // each test crate uses a different part of common
pub use check_mesh::{parse_vector, CheckMesh};

/// Where Debian's `openfoam-examples` package puts the tutorials.
pub const TUTORIALS: &str = "/usr/share/doc/openfoam-examples/examples";
/// `WM_PROJECT_DIR` that Debian's binaries need at run time (their etc/ lives there).
pub const WM_PROJECT_DIR: &str = "/usr/share/openfoam";

pub struct OpenFoam {
    _private: (),
}

/// OpenFOAM if installed; otherwise `None` after a SKIPPED line, or a panic under CI.
pub fn openfoam(test: &str) -> Option<OpenFoam> {
    let found = Path::new("/usr/bin/blockMesh").exists() && Path::new(WM_PROJECT_DIR).exists();
    if found {
        return Some(OpenFoam { _private: () });
    }
    let required = std::env::var_os("CI").is_some() || std::env::var_os("ERODEM_REQUIRE_OPENFOAM").is_some();
    if required {
        panic!("{test}: OpenFOAM is required here (CI or ERODEM_REQUIRE_OPENFOAM set) but /usr/bin/blockMesh is missing; run scripts/install");
    }
    eprintln!("\n*** SKIPPED {test}: OpenFOAM is not installed (run scripts/install) ***\n");
    None
}

impl OpenFoam {
    /// Runs an OpenFOAM application (a name on PATH or a path) with `args` and `-case case`.
    fn output(app: &std::ffi::OsStr, case: &Path, args: &[&str]) -> std::process::Output {
        Command::new(app)
            .args(args)
            .arg("-case")
            .arg(case)
            .env("WM_PROJECT_DIR", WM_PROJECT_DIR)
            .output()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", app.to_string_lossy()))
    }

    /// Runs an OpenFOAM utility in `case`, panicking with its log if it fails.
    /// Returns the utility's standard output.
    pub fn run(&self, case: &Path, app: &str, args: &[&str]) -> String {
        let out = Self::output(app.as_ref(), case, args);
        let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
        if !out.status.success() {
            panic!(
                "{app} {args:?} failed in {}:\n{stdout}\n{}",
                case.display(),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        stdout
    }

    /// Runs an OpenFOAM application in `case` as [`Self::run`] does, and returns whether it
    /// succeeded with its standard output and error together: for the tests that expect a
    /// failure and read its message.
    pub fn run_logged(&self, app: impl AsRef<std::ffi::OsStr>, case: &Path, args: &[&str]) -> (bool, String) {
        let out = Self::output(app.as_ref(), case, args);
        let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        (out.status.success(), log)
    }

    /// Copies a tutorial case (path relative to [`TUTORIALS`]) into a fresh temporary folder,
    /// uncompressing any `.gz` files Debian's doc packaging compressed.
    pub fn tutorial(&self, rel: &str) -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("temporary folder");
        copy_tree(&Path::new(TUTORIALS).join(rel), dir.path());
        dir
    }

    /// The shipped elbow case (`foam-case/elbow`) in a fresh temporary folder, meshed with
    /// `makeBlockMeshDict.py RESOLUTION` (`coarse` or `paper`) and blockMesh.
    pub fn elbow(&self, resolution: &str) -> tempfile::TempDir {
        let case = self.repo_case("foam-case/elbow");
        let out = Command::new("python3")
            .arg(case.path().join("makeBlockMeshDict.py"))
            .arg(resolution)
            .arg("--output")
            .arg(case.path().join("system/blockMeshDict"))
            .output()
            .expect("python3 runs makeBlockMeshDict.py");
        assert!(out.status.success(), "makeBlockMeshDict.py {resolution}: {}", String::from_utf8_lossy(&out.stderr));
        self.run(case.path(), "blockMesh", &[]);
        case
    }

    /// Runs checkMesh in `case` and parses what it prints.
    pub fn check_mesh(&self, case: &Path) -> CheckMesh {
        CheckMesh::parse(&self.run(case, "checkMesh", &[]))
    }

    /// Copies a case shipped in this repository (path relative to the repository root).
    pub fn repo_case(&self, rel: &str) -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("temporary folder");
        copy_tree(&repo_root().join(rel), dir.path());
        dir
    }
}

/// Points the elbow's committed fvSchemes and fvSolution switch files (written by
/// caseFunctions' `write_switch simple`) at their transient `.pimple` versions, as
/// `write_switch pimple` does, leaving controlDict to the caller.
pub fn pimple_switches(case: &Path) {
    for file in ["fvSchemes", "fvSolution"] {
        let path = case.join("system").join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let from = format!("#include \"{file}.simple\"");
        assert!(text.contains(&from), "{file} is not the committed switch file");
        std::fs::write(&path, text.replace(&from, &format!("#include \"{file}.pimple\""))).unwrap();
    }
}

pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A copy of the corpus cavity (`tests/corpus/cavity-ascii`: 400 cells of 5 × 5 × 10 mm,
/// walls `movingWall` and `fixedWalls`) at time 0 (its 0.5 results removed), with a
/// transportProperties holding the tutorial's `nu 0.01` only (the corpus keeps only the mesh
/// under constant/; no `rho`, as icoFoam's).
pub fn corpus_cavity() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temporary folder");
    copy_tree(&repo_root().join("tests/corpus/cavity-ascii"), dir.path());
    let _ = std::fs::remove_dir_all(dir.path().join("0.5"));
    std::fs::write(
        dir.path().join("constant/transportProperties"),
        "FoamFile { version 2.0; format ascii; class dictionary; object transportProperties; }\nnu 0.01;\n",
    )
    .unwrap();
    dir
}

/// Recursive copy; `.gz` files are written uncompressed without the suffix.
pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap_or_else(|e| panic!("{}: {e}", from.display())) {
        let entry = entry.unwrap();
        let src = entry.path();
        let name = entry.file_name();
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&src, &to.join(&name));
        } else if let Some(stem) = name.to_str().and_then(|n| n.strip_suffix(".gz")) {
            let out = Command::new("gzip").arg("-dc").arg(&src).output().expect("gzip");
            assert!(out.status.success(), "gzip -dc {}", src.display());
            std::fs::write(to.join(stem), out.stdout).unwrap();
        } else {
            std::fs::copy(&src, to.join(&name)).unwrap();
        }
    }
}

/// `liberodem.so` built with the test profile (the build `cargo test` already made, so no
/// second compilation): `cargo build --lib --profile test`, then its path.
pub fn test_profile_cdylib() -> PathBuf {
    let root = repo_root();
    let status = Command::new(env!("CARGO"))
        .args(["build", "--lib", "--profile", "test", "--quiet", "--manifest-path"])
        .arg(root.join("Cargo.toml"))
        .status()
        .expect("cargo");
    assert!(status.success(), "cargo build --lib --profile test failed");
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from);
    target.join("debug").join("liberodem.so")
}

/// A small deterministic generator for test points and jitter (xorshift64*): the tests need
/// reproducible numbers, not statistical quality.
pub struct XorShift(pub u64);

impl XorShift {
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [-1, 1) (exactly 2 unit() - 1).
    pub fn signed(&mut self) -> f64 {
        2.0 * self.unit() - 1.0
    }
}
