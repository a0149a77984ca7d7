//! Incremental neighbour-list updates (`ContactSystem`'s doc, docs/contacts.md "Skin and list
//! rebuilds"): bodies added, removed and renumbered between steps keep the other bodies' lists
//! instead of rebuilding all. The reference is the same sequence with a full rebuild at every
//! change (`ContactSystem::set_full_rebuilds`): forces, torques and wall events must be the same
//! bits at every step (forces come only from touching pairs, summed in ascending pair order),
//! and every pair of spheres that touches must be a candidate of the incremental lists (found
//! by a search over all pairs, independent of the grids).

mod contact_sim;
use contact_sim::*;
use erodem::math::{vec3, Vec3};
use erodem::contact::neighbour::wall_list_cut;
use erodem::contact::triangle::closest_point_on_triangle;
use erodem::mesh::WallTriangle;
use proptest::prelude::*;

const L: f64 = 6e-3;
const R: f64 = 5e-4;
const DT: f64 = 1e-6;

/// Floor z = 0 and four side walls of an open box L × L × 2L, normals inward.
fn walls() -> Vec<WallTriangle> {
    let mut w = floor(0.0, L, 0.0, L, 0.0, 0);
    let h = 2.0 * L;
    let quad = |a: Vec3, b: Vec3, c: Vec3, d: Vec3, face: u32| vec![tri(a, b, c, face), tri(a, c, d, face)];
    w.extend(quad(vec3(0.0, 0.0, 0.0), vec3(0.0, L, 0.0), vec3(0.0, L, h), vec3(0.0, 0.0, h), 1));
    w.extend(quad(vec3(L, 0.0, 0.0), vec3(L, 0.0, h), vec3(L, L, h), vec3(L, L, 0.0), 2));
    w.extend(quad(vec3(0.0, 0.0, 0.0), vec3(0.0, 0.0, h), vec3(L, 0.0, h), vec3(L, 0.0, 0.0), 3));
    w.extend(quad(vec3(0.0, L, 0.0), vec3(L, L, 0.0), vec3(L, L, h), vec3(0.0, L, h), 4));
    w
}

#[derive(Debug, Clone)]
enum Op {
    /// Steps of the dynamics.
    Steps(u16),
    /// Bodies appended at the end (the DEM engine's injection).
    Append(u8),
    /// Each body removed with probability 1/4 (the outflow), the rest compacted in order.
    Remove(u64),
    /// A random permutation.
    Permute(u64),
    /// Bodies put into slots between the others (the multi-rate engine's `attach_bodies`).
    Insert(u8, u64),
    /// The incremental system's state exported and imported (a restart; only right after steps).
    Restart,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => (1u16..150).prop_map(Op::Steps),
        2 => (1u8..6).prop_map(Op::Append),
        1 => any::<u64>().prop_map(Op::Remove),
        1 => any::<u64>().prop_map(Op::Permute),
        1 => (1u8..5, any::<u64>()).prop_map(|(m, s)| Op::Insert(m, s)),
        1 => Just(Op::Restart),
    ]
}

struct Lcg(u64);
impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A free spot in the box (no overlap with a body or a wall), and a velocity of up to 0.5 m/s per
/// component; mostly within two skins of a body, so that the new body's pairs matter.
fn free_spot(s: &Spheres, rng: &mut Lcg) -> Option<(Vec3, Vec3)> {
    for attempt in 0..100 {
        let x = if attempt % 4 != 3 && !s.x.is_empty() {
            let i = (rng.unit() * s.x.len() as f64) as usize % s.x.len();
            let d = vec3(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5).normalize();
            s.x[i] + d * (s.r[i] + R + 2e-4 * rng.unit())
        } else {
            vec3(R + (L - 2.0 * R) * rng.unit(), R + (L - 2.0 * R) * rng.unit(), R + 1.5 * L * rng.unit())
        };
        let inside = (0..2).all(|k| x[k] > R && x[k] < L - R) && x.z > R;
        if inside && s.x.iter().zip(&s.r).all(|(p, r)| (p - x).norm() > r + R + 1e-6) {
            let v = vec3(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
            return Some((x, v));
        }
    }
    None
}

fn pile(seed: u64) -> Spheres {
    let mut rng = Lcg(seed);
    let mut x = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..3 {
                x.push(vec3(0.9e-3 + 1.4e-3 * i as f64, 0.9e-3 + 1.4e-3 * j as f64, 0.6e-3 + 1.2e-3 * k as f64) + vec3(rng.unit(), rng.unit(), rng.unit()) * 1e-4);
            }
        }
    }
    let n = x.len();
    let t = table(ip(0.5, 0.6, 0.05), ip(0.5, 0.4, 0.05));
    let mut s = Spheres::new(x, vec![R; n], walls(), &t);
    s.gravity = vec3(0.0, 0.0, -9.81);
    for k in 0..n {
        s.v[k] = vec3(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5);
    }
    s
}

