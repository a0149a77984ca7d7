//! The decomposed particles of a parallel run (`parallel { particles decomposed; }`,
//! `coupled::decomposed`, docs/parallel.md): N ranks on threads of this process, each a
//! `DecomposedEngine` on its processor folder, with an in-process all-to-all (the harness of
//! tests/parallel_engine.rs, here behind the Rust `Exchange` trait so that the test can read
//! each rank's world). The reference is the serial engine (`CoupledDem`) on the undecomposed
//! case with the same frozen, non-uniform fluid.
//!
//! The decomposition is decomposePar's own (method simple on the corpus cavity, 20 × 20 × 1
//! cells of 5 mm), so OpenFOAM is needed.

mod common;

use common::hub::{Hub, HubExchange};

use std::path::Path;

use erodem::coupled::decomposed::{DecomposedEngine, HaloReach};
use erodem::coupled::parallel::engine_for_rank;
use erodem::coupled::{CoupledDem, CoupledEngine, CouplingFields, FluidState};
use erodem::dem::DemRun;

const DT: f64 = 1e-4;
/// Angular velocity of the vortex about the cavity's centre (rad/s).
const OMEGA: f64 = 200.0;
const CENTRE: [f64; 2] = [0.05, 0.05];


/// The frozen fluid in the undecomposed numbering: inside 12 mm of the centre a solid-body
/// vortex (u = Omega × r, DU/Dt = -Omega² r, grad p = Omega² r, curl U = 2 Omega), outside a
/// weak shear; a per-cell ripple in U so that a wrongly mapped cell would change the forces.
struct Fluid {
    u: Vec<f64>,
    p: Vec<f64>,
    grad_p: Vec<f64>,
    curl_u: Vec<f64>,
    dudt: Vec<f64>,
    alpha: Vec<f64>,
}

fn fluid(centres: &[[f64; 3]]) -> Fluid {
    let mut f = Fluid { u: vec![], p: vec![], grad_p: vec![], curl_u: vec![], dudt: vec![], alpha: vec![] };
    for (c, x) in centres.iter().enumerate() {
        let (dx, dy) = (x[0] - CENTRE[0], x[1] - CENTRE[1]);
        let ripple = 1e-3 * (c % 7) as f64;
        if dx.hypot(dy) < 0.012 {
            f.u.extend([-OMEGA * dy + ripple, OMEGA * dx, 0.0]);
            f.p.push(0.5 * OMEGA * OMEGA * (dx * dx + dy * dy));
            f.grad_p.extend([OMEGA * OMEGA * dx, OMEGA * OMEGA * dy, 0.0]);
            f.curl_u.extend([0.0, 0.0, 2.0 * OMEGA]);
            f.dudt.extend([-OMEGA * OMEGA * dx, -OMEGA * OMEGA * dy, 0.0]);
        } else {
            f.u.extend([0.05 * (x[1] / 0.1 - 0.5) + ripple, 0.0, 0.0]);
            f.p.push(0.0);
            f.grad_p.extend([0.0, 0.0, 0.0]);
            f.curl_u.extend([0.0, 0.0, -0.5]);
            f.dudt.extend([0.0, 0.0, 0.0]);
        }
        f.alpha.push(1.0);
    }
    f
}

/// One step of `engine` with the fluid restricted to `cells` (undecomposed ids).
fn step(engine: &mut dyn CoupledEngine, k: usize, f: &Fluid, cells: &[usize]) -> CouplingFields {
    let pick = |v: &[f64], per: usize| -> Vec<f64> { cells.iter().flat_map(|&c| v[per * c..per * c + per].to_vec()).collect() };
    let (u, p, gp, cu, dd, al) = (pick(&f.u, 3), pick(&f.p, 1), pick(&f.grad_p, 3), pick(&f.curl_u, 3), pick(&f.dudt, 3), pick(&f.alpha, 1));
    let state = FluidState { time: k as f64 * DT, dt: DT, n_cells: cells.len(), u: &u, p: &p, grad_p: &gp, curl_u: &cu, dudt: &dd, alpha: &al, rho: 998.2, nu: 1e-6 };
    let mut out = CouplingFields::new(cells.len());
    engine.step(&state, &mut out).unwrap_or_else(|e| panic!("step {k}: {e}"));
    out
}

/// The owned bodies of a world: id and the bits of position, velocity, orientation, angular
/// velocity.
type Snapshot = Vec<(u64, [u64; 13])>;

fn snapshot(run: &DemRun) -> Snapshot {
    let w = &run.world;
    let b = &w.bodies;
    (0..b.len())
        .filter(|&i| !w.is_ghost(i))
        .map(|i| {
            let (x, v, o, q) = (b.position[i], b.velocity[i], b.omega_body[i], b.orientation[i]);
            (b.ids[i], [x.x, x.y, x.z, v.x, v.y, v.z, o.x, o.y, o.z, q.w, q.i, q.j, q.k].map(f64::to_bits))
        })
        .collect()
}

fn write_case(dir: &Path, bodies: &str, extra: &str, split: [usize; 2]) {
    std::fs::write(
        dir.join("constant/demProperties"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}
engine dem;
gravity (0 0 0);
particles {{ shape cylinder; diameter 1e-3; aspectRatio 2; clumpSpheres 8; density 1000; }}
fluid {{ type openfoam; forces {{ drag SchillerNaumann; virtualMass yes; lift RubinowKeller; pressureGradient yes; buoyancy explicit; }} }}
coupling {{ subSteps 20; voidFraction divided; }}
parallel {{ particles decomposed; }}
{extra}
initialParticles
(
{bodies}
);
"
        ),
    )
    .unwrap();
    let n = split[0] * split[1];
    std::fs::write(
        dir.join("system/decomposeParDict"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object decomposeParDict; }}
