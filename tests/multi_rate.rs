//! Multi-rate sub-stepping (`coupling { multiRate on; }`, `coupled::multi_rate`, issue 14 §2)
//! in a real OpenFOAM flow (the coarse elbow after simpleFoam iterations,
//! `tests/common/elbow_flow.rs`): the coarse path must never miss a contact, and must follow
//! the exact path (every body at the DEM step) within the error its rule allows.
//!
//! Every run here turns on the engine's brute-force check (`MultiRate::set_verify`): after every
//! DEM step each free body's bounding sphere, at its path point of that time, is tested against
//! every body of the step pipeline and every wall triangle near it; the module doc proves that
//! none overlaps, and each test asserts that the check found none. The tests try to break that
//! claim with the cases of issue 14 §2: a fast head-on pair, a grazing wall approach, a spinning
//! elongated clump passing another, bodies injected next to others.

mod common;

use common::elbow_flow::{engine, solved_elbow, write_dem_properties, Flow, SHAPE};
use erodem::contact::triangle::closest_point_on_triangle;
use erodem::coupled::{CoupledDem, CoupledEngine, CouplingFields};
use erodem::dem::BodyForces;
use erodem::math::Vec3;

/// Fluid step and sub-steps of the elbow's Allrun on the coarse mesh.
const DT_FLUID: f64 = 5e-4;
const SUB_STEPS: u32 = 500;

fn coupling(multi_rate: bool) -> String {
    format!("coupling {{ subSteps {SUB_STEPS}; forceUpdate subStep; voidFraction divided; multiRate {}; }}\n", if multi_rate { "on" } else { "off" })
}

/// Runs `steps` fluid steps; returns the engine.
fn drive(dir: &std::path::Path, flow: &Flow, steps: usize, verify: bool) -> CoupledDem {
    let mut e = engine(dir, flow.n);
    if let Some(m) = e.multi_rate_mut() {
        m.set_verify(verify);
    }
    let mut out = CouplingFields::new(flow.n);
    for k in 0..steps {
        e.step(&flow.state(20.0 + k as f64 * DT_FLUID, DT_FLUID), &mut out).unwrap_or_else(|err| panic!("{err}"));
    }
    e
}

fn particles(list: &[(Vec3, Vec3, Vec3, Vec3)]) -> String {
    let mut s = String::from("initialParticles\n(\n");
    for (x, v, axis, w) in list {
        s.push_str(&format!(
            "    {{ position ({} {} {}); velocity ({} {} {}); axis ({} {} {}); angularVelocity ({} {} {}); }}\n",
            x.x, x.y, x.z, v.x, v.y, v.z, axis.x, axis.y, axis.z, w.x, w.y, w.z
        ));
    }
    s.push_str(");\n");
    s
}

struct Compared {
    exact: CoupledDem,
    fast: CoupledDem,
}

/// Clump-steps on the coarse step in the first fluid step of `body`, multi-rate.
fn first_step_free(dir: &std::path::Path, flow: &Flow, body: &str) -> u64 {
    write_dem_properties(dir, &format!("{}{body}", coupling(true)));
    let e = drive(dir, flow, 1, true);
    assert_eq!(e.multi_rate().unwrap().violations, 0);
    e.run().world.stats.coarse_body_steps
}

/// The same case run exactly and multi-rate (with the brute-force check).
fn compare(dir: &std::path::Path, flow: &Flow, body: &str, steps: usize) -> Compared {
    write_dem_properties(dir, &format!("{}{body}", coupling(false)));
    let exact = drive(dir, flow, steps, false);
    write_dem_properties(dir, &format!("{}{body}", coupling(true)));
    let fast = drive(dir, flow, steps, true);
    let m = fast.multi_rate().unwrap();
    assert_eq!(m.violations, 0, "a free body overlapped a pipeline body or a wall");
    Compared { exact, fast }
}

