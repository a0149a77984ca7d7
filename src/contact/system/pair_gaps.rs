//! Gap bounds of candidate body pairs: a clump pair whose sub-spheres were found apart by a
//! gap g is not tested again, sub-sphere by sub-sphere, while the two bodies cannot have closed
//! that gap by their relative motion since.
//!
//! # The bound
//! When `body_pair` tests the sub-spheres of bodies i and j (their hulls overlap) and finds no
//! touching pair, it also finds a lower bound g of every sub-sphere gap |p_a - p_b| - r_a - r_b
//! (a of i, b of j): exactly for the sphere pairs it compares, and for a sphere left out of the
//! other body's hull by its distance to that hull (a sphere b inside the hull H_j gives
//! |p_a - p_b| >= dist(p_a, H_j) - ... : see `outside_gap` in `body_pair`). It stores g with
//! the pair's state then: the relative centre x_i - x_j and both orientations q_i, q_j.
//!
//! A sub-sphere's world centre is p_a = x_i + R(q_i) l_a with |l_a| <= rb_i (the bounding
//! radius holds the sphere). Between that step and a later one,
//! p_a - p_b changes by Δ(x_i - x_j) + (R_i' - R_i) l_a - (R_j' - R_j) l_b, whose length is at
//! most |Δ(x_i - x_j)| + c_i rb_i + c_j rb_j, where c = |R' - R|'s largest stretch = the chord
//! 2 sin(θ/2) of the rotation angle θ between the two orientations. For unit quaternions
//! cos(θ/2) = |q · q'|, so c = 2 sqrt(1 - (q · q')²). Every sub-sphere gap is then at least
//! g minus that length: while the length is below g, no sub-sphere pair touches, and the pair's
//! contact test would find nothing, so skipping it changes no result (the forces, histories and
//! counts come only from touching sphere pairs; `tests/dem_clump_shortcuts.rs` checks the
//! bits against the path without the bounds).
//!
//! Round-off: the stored g is reduced by [`GAP_MARGIN`] times the pair's bounding radii (the
//! gaps are differences of numbers of the bodies' size, with errors of a few ulps of it), and
//! the chord carries an absolute term under its root that covers the error of q · q' (unit
//! quaternions to ~1e-16: the dot product is off by at most ~1e-15, so 1 - (q · q')² by at most
//! ~4e-15).
//!
//! The bounds live beside the candidate list (one entry per pair, same order). A full rebuild
//! or an added body keeps the entries of the pairs that stay (the list is sorted, merged by one
//! walk); a renumbering, an import or an invalidation of the lists drops them all.

use crate::math::{Quat, Vec3};

/// Relative margin of a stored gap (of the pair's bounding radii), far above the round-off of
/// the gap arithmetic (~1e-16 of the bodies' size).
pub(super) const GAP_MARGIN: f64 = 1e-9;

/// The absolute term under the chord's root (see the module doc): 4e-15 covers the error of
/// 1 - (q · q')² for unit quaternions; it adds 2 sqrt(4e-15) ≈ 1.3e-7 rb to each body's term.
const CHORD_FLOOR: f64 = 4e-15;

/// The state of a pair when its sub-spheres were last found apart, and the gap bound then.
#[derive(Debug, Clone, Copy)]
pub(super) struct PairGap {
    /// x_i - x_j then [m].
    rel: Vec3,
    qi: Quat,
    qj: Quat,
    /// Lower bound of every sub-sphere gap then, less the margin [m]; not positive: no bound
    /// (the pair touched, or was never tested).
    gap: f64,
}

impl Default for PairGap {
    fn default() -> Self {
        Self { rel: Vec3::zeros(), qi: Quat::identity(), qj: Quat::identity(), gap: f64::NEG_INFINITY }
    }
}

impl PairGap {
    /// Whether the pair's sub-spheres cannot touch now (centres `xi`, `xj` [m], orientations
    /// `qi`, `qj`, bounding radii `rbi`, `rbj` [m]): its relative motion since the bound was
    /// stored is shorter than the gap.
    #[inline]
    pub(super) fn holds(&self, xi: &Vec3, xj: &Vec3, qi: &Quat, qj: &Quat, rbi: f64, rbj: f64) -> bool {
        self.gap > 0.0 && motion_bound(&self.rel, &self.qi, &self.qj, xi, xj, qi, qj, rbi, rbj) < self.gap
    }

    /// Stores the pair's state and `lower` [m], a lower bound of every sub-sphere gap now
    /// (negative or `NEG_INFINITY`: the pair touches).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(super) fn store(&mut self, xi: &Vec3, xj: &Vec3, qi: &Quat, qj: &Quat, rbi: f64, rbj: f64, lower: f64) {
        *self = Self { rel: xi - xj, qi: *qi, qj: *qj, gap: lower - GAP_MARGIN * (rbi + rbj) };
    }
}

