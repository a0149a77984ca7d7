//! The decomposed particles (`parallel { particles decomposed; }`, docs/parallel.md) with
//! injection and an outlet: a straight channel (blockMesh, 30 × 10 × 10 mm, inlet at x = 0,
//! outlet at x = 30 mm, walls around), bodies injected at the inlet, carried to the outlet and
//! removed there. N ranks on threads of this process with an in-process all-to-all (the
//! harness of tests/parallel_decomposed.rs); the reference is the serial engine on the
//! undecomposed case with the same frozen fluid.
//!
//! The decomposition is `method manual` (constant/cellDecomposition): rank 0 holds only the
//! first layer of cells at the inlet, so that every injected body migrates within a few steps
//! and the bodies that can defer an injection are mostly another rank's.

mod common;

use common::hub::{Hub, HubExchange};

use std::path::Path;

use erodem::coupled::decomposed::DecomposedEngine;
use erodem::coupled::{CoupledDem, CoupledEngine, CouplingFields, FluidState};
use erodem::dem::DemRun;

const DT: f64 = 1e-4;
/// The fluid's velocity along the channel (m/s).
const U: f64 = 2.0;


/// The frozen fluid: U along x with a per-cell ripple (so that a wrongly mapped cell would
/// change the forces) and a weak shear, no pressure gradient.
struct Fluid {
    u: Vec<f64>,
    zeros3: Vec<f64>,
    zeros1: Vec<f64>,
    alpha: Vec<f64>,
}

fn fluid(centres: &[erodem::math::Vec3]) -> Fluid {
    let mut u = Vec::new();
    for (c, x) in centres.iter().enumerate() {
        u.extend([U * (0.9 + 20.0 * x.y) + 1e-3 * (c % 7) as f64, 0.0, 0.0]);
    }
    let n = centres.len();
    Fluid { u, zeros3: vec![0.0; 3 * n], zeros1: vec![0.0; n], alpha: vec![1.0; n] }
}

/// One step of `engine` with the fluid restricted to `cells` (undecomposed ids).
fn step(engine: &mut dyn CoupledEngine, k: usize, f: &Fluid, cells: &[usize]) -> CouplingFields {
    let pick = |v: &[f64], per: usize| -> Vec<f64> { cells.iter().flat_map(|&c| v[per * c..per * c + per].to_vec()).collect() };
    let (u, z3, z1, al) = (pick(&f.u, 3), pick(&f.zeros3, 3), pick(&f.zeros1, 1), pick(&f.alpha, 1));
    let state = FluidState { time: k as f64 * DT, dt: DT, n_cells: cells.len(), u: &u, p: &z1, grad_p: &z3, curl_u: &z3, dudt: &z3, alpha: &al, rho: 998.2, nu: 1e-6 };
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

/// The channel: blockMesh in a copy of the corpus cavity (its 0/ fields removed: they name
/// the cavity's patches), 15 × 5 × 5 cells of 2 mm.
fn channel(foam: &common::OpenFoam) -> tempfile::TempDir {
    let dir = common::corpus_cavity();
    let case = dir.path();
    let _ = std::fs::remove_dir_all(case.join("0"));
    std::fs::create_dir_all(case.join("0")).unwrap();
    std::fs::write(
        case.join("system/blockMeshDict"),
        "FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }
scale 0.001;
vertices ((0 0 0) (30 0 0) (30 10 0) (0 10 0) (0 0 10) (30 0 10) (30 10 10) (0 10 10));
blocks (hex (0 1 2 3 4 5 6 7) (15 5 5) simpleGrading (1 1 1));
boundary
(
    inlet { type patch; faces ((0 4 7 3)); }
    outlet { type patch; faces ((1 2 6 5)); }
    walls { type wall; faces ((3 7 6 2) (1 5 4 0) (0 3 2 1) (4 5 6 7)); }
);
",
    )
    .unwrap();
    foam.run(case, "blockMesh", &[]);
    dir
}

/// demProperties: clumps of 8 spheres (1 mm cylinders of aspect ratio 2) injected at the inlet
/// at U, about one per fluid step, gravity across the channel; `outlets (outlet)`.
fn write_dem(case: &Path) {
    write_dem_with(case, "");
}

/// [`write_dem`] with `coupling` added to `coupling { }`.
fn write_dem_with(case: &Path, coupling: &str) {
    std::fs::write(
        case.join("constant/demProperties"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}
engine dem;
gravity (0 -50 0);
particles {{ shape cylinder; diameter 1e-3; aspectRatio 2; clumpSpheres 8; density 2500; }}
fluid {{ type openfoam; forces {{ drag SchillerNaumann; virtualMass yes; lift RubinowKeller; pressureGradient yes; buoyancy explicit; }} }}
coupling {{ subSteps 20; voidFraction divided; {coupling} }}
parallel {{ particles decomposed; }}
injection {{ patch inlet; massFlowRate 0.05; velocity ({U} -0.5 0); seed 11; }}
outlets (outlet);
initialParticles ();
"
        ),
    )
    .unwrap();
}