fn share(e: &CoupledDem) -> f64 {
    let s = &e.run().world.stats;
    s.coarse_body_time / (s.coarse_body_time + s.fine_body_time)
}

#[test]
fn free_clumps_take_the_coarse_step_and_follow_the_exact_path() {
    let Some(foam) = common::openfoam("free_clumps_take_the_coarse_step_and_follow_the_exact_path") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let mut rng = common::XorShift(11);
    let list: Vec<_> = (0..40)
        .map(|i| {
            let x = Vec3::new(-0.45 + 0.008 * i as f64, 0.008 * rng.signed(), 0.008 * rng.signed());
            (x, Vec3::new(3.5, 0.1 * rng.signed(), 0.1 * rng.signed()), Vec3::new(rng.signed(), rng.signed(), 1.0), Vec3::new(0.0, 30.0, 0.0))
        })
        .collect();
    let c = compare(dir, &flow, &format!("{SHAPE}{}", particles(&list)), 20);
    let (a, b) = (&c.exact.run().world, &c.fast.run().world);
    assert_eq!(a.bodies.ids, b.bodies.ids);
    let mut dx: f64 = 0.0;
    let mut dv: f64 = 0.0;
    for i in 0..a.bodies.len() {
        dx = dx.max((a.bodies.position[i] - b.bodies.position[i]).norm());
        dv = dv.max((a.bodies.velocity[i] - b.bodies.velocity[i]).norm());
    }
    // The slip each clump starts with (the fields are the same at every step).
    let slip = list.iter().map(|(x, v, _, _)| (c.fast.fluid().velocity_at(x).expect("in the mesh") - v).norm()).fold(0.0, f64::max);
    eprintln!("free clumps: coarse share {:.3}, woken {}, largest initial slip {slip:.3} m/s, max |dx| {dx:.3e} m, max |dv| {dv:.3e} m/s", share(&c.fast), b.stats.woken);
    // Every clump is far from the walls and from the others: all of them free at every step.
    assert!(share(&c.fast) > 0.999, "coarse share {}", share(&c.fast));
    // Verlet's error in a relaxing slip is about (H/tau)/4 <= c/4 of the slip (module doc of
    // coupled::multi_rate; c = 0.05): allowed twice that, of the largest initial slip.
    let allowed = 2.0 * 0.05 / 4.0 * slip;
    assert!(dv <= allowed, "max |dv| {dv} m/s > {allowed} m/s");
    // Positions: that velocity error over the 10 ms run.
    assert!(dx <= allowed * 0.01, "max |dx| {dx} m");

    // The other lever of issue 14 §2, `forceUpdate fluidStep` (every clump at the DEM step, its
    // fluid force of the fluid step's first sub-step held): the held force lags a relaxing slip
    // like explicit Euler over dt_f, about (dt_f/tau)/2 of the slip, and every clump here has
    // dt_f <= 0.05 tau (they all went free): allowed twice 0.025 of the largest slip.
    write_dem_properties(dir, &format!("coupling {{ subSteps {SUB_STEPS}; forceUpdate fluidStep; voidFraction divided; }}\n{SHAPE}{}", particles(&list)));
    let held = drive(dir, &flow, 20, false);
    let dv_held = max_dv(&c.exact, &held);
    eprintln!("forceUpdate fluidStep against subStep: max |dv| {dv_held:.3e} m/s (multi-rate {dv:.3e})");
    assert!(dv_held <= 2.0 * 0.025 * slip, "forceUpdate fluidStep: max |dv| {dv_held} m/s");
}

/// Largest velocity difference (m/s) of the same bodies in two runs.
fn max_dv(a: &CoupledDem, b: &CoupledDem) -> f64 {
    let (a, b) = (&a.run().world.bodies, &b.run().world.bodies);
    assert_eq!(a.ids, b.ids);
    (0..a.len()).map(|i| (a.velocity[i] - b.velocity[i]).norm()).fold(0.0, f64::max)
}

