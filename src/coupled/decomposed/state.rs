//! The restart state of the decomposed mode (docs/parallel.md, "Restart"): at a write time
//! rank 0 gathers every rank's bodies (with their contact histories), outflow centres, next
//! id and the injecting rank's injector into the serial engine's state file; a restart reads
//! that file on every rank and keeps each rank's share.

use std::collections::BTreeMap;

use super::schedule::OutflowSchedule;
use crate::contact::{PairKey, WallKey, WallMemory};
use crate::dem::partition::BodyRecord;
use crate::dem::{DemWorld, GatheredState, InjectorState};
use crate::math::Vec3;

/// This rank's share of the state beyond its body records, as little-endian 8-byte words: per
/// owned body in id order (the order of its records) the centre at the last outflow check, then
/// the next id, then 1 and the injector's state (seed as 4 words, stream, word position high
/// and low, carry, injected, deferred) on the injecting rank, else 0.
pub(super) fn pack_extras(w: &DemWorld, schedule: &OutflowSchedule, injector: Option<InjectorState>) -> Vec<u8> {
    let mut v: Vec<u64> = Vec::new();
    let b = &w.bodies;
    for i in (0..b.len()).filter(|&i| !w.is_ghost(i)) {
        // Every owned body has one (schedule's module doc); its position otherwise.
        let c = schedule.centre_of(b.ids[i]).unwrap_or(b.position[i]);
        v.extend([c.x.to_bits(), c.y.to_bits(), c.z.to_bits()]);
    }
    v.push(b.next_id());
    match injector {
        Some(s) => {
            v.push(1);
            v.extend(s.seed.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))));
            v.extend([s.stream, (s.word_pos >> 64) as u64, s.word_pos as u64, s.carry.to_bits(), s.injected, s.deferred]);
        }
        None => v.push(0),
    }
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// One rank's extras ([`pack_extras`]) for `n` records.
pub(super) struct Extras {
    pub centres: Vec<Vec3>,
    pub next_id: u64,
    pub injector: Option<InjectorState>,
}

pub(super) fn unpack_extras(bytes: &[u8], n: usize) -> Result<Extras, String> {
    if bytes.len() % 8 != 0 {
        return Err(format!("{} bytes of restart extras, not whole words", bytes.len()));
    }
    let w: Vec<u64> = bytes.chunks_exact(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
    let short = || format!("{} words of restart extras for {n} bodies", w.len());
    if w.len() < 3 * n + 2 {
        return Err(short());
    }
    let centres = (0..n).map(|k| Vec3::new(f64::from_bits(w[3 * k]), f64::from_bits(w[3 * k + 1]), f64::from_bits(w[3 * k + 2]))).collect();
    let (next_id, tail) = (w[3 * n], &w[3 * n + 1..]);
    let injector = match tail {
        [0] => None,
        [1, s0, s1, s2, s3, stream, hi, lo, carry, injected, deferred] => {
            let mut seed = [0u8; 32];
            for (k, x) in [s0, s1, s2, s3].iter().enumerate() {
                seed[8 * k..8 * k + 8].copy_from_slice(&x.to_le_bytes());
            }
            Some(InjectorState { seed, stream: *stream, word_pos: (u128::from(*hi) << 64) | u128::from(*lo), carry: f64::from_bits(*carry), injected: *injected, deferred: *deferred })
        }
        _ => return Err(short()),
    };
    Ok(Extras { centres, next_id, injector })
}

/// Rank 0: the state of all bodies from every rank's records (owned bodies with their
/// histories, as migrants) and extras, with the combined statistics and erosion (`stats`).
pub(super) fn gather(
    w: &DemWorld,
    ranks: Vec<(Vec<BodyRecord>, Extras)>,
    stats: crate::dem::DemStatistics,
    erosion: crate::erosion::WallErosion,
    locate_due: bool,
) -> Result<GatheredState, String> {
    let mut all: Vec<(BodyRecord, Vec3)> = Vec::new();
    let mut next_id = 0;
    let mut injector = None;
    for (records, extras) in ranks {
        next_id = next_id.max(extras.next_id);
        injector = injector.or(extras.injector);
        all.extend(records.into_iter().zip(extras.centres));
    }
    all.sort_by_key(|(r, _)| r.id);
    if let Some(d) = all.windows(2).find(|p| p[0].0.id == p[1].0.id) {
        return Err(format!("particle {} is owned by two ranks", d[0].0.id));
    }
    let ids: Vec<u64> = all.iter().map(|(r, _)| r.id).collect();
    let index = |id: u64| ids.binary_search(&id).ok().map(|i| i as u32);
    let mut bodies = w.bodies.empty_like();
    bodies.set_next_id(next_id);
    let mut g = GatheredState {
        bodies: w.bodies.empty_like(),
        cell: Vec::new(),
        wall_touch: Vec::new(),
        bend_state: Vec::new(),
        pair_history: Vec::new(),
        wall_history: Vec::new(),
        stats,
        erosion,
        injector,
        locate_due,
        outflow_from: Vec::new(),
    };
    // A pair's history from the owner of its lower id (both owners hold the same one).
    let mut pairs: BTreeMap<PairKey, Vec3> = BTreeMap::new();
    let mut walls: Vec<(WallKey, WallMemory)> = Vec::new();
    for (k, (r, centre)) in all.iter().enumerate() {
        bodies.ids.push(r.id);
        bodies.template.push(r.template);
        bodies.position.push(r.position);
        bodies.orientation.push(r.orientation);
        bodies.velocity.push(r.velocity);
        bodies.omega_body.push(r.omega_body);
        bodies.force.push(r.force);
        bodies.torque.push(r.torque);
        g.cell.push(r.cell);
        g.wall_touch.push(r.wall_touch);
        g.bend_state.push(r.bend_state);
        g.outflow_from.push(*centre);
        for p in r.pairs.iter().filter(|p| p.id_lo == r.id) {
            let Some(hi) = index(p.id_hi) else { return Err(format!("particle {} has a contact history with particle {}, which no rank owns", r.id, p.id_hi)) };
            pairs.insert(PairKey { body_i: k as u32, body_j: hi, sphere_i: p.sphere_lo, sphere_j: p.sphere_hi }, p.displacement);
        }
        walls.extend(r.walls.iter().map(|h| (WallKey { body: k as u32, sphere: h.sphere, feature: h.feature }, h.memory)));
    }
    walls.sort_by(|a, b| a.0.cmp(&b.0));
    g.bodies = bodies;
    g.pair_history = pairs.into_iter().collect();
    g.wall_history = walls;
    Ok(g)
}

