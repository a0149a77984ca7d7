//! Whole-engine DEM benchmarks (issue 3 §8), printing figures (nothing asserted):
//! - dense: spheres d 1 mm, rho 3000, E 2.5e8 Pa (G = E/(2(1+nu)) = 1e8 Pa), nu 0.25, e 0.5,
//!   friction 0.6, rolling 0.05, dt 1e-6 s, gravity -z, on a 1.2 mm simple-cubic lattice with
//!   ±50 µm x-y jitter in a walled box (walls = the box mesh's triangles): 40 × 40 × 20 in
//!   48 × 48 × 30 mm and 20 × 20 × 20 in 24 × 24 × 24 mm. (a) loading: the first 20,000 steps
//!   after release, timed at 1 thread and again (a second run from release) at 2 threads;
//!   (b) settled: the 2-thread run goes on until the bed has settled (the criterion of
//!   [`settled`]), then 20,000 steps are timed at 1 thread and 20,000 more at 2 threads.
//! - dilute: 13,000 Ar = 2 clumps (143 spheres) in flight along the inlet leg of the coarse
//!   elbow (blockMesh; skipped without OpenFOAM), a few at the wall.
//! - dilute-inject: the dilute deck with the paper's feed injected at the inlet (0.2 kg/s at
//!   4 m/s, a clump every ~24 steps), timed with the neighbour lists updated incrementally
//!   (the default) and rebuilt in full at every change (`ContactSystem::set_full_rebuilds`);
//!   equal checksums: the same bits.
//!
//! Environment (the defaults are the real decks):
//! - `ERODEM_BENCH_SCALE` scales the timed step counts (default 1);
//! - `ERODEM_BENCH_SETTLE_MAX` caps the settling steps (default 400,000; 0 times the "settled"
//!   phase right after loading, for a quick or profiled run);
//! - `ERODEM_BENCH_ONLY` = comma list of `8000`, `32000`, `dilute`, `dilute-inject` (default all);
//! - `ERODEM_BENCH_THREADS` = comma list of thread counts (default `1,2`);
//! - `ERODEM_BENCH_PHASES` = comma list of `loading`, `settled` (default both): a left-out
//!   phase is not timed (for profiling one phase; the settled bed then needs `ERODEM_BENCH_BED`
//!   or the settling steps);
//! - `ERODEM_BENCH_BED` = a file prefix for profiling: the settled bed of each deck is written to
//!   `PREFIX-N.txt` (N = sphere count) when missing, and read instead of loading and settling
//!   when present (histories are not stored: the first steps rebuild them); the lattice at
//!   release is written to `PREFIX-N-start.txt` when missing (same format; benches/liggghts
//!   runs LIGGGHTS-PUBLIC from both files);
//! - `ERODEM_BENCH_SKIN` = `neighbourSkin` of the dense decks in m (default: the key's default,
//!   0.1 d; the trajectories do not depend on it).
//!
//! After loading and after the settled-bed steps a state checksum is printed (equal hashes from
//! two builds = bit-identical results).
//!
//! Rates are printed per core from the wall clock and from the process CPU time (on this shared
//! machine the wall clock also measures the neighbours' load; CPU time at 2 threads includes
//! rayon's idle spinning).

mod common;

use std::path::Path;
use std::time::Instant;

