//! The neighbour lists of [`ContactSystem`]: full rebuilds, incremental updates when bodies are
//! added, removed or renumbered (the rule and its proof are in the type's doc), and the state a
//! restart carries.

use super::*;

impl ContactSystem {
    /// Number of incremental list updates so far: steps whose lists were kept but changed for
    /// bodies added, removed or renumbered (see the type's doc).
    pub fn list_updates(&self) -> usize {
        self.updates
    }

    /// With `true`, every change of the bodies (added, removed, renumbered) rebuilds every
    /// list, as a system without incremental updates would: for tests and benchmarks, the
    /// reference the incremental updates must equal bit for bit. Takes effect at the next change.
    /// A system is made with it on when the environment has `ERODEM_FULL_LIST_REBUILDS=1`
    /// (for timing whole runs against the reference; not an input of the case).
    pub fn set_full_rebuilds(&mut self, on: bool) {
        self.full_rebuilds = on;
    }

    /// Whether the system keeps its lists through changes of the bodies: it has lists and
    /// [`ContactSystem::set_full_rebuilds`] is off. The DEM engine then places, after such a
    /// change, only the sub-spheres that the standing lists read (and those of the added bodies).
    pub fn keeps_lists(&self) -> bool {
        self.lists_valid && !self.full_rebuilds
    }

    /// The bodies given their lists by the last incremental update, ascending, until the next
    /// `compute`: it checks their bounding radii against their sub-spheres, so a caller that
    /// places sub-spheres selectively must place theirs.
    pub fn fresh_bodies(&self) -> &[u32] {
        &self.fresh
    }

    /// Number of candidate body pairs in the current Verlet list.
    pub fn candidate_pairs(&self) -> usize {
        self.pairs.pairs.len()
    }

    /// Forgets the neighbour lists, which the next `compute` rebuilds in full; histories are kept.
    pub fn invalidate_lists(&mut self) {
        self.built_at.clear();
        self.lists_valid = false;
        self.unbuilt.clear();
        self.fresh.clear();
        self.pair_grid = None;
        self.added_grid = None;
        self.grids_ready = false;
        self.renumbered = false;
        self.prebuilt = None;
        self.checked_current = false;
        self.gaps.clear();
    }

    /// Renumbers the bodies after the caller removed, added or reordered some:
    /// `new_index[old] = Some(new)` keeps body `old` as `new`, `None` drops it (bodies beyond the
    /// slice are dropped too). Contact histories follow their bodies (a pair whose order flips
    /// has its displacement negated, as it is that of i relative to j). The lists follow too
    /// (see the type's doc): slots no kept body takes, and bodies beyond, get theirs at the next
    /// [`ContactSystem::compute`], the others keep theirs. With
    /// [`ContactSystem::set_full_rebuilds`] the lists are instead rebuilt at the next `compute`.
    pub fn remap_bodies(&mut self, new_index: &[Option<u32>]) {
        let map = |b: u32| new_index.get(b as usize).copied().flatten();
        let pairs: Vec<(PairKey, Vec3)> = (0..self.pair_history.len())
            .filter_map(|k| {
                let (key, d) = self.pair_history.at(k);
                let (i, j) = (map(key.body_i)?, map(key.body_j)?);
                Some(if i < j {
                    (PairKey { body_i: i, body_j: j, sphere_i: key.sphere_i, sphere_j: key.sphere_j }, *d)
                } else {
                    (PairKey { body_i: j, body_j: i, sphere_i: key.sphere_j, sphere_j: key.sphere_i }, -*d)
                })
            })
            .collect();
        let walls: Vec<(WallKey, WallMemory)> = (0..self.wall_history.len())
            .filter_map(|k| {
                let (key, m) = self.wall_history.at(k);
                Some((WallKey { body: map(key.body)?, ..*key }, *m))
            })
            .collect();
        self.pair_history = HistoryTable::from_pairs(pairs);
        self.wall_history = HistoryTable::from_pairs(walls);
        self.events.clear();
        if self.full_rebuilds || !self.lists_valid {
            self.invalidate_lists();
        } else {
            self.renumber_lists(new_index);
        }
    }

