//! Fully developed turbulent pipe flow (issue 7 §3): the elbow's pipe (D = 34 mm), bulk
//! velocity 4 m/s, ν = 1e-6 m²/s (Re = U D/ν = 1.36e5), realizable k-ε with the standard wall
//! functions and the elbow's schemes, O-grid of 320 cells per cross-section (first cell
//! 0.58 mm, y⁺ ≈ 50). The friction must match a smooth-pipe correlation within 10%: Haaland's
//! (smooth, 1/√f = −1.8 log10(6.9/Re)), with Blasius' (f = 0.316 Re^-1/4) printed beside it.
//!
//! Fully developed flow without cyclic patches, in under a minute: a pipe one diameter long
//! (4 axial cells; developed flow does not vary along z) whose inlet takes, after every step,
//! the velocity (rescaled to the bulk velocity), k and ε of the cells next to the outlet (a
//! periodic pipe lagged by one step). Its friction is measured as the wall-shear balance of
//! developed flow, dp/dz = −τ_w P/A, with the wall function's τ_w = (ν + ν_t,w)|U_c|/(n·d) on
//! the two middle layers: the pressure itself is not periodic there (the inlet's zero-gradient
//! p halves the first cell's pressure force), so the layer pressures overstate dp/dz (printed).
//! The long-pipe study `long_pipe_study` (ignored by default, 3.5 min: 40 D, 25,600 cells,
//! uniform inlet, `cargo test --test fluid_pipe_turbulent -- --ignored`) measures the pressure
//! gradient directly: 3.590 m/s² over 30-38 D against Haaland's 3.937 (−8.8%), Blasius' 3.872
//! (−7.3%); the short check's wall-shear balance gives 3.70 (−6%).

mod common;

use std::path::Path;

use erodem::fluid::FluidCase;

const R: f64 = 0.017;
const L: f64 = 0.034;
const UB: f64 = 4.0;
const NU: f64 = 1e-6;
const NZ: usize = 4;

/// O-grid pipe along z (as tests/fluid_poiseuille.rs): a square core of half-width 0.4 R, four
/// outer blocks graded 4:1 towards the wall (first cell about 0.58 mm, y⁺ ≈ 50 at the wall
/// cell centre), `nc` cells along each core side, `nr` radially.
fn block_mesh_dict(nc: usize, nr: usize, nz: usize, l: f64) -> String {
    let s = 0.4 * R;
    let c = R / 2f64.sqrt();
    let mut v = String::new();
    for z in [0.0, l] {
        for (x, y) in [(-s, -s), (s, -s), (s, s), (-s, s), (-c, -c), (c, -c), (c, c), (-c, c)] {
            v.push_str(&format!("    ({x} {y} {z})\n"));
        }
    }
    let mut arcs = String::new();
    for (k, z) in [(0, 0.0), (8, l)] {
        for (a, b, mx, my) in [(4, 5, 0.0, -R), (5, 6, R, 0.0), (6, 7, 0.0, R), (7, 4, -R, 0.0)] {
            arcs.push_str(&format!("    arc {} {} ({mx} {my} {z})\n", a + k, b + k));
        }
    }
    format!(
        r#"FoamFile {{ version 2.0; format ascii; class dictionary; object blockMeshDict; }}
convertToMeters 1;
vertices
(
{v});
blocks
(
    hex (0 1 2 3 8 9 10 11) ({nc} {nc} {nz}) simpleGrading (1 1 1)
    hex (4 5 1 0 12 13 9 8) ({nc} {nr} {nz}) simpleGrading (1 4 1)
    hex (5 6 2 1 13 14 10 9) ({nc} {nr} {nz}) simpleGrading (1 4 1)
    hex (6 7 3 2 14 15 11 10) ({nc} {nr} {nz}) simpleGrading (1 4 1)
    hex (7 4 0 3 15 12 8 11) ({nc} {nr} {nz}) simpleGrading (1 4 1)
);
edges
(
{arcs});
boundary
(
    inlet {{ type patch; faces ((0 3 2 1) (4 0 1 5) (5 1 2 6) (6 2 3 7) (7 3 0 4)); }}
    outlet {{ type patch; faces ((8 9 10 11) (12 13 9 8) (13 14 10 9) (14 15 11 10) (15 12 8 11)); }}
    wall {{ type wall; faces ((4 5 13 12) (5 6 14 13) (6 7 15 14) (7 4 12 15)); }}
);
"#
    )
}

