//! Domain decomposition, the particle side (`erodem::dem::partition`), in one process: one
//! serial world against N = 2 and N = 3 worlds that each own the bodies of their slab of cells
//! and exchange migrants and ghosts through byte buffers after every step. The partitioned run
//! must be the serial run: at every step every body is owned by exactly one rank, with the
//! serial state; the collision counts and the wall erosion and energies summed over the ranks
//! are the serial ones. And a short or corrupt buffer is an error naming what was wrong.

use std::collections::BTreeMap;
use std::path::Path;

use erodem::dem::partition::{wire, ExchangeReport, Partition, PartitionError};
use erodem::dem::{build_world_from_mesh, DemConfig, DemRun};
use erodem::foam::parse_dictionary;
use erodem::math::{vec3, Quat, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;

/// Cells: 8 × 4 × 3 of 2 mm in a 16 × 8 × 6 mm wall box. N = 2 splits at x = 0, N = 3 at
/// x = -2 and 2 mm (cell faces).
const CELLS: [usize; 3] = [8, 4, 3];

/// Ar 2 cylinders (d = 1 mm, 8 spheres) under gravity: settling onto the floor and resting on it,
/// four clumps lying across the cuts (x = 0, x = ±2 mm); at z = 2.2 mm three head-on pairs
/// across the cuts at 1.5 m/s each; at z = 4.6 mm a layer of 18 flying at up to 3 m/s into
/// each other and the walls, several across the cuts; two sliding on the floor across the cuts.
fn case_text() -> String {
    let mut bodies = String::new();
    // The clump's spheres reach 0.5065 mm from its axis: 3.5 µm above the floor, settling
    // onto it at 2 cm/s.
    let z0 = 0.51e-3;
    for (x, y, axis) in [(0.0, -2.5e-3, "1 0 0"), (2e-3, 0.0, "1 0 0"), (-2e-3, 2.5e-3, "1 0 0"), (-5e-3, 0.0, "0 1 0")] {
        bodies.push_str(&format!("  {{ position ({x} {y} {z0}); velocity (0 0 -0.02); axis ({axis}); }}\n"));
    }
    // Two sliding along the floor at 0.5 m/s across the cuts x = 0 and x = 2 mm, with their
    // wall contacts.
    for (x, y) in [(-0.8e-3, 1.2e-3), (1.4e-3, -1.4e-3)] {
        bodies.push_str(&format!("  {{ position ({x} {y} {z0}); velocity (0.5 0 -0.02); axis (1 0 0); }}\n"));
    }
    for (xc, y) in [(0.0, 0.0), (2e-3, 2.5e-3), (-2e-3, -2.5e-3)] {
        for (dx, v) in [(-0.9e-3, 1.5), (0.9e-3, -1.5)] {
            bodies.push_str(&format!("  {{ position ({} {y} 2.2e-3); velocity ({v} 0 0); axis (0 1 0); }}\n", xc + dx));
        }
    }
    // A fixed pseudo-random sequence (LCG) for the flying layer.
    let mut s: u64 = 12345;
    let mut rnd = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for x in [-6e-3, -3.6e-3, -1.2e-3, 1.2e-3, 3.6e-3, 6e-3] {
        for y in [-2.5e-3, 0.0, 2.5e-3] {
            let (vx, vy, vz) = (3.0 * rnd(), rnd(), rnd());
            let (ax, ay, az) = (rnd(), rnd(), rnd());
            bodies.push_str(&format!("  {{ position ({x} {y} 4.6e-3); velocity ({vx} {vy} {vz}); angularVelocity (0 0 {}); axis ({ax} {ay} {az}); }}\n", 300.0 * rnd()));
        }
    }
    format!(
        "timeStep 1e-6; endTime 1; gravity (0 0 -9.81);
particles {{ shape cylinder; diameter 1e-3; aspectRatio 2; clumpSpheres 8; density 3000; }}
initialParticles (
{bodies});
"
    )
}

fn build() -> DemRun {
    let dict = parse_dictionary(case_text().as_bytes(), Path::new("demProperties")).expect("dictionary");
    let config = DemConfig::from_dictionary(&dict).expect("config");
    let mesh = Mesh::new(box_mesh(vec3(-8e-3, -4e-3, 0.0), vec3(8e-3, 4e-3, 6e-3), CELLS, "wall")).expect("mesh");
    build_world_from_mesh(mesh, &config).expect("world")
}

/// Slabs of cell columns along x: column i goes to rank i n / 8.
fn slab_ranks(n: u32) -> Vec<u32> {
    let [nx, ny, nz] = CELLS;
    (0..nx * ny * nz).map(|c| ((c % nx) as u32 * n) / nx as u32).collect()
}

/// Cells dealt to ranks in a scattered pattern (neighbouring cells mostly of other ranks):
/// every cell crossing is a migration.
fn scattered_ranks(n: u32) -> Vec<u32> {
    let [nx, ny, nz] = CELLS;
    (0..nx * ny * nz).map(|c| ((c * 7 + c / 5) % n as usize) as u32).collect()
}

/// The partitioned worlds: each built from the whole case (so the primed forces are the
/// serial ones), then reduced to its own bodies.
fn partitioned(n: u32) -> (Vec<DemRun>, Vec<Partition>) {
    partitioned_by(n, slab_ranks(n))
}

fn partitioned_by(n: u32, cell_rank: Vec<u32>) -> (Vec<DemRun>, Vec<Partition>) {
    let mut runs: Vec<DemRun> = (0..n).map(|_| build()).collect();
    let mut parts = Vec::new();
    for (k, run) in runs.iter_mut().enumerate() {
        let rb = run.world.templates.iter().map(|t| t.clump.bounding_radius).fold(0.0, f64::max);
        let p = Partition::new(&run.mesh, cell_rank.clone(), k as u32, n, rb, run.world.contacts.skin()).expect("partition");
        p.adopt(&mut run.world, &mut run.pipeline);
        parts.push(p);
    }
    (runs, parts)
}

/// One all-to-all exchange: rank r's `send[k]` is rank k's `recv[r]`.
fn exchange(runs: &mut [DemRun], parts: &mut [Partition]) -> Result<Vec<ExchangeReport>, PartitionError> {
    let mut sends = Vec::new();
    for (run, p) in runs.iter_mut().zip(parts.iter_mut()) {
        sends.push(p.pack(&mut run.world, &run.params)?);
    }
    let mut reports = Vec::new();
    for (k, (run, p)) in runs.iter_mut().zip(parts.iter_mut()).enumerate() {
        let recv: Vec<&[u8]> = sends.iter().map(|s| &s[k][..]).collect();
        reports.push(p.unpack(&mut run.world, &mut run.pipeline, &recv)?);
    }
    Ok(reports)
}

/// The state of one body: position, orientation, velocity, body-frame angular velocity.
type State = (Vec3, Quat, Vec3, Vec3);

fn states(run: &DemRun, owned_only: bool) -> BTreeMap<u64, State> {
    let (w, b) = (&run.world, &run.world.bodies);
    (0..b.len()).filter(|&i| !(owned_only && w.is_ghost(i))).map(|i| (b.ids[i], (b.position[i], b.orientation[i], b.velocity[i], b.omega_body[i]))).collect()
}

/// Largest differences (position m, orientation, velocity m/s, angular velocity rad/s).
#[derive(Debug, Default, Clone, Copy)]
struct Deviation {
    x: f64,
    q: f64,
    v: f64,
    w: f64,
}

/// Runs serial and partitioned side by side for `steps` steps and checks the ownership and
/// the states at every step; returns the largest deviations and the exchange totals.
fn compare(n: u32, cell_rank: Vec<u32>, steps: usize) -> (Deviation, ExchangeReport, DemRun, Vec<DemRun>) {
    let mut serial = build();
    let (mut runs, mut parts) = partitioned_by(n, cell_rank);
    let mut dev = Deviation::default();
    let mut total = ExchangeReport::default();
    // The first exchange (before the first step) makes the ghosts.
    for step in 0..=steps {
        if step > 0 {
            serial.step().expect("serial step");
            for r in runs.iter_mut() {
                r.step().expect("partitioned step");
            }
        }
        for rep in exchange(&mut runs, &mut parts).expect("exchange") {
            total.migrated_out += rep.migrated_out;
            total.migrated_in += rep.migrated_in;
            total.ghosts += rep.ghosts;
            total.ghosts_added += rep.ghosts_added;
            total.ghosts_dropped += rep.ghosts_dropped;
            total.histories_moved += rep.histories_moved;
        }
        // Every body owned by exactly one rank, the ids those of the serial run.
        let reference = states(&serial, false);
        let mut owned: BTreeMap<u64, (usize, State)> = BTreeMap::new();
        for (k, r) in runs.iter().enumerate() {
            let ids = &r.world.bodies.ids;
            assert!(ids.windows(2).all(|w| w[0] < w[1]), "step {step}: rank {k}'s ids are not unique and ascending");
            for (id, s) in states(r, true) {
                if let Some((other, _)) = owned.insert(id, (k, s)) {
                    panic!("step {step}: particle {id} is owned by ranks {other} and {k}");
                }
            }
            // Owned by the rank of its cell.
            for i in 0..r.world.bodies.len() {
                if !r.world.is_ghost(i) {
                    assert_eq!(parts[k].owner_of_cell(r.world.cell[i]), Some(k as u32), "step {step}: rank {k} owns particle {} of cell {}", ids[i], r.world.cell[i]);
                }
            }
        }
        assert_eq!(owned.keys().collect::<Vec<_>>(), reference.keys().collect::<Vec<_>>(), "step {step}: owned ids against the serial ones");
        for (id, (_, (x, q, v, w))) in &owned {
            let (xs, qs, vs, ws) = reference[id];
            dev.x = dev.x.max((x - xs).norm());
            dev.q = dev.q.max((q.coords - qs.coords).norm());
            dev.v = dev.v.max((v - vs).norm());
            dev.w = dev.w.max((w - ws).norm());
        }
        // A ghost holds its owner's state.
        for (k, r) in runs.iter().enumerate() {
            for (id, s) in states(r, false) {
                if let Some(&(owner, o)) = owned.get(&id).filter(|(owner, _)| *owner != k) {
                    assert!(s == o, "step {step}: rank {k}'s ghost of particle {id} differs from rank {owner}'s body");
                }
            }
        }
    }
    (dev, total, serial, runs)
}

/// The sums over ranks of the counters and erosion totals against the serial ones.
fn check_sums(n: u32, serial: &DemRun, runs: &[DemRun]) {
    let s = &serial.world.stats;
    let sum = |f: &dyn Fn(&DemRun) -> u64| runs.iter().map(f).sum::<u64>();
    let pp = sum(&|r| r.world.stats.particle_particle_collisions);
    let pw = sum(&|r| r.world.stats.particle_wall_collisions);
    println!("N = {n}: particle-particle collisions {pp} (serial {}), particle-wall {pw} (serial {})", s.particle_particle_collisions, s.particle_wall_collisions);
    assert_eq!(pp, s.particle_particle_collisions, "N = {n}: particle-particle collisions summed over ranks");
    assert_eq!(pw, s.particle_wall_collisions, "N = {n}: particle-wall collisions summed over ranks");
    assert_eq!(sum(&|r| r.world.stats.particles as u64), s.particles as u64, "N = {n}: particles");
    assert_eq!(sum(&|r| r.world.stats.fine_body_steps), s.fine_body_steps, "N = {n}: body steps");
    assert_eq!(sum(&|r| r.world.stats.particle_contacts_now as u64), s.particle_contacts_now as u64, "N = {n}: sub-sphere pair contacts now");
    assert_eq!(sum(&|r| r.world.stats.wall_contacts_now as u64), s.wall_contacts_now as u64, "N = {n}: wall contacts now");
    // Per wall face, the sum of the ranks' totals: each contact is recorded by one rank (the
    // owner of its body) with the serial values, so the sums agree to the rounding of adding
    // the same terms grouped by rank: 1e-12 relative to the largest face total.
    let e = &serial.world.erosion;
    type Field = fn(&erodem::erosion::WallErosion) -> &Vec<f64>;
    let fields: [(&str, Field); 4] = [
        ("archard_volume", |e| &e.archard_volume),
        ("impact_volume", |e| &e.impact_volume),
        ("normal_energy", |e| &e.normal_energy),
        ("tangential_energy", |e| &e.tangential_energy),
    ];
    for (name, get) in fields {
        let reference = get(e);
        let scale = reference.iter().cloned().fold(0.0, f64::max);
        let mut worst = 0.0f64;
        for f in 0..reference.len() {
            let total: f64 = runs.iter().map(|r| get(&r.world.erosion)[f]).sum();
            worst = worst.max((total - reference[f]).abs());
        }
        println!("N = {n}: {name}: largest face total {scale:.6e}, largest difference of the rank sum {worst:.3e}");
        assert!(worst <= 1e-12 * scale, "N = {n}: {name} differs by {worst:e} (largest {scale:e})");
        if name == "normal_energy" {
            assert!(scale > 0.0, "the run has wall contacts");
        }
    }
    for f in 0..e.impacts.len() {
        assert_eq!(runs.iter().map(|r| r.world.erosion.impacts[f]).sum::<u64>(), e.impacts[f], "N = {n}: impacts on face {f}");
    }
}

/// Tolerances of the states: each owned body's force is the same terms as the serial one's
/// (gravity, then its touching pairs in ascending pair order, index order being id order on
/// every rank, then its walls), so equal bits are expected; the tolerance allows for summation
/// in another order (a few ulps of the largest contact force per step, 1e-13 m over the run for
/// a 1 mm body, far below any physical effect) should the contact scatter change.
const TOL_X: f64 = 1e-13;
const TOL_Q: f64 = 1e-12;
const TOL_V: f64 = 1e-9;
const TOL_W: f64 = 1e-6;

fn partitioned_equals_serial(n: u32, scattered: bool) {
    let steps = 2000;
    let cell_rank = if scattered { scattered_ranks(n) } else { slab_ranks(n) };
    let (dev, total, serial, runs) = compare(n, cell_rank, steps);
    let label = if scattered { " (scattered cells)" } else { "" };
    println!(
        "N = {n}{label}, {steps} steps: largest deviation |dx| {:.3e} m, |dq| {:.3e}, |dv| {:.3e} m/s, |dw| {:.3e} rad/s; {} migrations carrying {} contact histories, {} ghosts added, {} dropped, {} ghost-steps",
        dev.x, dev.q, dev.v, dev.w, total.migrated_in, total.histories_moved, total.ghosts_added, total.ghosts_dropped, total.ghosts
    );
    assert!(dev.x <= TOL_X && dev.q <= TOL_Q && dev.v <= TOL_V && dev.w <= TOL_W, "N = {n}: {dev:?}");
    assert_eq!(total.migrated_in, total.migrated_out, "every migrant arrives");
    // The run exercised what it checks: bodies crossed the cuts, ghosts came and went, and
    // there were collisions.
    assert!(total.migrated_in >= 4 && total.histories_moved >= 1, "N = {n}: {total:?}");
    // (Scattered cells put every rank in reach of every cell: ghosts are never dropped there.)
    assert!(total.ghosts_added >= 4 && (scattered || total.ghosts_dropped >= 1), "N = {n}: {total:?}");
    assert!(serial.world.stats.particle_particle_collisions >= 4, "{} collisions", serial.world.stats.particle_particle_collisions);
    check_sums(n, &serial, &runs);
}

#[test]
fn two_slabs_equal_serial() {
    partitioned_equals_serial(2, false);
}

#[test]
fn three_slabs_equal_serial() {
    partitioned_equals_serial(3, false);
}

/// Cells dealt out scattered among three ranks: most cell crossings change the owner.
#[test]
fn three_scattered_partitions_equal_serial() {
    partitioned_equals_serial(3, true);
}

/// Every truncation and every single-byte change of a real buffer (a migrant with contact
/// histories, and ghosts) is an error, not a panic; a few name their cause.
#[test]
fn corrupt_buffers_are_errors() {
    let (mut runs, mut parts) = partitioned(2);
    exchange(&mut runs, &mut parts).expect("first exchange");
    // Step until a rank sends a migrant with contact histories (the slider crossing x = 0).
    let mut buf = None;
    for _ in 0..2000 {
        for r in runs.iter_mut() {
            r.step().expect("step");
        }
        let sends: Vec<Vec<Vec<u8>>> = runs.iter_mut().zip(parts.iter_mut()).map(|(r, p)| p.pack(&mut r.world, &r.params).expect("pack")).collect();
        for k in 0..2 {
            let m = wire::decode(&sends[k][1 - k]).expect("a buffer just written decodes");
            if m.records.iter().any(|r| r.kind == wire::RecordKind::Migrant && !(r.pairs.is_empty() && r.walls.is_empty())) && m.records.len() > 1 {
                buf = Some((k, sends[k][1 - k].clone()));
            }
        }
        for (k, (run, p)) in runs.iter_mut().zip(parts.iter_mut()).enumerate() {
            let recv: Vec<&[u8]> = sends.iter().map(|s| &s[k][..]).collect();
            p.unpack(&mut run.world, &mut run.pipeline, &recv).expect("unpack");
        }
        if buf.is_some() {
            break;
        }
    }
    let (from, good) = buf.expect("a migrant with contact histories within 2000 steps");
    println!("buffer from rank {from}: {} bytes", good.len());
    // Decoding and encoding again gives the same bytes.
    let m = wire::decode(&good).expect("decodes");
    assert_eq!(wire::encode(m.from, m.to, &m.records), good, "round trip");
    let every_cut_and_byte_is_an_error = |good: &[u8]| {
        for len in 0..good.len() {
            assert!(wire::decode(&good[..len]).is_err(), "a buffer cut to {len} of {} bytes decoded", good.len());
        }
        for k in 0..good.len() {
            let mut b = good.to_vec();
            b[k] ^= 0x5a;
            assert!(wire::decode(&b).is_err(), "byte {k} changed and the buffer decoded");
        }
    };
    every_cut_and_byte_is_an_error(&good);
    // A migrant with held cell weights (`weightUpdate fluidStep`): round trip, every cut and
    // byte change an error; held weights in a ghost, or cells not ascending, are refused.
    let mut held = m.clone();
    let k = held.records.iter().position(|r| r.kind == wire::RecordKind::Migrant).expect("a migrant");
    let hw = |cell: u32, weight: f64| wire::HeldWeight { cell, weight, velocity: erodem::math::Vec3::new(0.5, -0.25, 1e-3 * cell as f64) };
    held.records[k].held.weights = Some(vec![hw(3, 0.25), hw(4, 0.5), hw(17, 0.25)]);
    // And its held fluid record (`forceUpdate fluidStep`).
    let v = |a: f64| erodem::math::Vec3::new(a, -2.0 * a, 0.5 * a);
    let exchange = erodem::coupling::source::BodyExchange { volume: 1.5e-9, drag_coefficient: 2e-5, velocity: v(0.3), fluid_velocity: v(0.4), other_force: v(1e-7) };
    held.records[k].held.fluid = Some(erodem::dem::BodyRecord::held(held.records[k].id, 17, v(1e-6), 7e-7, 1.1e-6, v(9e-7), exchange));
    let with_held = wire::encode(held.from, held.to, &held.records);
    assert_eq!(wire::decode(&with_held).expect("decodes"), held, "round trip of held weights and fluid record");
    assert_eq!(with_held.len(), good.len() + 4 + 3 * 36 + 156, "a count and 36 bytes per held cell, 156 bytes of held fluid record");
    every_cut_and_byte_is_an_error(&with_held);
    let refused = |records: &[wire::BodyRecord]| wire::decode(&wire::encode(held.from, held.to, records)).unwrap_err().to_string();
    let mut descending = held.records.clone();
    descending[k].held.weights = Some(vec![hw(4, 0.5), hw(3, 0.5)]);
    assert!(refused(&descending).contains("held weight cells = 3 after 4"), "{}", refused(&descending));
    if let Some(g) = held.records.iter().position(|r| r.kind == wire::RecordKind::Ghost) {
        // Written as a ghost the held state is left out; a ghost whose held byte is set is refused.
        let mut ghost = held.records.clone();
        ghost[g].held.weights = Some(vec![hw(1, 1.0)]);
        let mut b = wire::encode(held.from, held.to, &ghost);
        assert_eq!(wire::decode(&b).unwrap().records[g].held, wire::Held::default(), "a ghost carries no held state");
        assert_eq!(wire::decode(&b).unwrap().records[k].held, held.records[k].held, "the migrant's held state");
        let at = 24 + held.records[..g].iter().map(|r| wire::encode(0, 0, std::slice::from_ref(r)).len() - 32).sum::<usize>() + 3;
        b[at] = 1;
        let n = b.len() - 8;
        let sum = wire::checksum(&b[..n]);
        b[n..].copy_from_slice(&sum.to_le_bytes());
        let e = wire::decode(&b).unwrap_err().to_string();
        assert!(e.contains("held = 1"), "{e}");
        println!("a ghost with the held byte set: {e}");
    }
    let msg = |b: &[u8]| wire::decode(b).unwrap_err().to_string();
    let m = msg(&good[..good.len() - 3]);
    assert!(m.contains("payload bytes"), "{m}");
    let mut b = good.clone();
    b[0] = b'X';
    assert!(msg(&b).contains("magic"), "{}", msg(&b));
    let mut b = good.clone();
    b[4] = 9;
    assert!(msg(&b).contains("version 9"), "{}", msg(&b));
    let mut b = good.clone();
    let last = b.len() - 1;
    b[last - 20] ^= 1;
    assert!(msg(&b).contains("checksum"), "{}", msg(&b));
    // A bad field with a valid checksum: the first record's kind.
    let mut b = good[..good.len() - 8].to_vec();
    b[24] = 7;
    let sum = wire::checksum(&b);
    b.extend_from_slice(&sum.to_le_bytes());
    let m = msg(&b);
    assert!(m.contains("record 0: kind = 7"), "{m}");
    // Through the partition: the error names the slot, and an unpack without a pack is refused.
    let run = &mut runs[1 - from];
    let p = &mut parts[1 - from];
    let _ = p.pack(&mut run.world, &run.params).expect("pack");
    let own = wire::encode(1 - from as u32, 1 - from as u32, &[]);
    let mut recv: Vec<&[u8]> = vec![&own[..], &good[..10]];
    if from == 0 {
        recv.swap(0, 1);
    }
    let e = p.unpack(&mut run.world, &mut run.pipeline, &recv).unwrap_err().to_string();
    assert!(e.contains(&format!("from rank {from}")) && e.contains("shorter than"), "{e}");
}

/// Bad set-up and a body too fast for the ghost rule are errors that say what to change.
#[test]
fn bad_partitions_and_fast_bodies_are_errors() {
    let mut run = build();
    let skin = run.world.contacts.skin();
    let cells = slab_ranks(2).len();
    let e = Partition::new(&run.mesh, vec![0; cells - 1], 0, 2, 1e-3, skin).unwrap_err().to_string();
    assert!(e.contains(&format!("{} cell ranks for a mesh of {cells} cells", cells - 1)), "{e}");
    let e = Partition::new(&run.mesh, vec![3; cells], 0, 2, 1e-3, skin).unwrap_err().to_string();
    assert!(e.contains("cell 0 has rank 3, but there are 2 ranks"), "{e}");
    let e = Partition::new(&run.mesh, slab_ranks(2), 2, 2, 1e-3, skin).unwrap_err().to_string();
    assert!(e.contains("rank 2 of 2"), "{e}");
    // Made for smaller bodies than the world's.
    let mut p = Partition::new(&run.mesh, slab_ranks(2), 0, 2, 1e-4, skin).expect("partition");
    let e = p.pack(&mut run.world, &run.params).unwrap_err().to_string();
    assert!(e.contains("bounding radius"), "{e}");
    // A body that would drift more than skin/2 in one step.
    let rb = run.world.templates[0].clump.bounding_radius;
    let mut p = Partition::new(&run.mesh, slab_ranks(2), 0, 2, rb, skin).expect("partition");
    p.adopt(&mut run.world, &mut run.pipeline);
    run.world.bodies.velocity[0].x = skin / run.params.dt;
    let e = p.pack(&mut run.world, &run.params).unwrap_err().to_string();
    assert!(e.contains(&format!("particle {} will drift", run.world.bodies.ids[0])) && e.contains("skin/2"), "{e}");
    // Buffers for another number of ranks, and an unpack without a pack.
    let own = wire::encode(0, 0, &[]);
    let e = p.unpack(&mut run.world, &mut run.pipeline, &[&own[..]]).unwrap_err().to_string();
    assert!(e.contains("without a pack") || e.contains("1 received buffers for 2 ranks"), "{e}");
    let mut q = Partition::new(&run.mesh, slab_ranks(2), 0, 2, rb, skin).expect("partition");
    let e = q.unpack(&mut run.world, &mut run.pipeline, &[&own[..], &own[..]]).unwrap_err().to_string();
    assert!(e.contains("without a pack"), "{e}");
}

/// Skipping the exchange after a step is an error: a ghost is exact for one step only.
#[test]
fn a_skipped_exchange_is_an_error() {
    let (mut runs, mut parts) = partitioned(2);
    exchange(&mut runs, &mut parts).expect("first exchange");
    for r in runs.iter_mut() {
        r.step().expect("step");
    }
    exchange(&mut runs, &mut parts).expect("exchange after one step");
    for _ in 0..2 {
        runs[0].step().expect("step");
    }
    let r = &mut runs[0];
    let e = parts[0].pack(&mut r.world, &r.params).unwrap_err().to_string();
    assert!(e.contains("2 steps since the last exchange"), "{e}");
}
