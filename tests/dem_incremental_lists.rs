//! A DEM run with injection and outflow, whose body count changes every few dozen steps, with
//! the neighbour lists updated incrementally and the pipeline's per-body arrays extended and
//! compacted (the defaults), against lists rebuilt in full at every change
//! (`ContactSystem::set_full_rebuilds`) and arrays remade at every step
//! (`DemPipeline::forget_layout`): everything but the list counters must be the same bits
//! (bodies, forces, contact histories, erosion, statistics, removals at the same steps), as
//! forces come only from touching pairs summed in ascending pair order, and the outflow check
//! follows every list change in both (docs/contacts.md, "Skin and list rebuilds").

use std::path::Path;

use erodem::dem::{build_world_from_mesh, DemConfig, DemRun};
use erodem::foam::parse_dictionary;
use erodem::math::vec3;
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;

/// Ar 2 cylinders of 20 spheres injected at the top of a 12 × 12 × 8 mm channel at 0.1 kg/s
/// (one every ~50 µs), falling at 1.5 m/s in a downward stream onto each other and the side
/// walls, leaving through the bottom (`outlets (zMin)`).
const CASE: &str = "timeStep 1e-6; endTime 1; gravity (0 0 -9.81);
particles { shape cylinder; diameter 1e-3; aspectRatio 2; clumpSpheres 20; density 3000; }
wall { patches (xMin xMax yMin yMax); }
outlets (zMin);
injection { patch zMax; massFlowRate 0.1; velocity (0.4 0.3 -1.5); seed 7; }
fluid { type uniform; U (0 0 -1); }
";

fn run(full_rebuilds: bool) -> DemRun {
    let dict = parse_dictionary(CASE.as_bytes(), Path::new("demProperties")).expect("dictionary");
    let config = DemConfig::from_dictionary(&dict).expect("config");
    let mesh = Mesh::new(box_mesh(vec3(-6e-3, -6e-3, 0.0), vec3(6e-3, 6e-3, 8e-3), [4, 4, 3], "wall")).expect("mesh");
    let mut run = build_world_from_mesh(mesh, &config).expect("world");
    run.world.contacts.set_full_rebuilds(full_rebuilds);
    run
}

/// Everything a step reads or writes but the lists and their counters, printed with `{:?}`
/// (shortest round-trip form: equal strings mean equal bits for finite values).
fn fingerprint(run: &DemRun) -> Vec<String> {
    let w = &run.world;
    let b = &w.bodies;
    let mut stats = w.stats.clone();
    stats.seconds = Default::default();
    (stats.rebuilds, stats.list_updates) = (0, 0);
    let c = w.contacts.export_state();
    vec![
        format!("{:?} {:?} {:?}", b.ids, b.next_id(), b.template),
        format!("{:?} {:?}", b.position, b.orientation),
        format!("{:?} {:?}", b.velocity, b.omega_body),
        format!("{:?} {:?}", b.force, b.torque),
        format!("{:?} {:?} {:?}", w.cell, w.wall_touch, w.bend_state),
        format!("{:?} {:?}", c.pair_history, c.wall_history),
        format!("{:?}", w.erosion),
        format!("{:?} {:?} {:?}", stats, stats.drag_sum, stats.drag_samples),
        format!("{:?} {}", w.time, run.pipeline.locate_due()),
    ]
}

#[test]
fn injection_and_outflow_equal_full_rebuilds() {
    let (mut inc, mut full) = (run(false), run(true));
    let (mut injected_steps, mut removal_steps, mut pair_steps, mut wall_steps) = (0, 0, 0, 0);
    for step in 0..10000 {
        let a = inc.step().unwrap();
        // The reference also remakes the pipeline's per-body arrays at every step, which the
        // default extends at injections and compacts at removals.
        full.pipeline.forget_layout();
        let b = full.step().unwrap();
        assert_eq!((a.injected, a.removed), (b.injected, b.removed), "step {step}");
        assert_eq!((a.contacts.particle_contacts, a.contacts.wall_contacts), (b.contacts.particle_contacts, b.contacts.wall_contacts), "step {step}");
        injected_steps += (a.injected > 0) as usize;
        removal_steps += (a.removed > 0) as usize;
        pair_steps += (a.contacts.particle_contacts > 0) as usize;
        wall_steps += (a.contacts.wall_contacts > 0) as usize;
        if step % 500 == 499 || std::env::var("DEBUG_EVERY").is_ok() {
            for (k, (x, y)) in fingerprint(&inc).iter().zip(&fingerprint(&full)).enumerate() {
                assert!(x == y, "step {step}: item {k} differs:\n{}\n{}", &x[..x.len().min(400)], &y[..y.len().min(400)]);
            }
        }
    }
    let (sa, sb) = (&inc.world.stats, &full.world.stats);
    println!(
        "{} bodies, {} injected, {} left through the outlet; steps with injection {injected_steps}, removal {removal_steps}, pair contacts {pair_steps}, wall contacts {wall_steps}; incremental: {} rebuilds + {} updates, full: {} rebuilds",
        inc.world.bodies.len(),
        sa.injected,
        sa.left_through_outlets,
        sa.rebuilds,
        sa.list_updates,
        sb.rebuilds
    );
    for (k, (x, y)) in fingerprint(&inc).iter().zip(&fingerprint(&full)).enumerate() {
        assert!(x == y, "item {k} differs:\n{}\n{}", &x[..x.len().min(400)], &y[..y.len().min(400)]);
    }
    // The run exercised what it checks.
    assert!(sa.injected > 100 && sa.left_through_outlets > 30, "{} injected, {} out", sa.injected, sa.left_through_outlets);
    assert!(pair_steps > 1000 && wall_steps > 1000, "{pair_steps} pair steps, {wall_steps} wall steps");
    assert!(sa.list_updates > 100 && sa.rebuilds < sb.rebuilds, "{} updates; {} against {} rebuilds", sa.list_updates, sa.rebuilds, sb.rebuilds);
    assert_eq!(sb.list_updates, 0);
}