/// `method manual` over `n` ranks: rank 0 the first layer of cells (x < 2 mm), the others
/// equal slabs of the rest along x; decomposePar.
fn decompose(foam: &common::OpenFoam, case: &Path, n: usize) {
    decompose_with(foam, case, n, &[]);
}

/// [`decompose`] with the cells of `moved` given to other ranks (cell, rank).
fn decompose_with(foam: &common::OpenFoam, case: &Path, n: usize, moved: &[(usize, usize)]) {
    let mesh = erodem::mesh::Mesh::read(case).unwrap();
    let mut ranks: Vec<usize> = mesh.cell_centres().iter().map(|x| if x.x < 2e-3 || n == 1 { 0 } else { 1 + (((x.x - 2e-3) / 28e-3 * (n - 1) as f64) as usize).min(n - 2) }).collect();
    for &(c, r) in moved {
        ranks[c] = r;
    }
    let list: String = ranks.iter().map(|r| format!("{r}\n")).collect();
    std::fs::write(case.join("constant/cellDecomposition"), format!("FoamFile {{ version 2.0; format ascii; class labelList; object cellDecomposition; }}\n{}\n(\n{list})\n", ranks.len())).unwrap();
    std::fs::write(
        case.join("system/decomposeParDict"),
        format!("FoamFile {{ version 2.0; format ascii; class dictionary; object decomposeParDict; }}\nnumberOfSubdomains {n};\nmethod manual;\nmanualCoeffs {{ dataFile \"cellDecomposition\"; }}\n"),
    )
    .unwrap();
    foam.run(case, "decomposePar", &["-force"]);
}

fn cell_proc_addressing(case: &Path, rank: usize) -> Vec<usize> {
    erodem::foam::read_labels(&case.join(format!("processor{rank}/constant/polyMesh/cellProcAddressing"))).unwrap().into_iter().map(|c| c as usize).collect()
}

/// The serial reference over `steps` fluid steps: fields and owned states per step.
fn serial(case: &Path, f: &Fluid, n_cells: usize, steps: usize) -> (Vec<CouplingFields>, Vec<Snapshot>, CoupledDem) {
    let mut engine = CoupledDem::new(case, n_cells).unwrap();
    let all: Vec<usize> = (0..n_cells).collect();
    let (mut outs, mut snaps) = (Vec::new(), Vec::new());
    for k in 0..steps {
        outs.push(step(&mut engine, k, f, &all));
        snaps.push(snapshot(engine.run()));
    }
    (outs, snaps, engine)
}

/// What one rank recorded at every fluid step.
struct RankRun {
    cells: Vec<usize>,
    outs: Vec<CouplingFields>,
    snapshots: Vec<Snapshot>,
    engine: DecomposedEngine,
}

