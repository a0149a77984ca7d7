//! Shared helpers for integration tests that run Debian's OpenFOAM for real.
//!
//! What a missing requirement (OpenFOAM, python3, the post-processing venv) does is decided in
//! one place, [`missing`]: outside CI the test prints a loud SKIPPED line and passes, so
//! `cargo test` works on a bare machine; under CI (`CI` set) or with `ERODEM_REQUIRE_OPENFOAM`
//! set (scripts/test sets it) it fails instead.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

mod check_mesh;
pub mod coupling_lib;
pub mod elbow_flow;
pub mod fields;
pub mod hertz;
pub mod hub;
pub mod transient_elbow;
#[allow(unused_imports)] // each test crate uses a different part of common
pub use check_mesh::{parse_vector, CheckMesh};

/// Where Debian's `openfoam-examples` package puts the tutorials.
pub const TUTORIALS: &str = "/usr/share/doc/openfoam-examples/examples";
/// `WM_PROJECT_DIR` that Debian's binaries need at run time (their etc/ lives there).
pub const WM_PROJECT_DIR: &str = "/usr/share/openfoam";

/// Whether every requirement of the tests must be present: under CI (`CI` set) or with
/// `ERODEM_REQUIRE_OPENFOAM` set (scripts/test sets it), whatever the value.
pub fn requirements_required() -> bool {
    std::env::var_os("CI").is_some() || std::env::var_os("ERODEM_REQUIRE_OPENFOAM").is_some()
}

/// The one decision for a test (or a check within one) whose requirement is missing (`what`
/// says which): panics naming it and `fix` where requirements are required
/// ([`requirements_required`]), else prints a loud SKIPPED line; the caller then returns
/// without checking.
pub fn missing(test: &str, what: &str, fix: &str) {
    if requirements_required() {
        panic!("{test}: {what}, which is required here (CI or ERODEM_REQUIRE_OPENFOAM set); {fix}");
    }
    eprintln!("\n*** SKIPPED {test}: {what} ({fix}) ***\n");
}

pub struct OpenFoam {
    _private: (),
}

/// OpenFOAM if installed; otherwise `None` after [`missing`]'s SKIPPED line, or its panic
/// under CI.
pub fn openfoam(test: &str) -> Option<OpenFoam> {
    let found = Path::new("/usr/bin/blockMesh").exists() && Path::new(WM_PROJECT_DIR).exists();
    if found {
        return Some(OpenFoam { _private: () });
    }
    missing(test, "OpenFOAM is not installed (no /usr/bin/blockMesh)", "run scripts/install");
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

    /// The shipped elbow case (`foam-case/elbow`, as [`copy_shipped`] copies it) in a fresh
    /// temporary folder with the steady switch files ([`write_switch`]), meshed with
    /// `makeBlockMeshDict.py RESOLUTION` (`coarse` or `paper`) and blockMesh.
    pub fn elbow(&self, resolution: &str) -> tempfile::TempDir {
        let case = self.repo_case("foam-case/elbow");
        write_switch(case.path(), "simple");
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

    /// A case shipped in this repository (path relative to the repository root) in a fresh
    /// temporary folder, as [`copy_shipped`] copies it.
    pub fn repo_case(&self, rel: &str) -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("temporary folder");
        copy_shipped(rel, dir.path());
        dir
    }
}

/// Writes the elbow case's switch files (system/controlDict, fvSchemes, fvSolution; not
/// tracked) in `case` with caseFunctions' `write_switch ARGS` (`simple`, `pimple ENDTIME`,
/// ...), as Allrun does. It writes controlDict too, so a test that needs its own controlDict
/// writes it afterwards.
pub fn write_switch(case: &Path, args: &str) {
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(". ./caseFunctions && write_switch {args}"))
        .current_dir(case)
        .output()
        .expect("bash");
    assert!(out.status.success(), "write_switch {args} in {}: {}", case.display(), String::from_utf8_lossy(&out.stderr));
}

pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Copies what the repository ships under `rel` (a folder relative to the repository root)
/// into `to`: its tracked files and any new ones git does not ignore (`git ls-files --cached
/// --others --exclude-standard`), never what an earlier run left there (mesh, time folders,
/// logs, switch files: the case's .gitignore), so a test sees the case as committed plus the
/// user's edits. `.gz` files are written uncompressed, as in [`copy_tree`]. Outside a git
/// checkout (a source archive) the whole folder is copied and its `Allclean`, if it has one,
/// restores the copy.
pub fn copy_shipped(rel: &str, to: &Path) {
    let root = repo_root();
    let listed = Command::new("git")
        .arg("-C")
        .arg(&root)
        .args(["ls-files", "-z", "--cached", "--others", "--exclude-standard", "--"])
        .arg(rel)
        .output();
    match listed {
        Ok(out) if out.status.success() && !out.stdout.is_empty() => {
            for name in out.stdout.split(|b| *b == 0).filter(|n| !n.is_empty()) {
                let name = Path::new(std::str::from_utf8(name).expect("UTF-8 file names"));
                let src = root.join(name);
                if !src.is_file() {
                    continue; // tracked but deleted in the working tree
                }
                let dst = to.join(name.strip_prefix(rel).expect("git lists the paths under rel"));
                std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
                copy_file(&src, &dst);
            }
        }
        _ => {
            copy_tree(&root.join(rel), to);
            if to.join("Allclean").is_file() {
                let out = Command::new(to.join("Allclean")).output().expect("run Allclean");
                assert!(out.status.success(), "Allclean in {}: {}", to.display(), String::from_utf8_lossy(&out.stderr));
            }
        }
    }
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
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&src, &to.join(entry.file_name()));
        } else {
            copy_file(&src, &to.join(entry.file_name()));
        }
    }
}

/// Copies one file to `to`; a `.gz` file is written uncompressed, without the suffix.
fn copy_file(src: &Path, to: &Path) {
    let name = to.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    if let Some(stem) = name.strip_suffix(".gz") {
        let out = Command::new("gzip").arg("-dc").arg(src).output().expect("gzip");
        assert!(out.status.success(), "gzip -dc {}", src.display());
        std::fs::write(to.with_file_name(stem), out.stdout).unwrap();
    } else {
        std::fs::copy(src, to).unwrap_or_else(|e| panic!("copy {}: {e}", src.display()));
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
