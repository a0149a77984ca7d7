//! Laminar Hagen-Poiseuille flow (issue 7 §3): a straight pipe of radius R = 0.5 m, length 10 D,
//! uniform inlet velocity U = 1 m/s, ν = 0.01 m²/s (Re = U D/ν = 100), zero-gradient outlet at
//! p = 0. The development length is about 0.06 Re D = 6 D, so the last 3 D are fully developed:
//! there the axial velocity must be the parabola u = 2U(1 − r²/R²) and the pressure gradient
//! dp/dz = −8 ν U/R² (kinematic pressure), both within 2%.

mod common;

use std::path::Path;

use erodem::fluid::FluidCase;

const R: f64 = 0.5;
const L: f64 = 10.0;
const U: f64 = 1.0;
const NU: f64 = 0.01;

/// An O-grid pipe along z: a square core of half-width 0.4 R and four outer blocks whose outer
/// edges are arcs of radius R; `nc` cells along each side of the core, `nr` radially (graded
/// towards the wall), `nz` axially.
fn block_mesh_dict(nc: usize, nr: usize, nz: usize) -> String {
    let s = 0.4 * R;
    let c = R / 2f64.sqrt();
    let mut v = String::new();
    for z in [0.0, L] {
        for (x, y) in [(-s, -s), (s, -s), (s, s), (-s, s), (-c, -c), (c, -c), (c, c), (-c, c)] {
            v.push_str(&format!("    ({x} {y} {z})\n"));
        }
    }
    let mut arcs = String::new();
    for (k, z) in [(0, 0.0), (8, L)] {
        for (a, b, mx, my) in [(4, 5, 0.0, -R), (5, 6, R, 0.0), (6, 7, 0.0, R), (7, 4, -R, 0.0)] {
            arcs.push_str(&format!("    arc {} {} ({mx} {my} {z})\n", a + k, b + k));
        }
    }
    // The outer blocks' second direction runs from the wall inwards; simpleGrading is the last
    // over the first cell size, so 2 puts the finest cells at the wall.
    format!(
        r#"FoamFile {{ version 2.0; format ascii; class dictionary; object blockMeshDict; }}
convertToMeters 1;
vertices
(
{v});
blocks
(
    hex (0 1 2 3 8 9 10 11) ({nc} {nc} {nz}) simpleGrading (1 1 1)
    hex (4 5 1 0 12 13 9 8) ({nc} {nr} {nz}) simpleGrading (1 2 1)
    hex (5 6 2 1 13 14 10 9) ({nc} {nr} {nz}) simpleGrading (1 2 1)
    hex (6 7 3 2 14 15 11 10) ({nc} {nr} {nz}) simpleGrading (1 2 1)
    hex (7 4 0 3 15 12 8 11) ({nc} {nr} {nz}) simpleGrading (1 2 1)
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

fn write_case(dir: &Path, dt: f64, end: f64, rho: f64, algorithm: &str) {
    for sub in ["system", "constant", "0"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
    }
    std::fs::write(dir.join("system/blockMeshDict"), block_mesh_dict(8, 8, 50)).unwrap();
    std::fs::write(
        dir.join("system/controlDict"),
        format!("{HEADER}controlDict; }}\napplication icoFoam;\nstartFrom startTime;\nstartTime 0;\nstopAt endTime;\nendTime {end};\ndeltaT {dt};\nwriteControl runTime;\nwriteInterval {end};\nwritePrecision 17;\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("system/fvSchemes"),
        format!("{HEADER}fvSchemes; }}\nddtSchemes {{ default Euler; }}\ngradSchemes {{ default Gauss linear; }}\ndivSchemes {{ default none; div(phi,U) Gauss linear; div((nuEff*dev2(T(grad(U))))) Gauss linear; }}\nlaplacianSchemes {{ default Gauss linear corrected; }}\ninterpolationSchemes {{ default linear; }}\nsnGradSchemes {{ default corrected; }}\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("system/fvSolution"),
        format!("{HEADER}fvSolution; }}\nsolvers {{ p {{ solver PCG; preconditioner DIC; tolerance 1e-7; relTol 0.01; }} pFinal {{ $p; relTol 0; }} U {{ solver PBiCGStab; preconditioner DILU; tolerance 1e-8; relTol 0; }} UFinal {{ $U; }} }}\n{algorithm} {{ nCorrectors 2; nNonOrthogonalCorrectors 1; }}\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join("constant/turbulenceProperties"),
        format!("{HEADER}turbulenceProperties; }}\nsimulationType laminar;\n"),
    )
    .unwrap();
    std::fs::write(dir.join("constant/transportProperties"), format!("{HEADER}transportProperties; }}\ntransportModel Newtonian;\nnu [0 2 -1 0 0 0 0] {NU};\nrho [1 -3 0 0 0 0 0] {rho};\n")).unwrap();
    std::fs::write(
        dir.join("0/U"),
        format!("{HEADER}U; class volVectorField; }}\ndimensions [0 1 -1 0 0 0 0];\ninternalField uniform (0 0 {U});\nboundaryField {{ inlet {{ type fixedValue; value uniform (0 0 {U}); }} outlet {{ type zeroGradient; }} wall {{ type noSlip; }} }}\n").replace("object U; class volVectorField;", "class volVectorField; object U;"),
    )
    .unwrap();
    std::fs::write(
        dir.join("0/p"),
        format!("{HEADER}p; class volScalarField; }}\ndimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\nboundaryField {{ inlet {{ type zeroGradient; }} outlet {{ type fixedValue; value uniform 0; }} wall {{ type zeroGradient; }} }}\n").replace("object p; class volScalarField;", "class volScalarField; object p;"),
    )
    .unwrap();
}

const DZ: f64 = L / 50.0;

/// Largest |u_z − exact(r)| / scale over the cells of the axial layer nearest z = 9 D.
fn profile_error(case: &FluidCase, exact: impl Fn(f64) -> f64, scale: f64) -> f64 {
    let s = &case.solver;
    let mut worst: f64 = 0.0;
    for (c, x) in s.mesh.cell_centres().iter().enumerate() {
        if (x.z - 9.0).abs() < 0.5 * DZ {
            let r = (x.x * x.x + x.y * x.y).sqrt();
            worst = worst.max((s.u[c].z - exact(r)).abs() / scale);
        }
    }
    worst
}

/// dp/dz between the volume-averaged p of the axial layers nearest z = 7 D and 9 D.
fn pressure_gradient(case: &FluidCase) -> f64 {
    let s = &case.solver;
    let (cc, vol) = (s.mesh.cell_centres(), s.mesh.cell_volumes());
    let slab = |z: f64| -> f64 {
        let (mut pv, mut v) = (0.0, 0.0);
        for (c, x) in cc.iter().enumerate() {
            if (x.z - z).abs() < 0.5 * DZ {
                pv += s.p[c] * vol[c];
                v += vol[c];
            }
        }
        pv / v
    };
    let (z1, z2) = (7.0 + 0.5 * DZ, 9.0 + 0.5 * DZ);
    (slab(z2) - slab(z1)) / (z2 - z1)
}

#[test]
fn developed_profile_and_pressure_gradient() {
    let Some(of) = common::openfoam("fluid_poiseuille") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    // 60 steps of 0.5 s (Courant number up to about 5, fine for implicit Euler towards a steady
    // state): 30 s is 7 viscous decay times R²/(5.78 ν) = 4.3 s. Measured (8×8 core, 8 radial,
    // 50 axial, 16,000 cells): profile within 0.88% of u_max, dp/dz +1.45% (of which +0.64% is
    // the 32-sided polygon's smaller area: the same flow rate through it needs a steeper gradient).
    write_case(dir.path(), 0.5, 30.0, 1.0, "PISO");
    of.run(dir.path(), "blockMesh", &[]);
    let mut case = FluidCase::read(dir.path()).expect("read pipe case");
    let t0 = std::time::Instant::now();
    let mut last = None;
    case.run(|r| last = Some(r.clone())).expect("run");
    eprintln!(
        "{} cells, {} steps in {:.1} s; last step {:?}",
        case.solver.mesh.n_cells(),
        case.solver.steps,
        t0.elapsed().as_secs_f64(),
        last
    );

    let worst = profile_error(&case, |r| 2.0 * U * (1.0 - r * r / (R * R)), 2.0 * U);
    let dpdz = pressure_gradient(&case);
    let exact = -8.0 * NU * U / (R * R);
    eprintln!(
        "profile: max |u - parabola| / u_max = {worst:.4}; dp/dz = {dpdz:.5} vs {exact:.5} ({:+.2}%)",
        100.0 * (dpdz / exact - 1.0)
    );
    assert!(worst < 0.02, "velocity profile off the parabola by {worst}");
    assert!((dpdz / exact - 1.0).abs() < 0.02, "dp/dz {dpdz} vs {exact}");
}

/// Modified Bessel functions I0 and I1 by their power series (converged for x up to ~10).
fn bessel_i0_i1(x: f64) -> (f64, f64) {
    let (mut i0, mut i1) = (0.0, 0.0);
    let mut term = 1.0; // (x/2)^(2k) / (k!)^2
    for k in 0..60 {
        let kf = k as f64;
        i0 += term;
        i1 += term * (x / 2.0) / (kf + 1.0);
        term *= (x / 2.0) * (x / 2.0) / ((kf + 1.0) * (kf + 1.0));
    }
    (i0, i1)
}

#[test]
fn volume_averaged_brinkman_pipe() {
    brinkman_pipe(false);
}

#[test]
fn volume_averaged_brinkman_pipe_with_alpha_pressure() {
    brinkman_pipe(true);
}

/// The volume-averaged equations with uniform α = 0.5, drag K_sl = 80 kg m⁻³ s⁻¹ towards
/// particles at rest (S_exp's drag part zero) and an explicit body force S_exp = 100 N/m³
/// along the pipe, ρ = 1000 kg/m³ (PIMPLE form, with the dev2 stress). Developed, the
/// momentum balance is  αν ∇²u − (K/ρ) u = a dp/dz − S/ρ  with a = 1 (the pressure term
/// -∇p, demPimpleFoam with the pressure-gradient force off) or a = α (`alpha_pressure`: -α∇p,
/// the force on), whose solution with no slip at r = R is Brinkman's
///   u(r) = G/k (1 − I0(βr)/I0(βR)),  k = K/ρ,  β² = k/(αν),  G = S/ρ − a dp/dz,
/// and the mean velocity U fixes G = k U / (1 − 2 I1(βR)/(βR I0(βR))). Here βR = 2.
fn brinkman_pipe(alpha_pressure: bool) {
    let Some(of) = common::openfoam("fluid_poiseuille") else {
        return;
    };
    let (alpha, rho, ksl, sexp) = (0.5, 1000.0, 80.0, 100.0);
    let dir = tempfile::tempdir().unwrap();
    write_case(dir.path(), 0.5, 30.0, rho, "PIMPLE");
    of.run(dir.path(), "blockMesh", &[]);
    let mut case = FluidCase::read(dir.path()).expect("read pipe case");
    let n = case.solver.mesh.n_cells();
    case.solver.set_alpha_pressure(alpha_pressure);
    // Twice, so that the old level is 0.5 too (no ∂α/∂t in the first step).
    case.solver.set_void_fraction(&vec![alpha; n]).unwrap();
    case.solver.set_void_fraction(&vec![alpha; n]).unwrap();
    case.solver
        .set_particle_source(&vec![ksl; n], &vec![erodem::math::Vec3::new(0.0, 0.0, sexp); n])
        .unwrap();
    case.run(|_| {}).expect("run");

    let k = ksl / rho;
    let beta = (k / (alpha * NU)).sqrt();
    let (i0r, i1r) = bessel_i0_i1(beta * R);
    let g = k * U / (1.0 - 2.0 * i1r / (beta * R * i0r));
    let exact_u = |r: f64| g / k * (1.0 - bessel_i0_i1(beta * r).0 / i0r);
    let worst = profile_error(&case, exact_u, exact_u(0.0));
    let dpdz = pressure_gradient(&case);
    let a = if alpha_pressure { alpha } else { 1.0 };
    let exact_dpdz = (sexp / rho - g) / a;
    eprintln!(
        "Brinkman (pressure term -{}grad p): max |u - exact| / u_max = {worst:.4}; dp/dz = {dpdz:.5} vs {exact_dpdz:.5} ({:+.2}%)",
        if alpha_pressure { "alpha " } else { "" },
        100.0 * (dpdz / exact_dpdz - 1.0)
    );
    // Same 2% as the plain pipe: the same mesh and the same discretisation error.
    assert!(worst < 0.02, "velocity profile off Brinkman's by {worst}");
    assert!((dpdz / exact_dpdz - 1.0).abs() < 0.02, "dp/dz {dpdz} vs {exact_dpdz}");
}

#[test]
fn pipe_start_up_matches_pimplefoam() {
    // The same pipe (non-orthogonal O-grid cells, `Gauss linear corrected`, one non-orthogonal
    // corrector, the dev2 stress of the PIMPLE form, a zero-gradient outlet) for 10 steps of
    // 0.05 s from uniform flow, every solve converged to 1e-13, against
    // /usr/bin/pimpleFoam (laminar) on the same mesh: the discretisations are term by term the
    // same, so the fields agree to round-off accumulated over the steps: measured 1.4e-12 m/s
    // on U and 5e-13 on p (p spans 5.3 m²/s²); asserted 1e-10.
    let Some(of) = common::openfoam("fluid_poiseuille") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    write_case(dir.path(), 0.05, 0.5, 1.0, "PIMPLE");
    let fs = dir.path().join("system/fvSolution");
    let text = std::fs::read_to_string(&fs)
        .unwrap()
        .replace("tolerance 1e-7; relTol 0.01;", "tolerance 1e-13; relTol 0;")
        .replace("tolerance 1e-8;", "tolerance 1e-13;");
    std::fs::write(&fs, text).unwrap();
    of.run(dir.path(), "blockMesh", &[]);
    let ours = tempfile::tempdir().unwrap();
    common::copy_tree(dir.path(), ours.path());
    of.run(dir.path(), "pimpleFoam", &[]);
    let mut case = FluidCase::read(ours.path()).expect("read pipe case");
    case.run(|_| {}).expect("run");
    let n = case.solver.mesh.n_cells();
    let u_ref = erodem::foam::read_vol_vector_field(&dir.path().join("0.5/U"))
        .unwrap()
        .internal
        .values(n)
        .unwrap();
    let p_ref = erodem::foam::read_vol_scalar_field(&dir.path().join("0.5/p"))
        .unwrap()
        .internal
        .values(n)
        .unwrap();
    let du = case
        .solver
        .u
        .iter()
        .zip(&u_ref)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    let dp = case
        .solver
        .p
        .iter()
        .zip(&p_ref)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let p_span = p_ref.iter().cloned().fold(f64::MIN, f64::max) - p_ref.iter().cloned().fold(f64::MAX, f64::min);
    eprintln!("pimpleFoam: max |dU| = {du:.3e} m/s, max |dp| = {dp:.3e} (p spans {p_span:.3})");
    assert!(du < 1e-10 && dp < 1e-10, "differs from pimpleFoam: dU {du}, dp {dp}");
}

#[test]
fn falling_void_fraction_pushes_fluid_out() {
    // α uniform in space, falling by 0.01 per step: the volume-averaged continuity
    // ∂α/∂t + ∇·(α_f φ) = 0 integrated over the pipe says the outflow exceeds the inflow by
    // V (α_old − α)/(α Δt) (the particles take the room). Checked on the boundary fluxes after
    // each step, to the pressure solver's tolerance (1e-7 normalised residual; 1e-6 relative).
    let Some(of) = common::openfoam("fluid_poiseuille") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    write_case(dir.path(), 0.05, 0.25, 1.0, "PIMPLE");
    of.run(dir.path(), "blockMesh", &[]);
    let mut case = FluidCase::read(dir.path()).expect("read pipe case");
    let n = case.solver.mesh.n_cells();
    let volume = case.solver.mesh.total_volume();
    let inflow = U * case.solver.mesh.patches()[0]
        .faces()
        .map(|f| case.solver.mesh.face_areas()[f].norm())
        .sum::<f64>();
    let dt = 0.05;
    for k in 1..=5 {
        let (a_old, a) = (1.0 - 0.01 * (k - 1) as f64, 1.0 - 0.01 * k as f64);
        case.solver.set_void_fraction(&vec![a; n]).unwrap();
        case.solver.step().expect("step");
        let net_out: f64 = (case.solver.mesh.n_internal_faces()..case.solver.mesh.n_faces())
            .map(|f| case.solver.phi[f])
            .sum();
        let expected = volume * (a_old - a) / (a * dt);
        eprintln!("step {k}: net outflow {net_out:.6e} m³/s, expected {expected:.6e} (inflow {inflow:.4e})");
        assert!(
            (net_out - expected).abs() < 1e-6 * inflow,
            "step {k}: net outflow {net_out}, expected {expected}"
        );
    }
}