/// The chord 2 sin(θ/2) of the rotation between two orientations [-], rounded up (see the
/// module doc): the largest |R(q') l - R(q) l| / |l|.
#[inline]
pub fn rotation_chord(q: &Quat, q2: &Quat) -> f64 {
    let c = q.coords.dot(&q2.coords);
    2.0 * ((1.0 - c * c).max(0.0) + CHORD_FLOOR).sqrt()
}

/// Upper bound [m] of how far any sub-sphere of body i can have moved relative to any of body j
/// between a state (`rel` = x_i - x_j, orientations `qi0`, `qj0`) and the current one.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn motion_bound(rel: &Vec3, qi0: &Quat, qj0: &Quat, xi: &Vec3, xj: &Vec3, qi: &Quat, qj: &Quat, rbi: f64, rbj: f64) -> f64 {
    ((xi - xj) - rel).norm() + rotation_chord(qi0, qi) * rbi + rotation_chord(qj0, qj) * rbj
}

/// The state of a body with wall candidates when its sub-spheres were last found off every
/// wall, and the gap bound then (the walls are static: the motion is the body's own).
#[derive(Debug, Clone, Copy)]
pub(super) struct WallGap {
    x: Vec3,
    q: Quat,
    /// Lower bound [m] of the distance any sub-sphere must move to touch a wall triangle,
    /// less the margin; not positive: no bound. Besides the body's candidates it covers the
    /// triangles outside its list (farther than rb + skin/2 from the build position, so at
    /// least skin/2 - |x - built_at| away then), which a later list may hold.
    gap: f64,
}

impl Default for WallGap {
    fn default() -> Self {
        Self { x: Vec3::zeros(), q: Quat::identity(), gap: f64::NEG_INFINITY }
    }
}

impl WallGap {
    /// Whether no sub-sphere of the body (centre `x` [m], orientation `q`, bounding radius
    /// `rb` [m]) can touch a wall now.
    #[inline]
    pub(super) fn holds(&self, x: &Vec3, q: &Quat, rb: f64) -> bool {
        self.gap > 0.0 && (x - self.x).norm() + rotation_chord(&self.q, q) * rb < self.gap
    }

    /// Stores the body's state and `lower` [m] (negative: it touches).
    #[inline]
    pub(super) fn store(&mut self, x: &Vec3, q: &Quat, rb: f64, lower: f64) {
        *self = Self { x: *x, q: *q, gap: lower - GAP_MARGIN * rb };
    }
}

/// Entries of type `E` beside an ascending list of keys `K` (the candidate pairs, the bodies
/// with wall candidates), in its order.
#[derive(Debug)]
pub(super) struct GapTable<K, E> {
    /// The keys the entries belong to (the list when they were last synchronised).
    keys: Vec<K>,
    pub(super) entries: Vec<E>,
}

impl<K, E> Default for GapTable<K, E> {
    fn default() -> Self {
        Self { keys: Vec::new(), entries: Vec::new() }
    }
}

impl<K: Copy + Ord, E: Default> GapTable<K, E> {
    /// Forgets every entry.
    pub(super) fn clear(&mut self) {
        self.keys.clear();
        self.entries.clear();
    }

    /// Makes the entries follow `keys` (ascending): kept for the keys that were there, default
    /// (no bound) for the new ones. `same` says the list is unchanged since the last call.
    pub(super) fn sync(&mut self, keys: &[K], same: bool) {
        if same && self.keys.len() == keys.len() && self.entries.len() == keys.len() {
            return;
        }
        let mut old = std::mem::take(&mut self.entries).into_iter().zip(std::mem::take(&mut self.keys)).peekable();
        self.entries = keys
            .iter()
            .map(|p| {
                while old.next_if(|(_, k)| k < p).is_some() {}
                old.next_if(|(_, k)| k == p).map_or_else(E::default, |(e, _)| e)
            })
            .collect();
        self.keys = keys.to_vec();
    }
}

/// The bounds of the candidate pairs and of the bodies with wall candidates, and their counts.
#[derive(Debug, Default)]
pub(super) struct PairGaps {
    pub(super) pairs: GapTable<(u32, u32), PairGap>,
    pub(super) walls: GapTable<u32, WallGap>,
    /// Off: every pair and every body with wall candidates is tested every step
    /// ([`super::ContactSystem::set_pair_gaps`]).
    pub(super) off: bool,
    /// Pair tests skipped and made so far (pairs whose hulls overlapped).
    pub(super) skipped: u64,
    pub(super) tested: u64,
    /// The same for the wall tests of clumps with wall candidates.
    pub(super) wall_skipped: u64,
    pub(super) wall_tested: u64,
}

