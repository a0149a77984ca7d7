//! The statistics counters and erosion totals of one rank as a flat buffer of 8-byte
//! little-endian words, and their combination over the ranks on rank 0 for a write time.
//!
//! How each counter combines (docs/parallel.md, "Write times"):
//! - the same on every rank, rank 0's: `time`, `steps`, `initial` (every rank builds the
//!   world of all `initialParticles`);
//! - the injecting rank's (the one rank with an injector): `injected`, `injection_deferred`,
//!   `injected_at_rest`;
//! - the gathered body count: `particles`;
//! - summed (each body's events are counted by its owner): the collisions, the drag sums and
//!   samples, `particles_through_elbow`, `left_through_outlets`, `lost`, `non_finite`,
//!   `fine_body_steps`, `fine_body_time`, `coarse_body_steps`, `coarse_body_time`, `woken`, and
//!   the contacts of the last step `particle_contacts_now`, `wall_contacts_now` (a contact
//!   between bodies of two ranks counts on both);
//! - the largest over the ranks (each rank keeps its own lists and clock): `rebuilds`,
//!   `list_updates`, and each stage of the wall-clock split `seconds`;
//! - per wall face, summed in rank order: the erosion volumes, energies and impacts, and the
//!   untracked samples.
//!
//! `left_by_patch`: summed per outlet (each rank counts its own bodies that leave; a patch
//! appears once a body left through it, as in the serial run).

use crate::dem::DemStatistics;
use crate::erosion::WallErosion;

/// Words before the face arrays: 14 summed counters, the 2 largest and the face count, 4
/// summed floats, 8 stages of the time split.
const HEAD: usize = 29;

fn u(x: u64) -> f64 {
    f64::from_bits(x)
}

/// The words of `s` and `e` (see [`combine`] for their order).
fn words(s: &DemStatistics, e: &WallErosion) -> Vec<f64> {
    let t = &s.seconds;
    let mut v = vec![
        // 0..=13: summed counters (integers as their bits).
        u(s.particles_through_elbow),
        u(s.left_through_outlets),
        u(s.lost),
        u(s.non_finite),
        u(s.particle_particle_collisions),
        u(s.particle_wall_collisions),
        u(s.drag_samples),
        u(s.bend_drag_samples),
        u(s.particle_contacts_now as u64),
        u(s.wall_contacts_now as u64),
        u(s.fine_body_steps),
        u(s.coarse_body_steps),
        u(s.woken),
        u(e.untracked_samples),
        // 14, 15: the largest; 16: the wall face count (checked).
        u(s.rebuilds),
        u(s.list_updates),
        u(e.impacts.len() as u64),
        // 17..=20: summed floats.
        s.drag_sum,
        s.bend_drag_sum,
        s.fine_body_time,
        s.coarse_body_time,
    ];
    // 21..=28: the largest, per stage.
    v.extend([t.neighbour, t.particle_contacts, t.wall_contacts, t.integration, t.fluid, t.sphere_positions, t.bookkeeping, t.multi_rate]);
    v
}