numberOfSubdomains {n};
method simple;
simpleCoeffs {{ n ({} {} 1); delta 0.001; }}
",
            split[0], split[1]
        ),
    )
    .unwrap();
}

fn cell_proc_addressing(case: &Path, rank: usize) -> Vec<usize> {
    erodem::foam::read_labels(&case.join(format!("processor{rank}/constant/polyMesh/cellProcAddressing"))).unwrap().into_iter().map(|c| c as usize).collect()
}

/// What one rank recorded at every fluid step.
struct RankRun {
    cells: Vec<usize>,
    outs: Vec<CouplingFields>,
    snapshots: Vec<Snapshot>,
    /// (on_fluid + on_bodies) and the scale, solid and body volume of the global balance.
    balances: Vec<(f64, f64, f64, f64)>,
    engine: DecomposedEngine,
}

/// The N ranks of `case` over `steps` fluid steps of `f`, each engine first given to `setup`.
fn rank_runs(case: &Path, n: usize, steps: usize, f: &Fluid, setup: &(dyn Fn(&mut DecomposedEngine) + Sync)) -> Vec<RankRun> {
    let hub = Hub::new(n);
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|rank| {
                let hub = hub.clone();
                s.spawn(move || {
                    let cells = cell_proc_addressing(case, rank);
                    let mut engine = DecomposedEngine::new(&case.join(format!("processor{rank}")), rank, n, Box::new(HubExchange { hub, rank })).unwrap_or_else(|e| panic!("rank {rank}: {e}"));
                    setup(&mut engine);
                    let (mut outs, mut snapshots, mut balances) = (Vec::new(), Vec::new(), Vec::new());
                    for k in 0..steps {
                        outs.push(step(&mut engine, k, f, &cells));
                        snapshots.push(snapshot(engine.dem().run()));
                        let b = engine.balance();
                        balances.push(((b.on_fluid + b.on_bodies).norm(), b.on_fluid.norm().max(b.on_bodies.norm()), b.solid, b.bodies));
                    }
                    RankRun { cells, outs, snapshots, balances, engine }
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// The serial reference and the N ranks over `steps` fluid steps of `case`, with the fluid
/// halo (the default); checked bit for bit against the same ranks with the fluid all-gathered
/// (`parallel { fluid gathered; }`).
fn run(case: &Path, n: usize, steps: usize) -> ((Vec<CouplingFields>, Vec<Snapshot>, CoupledDem), Vec<RankRun>) {
    let mesh = erodem::mesh::Mesh::read(case).unwrap();
    let centres: Vec<[f64; 3]> = mesh.cell_centres().iter().map(|x| [x.x, x.y, x.z]).collect();
    let f = fluid(&centres);
    let mut serial = CoupledDem::new(case, mesh.n_cells()).unwrap();
    let all: Vec<usize> = (0..mesh.n_cells()).collect();
    let mut outs = Vec::new();
    let mut snaps = Vec::new();
    for k in 0..steps {
        outs.push(step(&mut serial, k, &f, &all));
        snaps.push(snapshot(serial.run()));
    }
    let ranks = rank_runs(case, n, steps, &f, &|_| ());
    let props = case.join("constant/demProperties");
    let text = std::fs::read_to_string(&props).unwrap();
    std::fs::write(&props, text.replace("particles decomposed;", "particles decomposed; fluid gathered;")).unwrap();
    let gathered = rank_runs(case, n, steps, &f, &|_| ());
    std::fs::write(&props, text).unwrap();
    same_as_gathered(n, steps, &ranks, &gathered);
    ((outs, snaps, serial), ranks)
}

/// The halo's fields and bodies equal the all-gather's bit for bit, at every fluid step on every
/// rank: a body samples and deposits only where the halo holds the fields (the sampled cells'
/// stencils, the deposit cells' velocities), so the same values go through the same arithmetic.
fn same_as_gathered(n: usize, steps: usize, halo: &[RankRun], gathered: &[RankRun]) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (rank, (h, g)) in halo.iter().zip(gathered).enumerate() {
        assert!(h.engine.halo().is_some() && g.engine.halo().is_none(), "N = {n}, rank {rank}: the halo by default, the all-gather with `fluid gathered;`");
        for k in 0..steps {
            let (a, b) = (&h.outs[k], &g.outs[k]);
            assert_eq!(bits(&a.alpha), bits(&b.alpha), "N = {n}, rank {rank}, step {k}: alpha_f, halo vs all-gather");
            assert_eq!(bits(&a.ksl), bits(&b.ksl), "N = {n}, rank {rank}, step {k}: K_sl, halo vs all-gather");
            assert_eq!(bits(&a.sexp), bits(&b.sexp), "N = {n}, rank {rank}, step {k}: S_exp, halo vs all-gather");
            assert!(h.snapshots[k] == g.snapshots[k], "N = {n}, rank {rank}, step {k}: the owned bodies, halo vs all-gather");
            assert_eq!(h.balances[k], g.balances[k], "N = {n}, rank {rank}, step {k}: the balance, halo vs all-gather");
        }
        let plan = h.engine.halo().unwrap();
        let (halo_bytes, gather_bytes) = h.engine.fluid_bytes();
        eprintln!(
            "N = {n}, rank {rank}: {} own cells + {} halo cells of {}; fluid bytes received per step {} (all-gather {gather_bytes}); bit for bit the all-gather's over {steps} steps",
            plan.sizes[rank].0,
            plan.sizes[rank].1,
            h.engine.dem().run().mesh.n_cells(),
            halo_bytes.unwrap()
        );
        assert!(halo_bytes.unwrap() < gather_bytes, "N = {n}, rank {rank}: the halo receives less than the all-gather");
    }
}

/// Checks, at every fluid step: every serial body owned by exactly one rank, with the serial
/// state bit for bit; every rank's fields in its cells equal to the serial ones to 1e-12 of
/// the field's largest magnitude; the global balances. Returns the migrations.
fn check(n: usize, steps: usize, serial: &(Vec<CouplingFields>, Vec<Snapshot>, CoupledDem), ranks: &[RankRun]) -> u64 {
    let (outs, snaps, _) = serial;
    for k in 0..steps {
        // Ids unique over the ranks and the bodies conserved: the union is the serial set.
        let mut owned: Vec<(u64, [u64; 13])> = ranks.iter().flat_map(|r| r.snapshots[k].iter().cloned()).collect();
        owned.sort_by_key(|b| b.0);
        let ids: Vec<u64> = owned.iter().map(|b| b.0).collect();
        let mut unique = ids.clone();
        unique.dedup();
        assert_eq!(unique.len(), ids.len(), "N = {n}, step {k}: a body is owned by two ranks: {ids:?}");
        assert_eq!(ids, snaps[k].iter().map(|b| b.0).collect::<Vec<_>>(), "N = {n}, step {k}: the owned ids summed over the ranks");
        // Each owned body's force is the serial terms in the serial order (gravity, fluid force
        // from the same gathered fields, its pairs in ascending order, its walls), and the
        // ghosts' state at contact time is the owner's: equal bits, tolerance 0.
        for (got, want) in owned.iter().zip(&snaps[k]) {
            assert!(got == want, "N = {n}, step {k}: particle {} differs from the serial one", got.0);
        }
        // The fields: the same deposits summed grouped by rank, so round-off: 1e-12 of the
        // field's largest magnitude over the mesh.
        let want = &outs[k];
        let scale = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(f64::MIN_POSITIVE);
        let (s_a, s_k, s_s) = (scale(&want.alpha.iter().map(|a| 1.0 - a).collect::<Vec<_>>()), scale(&want.ksl), scale(&want.sexp));
        for (rank, r) in ranks.iter().enumerate() {
            let got = &r.outs[k];
            for (i, &c) in r.cells.iter().enumerate() {
                assert!((got.alpha[i] - want.alpha[c]).abs() <= 1e-12 * s_a, "N = {n}, rank {rank}, step {k}, cell {c}: alpha {} vs serial {}", got.alpha[i], want.alpha[c]);
                assert!((got.ksl[i] - want.ksl[c]).abs() <= 1e-12 * s_k, "N = {n}, rank {rank}, step {k}, cell {c}: Ksl {} vs serial {}", got.ksl[i], want.ksl[c]);
                for d in 0..3 {
                    assert!((got.sexp[3 * i + d] - want.sexp[3 * c + d]).abs() <= 1e-12 * s_s, "N = {n}, rank {rank}, step {k}, cell {c}: Sexp {} vs serial {}", got.sexp[3 * i + d], want.sexp[3 * c + d]);
                }
            }
            // The balances over all ranks: the force on the fluid is minus that on the bodies and
            // the solid volume is the bodies' (round-off: 1e-12). The momentum sums' round-off is
            // of the size of their terms, not of the net force, which can pass through zero (the
            // vortex's clump with held weights: 2.2e-9 N at step 64, 1/250 of its largest, where
            // the serial run's own balance is 1.1e-12 of it): 1e-12 of the run's largest.
            let (err, scale, solid, bodies) = r.balances[k];
            let run_scale = r.balances.iter().map(|b| b.1).fold(scale, f64::max);
            assert!(err <= 1e-12 * run_scale, "N = {n}, rank {rank}, step {k}: momentum balance {err:e} of {scale:e} (largest of the run {run_scale:e})");
            assert!((solid - bodies).abs() <= 1e-12 * bodies, "N = {n}, rank {rank}, step {k}: solid volume {solid:e} vs bodies {bodies:e}");
            assert!(bodies > 0.0);
        }
        assert!(want.ksl.iter().any(|&x| x > 0.0), "step {k}: the bodies reach the fields");
    }
    let migrations: u64 = ranks.iter().map(|r| r.engine.exchange_totals().migrated_in).sum();
    let out: u64 = ranks.iter().map(|r| r.engine.exchange_totals().migrated_out).sum();
    assert_eq!(migrations, out, "N = {n}: migrants sent and received");
    migrations
}

/// `forceUpdate fluidStep` and `weightUpdate fluidStep`: the clump's fluid force, computed at
/// its first sub-step of each fluid step, is held through the others; a migration in the
/// middle of a step hands it to the new owner with the weights, so the trajectory stays the
/// serial one bit for bit (`check`).
#[test]
fn a_clump_circling_with_forces_held_through_the_fluid_step_follows_the_serial_trajectory() {
    clump_circling("a_clump_circling_with_forces_held_through_the_fluid_step_follows_the_serial_trajectory", "forceUpdate fluidStep; weightUpdate fluidStep;");
}

/// The clump on the vortex's circle about the corner where the four subdomains of simple
/// (2 2 1) meet, with `coupling` added to the case's `coupling { }`; returns the migrations.
fn clump_circling(name: &str, coupling: &str) -> u64 {
    let Some(foam) = common::openfoam(name) else { return 0 };
    let dir = common::corpus_cavity();
    // On the vortex's circle of radius 3 mm about the corner of the four subdomains of
    // simple (2 2 1), moving with the fluid (0.6 m/s): a lap in 31 ms crosses the four
    // processor faces.
    let v = OMEGA * 3e-3;
    write_case(dir.path(), &format!("  {{ position (0.053 0.05 0.005); velocity (0 {v} 0); axis (1 1 0); }}"), "", [2, 2]);
    add_coupling(dir.path(), coupling);
    foam.run(dir.path(), "decomposePar", &["-force"]);
    let steps = 400;
    let (serial, ranks) = run(dir.path(), 4, steps);
    let migrations = check(4, steps, &serial, &ranks);
    // Where it went: the quadrants it visited.
    let quadrant = |s: &Snapshot| s.first().map(|b| (f64::from_bits(b.1[0]) > 0.05, f64::from_bits(b.1[1]) > 0.05));
    let mut visited: Vec<(bool, bool)> = serial.1.iter().filter_map(quadrant).collect();
    visited.dedup();
    eprintln!("one clump, 4 ranks, `coupling {{ {coupling} }}`, {steps} fluid steps of 20 sub-steps: {migrations} migrations, quadrants in turn {visited:?}; every step bit for bit the serial state");
    assert!(migrations >= 4, "the clump crosses processor faces several times: {migrations} migrations");
    migrations
}

/// `extra` added to the `coupling { }` of the case's demProperties.
fn add_coupling(dir: &Path, extra: &str) {
    let props = dir.join("constant/demProperties");
    let text = std::fs::read_to_string(&props).unwrap();
    std::fs::write(&props, text.replace("voidFraction divided; }", &format!("voidFraction divided; {extra} }}"))).unwrap();
}

#[test]
fn a_clump_circling_where_four_subdomains_meet_follows_the_serial_trajectory() {
    clump_circling("a_clump_circling_where_four_subdomains_meet_follows_the_serial_trajectory", "");
}

/// `weightUpdate fluidStep`: the clump's cell weights, made at the start of each fluid step,
/// are held through the sub-steps; a migration in the middle of a step hands them (with the
/// fluid velocity of their cells, for u_w) to the new owner, whose K_sl and S_exp then equal
/// the serial ones (`check`: 1e-12 of the field's largest magnitude).
#[test]
fn a_clump_circling_with_weights_held_through_the_fluid_step_gives_the_serial_fields() {
    clump_circling("a_clump_circling_with_weights_held_through_the_fluid_step_gives_the_serial_fields", "weightUpdate fluidStep;");
}

#[test]
fn clumps_colliding_across_a_processor_face_give_the_serial_contacts_and_erosion() {
    let Some(foam) = common::openfoam("clumps_colliding_across_a_processor_face_give_the_serial_contacts_and_erosion") else { return };
    let dir = common::corpus_cavity();
    // Head-on across x = 0.05 (the face of simple (2 1 1)) at 1 m/s each, in the weak shear; a
    // third hits the bottom wall across the same face, sliding along it.
    let bodies = "  { position (0.0488 0.03 0.005); velocity (1 0 0); axis (0 1 0); }
  { position (0.0512 0.03 0.005); velocity (-1 0 0); axis (0 1 0); }
  { position (0.0497 0.0016 0.005); velocity (0.3 -1 0); axis (1 0 0); }";
    write_case(dir.path(), bodies, "", [2, 1]);
    foam.run(dir.path(), "decomposePar", &["-force"]);
    let steps = 40;
    let (serial, ranks) = run(dir.path(), 2, steps);
    let migrations = check(2, steps, &serial, &ranks);
    let s = &serial.2.run().world;
    let runs: Vec<&DemRun> = ranks.iter().map(|r| r.engine.dem().run()).collect();
    let pp: u64 = runs.iter().map(|r| r.world.stats.particle_particle_collisions).sum();
    let pw: u64 = runs.iter().map(|r| r.world.stats.particle_wall_collisions).sum();
    eprintln!("collisions: particle-particle {pp} (serial {}), particle-wall {pw} (serial {}); {migrations} migrations", s.stats.particle_particle_collisions, s.stats.particle_wall_collisions);
    assert!(s.stats.particle_particle_collisions >= 1 && s.stats.particle_wall_collisions >= 1, "the case has both kinds of collision");
    assert_eq!(pp, s.stats.particle_particle_collisions);
    assert_eq!(pw, s.stats.particle_wall_collisions);
    assert_eq!(runs.iter().map(|r| r.world.stats.fine_body_steps).sum::<u64>(), s.stats.fine_body_steps, "body steps");
    assert_eq!(runs.iter().map(|r| r.world.stats.drag_samples).sum::<u64>(), s.stats.drag_samples, "drag samples (ghosts are not sampled)");
    let drag: f64 = runs.iter().map(|r| r.world.stats.drag_sum).sum();
    assert!((drag - s.stats.drag_sum).abs() <= 1e-12 * s.stats.drag_sum, "drag sum {drag:e} vs serial {:e}", s.stats.drag_sum);
    // Per wall face, each contact is recorded by the owner of its body with the serial values:
    // the rank sums agree to the rounding of adding the same terms grouped by rank, 1e-12 of
    // the largest face total.
    type Field = fn(&erodem::erosion::WallErosion) -> &Vec<f64>;
    let fields: [(&str, Field); 4] =
        [("archard_volume", |e| &e.archard_volume), ("impact_volume", |e| &e.impact_volume), ("normal_energy", |e| &e.normal_energy), ("tangential_energy", |e| &e.tangential_energy)];
    for (name, get) in fields {
        let reference = get(&s.erosion);
        let scale = reference.iter().cloned().fold(0.0, f64::max);
        let worst = (0..reference.len()).map(|f| (runs.iter().map(|r| get(&r.world.erosion)[f]).sum::<f64>() - reference[f]).abs()).fold(0.0, f64::max);
        eprintln!("{name}: largest face total {scale:.6e}, largest difference of the rank sum {worst:.3e}");
        assert!(scale > 0.0, "{name}: the wall contact erodes");
        assert!(worst <= 1e-12 * scale, "{name} differs by {worst:e} (largest {scale:e})");
    }
    for f in 0..s.erosion.impacts.len() {
        assert_eq!(runs.iter().map(|r| r.world.erosion.impacts[f]).sum::<u64>(), s.erosion.impacts[f], "impacts on face {f}");
    }
}

#[test]
fn a_body_sampled_outside_a_halo_too_thin_is_an_error_naming_it_and_the_cell() {
    let Some(foam) = common::openfoam("a_body_sampled_outside_a_halo_too_thin_is_an_error_naming_it_and_the_cell") else { return };
    let dir = common::corpus_cavity();
    // One body on each side of the processor face of (2 1 1), each in a cell next to it: the
    // sampling stencil of either cell holds cells of the other rank.
    let bodies = "  { position (0.0488 0.03 0.005); velocity (1 0 0); axis (0 1 0); }
  { position (0.0512 0.03 0.005); velocity (-1 0 0); axis (0 1 0); }";
    write_case(dir.path(), bodies, "", [2, 1]);
    foam.run(dir.path(), "decomposePar", &["-force"]);
    let case = dir.path();
    let mesh = erodem::mesh::Mesh::read(case).unwrap();
    let centres: Vec<[f64; 3]> = mesh.cell_centres().iter().map(|x| [x.x, x.y, x.z]).collect();
    let f = fluid(&centres);
    let n = 2;
    let hub = Hub::new(n);
    // A reach of -10 mm: only the cells whose bounding spheres (6.1 mm radius, centres 5 mm
    // apart) overlap by more than 10 mm, i.e. each rank's own cells; the stencil layer off.
    let thin = HaloReach { sample: -0.01, deposit: -0.01, stencil_layer: false };
    let errors: Vec<(usize, String)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|rank| {
                let (hub, f) = (hub.clone(), &f);
                s.spawn(move || {
                    let cells = cell_proc_addressing(case, rank);
                    let mut engine = DecomposedEngine::new(&case.join(format!("processor{rank}")), rank, n, Box::new(HubExchange { hub, rank })).unwrap();
                    engine.set_halo_reach(thin);
                    assert_eq!(engine.halo().unwrap().sizes[rank], (cells.len(), 0), "rank {rank}: the thin halo is the own cells");
                    let pick = |v: &[f64], per: usize| -> Vec<f64> { cells.iter().flat_map(|&c| v[per * c..per * c + per].to_vec()).collect() };
                    let (u, p, gp, cu, dd, al) = (pick(&f.u, 3), pick(&f.p, 1), pick(&f.grad_p, 3), pick(&f.curl_u, 3), pick(&f.dudt, 3), pick(&f.alpha, 1));
                    let state = FluidState { time: 0.0, dt: DT, n_cells: cells.len(), u: &u, p: &p, grad_p: &gp, curl_u: &cu, dudt: &dd, alpha: &al, rho: 998.2, nu: 1e-6 };
                    let mut out = CouplingFields::new(cells.len());
                    // Both ranks fail in the priming's fluid forces, after the same collectives.
                    (rank, engine.step(&state, &mut out).err().map(|e| e.to_string()).unwrap_or_default())
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (rank, e) in &errors {
        eprintln!("rank {rank}: {e}");
        assert!(e.contains(&format!("rank {rank}: particle {rank} at")) && e.contains("is sampled in cell") && e.contains("outside this rank's fluid halo"), "rank {rank}: the error names the rank, the particle and the cell: `{e}`");
        // The cell it names is the other rank's.
        let missing: usize = e.split("needs the fields of cell ").nth(1).and_then(|t| t.split(',').next()).and_then(|t| t.trim().parse().ok()).expect("the missing cell");
        assert!(!cell_proc_addressing(case, *rank).contains(&missing), "rank {rank}: cell {missing} is another rank's");
    }
}

#[test]
fn a_body_depositing_outside_the_halo_is_an_error_naming_it_and_the_cell() {
    let Some(foam) = common::openfoam("a_body_depositing_outside_the_halo_is_an_error_naming_it_and_the_cell") else { return };
    let dir = common::corpus_cavity();
    // One body on each side of the processor face of (2 1 1), each straddling it (centre
    // 0.2 mm from it, sub-spheres reaching 1 mm): its divided points fall in the other rank's
    // cells.
    let bodies = "  { position (0.0498 0.03 0.005); velocity (0 0 0); axis (1 0 0); }
  { position (0.0502 0.07 0.005); velocity (0 0 0); axis (1 0 0); }";
    write_case(dir.path(), bodies, "", [2, 1]);
    foam.run(dir.path(), "decomposePar", &["-force"]);
    let case = dir.path();
    let mesh = erodem::mesh::Mesh::read(case).unwrap();
    let centres: Vec<[f64; 3]> = mesh.cell_centres().iter().map(|x| [x.x, x.y, x.z]).collect();
    let f = fluid(&centres);
    let n = 2;
    let hub = Hub::new(n);
    let errors: Vec<(usize, String)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|rank| {
                let (hub, f, mesh) = (hub.clone(), &f, &mesh);
                s.spawn(move || {
                    let cells = cell_proc_addressing(case, rank);
                    let mut engine = DecomposedEngine::new(&case.join(format!("processor{rank}")), rank, n, Box::new(HubExchange { hub, rank })).unwrap();
                    // Held: the own cells only, but every cell claimed sampleable, so that the
                    // sample passes and the deposit's own check is what answers.
                    let mut held = vec![false; mesh.n_cells()];
                    cells.iter().for_each(|&c| held[c] = true);
                    engine.set_fluid_cells_for_test(erodem::dem::FluidCells { rank, held, sampleable: vec![true; mesh.n_cells()] });
                    let pick = |v: &[f64], per: usize| -> Vec<f64> { cells.iter().flat_map(|&c| v[per * c..per * c + per].to_vec()).collect() };
                    let (u, p, gp, cu, dd, al) = (pick(&f.u, 3), pick(&f.p, 1), pick(&f.grad_p, 3), pick(&f.curl_u, 3), pick(&f.dudt, 3), pick(&f.alpha, 1));
                    let state = FluidState { time: 0.0, dt: DT, n_cells: cells.len(), u: &u, p: &p, grad_p: &gp, curl_u: &cu, dudt: &dd, alpha: &al, rho: 998.2, nu: 1e-6 };
                    let mut out = CouplingFields::new(cells.len());
                    // Both ranks fail in the first sub-step's deposit, after the same collectives.
                    (rank, engine.step(&state, &mut out).err().map(|e| e.to_string()).unwrap_or_default())
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (rank, e) in &errors {
        eprintln!("rank {rank}: {e}");
        assert!(e.contains(&format!("rank {rank}: particle {rank} at")) && e.contains("deposits into cell") && e.contains("outside this rank's fluid halo"), "rank {rank}: the error names the rank, the particle and the cell: `{e}`");
        let cell: usize = e.split("deposits into cell ").nth(1).and_then(|t| t.split(',').next()).and_then(|t| t.trim().parse().ok()).expect("the cell");
        assert!(!cell_proc_addressing(case, *rank).contains(&cell), "rank {rank}: cell {cell} is another rank's");
    }
}

/// Text files `name` of `a` and `b` equal field by field: integers (and words) exactly, other
/// numbers to `tol` of the largest magnitude of their column.
fn same_csv(a: &Path, b: &Path, tol: f64) -> usize {
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let (ta, tb) = (read(a), read(b));
    let rows = |t: &str| -> Vec<Vec<String>> { t.lines().map(|l| l.split(',').map(|f| f.trim().to_string()).collect()).collect() };
    let (ra, rb) = (rows(&ta), rows(&tb));
    assert_eq!(ra.len(), rb.len(), "{} and {}: row counts", a.display(), b.display());
    let cols = ra.first().map_or(0, Vec::len);
    let mut scale = vec![0.0f64; cols];
    for r in &ra {
        for (k, f) in r.iter().enumerate() {
            if let Ok(x) = f.parse::<f64>() {
                scale[k.min(cols - 1)] = scale[k.min(cols - 1)].max(x.abs());
            }
        }
    }
    for (i, (x, y)) in ra.iter().zip(&rb).enumerate() {
        assert_eq!(x.len(), y.len(), "{}: row {i}: field counts", b.display());
        for (k, (f, g)) in x.iter().zip(y).enumerate() {
            if f == g {
                continue;
            }
            let integer = |s: &str| s.parse::<i64>().is_ok();
            assert!(!integer(f) && !integer(g), "{}: row {i}, field {k}: {g}, serial {f} (counts are exact)", b.display());
            let (p, q): (f64, f64) = (f.parse().unwrap_or_else(|_| panic!("{}: row {i} field {k}: `{g}` vs serial `{f}`", b.display())), g.parse().unwrap());
            assert!((p - q).abs() <= tol * scale[k], "{}: row {i}, field {k}: {q:e}, serial {p:e} (column largest {:e})", b.display(), scale[k]);
        }
    }
    ra.len()
}

/// JSON values equal: integers, strings and booleans exactly, other numbers to `tol` relative.
fn same_json(path: &str, a: &serde_json::Value, b: &serde_json::Value, tol: f64) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.keys().collect::<Vec<_>>(), y.keys().collect::<Vec<_>>(), "{path}: keys");
            for (k, v) in x {
                same_json(&format!("{path}.{k}"), v, &y[k], tol);
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{path}: lengths");
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                same_json(&format!("{path}[{i}]"), v, w, tol);
            }
        }
        (Value::Number(x), Value::Number(y)) if x.is_f64() || y.is_f64() => {
            let (p, q) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((p - q).abs() <= tol * p.abs().max(q.abs()), "{path}: {q:e}, serial {p:e}");
        }
        _ => assert_eq!(a, b, "{path}"),
    }
}

#[test]
fn a_decomposed_run_writes_on_rank_0_the_serial_output() {
    let Some(foam) = common::openfoam("a_decomposed_run_writes_on_rank_0_the_serial_output") else { return };
    // The collision case above (head-on pair across the processor face, a wall hit), written
    // at two times; the serial engine in its own copy of the case.
    let bodies = "  { position (0.0488 0.03 0.005); velocity (1 0 0); axis (0 1 0); }
  { position (0.0512 0.03 0.005); velocity (-1 0 0); axis (0 1 0); }
  { position (0.0497 0.0016 0.005); velocity (0.3 -1 0); axis (1 0 0); }";
    let (serial_dir, dir) = (common::corpus_cavity(), common::corpus_cavity());
    write_case(serial_dir.path(), bodies, "", [2, 1]);
    write_case(dir.path(), bodies, "", [2, 1]);
    foam.run(dir.path(), "decomposePar", &["-force"]);
    let (steps, n) = (40, 2);
    let writes = [20usize, 40];
    let name = |k: usize| format!("{}", k as f64 * DT);
    let case = serial_dir.path();
    let mesh = erodem::mesh::Mesh::read(case).unwrap();
    let centres: Vec<[f64; 3]> = mesh.cell_centres().iter().map(|x| [x.x, x.y, x.z]).collect();
    let f = fluid(&centres);
    let mut serial = CoupledDem::new(case, mesh.n_cells()).unwrap();
    let all: Vec<usize> = (0..mesh.n_cells()).collect();
    for k in 0..steps {
        step(&mut serial, k, &f, &all);
        if writes.contains(&(k + 1)) {
            serial.write(&name(k + 1)).unwrap();
        }
    }
    let hub = Hub::new(n);
    let case = dir.path();
    let owned: Vec<usize> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|rank| {
                let (hub, f) = (hub.clone(), &f);
                s.spawn(move || {
                    let cells = cell_proc_addressing(case, rank);
                    let mut engine = DecomposedEngine::new(&case.join(format!("processor{rank}")), rank, n, Box::new(HubExchange { hub, rank })).unwrap();
                    let mut owned = 0;
                    for k in 0..steps {
                        step(&mut engine, k, f, &cells);
                        if writes.contains(&(k + 1)) {
                            engine.write(&name(k + 1)).unwrap_or_else(|e| panic!("rank {rank}: {e}"));
                            owned = engine.dem().run().world.owned_bodies();
                            // Every rank reports all ranks' bodies and the counts by rank (rank
                            // 0's `erodem: particles` line), its own among them.
                            assert_eq!(engine.n_particles(), 3, "rank {rank}: the particles of all ranks");
                            assert_eq!(engine.rank_counts()[rank], owned as u64, "rank {rank}: its count");
                            assert_eq!(engine.rank_counts().iter().sum::<u64>(), 3, "rank {rank}: the counts by rank");
                        }
                    }
                    owned
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    eprintln!("bodies owned at the last write: {owned:?}");
    assert_eq!(owned.iter().sum::<usize>(), 3);
    assert!(owned.iter().all(|&k| k > 0), "both ranks own bodies at the write: {owned:?}");
    let (a, b) = (serial_dir.path(), dir.path());
    // The bodies' states are the serial ones bit for bit (the test above): the particle files
    // are byte for byte the serial ones.
    for file in ["particles.csv", "particles.pvd", "particles_0.vtp", "particles_1.vtp"] {
        let p = |c: &Path| c.join("postProcessing/dem").join(file);
        assert_eq!(std::fs::read(p(b)).unwrap(), std::fs::read(p(a)).unwrap(), "{file}");
    }
    for t in writes.map(name) {
        // Per face, the rank sums of the serial terms grouped by rank: 1e-12 of the column's
        // largest value; impacts are counts, exact.
        let p = |c: &Path| c.join("postProcessing/erosion").join(&t).join("faces.csv");
        let rows = same_csv(&p(a), &p(b), 1e-12);
        // The summary: collision counts exact, the mean drag (a sum over ranks of per-rank sums
        // of the serial samples) to 1e-12 relative.
        let p = |c: &Path| c.join("postProcessing/erosion").join(&t).join("summary.json");
        let json = |p: &Path| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
        let (sa, sb) = (json(&p(a)), json(&p(b)));
        same_json("summary", &sa, &sb, 1e-12);
        eprintln!("time {t}: faces.csv {rows} rows, summary {sb}");
        // The statistics but the wall-clock split and the rank-local list counters.
        let p = |c: &Path| c.join("postProcessing/dem/statistics.json");
        let strip = |mut v: serde_json::Value| {
            for k in ["seconds", "rebuilds", "list_updates"] {
                v.as_object_mut().unwrap().remove(k);
            }
            v
        };
        if t == name(40) {
            same_json("statistics", &strip(json(&p(a))), &strip(json(&p(b))), 1e-12);
        }
        // The serial restart state (tests/parallel_decomposed_flow.rs restarts from it).
        assert!(b.join(&t).join("uniform/erodem/dem.state").is_file());
    }
    assert!(sb_has_collisions(&b.join("postProcessing/erosion").join(name(40)).join("summary.json")), "the case collides");
}

fn sb_has_collisions(p: &Path) -> bool {
    let t = std::fs::read_to_string(p).unwrap();
    let v: serde_json::Value = serde_json::from_str(&t).unwrap();
    let find = |v: &serde_json::Value, k: &str| -> u64 { v.pointer(&format!("/statistics/{k}")).or_else(|| v.get(k)).and_then(|x| x.as_u64()).unwrap_or(0) };
    find(&v, "particle_particle_collisions") >= 1 && find(&v, "particle_wall_collisions") >= 1
}

#[test]
fn what_the_decomposed_mode_does_not_do_is_refused_naming_the_key() {
    let Some(foam) = common::openfoam("what_the_decomposed_mode_does_not_do_is_refused_naming_the_key") else { return };
    let dir = common::corpus_cavity();
    let body = "  { position (0.03 0.03 0.005); }";
    write_case(dir.path(), body, "", [2, 1]);
    foam.run(dir.path(), "decomposePar", &["-force"]);
    let hub = Hub::new(1);
    let p0 = dir.path().join("processor0");
    let new = |extra: &str, coupling: &str| -> String {
        let text = std::fs::read_to_string(dir.path().join("constant/demProperties")).unwrap();
        write_case(dir.path(), body, extra, [2, 1]);
        if !coupling.is_empty() {
            let t = std::fs::read_to_string(dir.path().join("constant/demProperties")).unwrap();
            std::fs::write(dir.path().join("constant/demProperties"), t.replace("voidFraction divided;", &format!("voidFraction divided; {coupling}"))).unwrap();
        }
        let r = engine_for_rank(&p0, 0, 2, Box::new(HubExchange { hub: hub.clone(), rank: 0 }));
        std::fs::write(dir.path().join("constant/demProperties"), text).unwrap();
        match r {
            Ok(_) => "built".to_string(),
            Err(e) => e.to_string(),
        }
    };
    let cases = [
        // movingWall's cells lie on both ranks of (2 1 1).
        ("injection split", new("injection { patch movingWall; massFlowRate 1e-3; velocity (0 -1 0); }", ""), "the cells of the inlet patch `movingWall` belong to ranks [0, 1]"),
        ("multiRate", new("", "multiRate on;"), "`coupling.multiRate` with"),
        // Built: the held forces and weights migrate (the clump tests above).
        ("forceUpdate", new("", "forceUpdate fluidStep;"), "built"),
        ("weightUpdate", new("", "weightUpdate fluidStep;"), "built"),
        ("smoothing", new("", "voidFractionSmoothing 2e-3;"), "`coupling.voidFractionSmoothing` with"),
        ("faceReconstructed with the halo", {
            let text = std::fs::read_to_string(dir.path().join("constant/demProperties")).unwrap();
            std::fs::write(dir.path().join("constant/demProperties"), text.replace("fluid { type openfoam; forces {", "fluid { type openfoam; velocity faceReconstructed; forces {")).unwrap();
            let r = engine_for_rank(&p0, 0, 2, Box::new(HubExchange { hub: hub.clone(), rank: 0 })).err().map_or("built".to_string(), |e| e.to_string());
            std::fs::write(dir.path().join("constant/demProperties"), text).unwrap();
            r
        }, "`fluid.velocity faceReconstructed` with"),
    ];
    for (what, message, says) in &cases {
        eprintln!("{what}: {message}");
        if *says == "built" {
            assert_eq!(message, "built", "{what}: no longer refused");
            continue;
        }
        assert!(message.contains(says) && message.contains("constant/demProperties"), "{what}: the message should name the file and say `{says}`: {message}");
    }
    // An unknown mode names the key and the valid ones.
    let text = std::fs::read_to_string(dir.path().join("constant/demProperties")).unwrap();
    std::fs::write(dir.path().join("constant/demProperties"), text.replace("particles decomposed;", "particles scattered;")).unwrap();
    let e = engine_for_rank(&p0, 0, 2, Box::new(HubExchange { hub: hub.clone(), rank: 0 })).err().expect("refused").to_string();
    eprintln!("unknown mode: {e}");
    assert!(e.contains("particles") && e.contains("replicated, decomposed"), "{e}");
    std::fs::write(dir.path().join("constant/demProperties"), text).unwrap();
    // No state written: a fresh start (one rank of a one-rank hub suffices: it does not
    // exchange).
    let mut engine = DecomposedEngine::new(&p0, 0, 2, Box::new(HubExchange { hub: hub.clone(), rank: 0 })).unwrap();
    engine.restart("0").unwrap();
}

#[test]
fn the_parallel_key_is_read_only_with_the_dem_engine_and_defaults_to_replicated() {
    use erodem::dem::{DemConfig, ParallelParticles};
    let parse = |text: &str| DemConfig::from_dictionary(&erodem::foam::parse_dictionary(text.as_bytes(), Path::new("constant/demProperties")).unwrap());
    let e = parse("timeStep 1e-6; endTime 1; parallel { particles decomposed; }").unwrap_err().to_string();
    assert!(e.contains("`parallel` is read only with `engine dem;`"), "{e}");
    assert_eq!(parse("engine dem; coupling { subSteps 2; }").unwrap().parallel_particles, ParallelParticles::Replicated);
    assert_eq!(parse("engine dem; coupling { subSteps 2; } parallel { particles decomposed; }").unwrap().parallel_particles, ParallelParticles::Decomposed);
    let e = parse("engine dem; coupling { subSteps 2; } parallel { particle decomposed; }").unwrap_err().to_string();
    assert!(e.contains("particle"), "an unknown key is refused: {e}");
    // `fluid`: the halo by default with decomposed particles, gathered on request; the halo
    // with replicated particles (which sample every cell) is refused, and so is a wrong word.
    use erodem::dem::ParallelFluid;
    assert_eq!(parse("engine dem; coupling { subSteps 2; } parallel { particles decomposed; }").unwrap().parallel_fluid, ParallelFluid::Halo);
    assert_eq!(parse("engine dem; coupling { subSteps 2; } parallel { particles decomposed; fluid gathered; }").unwrap().parallel_fluid, ParallelFluid::Gathered);
    assert_eq!(parse("engine dem; coupling { subSteps 2; }").unwrap().parallel_fluid, ParallelFluid::Gathered);
    let e = parse("engine dem; coupling { subSteps 2; } parallel { fluid halo; }").unwrap_err().to_string();
    assert!(e.contains("`fluid halo;` needs `particles decomposed;`"), "{e}");
    let e = parse("engine dem; coupling { subSteps 2; } parallel { particles decomposed; fluid some; }").unwrap_err().to_string();
    assert!(e.contains("unknown `some`") && e.contains("gathered, halo"), "{e}");
}