/// Fast head-on pair: clump A flies against the flow at -6 m/s (slip about 10 m/s, so its
/// relaxation time is too short for the coarse step and it stays on the DEM step), clump B
/// moves with the flow at 4 m/s and is free. Their bounding spheres meet inside a fluid step:
/// the wake check must hand B back to the DEM step before, so that the contact is resolved as
/// on the exact path. Both bodies lie along the x axis, end-on, so the collision's outcome
/// does not hinge on where the sub-spheres meet: the velocities after it agree with the exact
/// path within 2 % of the 10 m/s approach speed (what is left is B's coarse-step error before
/// the wake, a few mm/s, and the contact time's shift by it).
#[test]
fn fast_head_on_pair_is_resolved_at_the_dem_step() {
    let Some(foam) = common::openfoam("fast_head_on_pair_is_resolved_at_the_dem_step") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let x = Vec3::new(1.0, 0.0, 0.0);
    let list = [(Vec3::new(-0.290, 0.0, 0.0), Vec3::new(-6.0, 0.0, 0.0), x, Vec3::zeros()), (Vec3::new(-0.300, 0.0, 0.0), Vec3::new(4.0, 0.0, 0.0), x, Vec3::zeros())];
    let c = compare(dir, &flow, &format!("{SHAPE}{}", particles(&list)), 8);
    let (a, b) = (&c.exact.run().world.stats, &c.fast.run().world.stats);
    assert_eq!(a.particle_particle_collisions, 1, "the exact path's collision");
    assert_eq!(b.particle_particle_collisions, a.particle_particle_collisions);
    assert!(b.woken >= 1, "B must have been woken by A: {b:?}");
    let dv = max_dv(&c.exact, &c.fast);
    eprintln!("head-on: woken {}, coarse share {:.3}, max |dv| after the collision {dv:.3e} m/s", b.woken, share(&c.fast));
    assert!(dv <= 0.02 * 10.0, "max |dv| {dv} m/s");
}

/// Grazing wall approach: a clump 2.5 mm above the bottom of the inlet leg's wall (bounding
/// sphere 1.4 mm from it) moving along the pipe at 4 m/s and towards the wall at 0.5 m/s, and
/// one 0.9 mm from the wall moving at 0.2 m/s towards it, which the coarse path must keep clear of
/// the wall until the step at which it could touch. Both make one wall collision on the exact
/// path; the multi-rate path must make the same ones, with velocities after them within
/// 0.05 m/s (1 % of the 4 m/s speed: the coarse-step error before the contact shifts its start
/// by a fraction of a DEM step).
#[test]
fn grazing_wall_approach_is_not_missed() {
    let Some(foam) = common::openfoam("grazing_wall_approach_is_not_missed") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let x = Vec3::new(1.0, 0.0, 0.0);
    let list = [
        (Vec3::new(-0.35, 0.0, -0.0134), Vec3::new(4.0, 0.0, -0.5), x, Vec3::zeros()),
        (Vec3::new(-0.40, 0.0, -0.0150), Vec3::new(4.0, 0.0, -0.2), x, Vec3::zeros()),
    ];
    let c = compare(dir, &flow, &format!("{SHAPE}{}", particles(&list)), 20);
    let (a, b) = (&c.exact.run().world.stats, &c.fast.run().world.stats);
    assert!(a.particle_wall_collisions >= 2, "the exact path's wall collisions: {a:?}");
    assert_eq!(b.particle_wall_collisions, a.particle_wall_collisions);
    let dv = max_dv(&c.exact, &c.fast);
    eprintln!("grazing: wall collisions {}, coarse share {:.3}, max |dv| {dv:.3e} m/s", b.particle_wall_collisions, share(&c.fast));
    assert!(dv <= 0.05, "max |dv| {dv} m/s");
}

