//! The Rust fluid's realizable k-ε model and wall functions against OpenFOAM v1912's pimpleFoam
//! (`realizableKE`, `nutkWallFunction`, `epsilonWallFunction`, `kqRWallFunction`,
//! `turbulentIntensityKineticEnergyInlet`, `turbulentMixingLengthDissipationRateInlet`,
//! `inletOutlet`) on a 2D channel (`tests/fluid_turbulent/channel`: 1 m × 0.1 m, 40 × 16 cells,
//! walls top and bottom, U = 1 m/s, ν = 1e-6 m²/s, Re = 1e5 on the height), with the elbow's
//! schemes (`bounded Gauss linearUpwindV grad(U)`, `cellLimited Gauss linear 1`, bounded upwind
//! k and ε), 20 steps of 5 ms, every solve to 1e-13.

mod common;

use std::path::Path;

use erodem::fluid::FluidCase;
use erodem::foam::{read_vol_scalar_field, read_vol_vector_field};

const CELLS: usize = 640;

fn scalars(path: &Path) -> Vec<f64> {
    read_vol_scalar_field(path).unwrap().internal.values(CELLS).unwrap()
}

/// Largest |a − b| relative to the largest |b|.
fn rel_max_diff(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale
}

/// Runs pimpleFoam and the Rust solver on copies of the channel with `schemes` replacing lines
/// of fvSchemes; returns the relative max differences of Ux, Uy, p, k, ε, ν_t at 0.1 s.
fn compare(test: &str, edit: &[(&str, &str)]) -> Option<[f64; 6]> {
    let of = common::openfoam(test)?;
    let foam = of.repo_case("tests/fluid_turbulent/channel");
    let sc = foam.path().join("system/fvSchemes");
    let mut text = std::fs::read_to_string(&sc).unwrap();
    for (from, to) in edit {
        assert!(text.contains(from), "{from} not in fvSchemes");
        text = text.replace(from, to);
    }
    std::fs::write(&sc, text).unwrap();
    of.run(foam.path(), "blockMesh", &[]);
    let rust = tempfile::tempdir().unwrap();
    common::copy_tree(foam.path(), rust.path());
    of.run(foam.path(), "pimpleFoam", &[]);

    let mut case = FluidCase::read(rust.path()).expect("read channel");
    assert_eq!(case.run(|_| {}).expect("run"), 20);
    let (a, b) = (rust.path().join("0.1"), foam.path().join("0.1"));
    let ua = read_vol_vector_field(&a.join("U")).unwrap().internal.values(CELLS).unwrap();
    let ub = read_vol_vector_field(&b.join("U")).unwrap().internal.values(CELLS).unwrap();
    let comp = |v: &[erodem::math::Vec3], d: usize| v.iter().map(|x| x[d]).collect::<Vec<f64>>();
    let mut out = [0.0; 6];
    out[0] = rel_max_diff(&comp(&ua, 0), &comp(&ub, 0));
    out[1] = rel_max_diff(&comp(&ua, 1), &comp(&ub, 1));
    for (k, name) in ["p", "k", "epsilon", "nut"].iter().enumerate() {
        out[k + 2] = rel_max_diff(&scalars(&a.join(name)), &scalars(&b.join(name)));
    }
    println!("{test}: relative max differences Ux {:.2e} Uy {:.2e} p {:.2e} k {:.2e} epsilon {:.2e} nut {:.2e}", out[0], out[1], out[2], out[3], out[4], out[5]);
    Some(out)
}

#[test]
fn realizable_ke_matches_pimplefoam_with_the_elbow_schemes() {
    let Some(d) = compare("fluid_turbulent elbow schemes", &[]) else { return };
    for x in d {
        assert!(x < 1e-6, "{d:?}");
    }
}