use erodem::dem::{build_world_from_mesh, DemConfig, DemRun};
use erodem::foam::parse_dictionary;
use erodem::math::{vec3, Quat, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;
use erodem::particles::BodyInit;

const DECK: &str = "timeStep 1e-6; endTime 1; gravity (0 0 -9.81);
particles { shape sphere; diameter 1e-3; density 3000; shearModulus 1e8; poissonsRatio 0.25; }
wall { shearModulus 1e8; poissonsRatio 0.25; density 3000; }
interactions { particleParticle { restitution 0.5; friction 0.6; rollingFriction 0.05; }
               particleWall { restitution 0.5; friction 0.6; rollingFriction 0.05; } }";


fn scale() -> f64 {
    std::env::var("ERODEM_BENCH_SCALE").ok().and_then(|s| s.parse().ok()).unwrap_or(1.0)
}

fn config(text: &str) -> DemConfig {
    DemConfig::from_dictionary(&parse_dictionary(text.as_bytes(), Path::new("demProperties")).unwrap()).unwrap()
}

/// The deck with the friction and rolling friction of both interactions replaced (for settling).
fn deck_with_friction(mu: f64) -> String {
    DECK.replace("friction 0.6; rollingFriction 0.05;", &format!("friction {mu}; rollingFriction 0;"))
}

/// An empty run of `deck` in the walled box of `box_mm` millimetres; `ERODEM_BENCH_SKIN=M` sets
/// `neighbourSkin M` (m) in the dense decks (benches/liggghts compares at 3e-4 m).
fn box_run(box_mm: [f64; 3], deck: &str) -> DemRun {
    let mesh = Mesh::new(box_mesh(Vec3::zeros(), vec3(box_mm[0], box_mm[1], box_mm[2]) * 1e-3, [4, 4, 4], "wall")).unwrap();
    let skin = std::env::var("ERODEM_BENCH_SKIN").map_or(String::new(), |m| format!("\nneighbourSkin {m};"));
    build_world_from_mesh(mesh, &config(&format!("{deck}{skin}"))).unwrap()
}

/// The jittered 1.2 mm lattice at rest in its box, primed (no sphere touches another or a wall).
fn dense_run(n: [usize; 3], box_mm: [f64; 3]) -> DemRun {
    let (spacing, jitter) = (1.2e-3, 50e-6);
    let mut run = box_run(box_mm, DECK);
    let mut rng = common::XorShift(0x2545F4914F6CDD1D);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let x = 0.6e-3 + spacing * i as f64 + jitter * rng.signed();
                let y = 0.6e-3 + spacing * j as f64 + jitter * rng.signed();
                let z = 0.5e-3 + 1e-7 + spacing * k as f64;
                run.world
                    .add_body(BodyInit { template: 0, position: vec3(x, y, z), orientation: Quat::identity(), velocity: Vec3::zeros(), angular_velocity: Vec3::zeros() })
                    .unwrap();
            }
        }
    }
    run.pipeline.prime(&mut run.world, &run.params, run.fluid.as_mut()).unwrap();
    run
}

/// Moves the bodies' state (and the clock) of `from` into `to` and recomputes the forces; the
/// contact histories start afresh, as after [`read_bed`].
fn transfer_bodies(from: &DemRun, to: &mut DemRun) {
    to.world.bodies = from.world.bodies.clone();
    to.world.cell = from.world.cell.clone();
    to.world.wall_touch = from.world.wall_touch.clone();
    to.world.time = from.world.time;
    to.world.contacts.invalidate_lists();
    // A bed overlaps by design: the forces are computed before the overlap is reported.
    let _ = to.pipeline.prime(&mut to.world, &to.params, to.fluid.as_mut());
}