/// Spinning elongated clumps: an Ar 2 clump tumbling at 3000 rad/s about the z axis (so its
/// reach across the y offset changes with its angle) is overtaken by another at 7 m/s
/// with 1.2 mm between their paths, less than the bounding radii's sum (2.24 mm) and a little
/// more than the capsules' (1 mm), so whether they touch depends on the orientations at the crossing. A
/// third clump tumbles towards the pair from the side. The brute-force check and equal
/// collision counts with the exact path show that the bounding sphere covers the spin.
#[test]
fn spinning_elongated_clumps_are_covered_by_their_bounding_spheres() {
    let Some(foam) = common::openfoam("spinning_elongated_clumps_are_covered_by_their_bounding_spheres") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let list = [
        (Vec3::new(-0.290, 0.0, 0.0), Vec3::new(4.3, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.2), Vec3::new(0.0, 0.0, 3000.0)),
        (Vec3::new(-0.296, 0.0012, 0.0), Vec3::new(7.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.0, 0.0, 0.0)),
        (Vec3::new(-0.286, -0.006, 0.0), Vec3::new(4.5, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.3), Vec3::new(2000.0, 0.0, 0.0)),
    ];
    let c = compare(dir, &flow, &format!("{SHAPE}{}", particles(&list)), 30);
    let (a, b) = (&c.exact.run().world.stats, &c.fast.run().world.stats);
    eprintln!("spinning: collisions exact {} multi-rate {}, woken {}, coarse share {:.3}", a.particle_particle_collisions, b.particle_particle_collisions, b.woken, share(&c.fast));
    assert!(a.particle_particle_collisions >= 1, "the exact path's collisions: {a:?}");
    assert_eq!(b.particle_particle_collisions, a.particle_particle_collisions);
}

/// Bodies injected next to others: injection at the paper's feed (0.2 kg/s of Ar 2 clumps at
/// the fluid velocity) into an inlet where slow clumps sit on rings 2, 6 and 10 mm downstream of
/// the patch, inside the injector's keep-out box (4.2 mm from the patch) and outside it. No
/// free centre enters the injector's deferral box (3.3 mm from the patch), so the injector
/// sees the same bodies as on the exact path: the same count is injected and deferred, and the
/// collision counts agree.
#[test]
fn bodies_injected_next_to_others_find_them() {
    let Some(foam) = common::openfoam("bodies_injected_next_to_others_find_them") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let mut rng = common::XorShift(5);
    // Three rings of 8 (radius 8 mm, 6.1 mm apart) at 2, 6 and 10 mm from the patch, plus
    // one on the axis of each ring.
    let list: Vec<_> = (0..27)
        .map(|i| {
            let (ring, k) = (i / 9, i % 9);
            let a = std::f64::consts::TAU * k as f64 / 8.0;
            let r = if k == 8 { 0.0 } else { 0.008 };
            let x = Vec3::new(-0.51 + 0.002 + 0.004 * ring as f64, r * a.cos(), r * a.sin());
            (x, Vec3::new(0.5, 0.0, 0.0), Vec3::new(rng.signed(), rng.signed(), 1.0), Vec3::zeros())
        })
        .collect();
    let body = format!("{SHAPE}injection {{ patch inlet; massFlowRate 0.2; velocity fluid; seed 3; }}\n{}", particles(&list));
    let c = compare(dir, &flow, &body, 12);
    let (a, b) = (&c.exact.run().world.stats, &c.fast.run().world.stats);
    eprintln!(
        "injection: injected {} / {}, deferred {} / {}, pp collisions {} / {}, woken {}, coarse share {:.3}",
        a.injected, b.injected, a.injection_deferred, b.injection_deferred, a.particle_particle_collisions, b.particle_particle_collisions, b.woken, share(&c.fast)
    );
    assert!(a.injected > 100, "{a:?}");
    assert_eq!(b.injected, a.injected);
    assert_eq!(b.injection_deferred, a.injection_deferred);
    assert_eq!(b.particle_particle_collisions, a.particle_particle_collisions);
}