/// The rearrangement of `op` for `s` (the same for both runs): `new_index` and the added bodies.
fn rearrangement(op: &Op, s: &Spheres, rng: &mut Lcg) -> (Vec<Option<u32>>, Vec<(usize, Vec3, Vec3, f64)>) {
    let n = s.x.len();
    match *op {
        Op::Steps(_) | Op::Restart => unreachable!(),
        Op::Append(m) => {
            let mut probe = Spheres::new(s.x.clone(), s.r.clone(), Vec::new(), &table(ip(0.5, 0.6, 0.05), ip(0.5, 0.4, 0.05)));
            let mut added = Vec::new();
            for _ in 0..m {
                if let Some((x, v)) = free_spot(&probe, rng) {
                    added.push((n + added.len(), x, v, R));
                    probe.x.push(x);
                    probe.r.push(R);
                }
            }
            ((0..n as u32).map(Some).collect(), added)
        }
        Op::Remove(seed) => {
            let mut r = Lcg(seed);
            let mut next = 0;
            let map = (0..n)
                .map(|_| {
                    (r.unit() >= 0.25).then(|| {
                        next += 1;
                        next - 1
                    })
                })
                .collect();
            (map, Vec::new())
        }
        Op::Permute(seed) => {
            let mut r = Lcg(seed);
            let mut perm: Vec<u32> = (0..n as u32).collect();
            for i in (1..n).rev() {
                perm.swap(i, (r.unit() * (i + 1) as f64) as usize % (i + 1));
            }
            (perm.into_iter().map(Some).collect(), Vec::new())
        }
        Op::Insert(m, seed) => {
            let mut r = Lcg(seed);
            let mut probe = Spheres::new(s.x.clone(), s.r.clone(), Vec::new(), &table(ip(0.5, 0.6, 0.05), ip(0.5, 0.4, 0.05)));
            let mut spots = Vec::new();
            for _ in 0..m {
                if let Some((x, v)) = free_spot(&probe, rng) {
                    spots.push((x, v));
                    probe.x.push(x);
                    probe.r.push(R);
                }
            }
            // Slots of the new bodies among n + m, at random; the old ones keep their order.
            let total = n + spots.len();
            let mut is_new = vec![false; total];
            let mut placed = 0;
            while placed < spots.len() {
                let k = (r.unit() * total as f64) as usize % total;
                if !is_new[k] {
                    is_new[k] = true;
                    placed += 1;
                }
            }
            let old_slots: Vec<u32> = (0..total as u32).filter(|&k| !is_new[k as usize]).collect();
            let new_slots = (0..total).filter(|&k| is_new[k]);
            let added = new_slots.zip(spots).map(|(k, (x, v))| (k, x, v, R)).collect();
            (old_slots.into_iter().map(Some).collect(), added)
        }
    }
}