/// CPU time of the whole process [s].
fn cpu_time() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes into the timespec we own.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// Times `steps` steps and prints the figures.
fn time_steps(label: &str, run: &mut DemRun, steps: usize, threads: usize, spheres_per_body: usize) {
    let before = run.world.stats.seconds;
    let c0 = cpu_time();
    let t0 = Instant::now();
    let mut contacts = 0usize;
    let (mut wall_touches, mut touched, mut placed) = (0usize, vec![false; run.world.bodies.len()], 0usize);
    for _ in 0..steps {
        let r = run.step().unwrap();
        // Coordination: each pair contact counts for both bodies.
        contacts += 2 * r.contacts.particle_contacts + r.contacts.wall_contacts;
        // A few events per step at most in the dilute deck, ~1,300 on the settled 8,000 bed
        // (0.1 % of its step): kept inside the timing.
        wall_touches += r.contacts.wall_contacts;
        // Injected bodies are appended (the count is a statistic: indices move at removals).
        touched.resize(touched.len().max(run.world.bodies.len()), false);
        for e in run.world.contacts.wall_events() {
            touched[e.body as usize] = true;
        }
        placed += run.pipeline.placed_bodies();
    }
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_time() - c0;
    let candidates = run.world.contacts.candidate_pairs() as f64 / run.world.bodies.len().max(1) as f64;
    let (rebuilds, updates) = (run.world.stats.rebuilds, run.world.stats.list_updates);
    let n = run.world.bodies.len();
    let s = run.world.stats.seconds;
    let split = |a: f64, b: f64| (a - b) / wall * 100.0;
    println!(
        "{label}: {threads} thread(s), {steps} steps, {n} bodies, {wall:.1} s wall, {cpu:.1} s CPU: {:.3e} body-steps/s per core ({:.3e} sphere-steps/s per core; by CPU time {:.3e}), {:.2} contacts per body (2 pairs + walls), {candidates:.2} candidate pairs per body at the end, {rebuilds} list builds and {updates} incremental updates so far; time split %: neighbour {:.0}, particle contacts {:.0}, walls {:.0}, integration {:.0}, sphere positions {:.0}, gravity/fluid {:.0}, other {:.0}",
        n as f64 * steps as f64 / wall / threads as f64,
        (n * spheres_per_body) as f64 * steps as f64 / wall / threads as f64,
        (n * spheres_per_body) as f64 * steps as f64 / cpu,
        contacts as f64 / steps as f64 / n as f64,
        split(s.neighbour, before.neighbour),
        split(s.particle_contacts, before.particle_contacts),
        split(s.wall_contacts, before.wall_contacts),
        split(s.integration, before.integration),
        split(s.sphere_positions, before.sphere_positions),
        split(s.fluid, before.fluid),
        split(s.bookkeeping, before.bookkeeping),
    );
    println!(
        "  over the timed steps: {:.1} sub-sphere wall contacts per step, {} of {n} bodies touched a wall; {:.1} % of the bodies placed per step",
        wall_touches as f64 / steps as f64,
        touched.iter().filter(|&&t| t).count(),
        placed as f64 / steps as f64 / n as f64 * 100.0
    );
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap()
}

fn env_list(key: &str, default: &str) -> Vec<String> {
    std::env::var(key).unwrap_or_else(|_| default.to_string()).split(',').map(|s| s.trim().to_string()).collect()
}

fn threads() -> Vec<usize> {
    env_list("ERODEM_BENCH_THREADS", "1,2").iter().filter_map(|s| s.parse().ok()).collect()
}

/// The settling criterion: the mean kinetic energy per sphere has dropped below 1e-3 m g d
/// (an rms speed of sqrt(2e-3 g d) = 4.4 mm/s, against the ~0.3 m/s at which the top layers
/// land), checked every 1,000 steps.
fn settled(run: &DemRun) -> bool {
    let n = run.world.bodies.len().max(1) as f64;
    let m = run.world.bodies.inertia[0].mass;
    run.world.kinetic_energy() / n < 1e-3 * m * 9.81 * 1e-3
}

