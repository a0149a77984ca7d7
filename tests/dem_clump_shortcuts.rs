//! The clump shortcuts of the engine (docs/dem.md, "Step"): between and at list rebuilds it
//! places only the clumps whose sub-spheres the contacts read this step, and body pairs and
//! their sub-spheres are filtered by capsules about the clumps' axes as well as by bounding
//! spheres. The reference is the same run placing every sub-sphere every step and filtering by
//! bounding spheres only (`DemPipeline::set_unfiltered`): the two must agree bit for bit, as the
//! placed positions come from the same expression, a sphere that is not placed is not read, and
//! the filters drop only sphere pairs that cannot touch, in the same loop order.

use std::path::Path;

use erodem::dem::{build_world_from_mesh, DemConfig, DemRun};
use erodem::foam::parse_dictionary;
use erodem::math::{vec3, Quat, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;
use erodem::particles::BodyInit;

mod common;

const DECK: &str = "timeStep 1e-6; endTime 1; gravity (0 0 -9.81);
particles { shape cylinder; aspectRatio 2; clumpSpheres 20; diameter 1e-3; density 3000; shearModulus 1e8; poissonsRatio 0.25; }
wall { shearModulus 1e8; poissonsRatio 0.25; density 3000; }
interactions { particleParticle { restitution 0.5; friction 0.6; rollingFriction 0.05; }
               particleWall { restitution 0.5; friction 0.6; rollingFriction 0.05; } }";

/// 64 clumps on a 3 mm lattice in a 12 mm box, random orientations, spins and velocities of
/// up to 1.5 m/s: within 3,000 steps (3 ms) they hit each other and the walls.
fn run(place_all: bool) -> DemRun {
    run_deck(DECK, place_all)
}

fn run_deck(deck: &str, place_all: bool) -> DemRun {
    let config = DemConfig::from_dictionary(&parse_dictionary(deck.as_bytes(), Path::new("demProperties")).unwrap()).unwrap();
    let mesh = Mesh::new(box_mesh(Vec3::zeros(), vec3(12e-3, 12e-3, 12e-3), [3, 3, 3], "wall")).unwrap();
    let mut run = build_world_from_mesh(mesh, &config).unwrap();
    let mut rng = common::XorShift(0x1a2b3c4d);
    for k in 0..4 {
        for j in 0..4 {
            for i in 0..4 {
                let x = vec3(1.5e-3 + 3e-3 * i as f64, 1.5e-3 + 3e-3 * j as f64, 1.5e-3 + 3e-3 * k as f64);
                let q = Quat::from_scaled_axis(vec3(rng.signed(), rng.signed(), rng.signed()) * std::f64::consts::PI);
                let v = vec3(rng.signed(), rng.signed(), rng.signed()) * 1.5;
                let w = vec3(rng.signed(), rng.signed(), rng.signed()) * 200.0;
                run.world.add_body(BodyInit { template: 0, position: x, orientation: q, velocity: v, angular_velocity: w }).unwrap();
            }
        }
    }
    run.pipeline.set_unfiltered(place_all);
    run.pipeline.prime(&mut run.world, &run.params, run.fluid.as_mut()).unwrap();
    run
}

#[test]
fn shortcuts_equal_placing_and_testing_every_sphere() {
    let (mut lazy, mut eager) = (run(false), run(true));
    let n = lazy.world.bodies.len();
    let (mut pair_steps, mut wall_steps, mut fewer) = (0, 0, 0);
    for step in 0..3000 {
        let a = lazy.step().unwrap();
        let b = eager.step().unwrap();
        assert_eq!(a.contacts.particle_contacts, b.contacts.particle_contacts, "step {step}");
        assert_eq!(a.contacts.wall_contacts, b.contacts.wall_contacts, "step {step}");
        pair_steps += (a.contacts.particle_contacts > 0) as usize;
        wall_steps += (a.contacts.wall_contacts > 0) as usize;
        fewer += (lazy.pipeline.placed_bodies() < n) as usize;
        assert_eq!(eager.pipeline.placed_bodies(), n);
    }
    let (x, y) = (&lazy.world.bodies, &eager.world.bodies);
    assert!(x.position == y.position && x.velocity == y.velocity, "positions or velocities differ");
    assert!(x.orientation == y.orientation && x.omega_body == y.omega_body, "orientations or spins differ");
    assert_eq!(lazy.world.stats.particle_particle_collisions, eager.world.stats.particle_particle_collisions);
    // The run exercised what it checks: pair and wall contacts, several list rebuilds, and
    // steps where the lazy run placed only some of the clumps.
    let rebuilds = lazy.world.stats.rebuilds;
    println!("{pair_steps} steps with pair contacts, {wall_steps} with wall contacts, {rebuilds} rebuilds, {fewer} steps placing fewer than all {n} clumps");
    assert!(pair_steps > 100 && wall_steps > 100, "{pair_steps} pair steps, {wall_steps} wall steps");
    assert!(rebuilds > 10, "{rebuilds} rebuilds");
    assert!(fewer > 2500, "{fewer} of 3000 steps placed fewer than all clumps");
    assert_eq!(lazy.world.stats.rebuilds, eager.world.stats.rebuilds);
}

/// The gap bounds of clump pairs and of clumps near walls (`contact::system::pair_gaps`): a
/// pair whose sub-spheres were found apart is not tested again while its relative motion
/// (translation, and rotation × the bounding radii) stays below the smallest gap found, and a
/// clump found off every wall likewise with its own motion. The reference keeps no bounds and
/// tests every pair whose hulls overlap and every clump with wall candidates at every step; the
/// two must agree bit for bit, since a skipped pair or clump has no touching sub-sphere and
/// forces, histories and counts come only from those.
/// Checked with the capsule filter and with bounding spheres alone (`set_unfiltered`: the
/// bound of a sphere outside the other's hull is then its gap to the bounding sphere).
#[test]
fn gap_bounds_change_no_bit() {
    for place_all in [false, true] {
        let (mut with, mut without) = (run(place_all), run(place_all));
        without.world.contacts.set_pair_gaps(false);
        for step in 0..3000 {
            let a = with.step().unwrap();
            let b = without.step().unwrap();
            assert_eq!(a.contacts.particle_contacts, b.contacts.particle_contacts, "step {step}");
        }
        let (x, y) = (&with.world.bodies, &without.world.bodies);
        assert!(x.position == y.position && x.velocity == y.velocity, "place_all {place_all}: positions or velocities differ");
        assert!(x.orientation == y.orientation && x.omega_body == y.omega_body, "place_all {place_all}: orientations or spins differ");
        assert_eq!(with.world.stats.particle_particle_collisions, without.world.stats.particle_particle_collisions);
        assert_eq!(with.world.stats.particle_wall_collisions, without.world.stats.particle_wall_collisions);
        // The reference tests every overlapping pair and every clump with wall candidates; the
        // bounds skipped a share of them (the clumps fly at up to 1.5 m/s and spin at up to
        // 200 rad/s, so most bounds last a few steps only: this deck checks the bits, not the gain).
        let c = (&with.world.contacts, &without.world.contacts);
        for (what, (skipped, tested), (skipped_ref, tested_ref)) in [("pair", c.0.pair_gap_counts(), c.1.pair_gap_counts()), ("wall", c.0.wall_gap_counts(), c.1.wall_gap_counts())] {
            println!("place_all {place_all}: {skipped} {what} tests skipped by their bounds, {tested} made; reference {tested_ref} made");
            assert_eq!(skipped_ref, 0, "{what}");
            assert_eq!(skipped + tested, tested_ref, "the same {what} tests");
            assert!(skipped * 4 > tested_ref, "only {skipped} of {tested_ref} {what} tests skipped");
        }
    }
}

/// `neighbourSkin` changes only how often the lists are rebuilt: 3e-4 m and the default 1e-4 m
/// (0.1 d) give bit-identical trajectories, with about 3 times fewer rebuilds; a bad value is
/// refused naming the key.
#[test]
fn neighbour_skin_changes_rebuilds_only() {
    let (mut a, mut b) = (run(false), run_deck(&format!("{DECK}\nneighbourSkin 3e-4;"), false));
    assert_eq!(b.world.contacts.skin(), 3e-4);
    for _ in 0..3000 {
        a.step().unwrap();
        b.step().unwrap();
    }
    let (x, y) = (&a.world.bodies, &b.world.bodies);
    assert!(x.position == y.position && x.velocity == y.velocity && x.orientation == y.orientation && x.omega_body == y.omega_body);
    let (ra, rb) = (a.world.stats.rebuilds, b.world.stats.rebuilds);
    println!("rebuilds: skin 1e-4 m {ra}, 3e-4 m {rb}");
    assert!(rb * 2 < ra, "{rb} rebuilds with the larger skin against {ra}");
    let bad = parse_dictionary(format!("{DECK}\nneighbourSkin -1;").as_bytes(), Path::new("demProperties")).unwrap();
    let err = DemConfig::from_dictionary(&bad).unwrap_err().to_string();
    assert!(err.contains("neighbourSkin"), "{err}");
}

/// A restart file stores the skin its lists were built with. Read by a run with a larger
/// `neighbourSkin`, those lists could miss pairs within the new skin, so `read_state` drops
/// them and the first step rebuilds; read with the same skin, the first step does what the
/// uninterrupted run does (here: no rebuild). Either way the trajectory goes on bit for bit as
/// the uninterrupted run's, since a skin never changes results.
#[test]
fn restart_with_another_skin_rebuilds_its_lists() {
    let mut a = run(false);
    for _ in 0..1500 {
        a.step().unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    erodem::dem::write_state(&a, dir.path()).unwrap();
    let mut same = run(false);
    erodem::dem::read_state(&mut same, dir.path()).unwrap();
    let mut other = run_deck(&format!("{DECK}\nneighbourSkin 3e-4;"), false);
    erodem::dem::read_state(&mut other, dir.path()).unwrap();
    assert_eq!(other.world.contacts.skin(), 3e-4);
    let (sa, ss, so) = (a.step().unwrap(), same.step().unwrap(), other.step().unwrap());
    assert!(!sa.contacts.rebuilt, "pick a restart step whose next step does not rebuild");
    assert!(!ss.contacts.rebuilt, "same skin: the stored lists must be kept");
    assert!(so.contacts.rebuilt, "another skin: the first step must rebuild the lists");
    for _ in 0..1500 {
        a.step().unwrap();
        same.step().unwrap();
        other.step().unwrap();
    }
    for r in [&same, &other] {
        let (x, y) = (&a.world.bodies, &r.world.bodies);
        assert!(x.position == y.position && x.velocity == y.velocity && x.orientation == y.orientation && x.omega_body == y.omega_body);
    }
}