/// Restart and thread count with multi-rate (issue 14 §6): on one thread, an engine driven 2M
/// fluid steps equals one driven M, written, and a new engine restarted from that write and
/// driven M more, bit for bit (positions, velocities, angular velocities, erosion totals, the
/// returned fields, the step-size counters); and the whole run on two threads equals it bit for
/// bit. Free clumps, clumps flying at the wall, clumps sliding on the bottom and injection.
#[test]
fn restart_and_thread_count_are_bit_exact() {
    let Some(foam) = common::openfoam("restart_and_thread_count_are_bit_exact") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let mut rng = common::XorShift(77);
    let mut list = Vec::new();
    for i in 0..24 {
        let x = -0.02 - 0.004 * i as f64;
        let a = std::f64::consts::TAU * rng.unit();
        let (r, vr) = if i % 2 == 0 { (0.0145, 3.0) } else { (0.008 * rng.unit(), 0.0) };
        list.push((Vec3::new(x - 0.2, r * a.cos(), r * a.sin()), Vec3::new(4.0, vr * a.cos(), vr * a.sin()), Vec3::new(rng.signed(), rng.signed(), 1.0), Vec3::new(0.0, 50.0, 0.0)));
    }
    for i in 0..4 {
        list.push((Vec3::new(-0.33 - 0.01 * i as f64, 0.0, -0.0163), Vec3::new(1.0, 0.0, -0.5), Vec3::new(1.0, 0.0, 0.0), Vec3::zeros()));
    }
    write_dem_properties(
        dir,
        &format!("coupling {{ subSteps 50; forceUpdate subStep; weightUpdate fluidStep; voidFraction divided; multiRate on; }}\n{SHAPE}injection {{ patch inlet; massFlowRate 0.05; velocity fluid; seed 5; }}\n{}", particles(&list)),
    );
    let (m, dt, t0) = (8usize, DT_FLUID, 20.0);
    let drive = |e: &mut CoupledDem, from: usize, to: usize| {
        let mut out = CouplingFields::new(flow.n);
        for k in from..to {
            e.step(&flow.state(t0 + k as f64 * dt, dt), &mut out).unwrap_or_else(|err| panic!("{err}"));
        }
        out
    };
    let pool = |n: usize| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let (whole, out_whole) = pool(1).install(|| {
        let mut e = engine(dir, flow.n);
        let out = drive(&mut e, 0, 2 * m);
        (Snapshot::of(&e), out)
    });
    let (second, out_second) = pool(1).install(|| {
        let mut first = engine(dir, flow.n);
        drive(&mut first, 0, m);
        first.write("20.004").unwrap();
        drop(first);
        let mut e = engine(dir, flow.n);
        e.restart("20.004").unwrap_or_else(|e| panic!("{e}"));
        let out = drive(&mut e, m, 2 * m);
        (Snapshot::of(&e), out)
    });
    assert!(whole == second, "restart: the states differ");
    assert_eq!(out_whole, out_second, "alpha, Ksl, Sexp of the last step after the restart");
    let (two, out_two) = pool(2).install(|| {
        let mut e = engine(dir, flow.n);
        let out = drive(&mut e, 0, 2 * m);
        (Snapshot::of(&e), out)
    });
    assert!(whole == two, "2 threads: the states differ");
    assert_eq!(out_whole, out_two, "alpha, Ksl, Sexp on 2 threads");
    let s = &whole.stats;
    eprintln!(
        "restart/threads: {} bodies ({} injected), coarse share {:.3}, woken {}, wall collisions {}: bit-identical",
        whole.ids.len(),
        s.injected,
        s.coarse_body_time / (s.coarse_body_time + s.fine_body_time),
        s.woken,
        s.particle_wall_collisions
    );
    assert!(s.coarse_body_steps > 0 && s.woken + s.particle_wall_collisions > 0, "the run must exercise free bodies and contacts: {s:?}");
}