fn dense(label: &str, n: [usize; 3], box_mm: [f64; 3], loading_steps: usize, settled_steps: usize, settle_max: usize) {
    let spheres = n[0] * n[1] * n[2];
    // Settling with another friction (rolling friction 0) packs a denser bed; it is timed with
    // the deck's own friction.
    let settle_mu: Option<f64> = std::env::var("ERODEM_BENCH_SETTLE_FRICTION").ok().and_then(|v| v.parse().ok());
    let mut runs: Vec<(usize, DemRun)> = Vec::new();
    for t in threads() {
        let mut run = dense_run(n, box_mm);
        // The lattice at release, for running the same deck elsewhere (benches/liggghts).
        if let Some(start) = std::env::var("ERODEM_BENCH_BED").ok().map(|p| format!("{p}-{spheres}-start.txt")) {
            if !Path::new(&start).exists() {
                std::fs::write(&start, write_bed(&run)).unwrap();
                println!("{label}: the lattice at release written to {start}");
            }
        }
        if phase("loading") {
            pool(t).install(|| time_steps(&format!("{label} loading (first {loading_steps} steps after release)"), &mut run, loading_steps, t, 1));
        }
        runs.push((t, run));
        if !phase("loading") {
            break;
        }
    }
    if let Some((_, a)) = runs.first() {
        println!("{label}: state checksum after loading {:016x} (compare builds: equal = bit-identical)", checksum(a));
    }
    if let [(_, a), (_, b), ..] = &runs[..] {
        let same = a.world.bodies.position == b.world.bodies.position && a.world.bodies.velocity == b.world.bodies.velocity;
        println!("{label}: positions and velocities after loading bit-identical between thread counts: {same}");
    }
    let Some((t_last, mut run)) = runs.pop() else { return };
    drop(runs);
    if !phase("settled") {
        return;
    }
    let suffix = settle_mu.map_or(String::new(), |mu| format!("-mu{mu}"));
    let cache = std::env::var("ERODEM_BENCH_BED").ok().map(|p| format!("{p}-{spheres}{suffix}.txt"));
    if let Some(text) = cache.as_ref().and_then(|c| std::fs::read_to_string(c).ok()) {
        read_bed(&mut run, &text);
        println!("{label}: settled bed read from {}", cache.as_deref().unwrap_or_default());
    } else {
        let t0 = Instant::now();
        let mut settle = 0;
        let mut soft = settle_mu.map(|mu| {
            let mut s = box_run(box_mm, &deck_with_friction(mu));
            transfer_bodies(&run, &mut s);
            s
        });
        let r = soft.as_mut().unwrap_or(&mut run);
        pool(t_last).install(|| {
            // At release the lattice is at rest (zero kinetic energy): a bed is not settled before
            // it has fallen, so the deck's 20,000 loading steps (20 ms) always run first.
            while settle < settle_max && (r.world.time < 20_000.0 * 1e-6 || !settled(r)) {
                for _ in 0..1000 {
                    r.step().unwrap();
                }
                settle += 1000;
            }
        });
        let ke = r.world.kinetic_energy() / spheres as f64 / (r.world.bodies.inertia[0].mass * 9.81 * 1e-3);
        println!(
            "{label}: {settle} more steps to settle at {t_last} thread(s){} ({:.0} s): mean kinetic energy per sphere {ke:.2e} m g d ({}), simulated time {:.4} s",
            settle_mu.map_or(String::new(), |mu| format!(" with friction {mu} and no rolling friction")),
            t0.elapsed().as_secs_f64(),
            if settled(r) { "settled" } else { "NOT settled: step cap ERODEM_BENCH_SETTLE_MAX reached" },
            r.world.time
        );
        if let Some(s) = &soft {
            transfer_bodies(s, &mut run);
        }
        if let Some(c) = &cache {
            std::fs::write(c, write_bed(&run)).unwrap();
        }
    }
    for t in threads() {
        pool(t).install(|| time_steps(&format!("{label} settled bed"), &mut run, settled_steps, t, 1));
    }
    println!("{label}: state checksum after the settled-bed steps {:016x}", checksum(&run));
}

/// FNV-1a hash of the bits of every body's position, orientation, velocity and omega.
fn checksum(run: &DemRun) -> u64 {
    let b = &run.world.bodies;
    let mut h = 0xcbf29ce484222325u64;
    for i in 0..b.len() {
        let q = b.orientation[i].coords;
        for v in b.position[i].iter().chain(q.iter()).chain(b.velocity[i].iter()).chain(b.omega_body[i].iter()) {
            h = (h ^ v.to_bits()).wrapping_mul(0x100000001b3);
        }
    }
    h
}

/// The bodies' state as text, one body a line (`{:?}` of f64 round-trips exactly).
fn write_bed(run: &DemRun) -> String {
    let b = &run.world.bodies;
    let mut out = String::new();
    for i in 0..b.len() {
        let (x, q, v, w) = (b.position[i], b.orientation[i].coords, b.velocity[i], b.omega_body[i]);
        let vals = [x.x, x.y, x.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z];
        out += &vals.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(" ");
        out.push('\n');
    }
    out
}

/// Replaces the bodies' state by [`write_bed`]'s text and recomputes the forces. With
/// `ERODEM_BENCH_SORT_BED=1` the lines are first ordered by 1.2 mm cells (z, then y, then x):
/// the bodies are identical spheres, so this only renumbers them, in the spatial order LIGGGHTS
/// keeps by sorting its atoms (every 1,000 steps by default); erodem keeps the order it is
/// given, and a bed that rearranged for long (the frictionless settling) has lost it.
fn read_bed(run: &mut DemRun, text: &str) {
    let mut rows: Vec<Vec<f64>> = text.lines().map(|line| line.split_whitespace().map(|s| s.parse().unwrap()).collect()).collect();
    if std::env::var("ERODEM_BENCH_SORT_BED").is_ok_and(|v| v == "1") {
        let cell = |v: &Vec<f64>| [v[2], v[1], v[0]].map(|x| (x / 1.2e-3).floor() as i64);
        rows.sort_by_key(cell);
        println!("  bed bodies ordered by 1.2 mm cells (ERODEM_BENCH_SORT_BED=1)");
    }
    let b = &mut run.world.bodies;
    for (i, v) in rows.iter().enumerate() {
        b.position[i] = vec3(v[0], v[1], v[2]);
        b.orientation[i] = Quat::new_unchecked(nalgebra::Quaternion::new(v[6], v[3], v[4], v[5]));
        b.velocity[i] = vec3(v[7], v[8], v[9]);
        b.omega_body[i] = vec3(v[10], v[11], v[12]);
    }
    run.world.contacts.invalidate_lists();
    // A settled bed overlaps by design: the forces are computed before the overlap is reported.
    let _ = run.pipeline.prime(&mut run.world, &run.params, run.fluid.as_mut());
}