/// Runs `ops` on the incremental and the full-rebuild system side by side; returns (full
/// rebuilds of each, incremental updates, steps with pair and with wall contacts).
fn compare(seed: u64, ops: &[Op]) -> Result<(usize, usize, usize, usize, usize), TestCaseError> {
    let (mut a, mut b) = (pile(seed), pile(seed));
    b.sys.set_full_rebuilds(true);
    let mut rng = Lcg(seed ^ 0x5555);
    let (mut pair_steps, mut wall_steps) = (0, 0);
    for (k, op) in ops.iter().enumerate() {
        if let Op::Steps(m) = *op {
            for step in 0..m {
                let (sa, sb) = (a.forces(DT), b.forces(DT));
                prop_assert!(a.f == b.f && a.t == b.t, "op {k}, step {step}: forces or torques differ");
                prop_assert!(a.events() == b.events(), "op {k}, step {step}: wall events differ");
                prop_assert_eq!((sa.particle_contacts, sa.wall_contacts, sa.new_pair_contacts), (sb.particle_contacts, sb.wall_contacts, sb.new_pair_contacts));
                pair_steps += (sa.particle_contacts > 0) as usize;
                wall_steps += (sa.wall_contacts > 0) as usize;
                // The incremental lists are exactly what their definition says: the pairs within
                // the cut at the build positions of both, the triangles within the wall cut of
                // each build position (all pairs and triangles searched).
                let state = a.sys.export_state();
                let (pairs, b_at) = (&state.pairs, &state.built_at);
                let mut want = Vec::new();
                for i in 0..a.x.len() {
                    for j in i + 1..a.x.len() {
                        let cut = a.r[i] + a.r[j] + a.sys.skin();
                        if (b_at[i] - b_at[j]).norm_squared() < cut * cut {
                            want.push((i as u32, j as u32));
                        }
                    }
                }
                prop_assert!(pairs == &want, "op {k}, step {step}: pair list {} pairs, definition {}", pairs.len(), want.len());
                let mesh = a.sys.wall_mesh();
                for i in 0..a.x.len() {
                    let cut = wall_list_cut(a.r[i], a.sys.skin());
                    let row: Vec<u32> = (0..mesh.len() as u32)
                        .filter(|&t| (closest_point_on_triangle(&b_at[i], &mesh.triangles[t as usize].vertices).0 - b_at[i]).norm_squared() < cut * cut)
                        .collect();
                    let (s0, s1) = (state.wall_list_start[i] as usize, state.wall_list_start[i + 1] as usize);
                    prop_assert!(state.wall_list_triangles[s0..s1] == row[..], "op {k}, step {step}: wall list of body {i}");
                }
                // Every touching pair is a candidate.
                for i in 0..a.x.len() {
                    for j in i + 1..a.x.len() {
                        if (a.x[i] - a.x[j]).norm() < a.r[i] + a.r[j] {
                            prop_assert!(pairs.binary_search(&(i as u32, j as u32)).is_ok(), "op {k}, step {step}: touching pair ({i}, {j}) not listed");
                        }
                    }
                }
                a.integrate(DT);
                b.integrate(DT);
                prop_assert!(a.x == b.x && a.w == b.w);
            }
        } else if let Op::Restart = op {
            // Restart files are written after a step (the lists then know every body).
            if k == 0 || !matches!(ops[k - 1], Op::Steps(_)) {
                continue;
            }
            let n = a.x.len();
            let state = a.sys.export_state();
            a.sys.import_state(state, n).map_err(|e| TestCaseError::fail(e.to_string()))?;
        } else {
            let (map, added) = rearrangement(op, &a, &mut rng);
            a.rearrange(&map, &added);
            b.rearrange(&map, &added);
        }
    }
    Ok((a.sys.rebuilds(), b.sys.rebuilds(), a.sys.list_updates(), pair_steps, wall_steps))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn incremental_lists_equal_full_rebuilds(seed in any::<u64>(), ops in prop::collection::vec(op(), 4..24)) {
        compare(seed, &ops)?;
    }
}

/// One fixed sequence of every kind of change, with figures: the comparison above is not
/// vacuous (contacts happen, the incremental path updates instead of rebuilding).
#[test]
fn a_fixed_sequence_updates_and_matches() {
    // Changes 30 steps apart, less than a body needs to move skin/2 at these speeds: each
    // change is an update, not a rebuild due anyway.
    let ops = [
        Op::Steps(800),
        Op::Append(4),
        Op::Steps(30),
        Op::Remove(7),
        Op::Steps(30),
        Op::Insert(3, 11),
        Op::Steps(30),
        Op::Restart,
        Op::Append(3),
        Op::Steps(30),
        Op::Permute(5),
        Op::Steps(30),
        Op::Append(2),
        Op::Remove(9),
        Op::Insert(2, 13),
        Op::Steps(400),
    ];
    let (ra, rb, updates, pair_steps, wall_steps) = compare(3, &ops).unwrap();
    println!("incremental: {ra} full rebuilds and {updates} updates; full path: {rb} rebuilds; {pair_steps} steps with pair contacts, {wall_steps} with wall contacts");
    assert!(pair_steps > 500 && wall_steps > 300, "{pair_steps} pair steps, {wall_steps} wall steps");
    // Six changes reach a step: each is an update.
    assert_eq!(updates, 6, "{updates} updates");
    assert!(ra < rb, "{ra} against {rb} rebuilds");
}
