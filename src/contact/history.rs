//! Contact history (the stored tangential displacement) between steps.
//!
//! Stored as a vector of (key, value) sorted by key: lookups are binary searches or cursor
//! walks (read-only, so the force loop can run in parallel), and the table of the next step is
//! written in key order by construction, so iteration order never depends on hashing or threads.
//! A contact absent in a step is simply not carried into the next table: its history is dropped.

use crate::math::Vec3;

/// Key of a particle-particle contact: sphere `sphere_i` of body `body_i` against sphere
/// `sphere_j` of body `body_j`, with `body_i < body_j`. Ordered by (body_i, body_j, sphere_i, sphere_j).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct PairKey {
    /// Lower body index.
    pub body_i: u32,
    /// Higher body index.
    pub body_j: u32,
    /// Sub-sphere of body i (index within its clump).
    pub sphere_i: u32,
    /// Sub-sphere of body j.
    pub sphere_j: u32,
}

/// Key of a sphere-wall contact: sub-sphere `sphere` of body `body` touching wall feature
/// `feature` (a facet, or an edge/vertex key of [`super::WallMesh`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct WallKey {
    /// Body index.
    pub body: u32,
    /// Sub-sphere within the body.
    pub sphere: u32,
    /// Wall feature key.
    pub feature: u32,
}

/// What a wall contact remembers: its tangential displacement and its last normal (used to
/// hand the history over when the contact moves to another feature of the same surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallMemory {
    /// Tangential displacement [m].
    pub displacement: Vec3,
    /// Contact normal of the last step (unit).
    pub normal: Vec3,
}

/// Sorted key-value table of contact histories (entries stored as (key, value) pairs, so a
/// step's table is refilled by copying whole chunks).
#[derive(Debug, Clone)]
pub struct HistoryTable<K, V> {
    entries: Vec<(K, V)>,
}

impl<K: Ord + Copy, V: Copy> Default for HistoryTable<K, V> {
    fn default() -> Self {
        HistoryTable { entries: Vec::new() }
    }
}

impl<K: Ord + Copy, V: Copy> HistoryTable<K, V> {
    /// Builds a table from (key, value) pairs; they are sorted here (stable), and for equal keys
    /// the first one is kept.
    pub fn from_pairs(mut pairs: Vec<(K, V)>) -> Self {
        if !pairs.windows(2).all(|w| w[0].0 < w[1].0) {
            pairs.sort_by_key(|p| p.0);
            pairs.dedup_by(|b, a| a.0 == b.0);
        }
        HistoryTable { entries: pairs }
    }

    /// The stored value of `key`.
    #[inline]
    pub fn get(&self, key: &K) -> Option<&V> {
        self.entries.binary_search_by(|e| e.0.cmp(key)).ok().map(|i| &self.entries[i].1)
    }

    /// Index of the first key `>= key`.
    #[inline]
    pub fn lower_bound(&self, key: &K) -> usize {
        self.entries.partition_point(|e| e.0 < *key)
    }

    /// Looks `key` up by advancing `cursor` (an index from [`HistoryTable::lower_bound`] of a
    /// smaller or equal key): for ascending lookups this walks the table once.
    #[inline]
    pub fn seek(&self, cursor: &mut usize, key: &K) -> Option<&V> {
        while *cursor < self.entries.len() && self.entries[*cursor].0 < *key {
            *cursor += 1;
        }
        match self.entries.get(*cursor) {
            Some(e) if e.0 == *key => Some(&e.1),
            _ => None,
        }
    }

    /// Replaces the contents with the concatenated `chunks`, whose keys must be strictly
    /// ascending overall (checked in debug builds); reuses the allocation.
    pub fn refill_from_chunks(&mut self, chunks: &[Vec<(K, V)>]) {
        self.refill_from_slices(chunks.iter().map(|c| &c[..]));
    }

    /// [`HistoryTable::refill_from_chunks`] from any sequence of slices (e.g. fields of
    /// per-chunk scratch structs); reuses the allocation.
    pub fn refill_from_slices<'a>(&mut self, chunks: impl Iterator<Item = &'a [(K, V)]> + Clone)
    where
        K: 'a,
        V: 'a,
    {
        self.entries.clear();
        self.entries.reserve(chunks.clone().map(|c| c.len()).sum());
        for c in chunks {
            self.entries.extend_from_slice(c);
        }
        debug_assert!(self.entries.windows(2).all(|w| w[0].0 < w[1].0), "history keys out of order");
    }

    /// Replaces the entries by `entries`, which must be in strictly ascending key order (as
    /// [`HistoryTable::refill_from_slices`] wants), and hands the old ones back in `entries`:
    /// no copy, and both buffers keep their memory.
    pub fn swap_entries(&mut self, entries: &mut Vec<(K, V)>) {
        std::mem::swap(&mut self.entries, entries);
        debug_assert!(self.entries.windows(2).all(|w| w[0].0 < w[1].0), "history keys out of order");
    }

    /// Like [`HistoryTable::range`], but advancing `cursor` (ascending queries walk the table
    /// once); `cursor` must not be past the first key `>= lo`.
    #[inline]
    pub fn range_from(&self, cursor: &mut usize, lo: &K, hi: &K) -> std::ops::Range<usize> {
        while *cursor < self.entries.len() && self.entries[*cursor].0 < *lo {
            *cursor += 1;
        }
        let a = *cursor;
        let mut b = a;
        while b < self.entries.len() && self.entries[b].0 < *hi {
            b += 1;
        }
        a..b
    }

    /// Index range of the keys `k` with `lo <= k < hi`.
    pub fn range(&self, lo: &K, hi: &K) -> std::ops::Range<usize> {
        let a = self.entries.partition_point(|e| e.0 < *lo);
        let b = self.entries.partition_point(|e| e.0 < *hi);
        a..b.max(a)
    }

    /// Key and value at index `i` (from [`HistoryTable::range`]).
    pub fn at(&self, i: usize) -> (&K, &V) {
        let e = &self.entries[i];
        (&e.0, &e.1)
    }

    /// Number of stored contacts.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when no contact is stored.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// All keys, ascending.
    pub fn keys(&self) -> impl Iterator<Item = &K> + '_ {
        self.entries.iter().map(|e| &e.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sorted_lookup_and_range() {
        let k = |b, s, f| WallKey { body: b, sphere: s, feature: f };
        let t = HistoryTable::from_pairs(vec![(k(2, 0, 5), 1.0), (k(1, 3, 9), 2.0), (k(1, 3, 2), 3.0), (k(2, 0, 5), 4.0)]);
        assert_eq!(t.len(), 3);
        assert_eq!(t.get(&k(1, 3, 9)), Some(&2.0));
        assert_eq!(t.get(&k(2, 0, 5)), Some(&1.0));
        assert_eq!(t.get(&k(0, 0, 0)), None);
        let r = t.range(&k(1, 3, 0), &k(1, 4, 0));
        assert_eq!(r, 0..2);
        assert_eq!(t.at(r.start).0.feature, 2);
    }
}
