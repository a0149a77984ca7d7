//! Momentum exchange of the coupled engine measured on both sides separately (issue 15 §5).
//!
//! The balance tests elsewhere (`tests/dem_engine.rs`, the engine's `balance` log line) compare
//! two sums built from the same per-body force records. Here the two sides are measured
//! independently of those records:
//! - on the particles: their momentum change over a fluid step, sum m (v_end - v_start) / dt_f,
//!   in a frozen uniform stream with gravity off and no contacts, so that the fluid forces are
//!   the only forces;
//! - on the fluid: the fields the engine hands back, integrated over the cell volumes,
//!   sum_c V_c (S_exp,c - K_sl,c u_c) (the force density the fluid's momentum equation gets,
//!   `-fvm::Sp(Ksl/rho, U) + Sexp/rho` times rho).
//!
//! Newton's third law asks F_fluid = -F_particles. They differ by one thing, which the test
//! bounds by hand: velocity Verlet gives the particles dt_p (F_0/2 + F_1 + ... + F_N-1 + F_N/2)
//! over N sub-steps, while the fluid gets the mean of F_1..F_N, so they differ by
//! (F_0 - F_N)/(2N). For a sphere relaxing towards the stream, (m + m_a) dv/dt = K(w) w with
//! Schiller-Naumann K = 3 pi mu d (1 + 0.15 Re^0.687): |F_0 - F_N| <= |F| (1 + 0.687) dt_f/tau,
//! tau = (m + m_a)/K (the 0.687 from d ln K/d ln Re <= 0.687). The corpus cavity mesh
//! (400 cells of 5 × 5 × 10 mm) serves as the box; no OpenFOAM is run.

mod common;

use std::f64::consts::PI;

use erodem::coupling::void_fraction::CellLocator;
use erodem::coupled::{CoupledDem, CoupledEngine, CouplingFields, FluidState};
use erodem::math::{vec3, Vec3};
use erodem::mesh::Mesh;

const RHO: f64 = 998.2;
const NU: f64 = 1.0e-6;
const D: f64 = 1e-3;
const RHO_P: f64 = 3000.0;
const SUB_STEPS: usize = 20;
const DT: f64 = 1e-4;

/// Six 1 mm spheres at rest, mid-depth, on cell faces and corners (the 5 mm grid lines) or
/// near them, so that their volume and exchange are divided between cells; 10 mm or more from
/// each other and from the walls.
const POSITIONS: [[f64; 3]; 6] =
    [[0.025, 0.025, 0.005], [0.0501, 0.05, 0.005], [0.0702, 0.0349, 0.005], [0.04, 0.07, 0.005], [0.075, 0.0751, 0.004], [0.0152, 0.0598, 0.006]];

fn case() -> tempfile::TempDir {
    let dir = common::corpus_cavity();
    let particles: String = POSITIONS.iter().map(|p| format!("    {{ position ({} {} {}); }}\n", p[0], p[1], p[2])).collect();
    std::fs::write(
        dir.path().join("constant/demProperties"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}
engine dem;
gravity (0 0 0);
particles {{ shape sphere; diameter {D}; density {RHO_P}; }}
fluid {{ type openfoam; forces {{ drag SchillerNaumann; voidage off; virtualMass yes; lift RubinowKeller; pressureGradient yes; buoyancy explicit; }} }}
coupling {{ subSteps {SUB_STEPS}; voidFraction divided; }}
initialParticles
(
{particles});
"
        ),
    )
    .unwrap();
    dir
}

/// Total momentum of the particles (kg m/s).
fn momentum(e: &CoupledDem) -> Vec3 {
    let b = &e.run().world.bodies;
    (0..b.len()).map(|i| b.inertia[b.template[i] as usize].mass * b.velocity[i]).sum()
}