/// One rank's buffer: the counters, then per wall face the Archard and impact volumes, the
/// normal and tangential energies and the impacts, then the injection counters (`injected`,
/// `injection_deferred`, `injected_at_rest`) and per name of `outlets` (the case's, in its
/// order) the bodies that left through it.
pub(super) fn pack(s: &DemStatistics, e: &WallErosion, outlets: &[String]) -> Vec<u8> {
    let mut v = words(s, e);
    debug_assert_eq!(v.len(), HEAD);
    for f in 0..e.impacts.len() {
        v.extend([e.archard_volume[f], e.impact_volume[f], e.normal_energy[f], e.tangential_energy[f], u(e.impacts[f])]);
    }
    v.extend([u(s.injected), u(s.injection_deferred), u(s.injected_at_rest)]);
    v.extend(outlets.iter().map(|name| u(s.left_by_patch.get(name).copied().unwrap_or(0))));
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Rank 0's statistics and erosion (`s0`, `e0`) with the counters of every rank's buffer
/// `recv[r]` combined as the module doc says; `particles` is the gathered body count,
/// `injector` the injecting rank (`None`: no injection, rank 0's counters), `outlets` the
/// case's outlet names ([`pack`]'s).
pub(super) fn combine(s0: &DemStatistics, e0: &WallErosion, recv: &[Vec<u8>], particles: usize, injector: Option<usize>, outlets: &[String]) -> Result<(DemStatistics, WallErosion), String> {
    let n_faces = e0.impacts.len();
    let tail = HEAD + 5 * n_faces;
    let want = 8 * (tail + 3 + outlets.len());
    let mut left = vec![0u64; outlets.len()];
    let mut s = s0.clone();
    let mut e = e0.clone();
    // Cleared, then every rank's added in rank order (rank 0's among them).
    let (mut sum_i, mut max_i, mut sum_f, mut max_t) = ([0u64; 14], [0u64; 2], [0.0f64; 4], [0.0f64; 8]);
    for v in [&mut e.archard_volume, &mut e.impact_volume, &mut e.normal_energy, &mut e.tangential_energy] {
        v.iter_mut().for_each(|x| *x = 0.0);
    }
    e.impacts.iter_mut().for_each(|x| *x = 0);
    for (r, bytes) in recv.iter().enumerate() {
        if bytes.len() != want {
            return Err(format!("rank {r} sent {} bytes of statistics and erosion totals, expected {want} ({n_faces} wall faces)", bytes.len()));
        }
        let w: Vec<f64> = bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
        if w[16].to_bits() != n_faces as u64 {
            return Err(format!("rank {r} has {} wall faces, rank 0 {n_faces}", w[16].to_bits()));
        }
        for (k, x) in sum_i.iter_mut().enumerate() {
            *x += w[k].to_bits();
        }
        for (k, x) in max_i.iter_mut().enumerate() {
            *x = (*x).max(w[14 + k].to_bits());
        }
        for (k, x) in sum_f.iter_mut().enumerate() {
            *x += w[17 + k];
        }
        for (k, x) in max_t.iter_mut().enumerate() {
            *x = x.max(w[21 + k]);
        }
        if r == injector.unwrap_or(0) {
            [s.injected, s.injection_deferred, s.injected_at_rest] = [w[tail].to_bits(), w[tail + 1].to_bits(), w[tail + 2].to_bits()];
        }
        for (k, x) in left.iter_mut().enumerate() {
            *x += w[tail + 3 + k].to_bits();
        }
        for (f, face) in w[HEAD..tail].chunks_exact(5).enumerate() {
            e.archard_volume[f] += face[0];
            e.impact_volume[f] += face[1];
            e.normal_energy[f] += face[2];
            e.tangential_energy[f] += face[3];
            e.impacts[f] += face[4].to_bits();
        }
    }
    s.particles = particles;
    s.left_by_patch.clear();
    for (name, &k) in outlets.iter().zip(&left) {
        if k > 0 {
            s.left_by_patch.insert(name.clone(), k);
        }
    }
    [
        s.particles_through_elbow,
        s.left_through_outlets,
        s.lost,
        s.non_finite,
        s.particle_particle_collisions,
        s.particle_wall_collisions,
        s.drag_samples,
        s.bend_drag_samples,
    ] = sum_i[..8].try_into().expect("8");
    s.particle_contacts_now = sum_i[8] as usize;
    s.wall_contacts_now = sum_i[9] as usize;
    [s.fine_body_steps, s.coarse_body_steps, s.woken, e.untracked_samples] = sum_i[10..14].try_into().expect("4");
    [s.rebuilds, s.list_updates] = max_i;
    [s.drag_sum, s.bend_drag_sum, s.fine_body_time, s.coarse_body_time] = sum_f;
    let t = &mut s.seconds;
    [t.neighbour, t.particle_contacts, t.wall_contacts, t.integration, t.fluid, t.sphere_positions, t.bookkeeping, t.multi_rate] = max_t;
    Ok((s, e))
}

/// After a restart from a state of all bodies (every rank read the same counters): this
/// rank's share, so that [`combine`] gives the read ones back. Rank 0 keeps the summed
/// counters, the erosion totals and `left_by_patch`, the others zero them; the injecting rank
/// (rank 0 without injection) keeps the injection counters, the others zero them. The
/// counters that are every rank's own (time, steps, the lists, the clock) are kept.
pub(super) fn keep_share(s: &mut DemStatistics, e: &mut WallErosion, rank: usize, injector: Option<usize>) {
    if rank != injector.unwrap_or(0) {
        (s.injected, s.injection_deferred, s.injected_at_rest) = (0, 0, 0);
    }
    if rank == 0 {
        return;
    }
    *s = DemStatistics {
        time: s.time,
        steps: s.steps,
        particles: s.particles,
        initial: s.initial,
        injected: s.injected,
        injection_deferred: s.injection_deferred,
        injected_at_rest: s.injected_at_rest,
        rebuilds: s.rebuilds,
        list_updates: s.list_updates,
        seconds: s.seconds.clone(),
        ..Default::default()
    };
    for v in [&mut e.archard_volume, &mut e.impact_volume, &mut e.normal_energy, &mut e.tangential_energy] {
        v.iter_mut().for_each(|x| *x = 0.0);
    }
    e.impacts.iter_mut().for_each(|x| *x = 0);
    e.untracked_samples = 0;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::erosion::{ArchardWear, FinnieErosion};

    fn rank(collisions: u64, rebuilds: u64, face: f64, seconds: f64) -> (DemStatistics, WallErosion) {
        let mut s = DemStatistics { time: 0.5, steps: 10, initial: 3, particle_particle_collisions: collisions, rebuilds, drag_sum: 2.0 * face, drag_samples: 4, ..Default::default() };
        s.seconds.fluid = seconds;
        let mut e = WallErosion::new(2, ArchardWear { wear_coefficient: 1e-8, hardness: 1e9 }, FinnieErosion { flow_stress: 1e9, cutting_fraction: 0.5 });
        e.archard_volume[1] = face;
        e.impacts[0] = collisions;
        (s, e)
    }

    #[test]
    fn counters_sum_lists_and_clocks_take_the_largest_and_faces_add_up() {
        let (s0, e0) = rank(1, 7, 0.25, 1.5);
        let (s1, e1) = rank(2, 9, 0.5, 0.5);
        let (mut s0, mut s1) = (s0, s1);
        let outlets = vec!["outlet".to_string(), "side".to_string()];
        s0.left_by_patch.insert("outlet".into(), 2);
        s1.left_by_patch.insert("outlet".into(), 3);
        (s1.injected, s1.injection_deferred, s1.injected_at_rest) = (11, 4, 1);
        let recv = [pack(&s0, &e0, &outlets), pack(&s1, &e1, &outlets)];
        let (s, e) = combine(&s0, &e0, &recv, 5, Some(1), &outlets).unwrap();
        assert_eq!((s.injected, s.injection_deferred, s.injected_at_rest), (11, 4, 1), "the injecting rank's");
        assert_eq!(s.left_by_patch.iter().map(|(k, v)| (k.as_str(), *v)).collect::<Vec<_>>(), vec![("outlet", 5)], "summed per outlet, an outlet nobody left through absent");
        // Exact: small integers and binary fractions.
        assert_eq!((s.time, s.steps, s.initial, s.particles), (0.5, 10, 3, 5), "rank 0's, and the gathered count");
        assert_eq!((s.particle_particle_collisions, s.drag_samples, s.drag_sum), (3, 8, 1.5), "summed");
        assert_eq!((s.rebuilds, s.seconds.fluid), (9, 1.5), "the largest");
        assert_eq!((e.archard_volume.clone(), e.impacts.clone()), (vec![0.0, 0.75], vec![3, 0]), "per face, summed");
        let e = combine(&s0, &e0, &[recv[0].clone(), recv[1][..16].to_vec()], 5, Some(1), &outlets).unwrap_err();
        assert!(e.contains("rank 1 sent 16 bytes") && e.contains("2 wall faces"), "{e}");
    }
}