    /// The lists of `remap_bodies`: those of dropped bodies dropped, the others renumbered.
    fn renumber_lists(&mut self, new_index: &[Option<u32>]) {
        let old_n = self.built_at.len();
        let mut had_lists = vec![true; old_n];
        self.unbuilt.iter().for_each(|&k| had_lists[k as usize] = false);
        let map = |b: u32| new_index.get(b as usize).copied().flatten();
        // Slots that a body with lists takes; the others (up to the last one taken) are unbuilt.
        let m = (0..old_n as u32).filter(|&b| had_lists[b as usize]).filter_map(map).max().map_or(0, |k| k as usize + 1);
        let mut from = vec![u32::MAX; m];
        let mut built_at = vec![Vec3::repeat(f64::NAN); m];
        for b in (0..old_n as u32).filter(|&b| had_lists[b as usize]) {
            if let Some(k) = map(b) {
                from[k as usize] = b;
                built_at[k as usize] = self.built_at[b as usize];
            }
        }
        self.unbuilt = (0..m as u32).filter(|&k| from[k as usize] == u32::MAX).collect();
        self.built_at = built_at;
        let pairs = &mut self.pairs.pairs;
        pairs.retain_mut(|(i, j)| match (map(*i), map(*j)) {
            (Some(a), Some(b)) => {
                (*i, *j) = (a.min(b), a.max(b));
                true
            }
            _ => false,
        });
        // A reordering may change the order: back to the canonical one of a full build.
        if !pairs.windows(2).all(|w| w[0] < w[1]) {
            pairs.sort_unstable();
        }
        let mut start = Vec::with_capacity(m + 1);
        let mut triangles = Vec::with_capacity(self.wall_lists.triangles.len());
        start.push(0);
        for &b in &from {
            if b != u32::MAX {
                triangles.extend_from_slice(self.wall_lists.of(b as usize));
            }
            start.push(triangles.len() as u32);
        }
        self.wall_lists = WallLists { start, triangles };
        self.wall_bodies = (0..m as u32).filter(|&i| !self.wall_lists.of(i as usize).is_empty()).collect();
        if let Some(g) = &mut self.pair_grid {
            g.renumber(map);
        }
        if let Some(g) = &mut self.added_grid {
            g.renumber(map);
        }
        self.fresh.clear();
        self.renumbered = true;
        // The bounds' pairs are of the old numbers (and a flipped pair's relative centre changes sign).
        self.gaps.clear();
        self.prebuilt = None;
        self.checked_current = false;
    }

    /// Whether the next [`ContactSystem::compute`] with these body centres [m] changes the
    /// neighbour lists: a full rebuild (a body moved more than skin/2 from where its lists were
    /// built, or the lists were invalidated) or an incremental update (bodies without lists, or
    /// lists renumbered since the last `compute`). Without a change only the sub-spheres of
    /// [`ContactSystem::mark_list_bodies`] are read, so a caller may place only those.
    /// A `false` is kept for the next `compute`, which then skips its own check (one pass over
    /// the bodies a step, not two): the centres must not move in between.
    pub fn will_rebuild(&mut self, position: &[Vec3]) -> bool {
        let due = self.lists_due(position) != ListPlan::Current;
        self.checked_current = !due;
        due
    }

    pub(super) fn lists_due(&self, position: &[Vec3]) -> ListPlan {
        let n = position.len();
        let grown = self.built_at.len() < n || !self.unbuilt.is_empty();
        if !self.lists_valid || self.built_at.len() > n || (self.full_rebuilds && grown) {
            return ListPlan::Full;
        }
        // Each body against its own build position (slots without lists hold NaN: never due).
        let lim = 0.25 * self.params.skin * self.params.skin;
        if position.par_iter().zip(self.built_at.par_iter()).any(|(p, q)| (p - q).norm_squared() > lim) {
            ListPlan::Full
        } else if grown {
            ListPlan::Add
        } else if self.renumbered {
            ListPlan::Renumbered
        } else {
            ListPlan::Current
        }
    }