/// The state of an engine compared bit for bit: bodies, erosion totals, counters.
#[derive(PartialEq)]
struct Snapshot {
    ids: Vec<u64>,
    bits: Vec<u64>,
    erosion: erodem::erosion::WallErosion,
    counters: [u64; 6],
    stats: erodem::dem::DemStatistics,
}

impl Snapshot {
    fn of(e: &CoupledDem) -> Self {
        let w = &e.run().world;
        let b = &w.bodies;
        let bits = b.position.iter().chain(&b.velocity).chain(&b.omega_body).flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()]).collect();
        let s = &w.stats;
        let counters = [s.fine_body_steps, s.coarse_body_steps, s.woken, s.injected, s.particle_wall_collisions, s.particle_particle_collisions];
        let mut stats = s.clone();
        // Wall-clock seconds differ from run to run.
        stats.seconds = Default::default();
        Self { ids: b.ids.clone(), bits, erosion: w.erosion.clone(), counters, stats }
    }
}

/// The world centres and radii of body `i`'s sub-spheres.
fn sub_spheres(e: &CoupledDem, i: usize) -> Vec<(Vec3, f64)> {
    let w = &e.run().world;
    let b = &w.bodies;
    let clump = &w.templates[b.template[i] as usize].clump;
    let r = b.orientation[i].to_rotation_matrix();
    clump.centres.iter().zip(&clump.radii).map(|(c, &rad)| (b.position[i] + r * c, rad)).collect()
}

/// Gap (m) between body i's sub-spheres and the walls, by brute force over every triangle.
fn wall_gap(e: &CoupledDem, i: usize) -> f64 {
    let mesh = e.run().world.contacts.wall_mesh();
    sub_spheres(e, i)
        .iter()
        .map(|(x, r)| mesh.triangles.iter().map(|t| (closest_point_on_triangle(x, &t.vertices).0 - x).norm()).fold(f64::INFINITY, f64::min) - r)
        .fold(f64::INFINITY, f64::min)
}

/// Gap (m) between the sub-spheres of bodies i and j.
fn body_gap(e: &CoupledDem, i: usize, j: usize) -> f64 {
    let (a, b) = (sub_spheres(e, i), sub_spheres(e, j));
    a.iter().flat_map(|(x, r)| b.iter().map(move |(y, s)| (x - y).norm() - r - s)).fold(f64::INFINITY, f64::min)
}

/// The fluid velocity of the cell whose centre is nearest `x` (the clumps below start at it,
/// so that their slip is small and rule 1 lets them go free).
fn fluid_velocity(dir: &std::path::Path, flow: &Flow, x: &Vec3) -> Vec3 {
    write_dem_properties(dir, &format!("{}{SHAPE}", coupling(false)));
    let e = engine(dir, flow.n);
    let centres = e.run().mesh.cell_centres();
    let c = (0..centres.len()).min_by(|&a, &b| (centres[a] - x).norm().total_cmp(&(centres[b] - x).norm())).unwrap();
    flow.cell_velocities()[c]
}

/// Places the bodies of `list`: builds the engine, measures each `(body, gap, direction)`
/// request's gap (to the walls, or to another body) and moves the body along `direction` by
/// the difference, twice (the gaps are then the targets to well under a micrometre).
fn place(dir: &std::path::Path, flow: &Flow, list: &mut [(Vec3, Vec3, Vec3, Vec3)], targets: &[(usize, Option<usize>, f64, Vec3)]) {
    for _ in 0..2 {
        write_dem_properties(dir, &format!("{}{SHAPE}{}", coupling(false), particles(list)));
        let e = engine(dir, flow.n);
        for &(i, other, gap, towards) in targets {
            let now = other.map_or_else(|| wall_gap(&e, i), |j| body_gap(&e, i, j));
            list[i].0 += towards * (now - gap);
        }
    }
    write_dem_properties(dir, &format!("{}{SHAPE}{}", coupling(false), particles(list)));
    let e = engine(dir, flow.n);
    for &(i, other, gap, _) in targets {
        let now = other.map_or_else(|| wall_gap(&e, i), |j| body_gap(&e, i, j));
        assert!((now - gap).abs() < 2e-6, "body {i}: gap {now} m, wanted {gap} m");
    }
}