#[test]
fn particles_and_fluid_exchange_opposite_momentum() {
    let dir = case();
    let mesh = Mesh::read(dir.path()).unwrap();
    let n = mesh.n_cells();
    let mut e = CoupledDem::new(dir.path(), n).unwrap_or_else(|err| panic!("{err}"));
    assert_eq!(e.run().world.bodies.len(), POSITIONS.len());

    // The frozen stream: uniform U, no pressure gradient, no vorticity, steady.
    let u0 = vec3(0.3, 0.1, 0.0);
    let u: Vec<f64> = (0..n).flat_map(|_| [u0.x, u0.y, u0.z]).collect();
    let zeros3 = vec![0.0; 3 * n];
    let (p, alpha) = (vec![0.0; n], vec![1.0; n]);
    let state = |time: f64| FluidState { time, dt: DT, n_cells: n, u: &u, p: &p, grad_p: &zeros3, curl_u: &zeros3, dudt: &zeros3, alpha: &alpha, rho: RHO, nu: NU };

    // Hand values for a sphere at rest in the stream (Schiller-Naumann, module doc).
    let mu = RHO * NU;
    let volume = PI * D * D * D / 6.0;
    let (m, m_a) = (RHO_P * volume, 0.5 * RHO * volume);
    let re0 = RHO * D * u0.norm() / mu;
    let k0 = 3.0 * PI * mu * D * (1.0 + 0.15 * re0.powf(0.687));
    let tau = (m + m_a) / k0;
    // The Verlet end-point term relative to the force, and its bound (module doc).
    let verlet = (1.0 + 0.687) * DT / tau / (2.0 * SUB_STEPS as f64);

    let mut out = CouplingFields::new(n);
    let (mut on_particles, mut on_fluid) = (Vec::new(), Vec::new());
    for step in 0..4 {
        let before = momentum(&e);
        e.step(&state(step as f64 * DT), &mut out).unwrap();
        on_particles.push((momentum(&e) - before) / DT);
        on_fluid.push((0..n).map(|c| mesh.cell_volume(c) * (vec3(out.sexp[3 * c], out.sexp[3 * c + 1], out.sexp[3 * c + 2]) - out.ksl[c] * u0)).sum::<Vec3>());
    }
    let show = |v: &Vec3| format!("({:.9e} {:.9e} {:.9e})", v.x, v.y, v.z);
    for (step, (fp, ff)) in on_particles.iter().zip(&on_fluid).enumerate() {
        let mismatch = (ff + fp).norm() / fp.norm();
        eprintln!("fluid step {step}: on particles {} N, on fluid {} N, |sum|/|F| {mismatch:.3e} (Verlet end-point bound {verlet:.3e})", show(fp), show(ff));
        assert!(mismatch <= verlet, "step {step}: momentum to the fluid {ff} vs from the particles {fp}: {mismatch:e}");
    }
    // Sharper: the end-point term (F_0 - F_N)/(2N) of step k, from the particles alone: F drops
    // over a step by about (F^(k-1) - F^(k+1))/2, F^(k) their measured mean forces. What is left
    // is the curvature of F(t), (dt_f/tau)² |F|/(2N) against the term's (dt_f/tau) |F|/(2N):
    // at most dt_f/tau (4.5e-3) of the term. Measured: 3e-4 and 2e-5.
    for step in 1..3 {
        let term = (on_particles[step - 1] - on_particles[step + 1]) / 2.0 / (2.0 * SUB_STEPS as f64);
        let left = (on_particles[step] + on_fluid[step] - term).norm();
        eprintln!("fluid step {step}: end-point term {} N, left {left:.3e} N ({:.2e} of the term)", show(&term), left / term.norm());
        assert!(left <= DT / tau * term.norm(), "step {step}: {left:e} N left over the end-point term {term}");
    }
    // The force itself, by hand: the spheres start at rest, so each feels m/(m + m_a) K0 w0 (the
    // added mass takes its share), to within its change over the step, 1.7 dt_f/tau.
    let expected = POSITIONS.len() as f64 * m / (m + m_a) * k0 * u0;
    let off = (on_particles[0] - expected).norm() / expected.norm();
    eprintln!("first step: {} N vs the hand value {} N: {off:.2e} (dt_f/tau = {:.2e})", show(&on_particles[0]), show(&expected), DT / tau);
    assert!(off <= 1.7 * DT / tau, "first step force {} vs {}: {off:e}", on_particles[0], expected);
    // The void fraction holds the spheres' volume (a separate check on the same fields).
    let solid: f64 = (0..n).map(|c| (1.0 - out.alpha[c]) * mesh.cell_volume(c)).sum();
    assert!((solid / (POSITIONS.len() as f64 * volume) - 1.0).abs() < 1e-10, "solid volume {solid:e}");
}