impl PairGaps {
    /// No bounds yet; `off`: none are kept.
    pub(super) fn new(off: bool) -> Self {
        Self { off, ..Self::default() }
    }

    /// Forgets every bound (the bodies were renumbered, or the lists replaced).
    pub(super) fn clear(&mut self) {
        self.pairs.clear();
        self.walls.clear();
    }
}

impl super::ContactSystem {
    /// With `false`, no gap bounds are kept and every clump pair whose hulls overlap has its
    /// sub-spheres tested at every step: the reference the bounds must equal bit for bit (for
    /// tests and benchmarks; `ERODEM_NO_PAIR_GAPS=1` makes a system with it off, to time whole
    /// runs against it). Takes effect at the next `compute`; turning it on starts without bounds.
    pub fn set_pair_gaps(&mut self, on: bool) {
        self.gaps.off = !on;
        self.gaps.clear();
    }

    /// Clump pairs whose hulls overlapped, so far: (skipped by their gap bound, tested sphere
    /// by sphere).
    pub fn pair_gap_counts(&self) -> (u64, u64) {
        (self.gaps.skipped, self.gaps.tested)
    }

    /// Wall tests of clumps with wall candidates, so far: (skipped by their gap bound, tested
    /// sphere by sphere).
    pub fn wall_gap_counts(&self) -> (u64, u64) {
        (self.gaps.wall_skipped, self.gaps.wall_tested)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{vec3, TestRng as Rng};

    fn random_quat(rng: &mut Rng) -> Quat {
        Quat::from_scaled_axis(rng.vec() * 6.0)
    }

    /// The bound is never below the true relative motion of any two sub-spheres: random bodies
    /// (arms up to rb), random rigid motions from tiny (1e-9 rad, where the chord's floor
    /// matters) to large, both arms placed as the engine places them (x + R l).
    #[test]
    fn motion_bound_holds_for_random_rigid_motions() {
        let mut rng = Rng(7);
        for k in 0..20_000 {
            let rb = (1e-4, 1e-3);
            let arm = |rng: &mut Rng, rb: f64| {
                let l = rng.vec();
                l / l.norm() * rb * rng.unit()
            };
            let (la, lb) = (arm(&mut rng, rb.0), arm(&mut rng, rb.1));
            let (xi, xj) = (rng.vec() * 2.0, rng.vec() * 2.0);
            let (qi, qj) = (random_quat(&mut rng), random_quat(&mut rng));
            let scale = [1e-9, 1e-6, 1e-3, 1.0][k % 4];
            let (dxi, dxj) = (rng.vec() * 1e-3 * scale, rng.vec() * 1e-3 * scale);
            let (ri, rj) = (Quat::from_scaled_axis(rng.vec() * scale), Quat::from_scaled_axis(rng.vec() * scale));
            let (xi2, xj2, qi2, qj2) = (xi + dxi, xj + dxj, ri * qi, rj * qj);
            let before = (xi + qi.to_rotation_matrix() * la) - (xj + qj.to_rotation_matrix() * lb);
            let after = (xi2 + qi2.to_rotation_matrix() * la) - (xj2 + qj2.to_rotation_matrix() * lb);
            let moved = (after - before).norm();
            let bound = motion_bound(&(xi - xj), &qi, &qj, &xi2, &xj2, &qi2, &qj2, rb.0, rb.1);
            assert!(moved <= bound, "case {k}: moved {moved:e} m, bound {bound:e} m");
        }
    }

    /// A full turn about any axis is no rotation (q and -q): the chord is ~0, not 2.
    #[test]
    fn chord_of_opposite_quaternions_is_zero() {
        let q = Quat::from_scaled_axis(vec3(0.3, -1.0, 0.2));
        let minus = Quat::new_unchecked(-q.into_inner());
        assert!(rotation_chord(&q, &minus) < 1e-6);
        assert!((rotation_chord(&q, &(Quat::from_scaled_axis(vec3(0.0, 0.0, std::f64::consts::PI)) * q)) - 2.0).abs() < 1e-12);
    }

    /// Synchronising keeps the entries of the pairs that stay, in the new order.
    #[test]
    fn sync_keeps_the_entries_of_kept_pairs() {
        let mut g = GapTable::<(u32, u32), PairGap>::default();
        g.sync(&[(0, 1), (0, 2), (1, 3)], false);
        for (k, e) in g.entries.iter_mut().enumerate() {
            e.gap = k as f64 + 1.0;
        }
        g.sync(&[(0, 2), (0, 5), (1, 3), (2, 3)], false);
        let gaps: Vec<f64> = g.entries.iter().map(|e| e.gap).collect();
        assert_eq!(gaps, [2.0, f64::NEG_INFINITY, 3.0, f64::NEG_INFINITY]);
    }
}