/// Lying Ar 2 clumps sliding along the bottom of the inlet leg with their sub-spheres 0.2 mm
/// above the wall (their bounding spheres reach 0.4 mm into it), at the fluid velocity. Two
/// tumble at 1500 rad/s about the transverse horizontal axis: within 0.2 rad an end dips into
/// the wall (the exact path's wall collisions). Their grown cover balls must keep them on the
/// DEM step; with a rotation bound too small they would go free (their cover balls at rest
/// clear the wall) and the contact would be missed. The other two do not tumble, or slowly
/// (50 rad/s): in the first fluid step exactly those two go free, on their covers. Over 12
/// fluid steps the same wall and particle collisions as the exact path, and nothing found by
/// the brute-force check.
#[test]
fn lying_clump_tumbling_above_a_wall_is_not_missed() {
    let Some(foam) = common::openfoam("lying_clump_tumbling_above_a_wall_is_not_missed") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let along = Vec3::new(1.0, 0.0, 0.0);
    let down = Vec3::new(0.0, 0.0, -1.0);
    let spins = [Vec3::new(0.0, 1500.0, 0.0), Vec3::zeros(), Vec3::new(0.0, 50.0, 0.0), Vec3::new(0.0, -1500.0, 0.0)];
    let mut list: Vec<_> = spins.iter().enumerate().map(|(k, w)| (Vec3::new(-0.44 + 0.03 * k as f64, 0.0, -0.0152), Vec3::zeros(), along, *w)).collect();
    for b in list.iter_mut() {
        b.1 = fluid_velocity(dir, &flow, &b.0);
    }
    let targets: Vec<_> = (0..list.len()).map(|i| (i, None, 0.2e-3, down)).collect();
    place(dir, &flow, &mut list, &targets);
    // In the first fluid step the tumbling clumps (0 and 3) stay on the DEM step, the others
    // go free on their covers.
    let first = first_step_free(dir, &flow, &format!("{SHAPE}{}", particles(&list)));
    let c = compare(dir, &flow, &format!("{SHAPE}{}", particles(&list)), 12);
    let (a, b) = (&c.exact.run().world.stats, &c.fast.run().world.stats);
    eprintln!(
        "lying tumbling: speeds {:?} m/s, wall collisions exact {} multi-rate {}, woken {}, coarse share {:.3}",
        list.iter().map(|b| b.1.norm()).collect::<Vec<_>>(),
        a.particle_wall_collisions,
        b.particle_wall_collisions,
        b.woken,
        share(&c.fast)
    );
    assert!(a.particle_wall_collisions >= 2, "the tumbling clumps' ends must touch on the exact path: {a:?}");
    assert_eq!(b.particle_wall_collisions, a.particle_wall_collisions);
    assert_eq!(b.particle_particle_collisions, a.particle_particle_collisions);
    eprintln!("lying tumbling: {first} of 4 clumps free in the first fluid step");
    assert_eq!(first, 2, "the two clumps that do not tumble fast go free on their covers in the first fluid step, the two that do stay on the DEM step");
}

