//! The coupled DEM engine's particle side (issue 6 §3b, issue 4 §4), printing figures (nothing
//! asserted): `CoupledDem::step` (`engine dem;`) on the coarse elbow (blockMesh; skipped without
//! OpenFOAM) with the elbow Allrun's coupling defaults (`forceUpdate subStep; weightUpdate
//! fluidStep; voidFraction divided;`, all fluid forces on, Haider-Levenspiel drag), DEM step
//! 1e-6 s, and N = 1000 and 4000 Ar 2 clumps (143 spheres) in flight along the inlet leg.
//!
//! The fluid is analytic, for timing only: Poiseuille flow along +x about the inlet leg's axis
//! (u_x = 2 U (1 - r²/R²), U = 4 m/s, R = 17 mm, zero outside the pipe radius), a uniform
//! kinematic pressure gradient of that Poiseuille flow, -dp/dx = 4 nu U_max / R², the
//! vorticity of the profile, DU/Dt = 0 (steady parallel flow), alpha 1.
//!
//! Sub-steps per fluid step: ERODEM_BENCH_SUBSTEPS (default 100; the lead's run has 500); one
//! fluid step untimed (priming, first weights), then ERODEM_BENCH_STEPS (default 2) timed.
//! Printed per thread count: clump-sub-steps/s and the split of the wall time into the
//! pipeline's stages (neighbour, contacts, walls, integration, sphere positions, fluid forces =
//! sampling + force models, pipeline bookkeeping) and the engine's own (deposit: cell weights +
//! sources + matching; the rest of the engine: fields update, finish, balances), and the process
//! CPU time per fluid step (CLOCK_PROCESS_CPUTIME_ID: with 1 thread the figure least disturbed
//! by other work on a shared machine, which stretches wall-clock time but not CPU time), and a
//! checksum of the bits of the returned alpha_f, K_sl and S_exp and of the bodies' positions and
//! velocities after the last step: two builds that print the same checksum gave bit-identical
//! results (how a speed-up is shown not to change them). Each configuration runs twice, side by
//! side: the fluid hook skipping cell searches inside a body's clearance (the default) and
//! searching at every call (`FoamFluid::set_search_every_call`, the reference), with their CPU
//! time ratio.

mod common;

use erodem::coupled::{CoupledDem, CouplingFields, FluidState};
use erodem::mesh::Mesh;

const U_MEAN: f64 = 4.0;
const R_PIPE: f64 = 0.017;
const NU: f64 = 1.003e-3 / 998.2;

/// demProperties of the Allrun defaults (no injection: the clump count stays N) with `n`
/// clumps on a lattice along the inlet leg.
fn dem_properties(n: usize, sub_steps: usize) -> String {
    let mut rng = common::XorShift(0x9E37_79B9_7F4A_7C15);
    let rb = 1.12e-3; // bounding radius of the Ar 2 clump, d 1 mm, L 2 mm (sqrt(0.5² + 1²) mm)
    let spacing = 2.0 * rb + 0.6e-3;
    let r_max = R_PIPE - rb - 0.3e-3;
    let mut s = String::from("initialParticles\n(\n");
    let centres = common::inlet_leg_lattice(n, spacing, r_max);
    for &(x, y, z) in &centres {
        let u = 2.0 * U_MEAN * (1.0 - (y * y + z * z) / (R_PIPE * R_PIPE));
        s.push_str(&format!(
            "{{ position ({x} {y} {z}); velocity ({} {} {}); axis ({} {} {}); }}\n",
            0.9 * u,
            0.3 * rng.signed(),
            0.3 * rng.signed(),
            rng.signed(),
            rng.signed(),
            rng.signed() + 1e-3
        ));
    }
    let placed = centres.len();
    assert_eq!(placed, n, "the inlet leg holds fewer than {n} clumps on this lattice");
    s.push_str(");\n");
    format!(
        "FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}
engine dem;
timeStep 1e-6;
gravity (0 0 -9.81);
coupling {{ subSteps {sub_steps}; forceUpdate subStep; weightUpdate fluidStep; voidFraction divided; }}
particles {{ shape cylinder; aspectRatio 2; diameter 1e-3; density 3000; shearModulus 1e8; poissonsRatio 0.25; }}
wall {{ patches (inletPipe bend outletPipe); shearModulus 2.5e10; poissonsRatio 0.32; density 7800; }}
interactions {{ particleParticle {{ restitution 0.5; friction 0.6; rollingFriction 0.05; }}
               particleWall {{ restitution 0.5; friction 0.4; rollingFriction 0.05; }} }}
erosion {{ wearCoefficient 3e-3; hardness 1.275e9; }}
outlets (outlet);
fluid {{ forces {{ drag HaiderLevenspiel; }} }}
{s}"
    )
}