/// N ranks over the fluid steps `from..to`, after `setup` (e.g. a restart) on each engine.
fn ranks(case: &Path, f: &Fluid, n: usize, from: usize, to: usize, setup: &(dyn Fn(&mut DecomposedEngine) + Sync)) -> Vec<RankRun> {
    let hub = Hub::new(n);
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..n)
            .map(|rank| {
                let hub = hub.clone();
                s.spawn(move || {
                    let cells = cell_proc_addressing(case, rank);
                    let mut engine = DecomposedEngine::new(&case.join(format!("processor{rank}")), rank, n, Box::new(HubExchange { hub, rank })).unwrap_or_else(|e| panic!("rank {rank}: {e}"));
                    setup(&mut engine);
                    let (mut outs, mut snapshots) = (Vec::new(), Vec::new());
                    for k in from..to {
                        outs.push(step(&mut engine, k, f, &cells));
                        snapshots.push(snapshot(engine.dem().run()));
                    }
                    RankRun { cells, outs, snapshots, engine }
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// At every fluid step: the owned ids unique over the ranks and together the serial set, each
/// owned state the serial one bit for bit, each rank's fields in its cells the serial ones to
/// 1e-12 of the field's largest magnitude (the same deposits summed grouped by rank).
fn check(label: &str, outs: &[CouplingFields], snaps: &[Snapshot], ranks: &[RankRun]) {
    for (k, (want, snap)) in outs.iter().zip(snaps).enumerate() {
        let mut owned: Vec<(u64, [u64; 13])> = ranks.iter().flat_map(|r| r.snapshots[k].iter().cloned()).collect();
        owned.sort_by_key(|b| b.0);
        let ids: Vec<u64> = owned.iter().map(|b| b.0).collect();
        let mut unique = ids.clone();
        unique.dedup();
        assert_eq!(unique.len(), ids.len(), "{label}, step {k}: a body is owned by two ranks");
        assert_eq!(ids, snap.iter().map(|b| b.0).collect::<Vec<_>>(), "{label}, step {k}: the owned ids over the ranks are not the serial set");
        for (got, want) in owned.iter().zip(snap) {
            assert!(got == want, "{label}, step {k}: particle {} differs from the serial one", got.0);
        }
        let scale = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(f64::MIN_POSITIVE);
        let (s_a, s_k, s_s) = (scale(&want.alpha.iter().map(|a| 1.0 - a).collect::<Vec<_>>()), scale(&want.ksl), scale(&want.sexp));
        for (rank, r) in ranks.iter().enumerate() {
            let got = &r.outs[k];
            for (i, &c) in r.cells.iter().enumerate() {
                assert!((got.alpha[i] - want.alpha[c]).abs() <= 1e-12 * s_a, "{label}, rank {rank}, step {k}, cell {c}: alpha {} vs serial {}", got.alpha[i], want.alpha[c]);
                assert!((got.ksl[i] - want.ksl[c]).abs() <= 1e-12 * s_k, "{label}, rank {rank}, step {k}, cell {c}: Ksl {} vs serial {}", got.ksl[i], want.ksl[c]);
                for d in 0..3 {
                    assert!((got.sexp[3 * i + d] - want.sexp[3 * c + d]).abs() <= 1e-12 * s_s, "{label}, rank {rank}, step {k}, cell {c}: Sexp");
                }
            }
        }
    }
}

#[test]
fn injected_bodies_migrate_and_leave_through_the_outlet_as_in_the_serial_run() {
    injected_bodies_migrate("injected_bodies_migrate_and_leave_through_the_outlet_as_in_the_serial_run", "");
}

/// `weightUpdate fluidStep`: every injected body migrates out of rank 0's inlet layer, most of
/// them in the middle of a fluid step, with the cell weights held since its start (and the
/// fluid velocity of their cells); the fields equal the serial ones (`check`).
#[test]
fn injected_bodies_with_weights_held_through_the_fluid_step_give_the_serial_fields() {
    injected_bodies_migrate("injected_bodies_with_weights_held_through_the_fluid_step_give_the_serial_fields", "weightUpdate fluidStep;");
}

/// `forceUpdate fluidStep` and `weightUpdate fluidStep`: the held fluid force migrates with
/// each body too; every state stays the serial one bit for bit (`check`).
#[test]
fn injected_bodies_with_forces_held_through_the_fluid_step_follow_the_serial_run() {
    injected_bodies_migrate("injected_bodies_with_forces_held_through_the_fluid_step_follow_the_serial_run", "forceUpdate fluidStep; weightUpdate fluidStep;");
}

/// The channel on 3 ranks against the serial run, with `coupling` added to `coupling { }`.
fn injected_bodies_migrate(name: &str, coupling: &str) {
    let Some(foam) = common::openfoam(name) else { return };
    let dir = channel(&foam);
    let case = dir.path();
    write_dem_with(case, coupling);
    let n = 3;
    decompose(&foam, case, n);
    let mesh = erodem::mesh::Mesh::read(case).unwrap();
    let f = fluid(mesh.cell_centres());
    // 30 mm at 2 m/s: the first bodies leave after about 150 steps.
    let steps = 220;
    let (outs, snaps, reference) = serial(case, &f, mesh.n_cells(), steps);
    let runs = ranks(case, &f, n, 0, steps, &|_| {});
    let label = format!("N = 3, `coupling {{ {coupling} }}`");
    check(&label, &outs, &snaps, &runs);
    let s = &reference.run().world.stats;
    let worlds: Vec<_> = runs.iter().map(|r| &r.engine.dem().run().world).collect();
    let sum = |g: &dyn Fn(&erodem::dem::DemStatistics) -> u64| worlds.iter().map(|w| g(&w.stats)).sum::<u64>();
    let migrations: u64 = runs.iter().map(|r| r.engine.exchange_totals().migrated_in).sum();
    eprintln!(
        "serial: injected {}, deferred {}, in the domain {}, left {} ({:?}), lost {}; {} migrations; ranks' bodies at the end {:?}",
        s.injected,
        s.injection_deferred,
        s.particles,
        s.left_through_outlets,
        s.left_by_patch,
        s.lost,
        migrations,
        worlds.iter().map(|w| w.owned_bodies()).collect::<Vec<_>>()
    );
    assert!(s.injected > 100 && s.injection_deferred > 0 && s.left_through_outlets > 10, "the case injects, defers and lets bodies out");
    // The counters: injection is rank 0's alone (it owns the inlet's cells), removals the
    // owners' and summed; every injected body is in the domain, left or lost: exactly.
    assert_eq!(runs[0].engine.injector_rank(), Some(0));
    assert_eq!((worlds[0].stats.injected, worlds[0].stats.injection_deferred), (s.injected, s.injection_deferred), "rank 0 injects as the serial injector");
    assert_eq!(sum(&|t| t.injected), s.injected, "the other ranks inject nothing");
    assert_eq!(sum(&|t| t.left_through_outlets), s.left_through_outlets, "left through the outlet");
    assert_eq!(sum(&|t| t.lost), s.lost, "lost");
    assert_eq!(sum(&|t| t.left_by_patch.get("outlet").copied().unwrap_or(0)), s.left_by_patch["outlet"]);
    let in_domain: usize = worlds.iter().map(|w| w.owned_bodies()).sum();
    assert_eq!(s.injected, in_domain as u64 + s.left_through_outlets + s.lost, "injected = in the domain + left + lost");
    assert_eq!(worlds[0].stats.left_through_outlets, 0, "rank 0 (the inlet layer) removes none");
    assert!(migrations >= s.injected, "every body injected in rank 0's layer migrates: {migrations} migrations for {} bodies", s.injected);
    assert_eq!(sum(&|t| t.particle_particle_collisions), s.particle_particle_collisions, "collisions");
    assert_eq!(sum(&|t| t.particle_wall_collisions), s.particle_wall_collisions, "wall collisions");
    assert_eq!(sum(&|t| t.fine_body_steps), s.fine_body_steps, "body steps");
}

#[test]
fn a_decomposed_write_time_restarts_a_decomposed_run_with_any_n_and_a_serial_run() {
    let Some(foam) = common::openfoam("a_decomposed_write_time_restarts_a_decomposed_run_with_any_n_and_a_serial_run") else { return };
    let dir = channel(&foam);
    let case = dir.path();
    write_dem(case);
    let mesh = erodem::mesh::Mesh::read(case).unwrap();
    let f = fluid(mesh.cell_centres());
    // Written at 170 steps, when bodies are in contact, cross the cuts and leave; 50 more.
    let (written, steps) = (170, 220);
    let name = format!("{}", written as f64 * DT);
    let (outs, snaps, _) = serial(case, &f, mesh.n_cells(), steps);
    // N = 2 up to the write time, which rank 0 writes from all ranks.
    decompose(&foam, case, 2);
    let first = ranks(case, &f, 2, 0, written, &|_| {});
    check("N = 2 before the write", &outs[..written], &snaps[..written], &first);
    std::thread::scope(|s| {
        let engines: Vec<DecomposedEngine> = first.into_iter().map(|r| r.engine).collect();
        let handles: Vec<_> = engines
            .into_iter()
            .map(|mut e| {
                let name = name.clone();
                s.spawn(move || {
                    e.write(&name).unwrap();
                    e
                })
            })
            .collect();
        for h in handles {
            h.join().unwrap();
        }
    });
    let state = case.join(&name).join("uniform/erodem/dem.state");
    assert!(state.is_file(), "{}", state.display());
    // A serial run from the same state.
    let mut engine = CoupledDem::new(case, mesh.n_cells()).unwrap();
    engine.restart(&name).unwrap();
    // The state carries contact histories, so the restarts continue contacts.
    let c = engine.run().world.contacts.export_state();
    eprintln!("the state at {name} s: {} bodies, {} particle-particle and {} wall contact histories", engine.run().world.bodies.len(), c.pair_history.len(), c.wall_history.len());
    assert!(!c.pair_history.is_empty() && !c.wall_history.is_empty(), "the restart continues contacts of both kinds");
    // A pair in contact at the write time whose bodies are in different cells: the restarts
    // below give those cells to different ranks, so that the pair's history must cross over
    // (the adoption drops it with the other rank's body; the restart puts it back).
    let w = &engine.run().world;
    let cell = |i: u32| mesh.locate(&w.bodies.position[i as usize]).unwrap();
    let (a, b) = c.pair_history.iter().map(|(k, _)| (cell(k.body_i), cell(k.body_j))).find(|(a, b)| a != b).expect("a contact across two cells");
    eprintln!("a pair in contact across cells {a} and {b}");
    // The restarted runs continue the serial run bit for bit.
    let restart = |e: &mut DecomposedEngine| e.restart(&name).unwrap_or_else(|err| panic!("restart: {err}"));
    for n in [2, 3] {
        decompose_with(&foam, case, n, &[(a, 0), (b, n - 1)]);
        let again = ranks(case, &f, n, written, steps, &restart);
        check(&format!("restarted at N = {n}"), &outs[written..], &snaps[written..], &again);
        let left: u64 = again.iter().map(|r| r.engine.dem().run().world.stats.left_through_outlets).sum();
        eprintln!("restarted at N = {n}: {} bodies at the restart, {} at the end; {left} left through the outlet in the whole run", snaps[written - 1].len(), snaps[steps - 1].len());
    }
    let all: Vec<usize> = (0..mesh.n_cells()).collect();
    for k in written..steps {
        let out = step(&mut engine, k, &f, &all);
        assert!(snapshot(engine.run()) == snaps[k], "serial restart, step {k}: the states differ from the continuous run");
        let scale = out.ksl.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = out.ksl.iter().zip(&outs[k].ksl).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-12 * scale, "serial restart, step {k}: Ksl differs by {worst:e} of {scale:e}");
    }
}

/// `Partition::reach_box`, the injecting rank's view of the injector's region: a body whose
/// centre lies anywhere in the box is in a cell that sends it to that rank (or in one of that
/// rank's cells). On the channel with rank 0 the first layer of cells, no ordinary reach
/// (bounding radius and skin 0, so only cells whose bounding spheres touch) and a box 7 mm deep:
/// checked at 20,000 random points of the box, which without `reach_box` miss (the third layer
/// of cells and beyond).
#[test]
fn the_injection_box_reaches_the_injecting_rank() {
    use erodem::dem::partition::Partition;
    use erodem::math::Vec3;
    let Some(foam) = common::openfoam("the_injection_box_reaches_the_injecting_rank") else { return };
    let dir = channel(&foam);
    let mesh = erodem::mesh::Mesh::read(dir.path()).unwrap();
    let cell_rank: Vec<u32> = mesh.cell_centres().iter().map(|x| u32::from(x.x >= 2e-3)).collect();
    let (lo, hi) = (Vec3::new(-1e-3, -1e-3, -1e-3), Vec3::new(7e-3, 11e-3, 11e-3));
    let plain = Partition::new(&mesh, cell_rank.clone(), 1, 2, 0.0, 0.0).unwrap();
    let mut wide = plain.clone();
    wide.reach_box(&mesh, 0, lo, hi);
    let mut rng = common::XorShift(12345);
    let (mut missed_plain, mut missed_wide, mut inside) = (0, 0, 0);
    for _ in 0..20_000 {
        let p = Vec3::new(lo.x + (hi.x - lo.x) * rng.unit(), lo.y + (hi.y - lo.y) * rng.unit(), lo.z + (hi.z - lo.z) * rng.unit());
        let Some(c) = mesh.locate(&p) else { continue };
        inside += 1;
        let sends = |part: &Partition| cell_rank[c] == 0 || part.near_ranks(c as u32).contains(&0);
        missed_plain += usize::from(!sends(&plain));
        missed_wide += usize::from(!sends(&wide));
    }
    eprintln!("{inside} points of the box in the mesh: {missed_plain} in cells that do not send to rank 0 by the ordinary reach, {missed_wide} with reach_box");
    assert!(missed_plain > 0, "the test box reaches beyond the ordinary reach");
    assert_eq!(missed_wide, 0, "every centre in the box is sent to the injecting rank");
    // Cells wholly beyond the box keep their near ranks.
    let far = mesh.cell_centres().iter().position(|x| x.x > 12e-3).unwrap();
    assert_eq!(wide.near_ranks(far as u32), plain.near_ranks(far as u32));
}