/// Two lying Ar 2 clumps side by side, their sub-spheres 0.1 mm apart, carried at the same
/// velocity along the middle of the inlet leg, one turning at 800 rad/s about the vertical
/// axis: its ends swing into the other within 0.2 ms (the exact path's collision). A second
/// pair, side by side 0.1 mm apart without turning, moves along with no contact. The same
/// collisions as the exact path, and nothing found by the brute-force check.
#[test]
fn parallel_clumps_one_turning_into_the_other() {
    let Some(foam) = common::openfoam("parallel_clumps_one_turning_into_the_other") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let along = Vec3::new(1.0, 0.0, 0.0);
    let side = Vec3::new(0.0, 1.0, 0.0);
    let mut list = vec![
        (Vec3::new(-0.40, -0.55e-3, 0.0), Vec3::zeros(), along, Vec3::new(0.0, 0.0, 800.0)),
        (Vec3::new(-0.40, 0.55e-3, 0.0), Vec3::zeros(), along, Vec3::zeros()),
        (Vec3::new(-0.44, -0.55e-3, 0.004), Vec3::zeros(), along, Vec3::zeros()),
        (Vec3::new(-0.44, 0.55e-3, 0.004), Vec3::zeros(), along, Vec3::zeros()),
    ];
    for k in [0, 2] {
        let u = fluid_velocity(dir, &flow, &list[k].0);
        list[k].1 = u;
        list[k + 1].1 = u;
    }
    place(dir, &flow, &mut list, &[(0, Some(1), 0.1e-3, side), (2, Some(3), 0.1e-3, side)]);
    let first = first_step_free(dir, &flow, &format!("{SHAPE}{}", particles(&list)));
    let c = compare(dir, &flow, &format!("{SHAPE}{}", particles(&list)), 12);
    let (a, b) = (&c.exact.run().world.stats, &c.fast.run().world.stats);
    eprintln!("parallel: collisions exact {} multi-rate {}, woken {}, coarse share {:.3}", a.particle_particle_collisions, b.particle_particle_collisions, b.woken, share(&c.fast));
    assert!(a.particle_particle_collisions >= 1, "the turning clump must touch its neighbour on the exact path: {a:?}");
    assert_eq!(b.particle_particle_collisions, a.particle_particle_collisions);
    assert_eq!(b.particle_wall_collisions, a.particle_wall_collisions);
    // The pair that does not turn goes free on its covers (their bounding spheres overlap by
    // 1 mm), the turning pair stays on the DEM step.
    eprintln!("parallel: {first} of 4 clumps free in the first fluid step");
    assert_eq!(first, 2, "the pair that does not turn goes free in the first fluid step, the turning pair does not");
}

/// End-on approach: two Ar 2 clumps on the pipe's axis, lying along it, their ends 0.3 mm
/// apart, the one behind faster by 0.15 m/s: they meet after about 2 ms, in the fourth fluid
/// step. End to end the cover balls reach past a clump's flat end by most of their radius and
/// the bounding sphere by about 0.1 mm, so the bounding spheres (the covers' other choice) let
/// the pair go free in the first fluid step; they must be back on the DEM step before they
/// touch: the same collision as the exact path, nothing found by the brute-force check.
#[test]
fn end_on_approach_is_not_missed() {
    let Some(foam) = common::openfoam("end_on_approach_is_not_missed") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let along = Vec3::new(1.0, 0.0, 0.0);
    let mut list = vec![(Vec3::new(-0.4022, 0.0, 0.0), Vec3::zeros(), along, Vec3::zeros()), (Vec3::new(-0.4, 0.0, 0.0), Vec3::zeros(), along, Vec3::zeros())];
    let u = fluid_velocity(dir, &flow, &list[1].0);
    list[0].1 = u + along * 0.075;
    list[1].1 = u - along * 0.075;
    place(dir, &flow, &mut list, &[(0, Some(1), 0.3e-3, along)]);
    let first = first_step_free(dir, &flow, &format!("{SHAPE}{}", particles(&list)));
    let c = compare(dir, &flow, &format!("{SHAPE}{}", particles(&list)), 12);
    let (a, b) = (&c.exact.run().world.stats, &c.fast.run().world.stats);
    eprintln!("end-on: collisions exact {} multi-rate {}, woken {}, coarse share {:.3}", a.particle_particle_collisions, b.particle_particle_collisions, b.woken, share(&c.fast));
    assert_eq!(a.particle_particle_collisions, 1, "the exact path's collision: {a:?}");
    assert_eq!(b.particle_particle_collisions, a.particle_particle_collisions);
    assert_eq!(first, 2, "the bounding spheres let the pair go free in the first fluid step");
}