fn phase(name: &str) -> bool {
    env_list("ERODEM_BENCH_PHASES", "loading,settled").iter().any(|d| d == name)
}

fn only(deck: &str) -> bool {
    env_list("ERODEM_BENCH_ONLY", "8000,32000,dilute,dilute-inject").iter().any(|d| d == deck)
}

/// Starting points of the dilute deck: centre [m] and unit tangent of the pipe's centreline there.
struct ElbowLattice {
    points: Vec<(Vec3, Vec3)>,
    spacing: f64,
}

/// `n` points of a cubic lattice through the elbow (docs/elbow-case.md: inlet leg along +x to
/// x = 0, bend about (0, 0, R), outlet leg along +z from z = R), within `r_max` of the
/// centreline, at least `rb` + 5 mm from the inlet and 45 mm + `rb` from the outlet (no clump
/// leaves in the deck's 10 ms at 4 m/s), ordered along the centreline; the spacing is the largest
/// (1 % steps down from 6 mm) that gives `n` points.
fn elbow_lattice(n: usize, r_max: f64, rb: f64) -> ElbowLattice {
    let (r_bend, leg) = (0.136, 0.51);
    // Distance to the centreline, arc length along it and the tangent, for a point in the pipe.
    let locate = |p: Vec3| -> (f64, f64, Vec3) {
        if p.x <= 0.0 {
            ((p.y * p.y + p.z * p.z).sqrt(), p.x + leg, Vec3::x())
        } else if p.z <= r_bend {
            let theta = p.x.atan2(r_bend - p.z);
            let rho = (p.x * p.x + (r_bend - p.z) * (r_bend - p.z)).sqrt();
            (((rho - r_bend).powi(2) + p.y * p.y).sqrt(), leg + r_bend * theta, vec3(theta.cos(), 0.0, theta.sin()))
        } else {
            (((p.x - r_bend).powi(2) + p.y * p.y).sqrt(), leg + r_bend * std::f64::consts::FRAC_PI_2 + p.z - r_bend, Vec3::z())
        }
    };
    let mut spacing = 6e-3;
    loop {
        let mut pts: Vec<(f64, usize, Vec3, Vec3)> = Vec::new();
        let (nx, ny, nz) = ((0.68 / spacing) as i64, (0.04 / spacing) as i64, (0.68 / spacing) as i64);
        for k in 0..=nz {
            for j in -ny..=ny {
                for i in 0..=nx {
                    let p = vec3(-leg + rb + 5e-3 + i as f64 * spacing, j as f64 * spacing, -0.017 + (k as f64 + 0.5) * spacing);
                    if p.z > r_bend + leg - 0.045 - rb || p.x > r_bend + 0.017 {
                        continue;
                    }
                    let (d, s, t) = locate(p);
                    if d <= r_max {
                        pts.push((s, pts.len(), p, t));
                    }
                }
            }
        }
        if pts.len() >= n {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            // Every other point of the surplus dropped along the whole length, not at one end.
            let keep: Vec<(Vec3, Vec3)> = (0..n).map(|k| pts[k * pts.len() / n]).map(|(_, _, p, t)| (p, t)).collect();
            return ElbowLattice { points: keep, spacing };
        }
        spacing *= 0.99;
    }
}