    /// Does what `plan` says from the centres [m] and bounding radii [m] (the incremental update
    /// of the type's doc, or a full rebuild).
    pub(super) fn apply_plan(&mut self, plan: ListPlan, position: &[Vec3], bounding_radius: &[f64]) {
        match plan {
            ListPlan::Full => self.rebuild_lists(position, bounding_radius),
            ListPlan::Add => self.add_bodies(position, bounding_radius),
            ListPlan::Renumbered => self.updates += 1,
            ListPlan::Current => {}
        }
    }

    /// Gives the bodies without lists (`unbuilt` and those beyond `built_at`) their lists at
    /// their centres now, keeping everyone else's (the type's doc).
    fn add_bodies(&mut self, position: &[Vec3], bounding_radius: &[f64]) {
        let n = position.len();
        let old_n = self.built_at.len();
        let skin = self.params.skin;
        let tail_only = self.unbuilt.is_empty();
        let mut fresh = std::mem::take(&mut self.unbuilt);
        fresh.extend(old_n as u32..n as u32);
        if !self.grids_ready {
            // Lists read from a restart: the grid of their build positions (slots without
            // lists hold NaN and stay out).
            self.pair_grid = PairGrid::new(&self.built_at, &bounding_radius[..old_n], skin);
            self.added_grid = None;
            self.grids_ready = true;
        }
        self.built_at.resize(n, Vec3::zeros());
        for &k in &fresh {
            self.built_at[k as usize] = position[k as usize];
        }
        let rmax = fresh.iter().map(|&k| bounding_radius[k as usize]).filter(|r| r.is_finite()).fold(0.0, f64::max);
        let added = self.added_grid.get_or_insert_with(|| BuiltGrid::new(2.0 * rmax + skin));
        let new_pairs = add_pairs(self.pair_grid.as_ref(), added, &self.built_at, bounding_radius, &fresh, skin);
        if !new_pairs.is_empty() {
            // Merge: both ascending and disjoint (each new pair holds a body that had none).
            let old = std::mem::take(&mut self.pairs.pairs);
            let mut merged = Vec::with_capacity(old.len() + new_pairs.len());
            let (mut a, mut b) = (old.into_iter().peekable(), new_pairs.into_iter().peekable());
            while let (Some(x), Some(y)) = (a.peek(), b.peek()) {
                merged.push(if x < y { a.next() } else { b.next() }.unwrap_or_default());
            }
            merged.extend(a);
            merged.extend(b);
            self.pairs.pairs = merged;
        }
        // Wall lists at the build positions, as a full build makes them.
        let reach = rmax + skin;
        if !self.wall.is_empty() && self.wall_grid.as_ref().is_none_or(|g| g.reach < reach) {
            self.wall_grid = Some(WallGrid::new(&self.wall, reach * 1.25));
        }
        let rows: Vec<Vec<u32>> = match &self.wall_grid {
            Some(g) => fresh.par_iter().map(|&k| wall_row(&self.wall, g, &position[k as usize], bounding_radius[k as usize], skin)).collect(),
            None => vec![Vec::new(); fresh.len()],
        };
        if self.wall_lists.start.is_empty() {
            self.wall_lists.start.push(0);
        }
        if tail_only {
            for (&k, row) in fresh.iter().zip(&rows) {
                self.wall_lists.triangles.extend_from_slice(row);
                self.wall_lists.start.push(self.wall_lists.triangles.len() as u32);
                if !row.is_empty() {
                    self.wall_bodies.push(k);
                }
            }
        } else {
            let mut start = Vec::with_capacity(n + 1);
            let mut triangles = Vec::with_capacity(self.wall_lists.triangles.len());
            start.push(0);
            let mut next = fresh.iter().zip(&rows).peekable();
            for i in 0..n {
                match next.peek() {
                    Some(&(&k, row)) if k as usize == i => {
                        triangles.extend_from_slice(row);
                        next.next();
                    }
                    _ if i < old_n => triangles.extend_from_slice(self.wall_lists.of(i)),
                    _ => {}
                }
                start.push(triangles.len() as u32);
            }
            self.wall_lists = WallLists { start, triangles };
            self.wall_bodies = (0..n as u32).filter(|&i| !self.wall_lists.of(i as usize).is_empty()).collect();
        }
        self.fresh = fresh;
        self.updates += 1;
    }

