//! Domain decomposition, the particle side: each of N worlds owns the bodies whose centre lies
//! in its cells, hands bodies that moved into another rank's cell over to it (migration) and
//! sends copies of the bodies that could touch another rank's bodies in the next step (ghosts).
//! The worlds exchange flat byte buffers ([`wire`]); who moves them (OpenFOAM's Pstream, or a
//! test in one process) is the caller's business. docs/parallel.md, "Migration and ghosts (the
//! DEM side)", has the rule and its proof.
//!
//! One exchange between two steps, on every rank:
//! 1. [`Partition::pack`]: locates every owned body from its cell, checks that its next drift is
//!    at most skin/2, and writes one buffer per rank: to the rank of its cell (if another) the
//!    body as a migrant, with its contact histories; to every other rank in reach of its cell
//!    ([`Partition::near_ranks`]) a ghost copy.
//! 2. the caller moves the buffers (all-to-all: `send[k]` of rank r arrives at rank k as `recv[r]`);
//! 3. [`Partition::unpack`]: drops stale ghosts and the bodies that left, updates the ghosts
//!    that stay in place (by id), attaches the new ones, and installs the migrants' histories.

pub mod wire;

use std::collections::{BTreeMap, HashMap};

use super::engine::{DemParams, DemPipeline, DemWorld, DetachedBodies};
use crate::contact::{PairKey, WallKey};
use crate::math::Vec3;
use crate::mesh::Mesh;
pub use wire::{BodyRecord, Held, HeldWeight, Message, PairRecord, RecordKind, WallRecord, WireError};

/// Body `i` of `w` as a record of `kind` in cell `cell`: its whole rigid-body state, without
/// contact histories (a migrant's are added by the caller).
pub fn body_record(w: &DemWorld, i: usize, kind: RecordKind, cell: u32) -> BodyRecord {
    let b = &w.bodies;
    BodyRecord {
        kind,
        id: b.ids[i],
        template: b.template[i],
        cell,
        bend_state: w.bend_state[i],
        wall_touch: w.wall_touch[i],
        position: b.position[i],
        orientation: b.orientation[i],
        velocity: b.velocity[i],
        omega_body: b.omega_body[i],
        force: b.force[i],
        torque: b.torque[i],
        pairs: Vec::new(),
        walls: Vec::new(),
        held: wire::Held::default(),
    }
}

/// What went wrong in setting up a partition or in an exchange.
#[derive(Debug, thiserror::Error)]
pub enum PartitionError {
    #[error("partition: {got} cell ranks for a mesh of {expected} cells")]
    CellCount { got: usize, expected: usize },
    #[error("partition: cell {cell} has rank {rank}, but there are {n_ranks} ranks")]
    CellRank { cell: usize, rank: u32, n_ranks: u32 },
    #[error("partition: rank {rank} of {n_ranks} ranks")]
    Rank { rank: u32, n_ranks: u32 },
    #[error("partition: {what} = {value} must be a finite length >= 0 m")]
    Length { what: &'static str, value: f64 },
    #[error("partition: the world has no mesh (`outflow`), which ownership by cell needs")]
    NoMesh,
    #[error("partition: a body's bounding radius {got} m exceeds the {limit} m the partition was made for")]
    BoundingRadius { got: f64, limit: f64 },
    #[error("partition: particle {id} will drift {drift:.3e} m in the next step, more than skin/2 = {limit:.3e} m, which the ghost rule allows (shorten the step or widen the skin)")]
    TooFast { id: u64, drift: f64, limit: f64 },
    #[error("partition: {got} received buffers for {expected} ranks")]
    Buffers { got: usize, expected: usize },
    #[error("partition: the buffer from rank {slot}: {source}")]
    Wire { slot: usize, source: WireError },
    #[error("partition: the buffer from rank {slot} {what}")]
    Message { slot: usize, what: String },
    #[error("partition: unpack without a pack before it")]
    NotPacked,
    #[error("partition: {steps} steps since the last exchange; ghosts hold for one step only (exchange after every step)")]
    Skipped { steps: u64 },
}

/// A body this rank owned at the last [`Partition::pack`] whose cell belongs to another rank.
#[derive(Debug, Clone, Copy)]
struct Leaving {
    id: u64,
    /// It stays here as a ghost (this rank is in reach of its cell).
    keep_as_ghost: bool,
}

/// What one exchange did on this rank.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExchangeReport {
    /// Bodies handed to other ranks, and received from them.
    pub migrated_out: usize,
    pub migrated_in: usize,
    /// Ghosts after the exchange, of which added (new ids) and dropped (stale ones).
    pub ghosts: usize,
    pub ghosts_added: usize,
    pub ghosts_dropped: usize,
    /// Contact histories (particle-particle and wall) of the received migrants installed here.
    pub histories_moved: usize,
    /// The flags of the received messages and this rank's own ([`Partition::pack_flagged`]),
    /// or-ed: the same on every rank after an exchange.
    pub flags: u16,
}