/// The dilute deck; with `inject`, the paper's feed at the inlet, timed with incremental list
/// updates and with full rebuilds at every change.
fn dilute(steps: usize, inject: bool) {
    let Some(case) = common::elbow_mesh("coarse") else { return };
    let mesh = Mesh::read(case.path()).unwrap();
    // Skin 0.3 d: at 4 m/s and 1e-6 s the default 0.1 d rebuilds every 12 steps, 0.3 d every
    // 37 (the same trajectories; tests/dem_clump_shortcuts.rs).
    let mut text = DECK.replace("shape sphere;", "shape cylinder; aspectRatio 2;") + "\noutlets (outlet);\nneighbourSkin 3e-4;";
    if inject {
        text += "\ninjection { patch inlet; massFlowRate 0.2; velocity (4 0 0); seed 1; }";
    }
    let t_build = Instant::now();
    let mut base = build_world_from_mesh(mesh, &config(&text)).unwrap();
    println!("dilute: clump template and world built in {:.1} s", t_build.elapsed().as_secs_f64());
    let rb = base.world.templates[0].clump.bounding_radius;
    let mut rng = common::XorShift(0x9E3779B97F4A7C15);
    let lattice = elbow_lattice(13_000, 17e-3 - rb - 0.2e-3, rb);
    for &(x, t) in &lattice.points {
        let q = Quat::from_scaled_axis(vec3(rng.signed(), rng.signed(), rng.signed()) * std::f64::consts::PI);
        let v = t * 4.0 + vec3(rng.signed(), rng.signed(), rng.signed()) * 0.3;
        base.world.add_body(BodyInit { template: 0, position: x, orientation: q, velocity: v, angular_velocity: vec3(rng.signed(), rng.signed(), rng.signed()) * 50.0 }).unwrap();
    }
    let placed = lattice.points.len();
    base.pipeline.prime(&mut base.world, &base.params, base.fluid.as_mut()).unwrap();
    println!(
        "dilute: {placed} clumps of 143 spheres on a {:.2} mm cubic lattice through the whole elbow (inlet leg, bend, outlet leg), {:.2} % solids by volume",
        lattice.spacing * 1e3,
        placed as f64 * base.world.templates[0].clump.mass_properties.volume / 1.12004e-3 * 100.0
    );
    let spheres = base.world.templates[0].clump.radii.len();
    let modes: &[bool] = if inject { &[false, true] } else { &[false] };
    for threads in threads() {
        for &full in modes {
            pool(threads).install(|| {
                let mut run = build_world_from_mesh(Mesh::read(case.path()).unwrap(), &config(&text)).unwrap();
                run.world.bodies = base.world.bodies.clone();
                run.world.cell = base.world.cell.clone();
                run.world.wall_touch = base.world.wall_touch.clone();
                run.world.contacts.set_full_rebuilds(full);
                run.pipeline.prime(&mut run.world, &run.params, run.fluid.as_mut()).unwrap();
                let label = match (inject, full) {
                    (false, _) => "dilute Ar=2 clumps",
                    (true, false) => "dilute Ar=2 clumps + 0.2 kg/s, lists updated",
                    (true, true) => "dilute Ar=2 clumps + 0.2 kg/s, lists rebuilt at every change",
                };
                time_steps(label, &mut run, steps, threads, spheres);
                if inject {
                    println!("{label}: {} injected; state checksum {:016x}", run.world.stats.injected, checksum(&run));
                }
            });
        }
    }
}

fn main() {
    let s = scale();
    let steps = |n: f64| ((n * s).round() as usize).max(10);
    let settle_max: usize = std::env::var("ERODEM_BENCH_SETTLE_MAX").ok().and_then(|v| v.parse().ok()).unwrap_or(400_000);
    println!("erodem DEM engine benchmark (ERODEM_BENCH_SCALE = {s}, settling cap {settle_max} steps); figures per core = wall-clock rate / threads");
    if only("8000") {
        dense("dense 8,000", [20, 20, 20], [24.0, 24.0, 24.0], steps(20_000.0), steps(20_000.0), settle_max);
    }
    if only("32000") {
        dense("dense 32,000", [40, 40, 20], [48.0, 48.0, 30.0], steps(20_000.0), steps(20_000.0), settle_max);
    }
    if only("dilute") {
        dilute(steps(10_000.0), false);
    }
    if only("dilute-inject") {
        dilute(steps(10_000.0), true);
    }
}
