//! The shipped elbow (coarse mesh) set up for a short transient run from rest, for the tests
//! that compare pressure solvers or the Rust fluid with pimpleFoam.

use std::path::{Path, PathBuf};

/// The p entry of the shipped `system/fvSolution.pimple` (pFinal is `$p` with relTol 0).
pub const SHIPPED_P_ENTRY: &str = "        solver          deflatedPCG;\n        preconditioner  DIC;\n        coarseCells     2000;\n        tolerance       1e-7;\n        relTol          0.05;\n";

/// The coarse elbow from rest (`0.orig`), meshed, with the `.pimple` switch files
/// (`write_switch pimple`) and, in place of its controlDict, one of `steps` steps of `dt` s
/// written once at the end at 17 digits (no function objects); with `libs`, controlDict loads
/// the coupling library built for the tests, as Allrun does, so a stock pimpleFoam has
/// deflatedPCG.
pub fn transient_elbow(of: &super::OpenFoam, steps: usize, dt: f64, libs: bool) -> tempfile::TempDir {
    let case = of.elbow("coarse");
    let p = case.path();
    super::copy_tree(&p.join("0.orig"), &p.join("0"));
    super::write_switch(p, "pimple");
    let end = steps as f64 * dt;
    let cd = std::fs::read_to_string(p.join("system/controlDict.pimple")).unwrap();
    let mut cd = cd[..cd.find("functions").unwrap()]
        .replace("writePrecision  10;", "writePrecision  17;")
        .replace("deltaT          1e-4;", &format!("deltaT          {dt};"))
        .replace("endTime         0.01;", &format!("endTime         {end};"))
        .replace("writeInterval   0.01;", &format!("writeInterval   {end};"));
    if libs {
        cd.push_str(&format!("\nlibs (\"{}\");\n", coupling_lib_so().display()));
    }
    std::fs::write(p.join("system/controlDict"), cd).unwrap();
    case
}

/// liberodemCoupling.so built for the tests (`coupling_lib::build_coupling_lib`).
pub fn coupling_lib_so() -> PathBuf {
    super::coupling_lib::build_coupling_lib()
        .parent()
        .and_then(Path::parent)
        .expect("platform/bin/demPimpleFoam")
        .join("lib/liberodemCoupling.so")
}

/// A p entry for fvSolution.pimple: `solver` with DIC, `tolerance`, `rel_tol`, then the lines
/// of `extra` (each indented, ending in a newline).
pub fn p_entry(solver: &str, tolerance: &str, rel_tol: &str, extra: &str) -> String {
    format!("        solver          {solver};\n        preconditioner  DIC;\n        tolerance       {tolerance};\n        relTol          {rel_tol};\n{extra}")
}

/// Replaces the shipped p entry of `case`'s fvSolution.pimple by `entry`.
pub fn set_p_entry(case: &Path, entry: &str) {
    let path = case.join("system/fvSolution.pimple");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(SHIPPED_P_ENTRY), "fvSolution.pimple's p entry changed");
    std::fs::write(&path, text.replace(SHIPPED_P_ENTRY, entry)).unwrap();
}

/// U, k and epsilon (fvSolution.solvers) solved to 1e-12, relTol 0.
pub fn tighten_u_k_epsilon(case: &Path) {
    let path = case.join("system/fvSolution.solvers");
    let fs = std::fs::read_to_string(&path).unwrap();
    let fs = fs.replace("tolerance       1e-7;\n    relTol          0.1;", "tolerance       1e-12; maxIter 5000;\n    relTol          0;");
    assert_eq!(fs.matches("maxIter 5000").count(), 1, "fvSolution.solvers layout changed");
    std::fs::write(&path, fs).unwrap();
}