/// One rank's view of the decomposition: the rank of every cell, and per cell the other ranks
/// within reach of it.
#[derive(Debug, Clone)]
pub struct Partition {
    rank: u32,
    n_ranks: u32,
    cell_rank: Vec<u32>,
    /// Per cell `c`, `near[near_start[c]..near_start[c + 1]]`: the ranks other than its own that
    /// own a cell whose bounding sphere comes within `reach` of its bounding sphere, ascending.
    near_start: Vec<u32>,
    near: Vec<u32>,
    /// Largest bounding radius [m] the rule allows, and the skin [m].
    max_bounding_radius: f64,
    skin: f64,
    leaving: Vec<Leaving>,
    /// 0..n_ranks, the targets of a body in no cell.
    all_ranks: Vec<u32>,
    packed: bool,
    /// The flags of this rank's last pack.
    flags: u16,
    /// `DemStatistics::steps` at the last unpack.
    last_exchange: Option<u64>,
    /// The held coupling state of the migrants the last unpack received, by id
    /// ([`Partition::take_arrived_held`]).
    arrived_held: Vec<(u64, Held)>,
}

impl Partition {
    /// The partition of `mesh` given by `cell_rank` (one rank per cell) as seen by `rank` of
    /// `n_ranks`, for bodies of bounding radius at most `max_bounding_radius` [m] and lists of
    /// skin `skin` [m]: two cells are in reach when their bounding spheres (centre, farthest
    /// point) are within `2 max_bounding_radius + skin` of each other (docs/parallel.md).
    pub fn new(mesh: &Mesh, cell_rank: Vec<u32>, rank: u32, n_ranks: u32, max_bounding_radius: f64, skin: f64) -> Result<Self, PartitionError> {
        let n = mesh.n_cells();
        if cell_rank.len() != n {
            return Err(PartitionError::CellCount { got: cell_rank.len(), expected: n });
        }
        if rank >= n_ranks {
            return Err(PartitionError::Rank { rank, n_ranks });
        }
        if let Some((cell, &r)) = cell_rank.iter().enumerate().find(|(_, &r)| r >= n_ranks) {
            return Err(PartitionError::CellRank { cell, rank: r, n_ranks });
        }
        for (what, value) in [("max_bounding_radius", max_bounding_radius), ("skin", skin)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(PartitionError::Length { what, value });
            }
        }
        // Cell bounding spheres: centre and farthest point, a hair larger against rounding.
        let centres = mesh.cell_centres();
        let radius = cell_bounding_radii(mesh);
        let reach = (2.0 * max_bounding_radius + skin) * (1.0 + 1e-9);
        let rmax = radius.iter().cloned().fold(0.0, f64::max);
        let h = (2.0 * rmax + reach).max(f64::MIN_POSITIVE);
        let bin = |x: &Vec3| ((x.x / h).floor() as i64, (x.y / h).floor() as i64, (x.z / h).floor() as i64);
        let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
        for (c, x) in centres.iter().enumerate() {
            grid.entry(bin(x)).or_default().push(c as u32);
        }
        let mut near_start = Vec::with_capacity(n + 1);
        let mut near = Vec::new();
        near_start.push(0);
        let mut found = vec![false; n_ranks as usize];
        for c in 0..n {
            found.iter_mut().for_each(|f| *f = false);
            let (bx, by, bz) = bin(&centres[c]);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(cells) = grid.get(&(bx + dx, by + dy, bz + dz)) else { continue };
                        for &d in cells {
                            let d = d as usize;
                            let r = cell_rank[d];
                            if r != cell_rank[c] && !found[r as usize] && (centres[c] - centres[d]).norm() <= radius[c] + radius[d] + reach {
                                found[r as usize] = true;
                            }
                        }
                    }
                }
            }
            near.extend((0..n_ranks).filter(|&r| found[r as usize]));
            near_start.push(near.len() as u32);
        }
        Ok(Self { rank, n_ranks, cell_rank, near_start, near, max_bounding_radius, skin, leaving: Vec::new(), all_ranks: (0..n_ranks).collect(), packed: false, flags: 0, last_exchange: None, arrived_held: Vec::new() })
    }

    /// This rank.
    pub fn rank(&self) -> u32 {
        self.rank
    }

    pub fn n_ranks(&self) -> u32 {
        self.n_ranks
    }

    /// The rank owning the bodies of cell `cell` (`u32::MAX`, no cell: none).
    pub fn owner_of_cell(&self, cell: u32) -> Option<u32> {
        self.cell_rank.get(cell as usize).copied()
    }

    /// The ranks other than its own within reach of cell `cell`, ascending.
    pub fn near_ranks(&self, cell: u32) -> &[u32] {
        let c = cell as usize;
        &self.near[self.near_start[c] as usize..self.near_start[c + 1] as usize]
    }

    /// Adds `rank` to the near ranks of every cell of another rank whose bounding sphere
    /// meets the box `lo`..`hi` [m], so that a body of such a cell is a ghost on `rank` at
    /// every exchange: the injecting rank's view of the injector's region
    /// (`coupled::decomposed`, docs/parallel.md "Injection").
    pub fn reach_box(&mut self, mesh: &Mesh, rank: u32, lo: Vec3, hi: Vec3) {
        let n = self.cell_rank.len();
        let centres = mesh.cell_centres();
        let mut near: Vec<Vec<u32>> = (0..n).map(|c| self.near_ranks(c as u32).to_vec()).collect();
        let radii = cell_bounding_radii(mesh);
        for (c, list) in near.iter_mut().enumerate() {
            if self.cell_rank[c] == rank || list.contains(&rank) {
                continue;
            }
            let x = centres[c];
            let radius = radii[c];
            // Distance from the centre to the box.
            let d = (lo - x).sup(&(x - hi)).sup(&Vec3::zeros()).norm();
            if d <= radius {
                list.push(rank);
                list.sort_unstable();
            }
        }
        self.near_start.clear();
        self.near.clear();
        self.near_start.push(0);
        for list in near {
            self.near.extend(list);
            self.near_start.push(self.near.len() as u32);
        }
    }

    /// Makes a world that holds every body (built from the whole case) this rank's: the bodies
    /// of other ranks' cells are removed (those in no cell stay with rank 0). The ghosts come
    /// with the first exchange, which must precede the first step; the forces the world holds
    /// (`DemPipeline::prime` with all bodies) are those of the whole set, as the next
    /// half-kick needs them.
    pub fn adopt(&self, w: &mut DemWorld, pipe: &mut DemPipeline) {
        w.ghost.resize(w.bodies.len(), false);
        let drop: Vec<usize> = (0..w.bodies.len()).filter(|&i| self.owner_of_cell(w.cell[i]).unwrap_or(0) != self.rank).collect();
        if !drop.is_empty() {
            w.remove_bodies(&drop);
            pipe.bodies_changed();
        }
        w.stats.particles = w.owned_bodies();
    }

    /// Step 1 of the module doc: the buffers to send, one per rank (`[rank]` is an empty
    /// message). Records are in ascending id order.
    pub fn pack(&mut self, w: &mut DemWorld, p: &DemParams) -> Result<Vec<Vec<u8>>, PartitionError> {
        self.pack_flagged(w, p, 0)
    }

    /// [`Partition::pack`] with `flags` in every message's header (`wire::FLAG_OUTFLOW_DUE`);
    /// [`Partition::unpack`] reports them or-ed over the ranks.
    pub fn pack_flagged(&mut self, w: &mut DemWorld, p: &DemParams, flags: u16) -> Result<Vec<Vec<u8>>, PartitionError> {
        self.pack_held(w, p, flags, &|_| Held::default())
    }

    /// [`Partition::pack_flagged`] with each migrant's held coupling state `held(id)` (the
    /// coupled engine's `fluidStep` weights and forces, which the new owner continues; the
    /// receiver's [`Partition::take_arrived_held`] returns them).
    pub fn pack_held(&mut self, w: &mut DemWorld, p: &DemParams, flags: u16, held: &dyn Fn(u64) -> Held) -> Result<Vec<Vec<u8>>, PartitionError> {
        self.flags = flags;
        if let Some(s) = self.last_exchange.filter(|&s| w.stats.steps > s + 1) {
            return Err(PartitionError::Skipped { steps: w.stats.steps - s });
        }
        let n = w.bodies.len();
        w.ghost.resize(n, false);
        w.bend_state.resize(n, super::engine::BEND_UNSEEN);
        let Some(of) = &w.outflow else { return Err(PartitionError::NoMesh) };
        if let Some(t) = w.templates.iter().find(|t| t.clump.bounding_radius > self.max_bounding_radius) {
            return Err(PartitionError::BoundingRadius { got: t.clump.bounding_radius, limit: self.max_bounding_radius });
        }
        let b = &w.bodies;
        let limit = 0.5 * self.skin * (1.0 - 1e-6);
        let mut sends: Vec<Vec<BodyRecord>> = vec![Vec::new(); self.n_ranks as usize];
        let mut migrant = vec![false; n];
        let mut leaving = std::mem::take(&mut self.leaving);
        leaving.clear();
        // Body i's entries of several arrays, some of them written.
        #[allow(clippy::needless_range_loop)]
        for i in 0..n {
            if w.ghost[i] {
                continue;
            }
            // Located every exchange, so that its cell holds its centre now (the rule's premise).
            let located = match of.locate(&b.position[i], w.cell[i]) {
                Some(c) => {
                    w.cell[i] = c;
                    true
                }
                None => false,
            };
            // The next half-kick and drift (`integrator::kick_drift`) move it by dt |v + F dt/(2m)|.
            let inv_m = b.inertia[b.template[i] as usize].inverse_mass();
            let drift = ((b.velocity[i] + b.force[i] * (0.5 * p.dt * inv_m)) * p.dt).norm();
            if drift.is_nan() || drift > limit {
                return Err(PartitionError::TooFast { id: b.ids[i], drift, limit: 0.5 * self.skin });
            }
            // The owner, and the other ranks in reach (the owner is not among them).
            let (cell, owner, near): (u32, u32, &[u32]) = match self.owner_of_cell(w.cell[i]).filter(|_| located) {
                Some(o) => (w.cell[i], o, self.near_ranks(w.cell[i])),
                // In no cell (it left the mesh; the outflow step removes it): kept, copied to
                // all as a body of no cell.
                None => (u32::MAX, self.rank, &self.all_ranks),
            };
            let record = |kind| body_record(w, i, kind, cell);
            for &r in near.iter().filter(|&&r| r != self.rank && r != owner) {
                sends[r as usize].push(record(RecordKind::Ghost));
            }
            if owner != self.rank {
                sends[owner as usize].push(record(RecordKind::Migrant));
                migrant[i] = true;
                leaving.push(Leaving { id: b.ids[i], keep_as_ghost: near.contains(&self.rank) });
            }
        }
        self.leaving = leaving;
        if !self.leaving.is_empty() {
            // The migrants' histories, by global id (index order is id order).
            let by_id = histories_by_id(w, &migrant);
            for r in sends.iter_mut().flat_map(|s| s.iter_mut()).filter(|r| r.kind == RecordKind::Migrant) {
                if let Some((p, wl)) = by_id.get(&r.id) {
                    (r.pairs, r.walls) = (p.clone(), wl.clone());
                }
                r.held = held(r.id);
            }
        }
        self.packed = true;
        Ok(sends.iter().enumerate().map(|(k, recs)| wire::encode_flagged(self.rank, k as u32, flags, recs)).collect())
    }

    /// The held coupling state of the migrants the last [`Partition::unpack`] received, by id
    /// ascending (empty ones included; taken: a second call returns none).
    pub fn take_arrived_held(&mut self) -> Vec<(u64, Held)> {
        std::mem::take(&mut self.arrived_held)
    }

    /// Step 3 of the module doc, with `recv[k]` the buffer rank k sent this rank. The buffers
    /// are all decoded and checked before the world changes: an error leaves it as it was.
    pub fn unpack(&mut self, w: &mut DemWorld, pipe: &mut DemPipeline, recv: &[&[u8]]) -> Result<ExchangeReport, PartitionError> {
        if !self.packed {
            return Err(PartitionError::NotPacked);
        }
        if recv.len() != self.n_ranks as usize {
            return Err(PartitionError::Buffers { got: recv.len(), expected: self.n_ranks as usize });
        }
        w.ghost.resize(w.bodies.len(), false);
        let n_cells = self.cell_rank.len();
        let index_of = |ids: &[u64], id: u64| ids.binary_search(&id).ok();
        let leaving: HashMap<u64, bool> = self.leaving.iter().map(|l| (l.id, l.keep_as_ghost)).collect();
        let mut incoming: BTreeMap<u64, BodyRecord> = BTreeMap::new();
        let mut flags = self.flags;
        for (slot, buf) in recv.iter().enumerate() {
            let m = wire::decode(buf).map_err(|source| PartitionError::Wire { slot, source })?;
            flags |= m.flags;
            let bad = |what: String| Err(PartitionError::Message { slot, what });
            if m.from as usize != slot || m.to != self.rank {
                return bad(format!("says it is from rank {} to rank {}, not from {slot} to {}", m.from, m.to, self.rank));
            }
            if slot == self.rank as usize && !m.records.is_empty() {
                return bad(format!("is this rank's own and holds {} bodies", m.records.len()));
            }
            for r in m.records {
                if r.template as usize >= w.templates.len() {
                    return bad(format!("has particle {} of template {}, of {} templates", r.id, r.template, w.templates.len()));
                }
                if r.cell != u32::MAX && r.cell as usize >= n_cells {
                    return bad(format!("has particle {} in cell {}, of {n_cells} cells", r.id, r.cell));
                }
                let owner = self.owner_of_cell(r.cell);
                match r.kind {
                    RecordKind::Migrant if owner != Some(self.rank) => return bad(format!("hands over particle {} in cell {} of rank {:?}, not of this rank {}", r.id, r.cell, owner, self.rank)),
                    RecordKind::Ghost if owner == Some(self.rank) => return bad(format!("sends a ghost of particle {} in cell {}, which this rank owns", r.id, r.cell)),
                    _ => {}
                }
                let n_spheres = w.templates[r.template as usize].clump.radii.len() as u32;
                let own_sphere_ok = r.pairs.iter().all(|p| if p.id_lo == r.id { p.sphere_lo < n_spheres } else { p.sphere_hi < n_spheres }) && r.walls.iter().all(|h| h.sphere < n_spheres);
                if !own_sphere_ok {
                    return bad(format!("has a contact history of particle {} naming a sub-sphere beyond its {n_spheres}", r.id));
                }
                if let Some(c) = r.held.weights.iter().flatten().map(|h| h.cell).chain(r.held.fluid.iter().map(|f| f.cell)).find(|&c| c as usize >= n_cells) {
                    return bad(format!("has held cell weights or forces of particle {} in cell {c}, of {n_cells} cells", r.id));
                }
                if let Some(i) = index_of(&w.bodies.ids, r.id) {
                    if !w.ghost[i] && !leaving.contains_key(&r.id) {
                        return bad(format!("sends particle {}, which this rank owns", r.id));
                    }
                    if w.bodies.template[i] != r.template {
                        return bad(format!("has particle {} of template {}, held here with template {}", r.id, r.template, w.bodies.template[i]));
                    }
                }
                let id = r.id;
                if incoming.insert(id, r).is_some() {
                    return bad(format!("sends particle {id}, which another rank sent too"));
                }
            }
        }
        let mut report = ExchangeReport { migrated_out: self.leaving.len(), flags, ..Default::default() };
        // Removed: stale ghosts, and bodies that left and are out of reach.
        let n = w.bodies.len();
        let mut drop = Vec::new();
        for i in 0..n {
            let id = w.bodies.ids[i];
            let gone = match leaving.get(&id) {
                Some(&keep) => !keep,
                None => w.ghost[i] && !incoming.contains_key(&id),
            };
            if gone {
                drop.push(i);
                report.ghosts_dropped += usize::from(w.ghost[i]);
            }
        }
        if !drop.is_empty() {
            w.remove_bodies(&drop);
        }
        // Kept bodies: those that left become ghosts; the received ones are updated in place.
        for i in 0..w.bodies.len() {
            let id = w.bodies.ids[i];
            if leaving.contains_key(&id) {
                w.ghost[i] = true;
                w.wall_touch[i] = false;
            }
            if let Some(r) = incoming.get(&id) {
                set_state(w, i, r);
            }
        }
        // New bodies, attached in id order (the incremental list path).
        let mut add = DetachedBodies::empty_like(&w.bodies);
        for r in incoming.values().filter(|r| index_of(&w.bodies.ids, r.id).is_none()) {
            let b = &mut add.bodies;
            b.ids.push(r.id);
            b.template.push(r.template);
            b.position.push(r.position);
            b.orientation.push(r.orientation);
            b.velocity.push(r.velocity);
            b.omega_body.push(r.omega_body);
            b.force.push(r.force);
            b.torque.push(r.torque);
            add.cell.push(r.cell);
            add.bend_state.push(r.bend_state);
            report.ghosts_added += usize::from(r.kind == RecordKind::Ghost);
        }
        let attached = !add.is_empty();
        if attached {
            w.attach_bodies(&add);
            w.ghost.resize(w.bodies.len(), false);
            for r in incoming.values() {
                if let Some(i) = index_of(&w.bodies.ids, r.id) {
                    set_state(w, i, r);
                }
            }
        }
        // The migrants' histories replace whatever this rank had for them (a ghost's pairs with
        // other ghosts may have begun while one of them was not here); pairs with bodies not
        // here are not in contact in the next step (the ghost rule) and are dropped.
        let migrants: Vec<&BodyRecord> = incoming.values().filter(|r| r.kind == RecordKind::Migrant).collect();
        report.migrated_in = migrants.len();
        self.arrived_held = migrants.iter().map(|r| (r.id, r.held.clone())).collect();
        if !migrants.is_empty() {
            let ids = &w.bodies.ids;
            let mut marked = vec![false; ids.len()];
            let (mut pairs, mut walls) = (Vec::new(), Vec::new());
            for r in &migrants {
                let Some(i) = index_of(ids, r.id) else { continue };
                marked[i] = true;
                for h in &r.pairs {
                    if let (Some(a), Some(b)) = (index_of(ids, h.id_lo), index_of(ids, h.id_hi)) {
                        pairs.push((PairKey { body_i: a as u32, body_j: b as u32, sphere_i: h.sphere_lo, sphere_j: h.sphere_hi }, h.displacement));
                    }
                }
                for h in &r.walls {
                    walls.push((WallKey { body: i as u32, sphere: h.sphere, feature: h.feature }, h.memory));
                }
            }
            report.histories_moved = pairs.len() + walls.len();
            w.contacts.replace_histories_of(&marked, pairs, walls);
        }
        if !drop.is_empty() || attached {
            pipe.bodies_changed();
        }
        report.ghosts = w.ghost.iter().filter(|&&g| g).count();
        w.stats.particles = w.owned_bodies();
        self.leaving.clear();
        self.packed = false;
        self.last_exchange = Some(w.stats.steps);
        Ok(report)
    }
}