/// The analytic fluid of the module doc, flat as over the C ABI.
struct Flow {
    u: Vec<f64>,
    p: Vec<f64>,
    grad_p: Vec<f64>,
    curl_u: Vec<f64>,
    dudt: Vec<f64>,
    alpha: Vec<f64>,
}

fn flow(mesh: &Mesh) -> Flow {
    let n = mesh.n_cells();
    let u_max = 2.0 * U_MEAN;
    let g = 4.0 * NU * u_max / (R_PIPE * R_PIPE); // -dp/dx of Poiseuille flow (kinematic)
    let mut f = Flow { u: vec![0.0; 3 * n], p: vec![0.0; n], grad_p: vec![0.0; 3 * n], curl_u: vec![0.0; 3 * n], dudt: vec![0.0; 3 * n], alpha: vec![1.0; n] };
    for (c, x) in mesh.cell_centres().iter().enumerate() {
        let r2 = (x.y * x.y + x.z * x.z).min(R_PIPE * R_PIPE);
        f.u[3 * c] = u_max * (1.0 - r2 / (R_PIPE * R_PIPE));
        f.p[c] = -g * x.x;
        f.grad_p[3 * c] = -g;
        f.curl_u[3 * c + 1] = -2.0 * u_max * x.z / (R_PIPE * R_PIPE);
        f.curl_u[3 * c + 2] = 2.0 * u_max * x.y / (R_PIPE * R_PIPE);
    }
    f
}

fn main() {
    let sub_steps = common::env("ERODEM_BENCH_SUBSTEPS", 100);
    let steps = common::env("ERODEM_BENCH_STEPS", 2);
    println!("erodem coupled engine benchmark: {sub_steps} sub-steps of 1e-6 s per fluid step, {steps} timed fluid steps after one untimed; figures per core = wall-clock rate / threads");
    let Some(dir) = common::elbow_mesh("coarse") else { return };
    let case = dir.path();
    let mesh = Mesh::read(case).unwrap();
    let n_cells = mesh.n_cells();
    let fl = flow(&mesh);
    let dt = 1e-6 * sub_steps as f64;
    let state = |time: f64| FluidState {
        time,
        dt,
        n_cells,
        u: &fl.u,
        p: &fl.p,
        grad_p: &fl.grad_p,
        curl_u: &fl.curl_u,
        dudt: &fl.dudt,
        alpha: &fl.alpha,
        rho: 998.2,
        nu: NU,
    };
    for n in [1000, 4000] {
        std::fs::write(case.join("constant/demProperties"), dem_properties(n, sub_steps)).unwrap();
        for threads in [1, 2] {
            // Two paths side by side: the fluid hook skipping a body's cell search inside its
            // clearance (the default), and searching at every call (the reference; the same
            // checksum, src/dem/foam_fluid.rs).
            let mut cpu = [0.0; 2];
            for (k, (path, every)) in [("clearance skip", false), ("search every call", true)].into_iter().enumerate() {
                common::pool(threads).install(|| {
                    let mut e = CoupledDem::new(case, n_cells).unwrap_or_else(|e| panic!("{e}"));
                    e.fluid_mut().set_search_every_call(every);
                    let mut out = CouplingFields::new(n_cells);
                    let t = common::time_coupled(&mut e, steps, |k| state(k as f64 * dt), &mut out);
                    let sub = (sub_steps * steps) as f64;
                    let (searched, skipped) = e.fluid().search_counts();
                    cpu[k] = t.cpu;
                    println!(
                        "{n} clumps ({} at the end), {threads} thread(s), {path}: {:.3e} clump-sub-steps/s ({:.3e} per core), {:.3} s per sub-step x 500 = {:.3} s per fluid step of 5e-4 s (CPU {:.3} s); cell searches skipped {:.1} %; time split %: {}; checksum {:016x}",
                        t.bodies.1,
                        t.effective_clump_steps / t.wall,
                        t.effective_clump_steps / t.wall / threads as f64,
                        t.wall / sub,
                        t.wall / sub * 500.0,
                        t.cpu / sub * 500.0,
                        100.0 * skipped as f64 / (searched + skipped).max(1) as f64,
                        t.split_text(),
                        t.checksum,
                    );
                });
            }
            println!("{n} clumps, {threads} thread(s): CPU time, search every call / clearance skip: {:.2}x", cpu[1] / cpu[0]);
        }
    }
}