#[test]
fn pressure_gradient_reaction_is_the_fluids_alpha_grad_p() {
    // The same spheres and stream with a uniform kinematic pressure gradient G [m/s²] across it
    // (docs/coupling.md "Pressure"): each sphere feels -rho V G, and its reaction reaches the
    // fluid through the pressure term -alpha grad p, whose particle part, minus the single-phase
    // -grad p, is rho G sum_c V_c (1 - alpha_c) = rho G V_solid; S_exp must not hold it again.
    // So sum_c V_c (S_exp - K_sl u_c) + rho G V_solid = -(the particles' momentum change), to the
    // same Verlet end-point bound as without G (G adds a constant force, which has no end-point
    // term; the drag's change over a step grows with the slip's, bounded by the same
    // (1 + 0.687) dt_f/tau of the drag).
    let dir = case();
    let mesh = Mesh::read(dir.path()).unwrap();
    let n = mesh.n_cells();
    let mut e = CoupledDem::new(dir.path(), n).unwrap_or_else(|err| panic!("{err}"));
    assert!(e.alpha_pressure(), "pressureGradient yes: the fluid's pressure term is -alpha grad p");
    let u0 = vec3(0.3, 0.1, 0.0);
    let g = vec3(0.0, 0.0, 20.0);
    let u: Vec<f64> = (0..n).flat_map(|_| [u0.x, u0.y, u0.z]).collect();
    let gp: Vec<f64> = (0..n).flat_map(|_| [g.x, g.y, g.z]).collect();
    let zeros3 = vec![0.0; 3 * n];
    let (p, alpha) = (vec![0.0; n], vec![1.0; n]);
    let mu = RHO * NU;
    let volume = PI * D * D * D / 6.0;
    let (m, m_a) = (RHO_P * volume, 0.5 * RHO * volume);
    let k0 = 3.0 * PI * mu * D * (1.0 + 0.15 * (RHO * D * u0.norm() / mu).powf(0.687));
    let tau = (m + m_a) / k0;
    let verlet = (1.0 + 0.687) * DT / tau / (2.0 * SUB_STEPS as f64);
    let mut out = CouplingFields::new(n);
    for step in 0..3 {
        let state = FluidState { time: step as f64 * DT, dt: DT, n_cells: n, u: &u, p: &p, grad_p: &gp, curl_u: &zeros3, dudt: &zeros3, alpha: &alpha, rho: RHO, nu: NU };
        let before = momentum(&e);
        e.step(&state, &mut out).unwrap();
        let on_particles = (momentum(&e) - before) / DT;
        let sources: Vec3 = (0..n).map(|c| mesh.cell_volume(c) * (vec3(out.sexp[3 * c], out.sexp[3 * c + 1], out.sexp[3 * c + 2]) - out.ksl[c] * u0)).sum();
        let solid: f64 = (0..n).map(|c| (1.0 - out.alpha[c]) * mesh.cell_volume(c)).sum();
        let pressure_part = RHO * g * solid;
        let drag_scale = POSITIONS.len() as f64 * k0 * u0.norm();
        let mismatch = (sources + pressure_part + on_particles).norm() / drag_scale;
        let show = |v: &Vec3| format!("({:.6e} {:.6e} {:.6e})", v.x, v.y, v.z);
        eprintln!(
            "fluid step {step}: on particles {} N, sources {} N, rho G V_solid {} N; |sum|/|F_drag| {mismatch:.3e} (bound {verlet:.3e})",
            show(&on_particles),
            show(&sources),
            show(&pressure_part)
        );
        assert!(mismatch <= verlet, "step {step}: the fluid's share {} vs the particles' {}: {mismatch:e}", show(&(sources + pressure_part)), show(&on_particles));
        // Without the -alpha grad p term (the reaction lost), the z balance would miss rho G
        // V_solid: make sure that is far outside the bound, so the check above can fail.
        assert!(pressure_part.norm() / drag_scale > 10.0 * verlet);
    }
}