const HEADER: &str = "FoamFile { version 2.0; format ascii; class dictionary; object ";

fn field(class: &str, name: &str, dims: &str, internal: &str, patches: &str) -> String {
    format!("FoamFile {{ version 2.0; format ascii; class {class}; object {name}; }}\ndimensions {dims};\ninternalField uniform {internal};\nboundaryField {{ {patches} }}\n")
}

fn write_case(dir: &Path, dt: f64, end: f64, mesh: String) {
    for sub in ["system", "constant", "0"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    let w = |rel: &str, text: String| std::fs::write(dir.join(rel), text).unwrap();
    w("system/blockMeshDict", mesh);
    w("system/controlDict", format!("{HEADER}controlDict; }}\napplication pimpleFoam;\nstartFrom startTime;\nstartTime 0;\nstopAt endTime;\nendTime {end};\ndeltaT {dt};\nwriteControl runTime;\nwriteInterval {end};\n"));
    // The elbow's schemes (foam-case/elbow/system/fvSchemes.common).
    w("system/fvSchemes", format!("{HEADER}fvSchemes; }}\nddtSchemes {{ default Euler; }}\ngradSchemes {{ default Gauss linear; grad(U) cellLimited Gauss linear 1; }}\ndivSchemes {{ default none; div(phi,U) bounded Gauss linearUpwindV grad(U); div(phi,k) bounded Gauss upwind; div(phi,epsilon) bounded Gauss upwind; div((nuEff*dev2(T(grad(U))))) Gauss linear; }}\nlaplacianSchemes {{ default Gauss linear corrected; }}\ninterpolationSchemes {{ default linear; }}\nsnGradSchemes {{ default corrected; }}\n"));
    w("system/fvSolution", format!("{HEADER}fvSolution; }}\nsolvers {{ p {{ solver PCG; preconditioner DIC; tolerance 1e-7; relTol 0.01; }} pFinal {{ $p; relTol 0; }} \"(U|k|epsilon)\" {{ solver PBiCGStab; preconditioner DILU; tolerance 1e-9; relTol 0; }} \"(U|k|epsilon)Final\" {{ $U; }} }}\nPIMPLE {{ nOuterCorrectors 1; nCorrectors 2; nNonOrthogonalCorrectors 0; }}\n"));
    w("constant/turbulenceProperties", format!("{HEADER}turbulenceProperties; }}\nsimulationType RAS;\nRAS {{ RASModel realizableKE; turbulence on; }}\n"));
    w("constant/transportProperties", format!("{HEADER}transportProperties; }}\ntransportModel Newtonian;\nnu [0 2 -1 0 0 0 0] {NU};\n"));
    w("0/U", field("volVectorField", "U", "[0 1 -1 0 0 0 0]", &format!("(0 0 {UB})"), &format!("inlet {{ type fixedValue; value uniform (0 0 {UB}); }} outlet {{ type inletOutlet; inletValue uniform (0 0 0); value uniform (0 0 {UB}); }} wall {{ type noSlip; }}")));
    w("0/p", field("volScalarField", "p", "[0 2 -2 0 0 0 0]", "0", "inlet { type zeroGradient; } outlet { type fixedValue; value uniform 0; } wall { type zeroGradient; }"));
    // The elbow's inlet values at 4 m/s (5% intensity, mixing length 0.07 D).
    w("0/k", field("volScalarField", "k", "[0 2 -2 0 0 0 0]", "0.06", "inlet { type fixedValue; value uniform 0.06; } outlet { type inletOutlet; inletValue uniform 0.06; value uniform 0.06; } wall { type kqRWallFunction; value uniform 0.06; }"));
    w("0/epsilon", field("volScalarField", "epsilon", "[0 2 -3 0 0 0 0]", "1.015", "inlet { type fixedValue; value uniform 1.015; } outlet { type inletOutlet; inletValue uniform 1.015; value uniform 1.015; } wall { type epsilonWallFunction; value uniform 1.015; }"));
    w("0/nut", field("volScalarField", "nut", "[0 2 -1 0 0 0 0]", "0", "inlet { type calculated; value uniform 0; } outlet { type calculated; value uniform 0; } wall { type nutkWallFunction; value uniform 0; }"));
}

/// For each inlet face (mesh id), the cell next to the outlet at the same (x, y).
fn inlet_to_outlet_cells(case: &FluidCase) -> Vec<(usize, usize)> {
    let m = &case.solver.mesh;
    let inlet = m.patches().iter().find(|p| p.name == "inlet").unwrap();
    let outlet = m.patches().iter().find(|p| p.name == "outlet").unwrap();
    let cf = m.face_centres();
    inlet
        .faces()
        .map(|f| {
            let g = outlet
                .faces()
                .min_by(|&a, &b| {
                    let da = (cf[a] - cf[f]).xy().norm();
                    let db = (cf[b] - cf[f]).xy().norm();
                    da.total_cmp(&db)
                })
                .unwrap();
            assert!((cf[g] - cf[f]).xy().norm() < 1e-9, "outlet face not above inlet face");
            (f, m.owner()[g] as usize)
        })
        .collect()
}

/// Copies the outlet cells' U (scaled to the bulk velocity), k and ε into the inlet faces.
fn recycle(case: &mut FluidCase, map: &[(usize, usize)]) {
    let s = &mut case.solver;
    let ni = s.mesh.n_internal_faces();
    let sf = s.mesh.face_areas().to_vec();
    let (mut q, mut a) = (0.0, 0.0);
    for &(f, c) in map {
        q -= s.u[c].dot(&sf[f]);
        a += sf[f].norm();
    }
    let scale = UB * a / q;
    for &(f, c) in map {
        s.u_bc.values[f - ni] = s.u[c] * scale;
    }
    let t = s.turbulence.as_mut().unwrap();
    for &(f, c) in map {
        t.k_bc.values[f - ni] = t.k[c];
        t.eps_bc.values[f - ni] = t.epsilon[c];
    }
}

/// dp/dz (m/s², kinematic) between the volume-averaged p of the two middle cell layers (the
/// end layers feel the inlet's zero-gradient pressure), and the wall-shear form of the same:
/// −τ_w P / A with the wall function's τ_w = (ν + ν_t,w) |U_c| / (n·d) over the middle layers.
fn pressure_gradient(case: &FluidCase) -> (f64, f64) {
    let s = &case.solver;
    let (cc, vol) = (s.mesh.cell_centres(), s.mesh.cell_volumes());
    let dz = L / NZ as f64;
    let layer = |z: f64| ((z / dz).floor() as usize).min(NZ - 1);
    let (mut pv, mut v) = (vec![0.0; NZ], vec![0.0; NZ]);
    for c in 0..cc.len() {
        pv[layer(cc[c].z)] += s.p[c] * vol[c];
        v[layer(cc[c].z)] += vol[c];
    }
    let (a, b) = (NZ / 2 - 1, NZ / 2);
    let dpdz = (pv[b] / v[b] - pv[a] / v[a]) / dz;
    let t = s.turbulence.as_ref().unwrap();
    let m = &s.mesh;
    let wall = m.patches().iter().find(|p| p.name == "wall").unwrap();
    let (mut force, mut volume) = (0.0, 0.0);
    for f in wall.faces() {
        let c = m.owner()[f] as usize;
        let l = layer(cc[c].z);
        if l == a || l == b {
            let nu_eff = NU + t.nut_bc.values[f - m.n_internal_faces()];
            force += nu_eff * s.u[c].z * s.geometry().delta_coeffs[f] * s.geometry().mag_sf[f];
        }
    }
    for c in 0..cc.len() {
        let l = layer(cc[c].z);
        if l == a || l == b {
            volume += vol[c];
        }
    }
    (dpdz, -force / volume)
}

#[test]
fn developed_pressure_gradient_matches_smooth_pipe_friction() {
    let Some(of) = common::openfoam("fluid_pipe_turbulent") else { return };
    let dir = tempfile::tempdir().unwrap();
    let (dt, end) = (1e-3, 0.6);
    write_case(dir.path(), dt, end, block_mesh_dict(8, 8, NZ, L));
    of.run(dir.path(), "blockMesh", &[]);
    let mut case = FluidCase::read(dir.path()).expect("read pipe");
    let map = inlet_to_outlet_cells(&case);
    let steps = (end / dt).round() as usize;
    let mut history = Vec::new();
    for k in 1..=steps {
        case.solver.step().expect("step");
        recycle(&mut case, &map);
        if k % 50 == 0 {
            let (dp, shear) = pressure_gradient(&case);
            history.push(shear);
            println!("t = {:.2} s: dp/dz = {dp:.4} m/s² (wall shear balance {shear:.4})", k as f64 * dt);
        }
    }
    let layer_dpdz = -pressure_gradient(&case).0;
    println!("middle-layer pressure difference: dp/dz = {layer_dpdz:.4} m/s² (not periodic, see the top)");
    let dpdz = -history[history.len() - 1];
    let change = (history[history.len() - 1] - history[history.len() - 2]).abs() / dpdz;
    let re = UB * 2.0 * R / NU;
    let f_haaland = (-1.8 * (6.9 / re).log10()).powi(-2);
    let f_blasius = 0.316 * re.powf(-0.25);
    let expected = |f: f64| f / (2.0 * R) * UB * UB / 2.0;
    let f = dpdz * 2.0 * (2.0 * R) / (UB * UB);
    println!(
        "Re {re:.3e}: wall-shear dp/dz = {dpdz:.4} m/s² (f = {f:.5}); Haaland {:.4} (f {f_haaland:.5}, {:+.1}%), Blasius {:.4} (f {f_blasius:.5}, {:+.1}%); last 0.05 s changed it by {:.2}%",
        expected(f_haaland),
        100.0 * (dpdz / expected(f_haaland) - 1.0),
        expected(f_blasius),
        100.0 * (dpdz / expected(f_blasius) - 1.0),
        100.0 * change
    );
    assert!(change < 0.01, "not developed: {history:?}");
    assert!((dpdz / expected(f_haaland) - 1.0).abs() < 0.10, "dp/dz {dpdz} against Haaland {}", expected(f_haaland));
    // The axial velocity at the wall cells is below the bulk and the core above it (a developed
    // turbulent profile: u_max/U_b about 1.2 at this Re).
    let umax = case.solver.u.iter().map(|u| u.z).fold(0.0, f64::max);
    println!("u_max / U_b = {:.3}", umax / UB);
    assert!(umax / UB > 1.05 && umax / UB < 1.35);
}

#[test]
#[ignore]
fn long_pipe_study() {
    let Some(of) = common::openfoam("fluid_pipe_turbulent long") else { return };
    let dir = tempfile::tempdir().unwrap();
    let nd: usize = std::env::var("PIPE_D").ok().and_then(|s| s.parse().ok()).unwrap_or(40);
    let (dt, end) = (2e-3, 0.6);
    write_case(dir.path(), dt, end, block_mesh_dict(8, 8, 2 * nd, nd as f64 * 2.0 * R));
    of.run(dir.path(), "blockMesh", &[]);
    let mut case = FluidCase::read(dir.path()).expect("read pipe");
    let steps = (end / dt).round() as usize;
    let t0 = std::time::Instant::now();
    for k in 1..=steps {
        case.solver.step().expect("step");
        if k % 25 == 0 {
            let s = &case.solver;
            let (cc, vol) = (s.mesh.cell_centres(), s.mesh.cell_volumes());
            let slab = |zd: f64| {
                let (mut pv, mut v) = (0.0, 0.0);
                for c in 0..cc.len() {
                    if (cc[c].z / (2.0 * R) - zd).abs() < 0.25 {
                        pv += s.p[c] * vol[c];
                        v += vol[c];
                    }
                }
                pv / v
            };
            let n = nd as f64;
            let g = |a: f64, b: f64| -(slab(b) - slab(a)) / ((b - a) * 2.0 * R);
            println!("t = {:.2} s ({:.0} s wall): dp/dz {:.0}-{:.0} D {:.4}, {:.0}-{:.0} D {:.4}, {:.0}-{:.0} D {:.4}", k as f64 * dt, t0.elapsed().as_secs_f64(),
                0.25*n, 0.5*n, g(0.25*n+0.25, 0.5*n+0.25), 0.5*n, 0.75*n, g(0.5*n+0.25, 0.75*n+0.25), 0.75*n, n-2.0, g(0.75*n+0.25, n-1.75));
        }
    }
}