    /// Sets `out[i]` (resized to `n` bodies) for every body whose sub-spheres `compute` reads
    /// while the current lists stand: the bodies of candidate pairs and those with wall candidates.
    pub fn mark_list_bodies(&self, n: usize, out: &mut Vec<bool>) {
        out.clear();
        out.resize(n, false);
        for &(i, j) in &self.pairs.pairs {
            out[i as usize] = true;
            out[j as usize] = true;
        }
        for &i in &self.wall_bodies {
            out[i as usize] = true;
        }
    }

    /// Rebuilds the neighbour lists now.
    pub fn rebuild(&mut self, b: &BodyView) {
        self.rebuild_lists(b.position, b.bounding_radius);
    }

    /// Rebuilds the neighbour lists from the body centres [m] and bounding radii [m] alone,
    /// before the sub-spheres are placed: the next [`ContactSystem::compute`] then reports
    /// `rebuilt` and reads only the sub-spheres of [`ContactSystem::mark_reachable_bodies`]. Unlike
    /// a rebuild inside `compute`, the bounding radii are not checked against the sub-spheres:
    /// the caller vouches for them (a rigid clump's radius holds all its spheres in any
    /// orientation, and `compute` checked it at the first build). Its time is not in the
    /// `neighbour_seconds` of `compute`: the caller measures it.
    ///
    /// Does whatever the lists need (a full rebuild or an incremental update, the type's doc;
    /// nothing if they stand): the next `compute` reports it. After an incremental update the
    /// bodies of [`ContactSystem::fresh_bodies`] are checked by `compute` and must be placed.
    pub fn prebuild(&mut self, position: &[Vec3], bounding_radius: &[f64]) {
        let plan = self.lists_due(position);
        self.apply_plan(plan, position, bounding_radius);
        self.prebuilt = Some(plan);
        self.checked_current = false;
    }

    /// Sets `out[i]` (resized to the body count) for every body whose sub-spheres the next
    /// [`ContactSystem::compute`] reads with these centres [m] and bounding radii [m] (those of
    /// the step's `BodyView`): the bodies of candidate pairs whose hulls overlap now (bounding
    /// spheres and, with `capsules`, capsules: `body_view::hulls_overlap`), and those with wall
    /// candidates. The lists must be current (built at this step or not due
    /// for a rebuild: see [`ContactSystem::will_rebuild`]). `capsules` must be the view's
    /// ([`BodyView::capsule_axis`]).
    pub fn mark_reachable_bodies(&self, position: &[Vec3], bounding_radius: &[f64], capsules: Option<Capsules>, out: &mut Vec<bool>) {
        out.clear();
        out.resize(position.len(), false);
        for &(i, j) in &self.pairs.pairs {
            let (i, j) = (i as usize, j as usize);
            // The test of `body_pair`, on the same values: a pair it skips reads no sub-sphere.
            if hulls_overlap(position, bounding_radius, capsules, i, j) {
                out[i] = true;
                out[j] = true;
            }
        }
        for &i in &self.wall_bodies {
            out[i as usize] = true;
        }
    }