/// Body `i` takes the state of record `r`: a ghost, or owned here (a migrant).
fn set_state(w: &mut DemWorld, i: usize, r: &BodyRecord) {
    let b = &mut w.bodies;
    b.position[i] = r.position;
    b.orientation[i] = r.orientation;
    b.velocity[i] = r.velocity;
    b.omega_body[i] = r.omega_body;
    b.force[i] = r.force;
    b.torque[i] = r.torque;
    w.cell[i] = r.cell;
    w.bend_state[i] = r.bend_state;
    let ghost = r.kind == RecordKind::Ghost;
    w.ghost[i] = ghost;
    w.wall_touch[i] = !ghost && r.wall_touch;
}

/// The contact histories of the marked bodies as a migrant record carries them (by global
/// ids): each pair under both of its bodies that are marked, each wall contact under its body.
pub fn histories_by_id(w: &DemWorld, marked: &[bool]) -> BTreeMap<u64, (Vec<PairRecord>, Vec<WallRecord>)> {
    let (pairs, walls) = w.contacts.histories_of(marked);
    let ids = &w.bodies.ids;
    let mut by_id: BTreeMap<u64, (Vec<PairRecord>, Vec<WallRecord>)> = BTreeMap::new();
    for (k, d) in pairs {
        let rec = PairRecord { id_lo: ids[k.body_i as usize], id_hi: ids[k.body_j as usize], sphere_lo: k.sphere_i, sphere_hi: k.sphere_j, displacement: d };
        for body in [k.body_i, k.body_j] {
            if marked[body as usize] {
                by_id.entry(ids[body as usize]).or_default().0.push(rec);
            }
        }
    }
    for (k, m) in walls {
        by_id.entry(ids[k.body as usize]).or_default().1.push(WallRecord { sphere: k.sphere, feature: k.feature, memory: m });
    }
    by_id
}

/// Each cell's bounding sphere radius about its centre (m): the farthest of its points, a hair
/// larger against rounding. The reach of ghosts, the injector's box and the fluid halo use it.
pub fn cell_bounding_radii(mesh: &Mesh) -> Vec<f64> {
    let centres = mesh.cell_centres();
    (0..mesh.n_cells())
        .map(|c| {
            let x = centres[c];
            let far = mesh.cell_faces(c).iter().flat_map(|&f| mesh.faces().face(f as usize)).map(|&p| (mesh.points()[p as usize] - x).norm()).fold(0.0, f64::max);
            far * (1.0 + 1e-9) + 1e-15
        })
        .collect()
}