    fn rebuild_lists(&mut self, position: &[Vec3], bounding_radius: &[f64]) {
        let skin = self.params.skin;
        let rmax = bounding_radius.iter().cloned().fold(0.0, f64::max);
        let reach = rmax + skin;
        if self.wall_grid.as_ref().is_none_or(|g| g.reach < reach) {
            self.wall_grid = Some(WallGrid::new(&self.wall, reach * 1.25));
        }
        (self.pairs, self.pair_grid) = build_pair_list_and_grid(position, bounding_radius, skin);
        let n = position.len();
        if let Some(g) = &self.wall_grid {
            self.wall_lists = build_wall_lists(&self.wall, g, position, bounding_radius, skin);
        }
        self.wall_bodies = (0..n as u32).filter(|&i| !self.wall_lists.of(i as usize).is_empty()).collect();
        self.built_at = position.to_vec();
        self.lists_valid = true;
        self.unbuilt.clear();
        self.fresh.clear();
        self.added_grid = None;
        self.grids_ready = true;
        self.renumbered = false;
        self.rebuilds += 1;
    }
}

/// Contact histories of some bodies: particle-particle and wall ones, each in key order.
pub type BodyHistories = (Vec<(PairKey, Vec3)>, Vec<(WallKey, WallMemory)>);

/// Moving bodies between systems (`dem::partition`): the histories that go with them.
impl ContactSystem {
    /// The contact histories of the bodies marked in `marked` (one entry per body): the
    /// particle-particle ones in which either body is marked, and their wall ones, in key order.
    pub fn histories_of(&self, marked: &[bool]) -> BodyHistories {
        let m = |b: u32| marked.get(b as usize).copied().unwrap_or(false);
        let pairs = (0..self.pair_history.len()).map(|k| self.pair_history.at(k)).filter(|(key, _)| m(key.body_i) || m(key.body_j)).map(|(k, d)| (*k, *d)).collect();
        let walls = (0..self.wall_history.len()).map(|k| self.wall_history.at(k)).filter(|(key, _)| m(key.body)).map(|(k, d)| (*k, *d)).collect();
        (pairs, walls)
    }

    /// Replaces every contact history of the bodies marked in `marked` (particle-particle ones
    /// in which either body is marked, and their wall ones) by `pairs` and `walls`, whose keys
    /// must name a marked body each (`body_i < body_j`); of equal keys the first is kept. The
    /// lists are not touched.
    pub fn replace_histories_of(&mut self, marked: &[bool], pairs: Vec<(PairKey, Vec3)>, walls: Vec<(WallKey, WallMemory)>) {
        let m = |b: u32| marked.get(b as usize).copied().unwrap_or(false);
        let mut p: Vec<(PairKey, Vec3)> = (0..self.pair_history.len()).map(|k| self.pair_history.at(k)).filter(|(key, _)| !(m(key.body_i) || m(key.body_j))).map(|(k, d)| (*k, *d)).collect();
        let mut w: Vec<(WallKey, WallMemory)> = (0..self.wall_history.len()).map(|k| self.wall_history.at(k)).filter(|(key, _)| !m(key.body)).map(|(k, d)| (*k, *d)).collect();
        p.extend(pairs);
        w.extend(walls);
        self.pair_history = HistoryTable::from_pairs(p);
        self.wall_history = HistoryTable::from_pairs(w);
    }
}

/// Restarts: the state that carries over between steps (`super::state`).
impl ContactSystem {
    /// The histories, the Verlet lists and their build positions, for a restart file.
    pub fn export_state(&self) -> crate::contact::ContactState {
        crate::contact::ContactState {
            pair_history: (0..self.pair_history.len()).map(|k| { let (key, d) = self.pair_history.at(k); (*key, *d) }).collect(),
            wall_history: (0..self.wall_history.len()).map(|k| { let (key, m) = self.wall_history.at(k); (*key, *m) }).collect(),
            // Slots without lists hold NaN here; the file gets 0 (unused, `unbuilt` names them).
            built_at: if self.lists_valid { self.built_at.iter().map(|p| if p.iter().all(|v| v.is_nan()) { Vec3::zeros() } else { *p }).collect() } else { Vec::new() },
            pairs: self.pairs.pairs.clone(),
            wall_list_start: self.wall_lists.start.clone(),
            wall_list_triangles: self.wall_lists.triangles.clone(),
            rebuilds: self.rebuilds,
            list_updates: self.updates,
            unbuilt: self.unbuilt.clone(),
            renumbered: self.renumbered,
        }
    }

    /// Replaces the carried-over state with `s` (from [`ContactSystem::export_state`] of a
    /// system with the same walls) for `n_bodies` bodies. Inconsistent input (indices out of
    /// range, unsorted keys or lists) is an error, and the system is then left unchanged.
    pub fn import_state(&mut self, s: crate::contact::ContactState, n_bodies: usize) -> Result<(), ContactError> {
        let bad = |m: String| Err(ContactError::State(m));
        let n = n_bodies as u64;
        if !s.pair_history.windows(2).all(|w| w[0].0 < w[1].0) || !s.wall_history.windows(2).all(|w| w[0].0 < w[1].0) {
            return bad("contact history keys are not strictly ascending".into());
        }
        if let Some((k, _)) = s.pair_history.iter().find(|(k, _)| !(k.body_i < k.body_j && (k.body_j as u64) < n)) {
            return bad(format!("particle-particle history of bodies {} and {} does not fit {n_bodies} bodies", k.body_i, k.body_j));
        }
        if let Some((k, _)) = s.wall_history.iter().find(|(k, _)| k.body as u64 >= n) {
            return bad(format!("wall history of body {} does not fit {n_bodies} bodies", k.body));
        }
        if !s.built_at.is_empty() {
            if s.built_at.len() != n_bodies {
                return bad(format!("neighbour lists built for {} bodies, not {n_bodies}", s.built_at.len()));
            }
            if !s.pairs.iter().all(|&(i, j)| i < j && (j as u64) < n) || !s.pairs.windows(2).all(|w| w[0] < w[1]) {
                return bad("candidate pairs out of range or not ascending".into());
            }
            let st = &s.wall_list_start;
            let rows_ok = st.len() == n_bodies + 1
                && st.first() == Some(&0)
                && st.windows(2).all(|w| w[0] <= w[1])
                && st.last().map(|&l| l as usize) == Some(s.wall_list_triangles.len());
            if !rows_ok || s.wall_list_triangles.iter().any(|&t| t as usize >= self.wall.len()) {
                return bad(format!("wall candidate lists do not fit {n_bodies} bodies and {} wall triangles", self.wall.len()));
            }
            let lists_of = |k: u32| st[k as usize] != st[k as usize + 1] || s.pairs.iter().any(|&(i, j)| i == k || j == k);
            if !s.unbuilt.windows(2).all(|w| w[0] < w[1]) || s.unbuilt.iter().any(|&k| k as u64 >= n || lists_of(k)) {
                return bad(format!("bodies without lists ({:?}) out of range, not ascending or with lists", s.unbuilt));
            }
        }
        self.pair_history = HistoryTable::from_pairs(s.pair_history);
        self.wall_history = HistoryTable::from_pairs(s.wall_history);
        self.rebuilds = s.rebuilds;
        self.updates = s.list_updates;
        self.events.clear();
        self.invalidate_lists();
        if s.built_at.is_empty() {
            return Ok(());
        }
        // The derived wall-body list, as `rebuild` makes it.
        self.pairs = PairList { pairs: s.pairs };
        self.wall_lists = WallLists { start: s.wall_list_start, triangles: s.wall_list_triangles };
        self.wall_bodies = (0..n_bodies as u32).filter(|&i| !self.wall_lists.of(i as usize).is_empty()).collect();
        self.built_at = s.built_at;
        for &k in &s.unbuilt {
            self.built_at[k as usize] = Vec3::repeat(f64::NAN);
        }
        self.unbuilt = s.unbuilt;
        self.renumbered = s.renumbered;
        self.lists_valid = true;
        Ok(())
    }
}
