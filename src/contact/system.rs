//! The contact pipeline of one step: (re)build neighbour lists if needed, particle-particle
//! contacts per candidate body pair, particle-wall contacts per body, forces and torques
//! accumulated per body in a fixed order, histories carried to the next step.
//!
//! Determinism: each candidate body pair that touches sums its sub-sphere contacts (in
//! sub-sphere order) into its chunk's compact list of touching pairs, in parallel; the lists are
//! then scattered onto the bodies in ascending pair order (in parallel over fixed ranges of
//! bodies, each range scanning all lists and keeping its own bodies), and wall contacts are added
//! sequentially in body order. No sum depends on how the work was split, so results are bit-identical whatever
//! the number of threads.

use rayon::prelude::*;

use super::history::{HistoryTable, PairKey, WallKey, WallMemory};
use super::kernel::{hertz_mindlin, rotate_into_tangent_plane, KernelInput, KernelOutput};
use super::body_view::{hulls_overlap, point_segment_distance2, sphere_in_capsule, BodyView, Capsules};
use super::error::ContactError;
use super::events::{StepStats, WallContactEvent};
use super::group_damping::{damping_mass, ClumpDamping, StiffnessGroup};
use super::material::{harmonic, MaterialTable, PairCoefficients};
use super::neighbour::{add_pairs, build_pair_list_and_grid, build_wall_lists, wall_row, BuiltGrid, PairGrid, PairList, WallGrid, WallLists};
use super::params::ContactParams;
use super::triangle::closest_point_on_triangle;
use super::wall_contact::{sphere_wall_gap, sphere_wall_touches, WallTouch};
use super::wall_mesh::WallMesh;
use crate::math::Vec3;
use crate::mesh::WallTriangle;


mod lists;
mod pair_gaps;
mod walls;

pub use pair_gaps::{motion_bound, rotation_chord};
use pair_gaps::{PairGap, PairGaps, WallGap};

/// Largest wall candidate list prefiltered on the stack for a clump.
const WALL_NEAR_CAP: usize = 64;

/// Wall-touching bodies per parallel work item (fixed, like [`PAIR_CHUNK`]).
const WALL_CHUNK: usize = 256;

/// Candidate pairs per parallel work item (fixed, so the split never depends on the threads).
const PAIR_CHUNK: usize = 1024;

/// Sum of the sub-sphere contacts of one touching body pair (i < j): force on i (j gets the
/// opposite), torques on i and j about their centres.
#[derive(Clone, Copy, Default)]
struct PairSum {
    force: Vec3,
    torque_i: Vec3,
    torque_j: Vec3,
    i: u32,
    j: u32,
}

/// What every sub-sphere contact of one body pair shares.
struct PairContext<'a, 'b> {
    b: &'a BodyView<'b>,
    i: usize,
    j: usize,
    c: &'a PairCoefficients,
    m_star: f64,
    dt: f64,
}

/// Wall contacts of a chunk of bodies: events and histories in (body, sphere) order, and one
/// force/torque sum per body that touches a wall; kept from step to step (cleared, not freed).
#[derive(Default)]
struct WallChunk {
    events: Vec<WallContactEvent>,
    hist: Vec<(WallKey, WallMemory)>,
    sums: Vec<(u32, Vec3, Vec3)>,
    scratch: Vec<WallTouch>,
    pending: Vec<PendingWall>,
    /// Clumps with wall candidates: skipped by their gap bound, and tested.
    skipped: u64,
    tested: u64,
}

/// Particle-particle scratch of a chunk of candidate pairs, kept from step to step: the
/// histories it produced (key order), the sums of its touching pairs (pair order; only those,
/// so the scatter reads a compact list instead of one slot per candidate), how many of those
/// began this step, and the lens list of sub-spheres.
#[derive(Default)]
struct PairChunk {
    hist: Vec<(PairKey, Vec3)>,
    sums: Vec<PairSum>,
    new_pairs: usize,
    /// Pairs whose hulls overlapped: skipped by their gap bound, and tested.
    skipped: u64,
    tested: u64,
    lens: Vec<u32>,
    touches: Vec<SphereTouch>,
}

/// The geometry of one touching sub-sphere pair, found before any force so that the damping
/// of a body pair's group can depend on all of them (`group_damping`).
#[derive(Clone, Copy)]
struct SphereTouch {
    /// Sphere indices in the sphere arrays and local to their bodies.
    a: u32,
    bb: u32,
    la: u32,
    lb: u32,
    /// Unit normal from sphere bb to sphere a.
    normal: Vec3,
    overlap: f64,
    /// Contact point [m].
    point: Vec3,
    /// R* of the two spheres [m].
    r_star: f64,
    /// Normal stiffness S_n [N/m], set where a group needs it.
    stiffness: f64,
}

/// A wall contact of one sub-sphere, found before any force of its body (`group_damping`).
#[derive(Clone, Copy)]
struct PendingWall {
    sphere: u32,
    local: u32,
    touch: WallTouch,
    /// The history it continues, if any.
    disp: Option<Vec3>,
    /// Normal stiffness S_n [N/m], set where a group needs it.
    stiffness: f64,
}

/// What the next [`ContactSystem::compute`] does to the neighbour lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ListPlan {
    /// Nothing: the lists stand.
    Current,
    /// Nothing more: the lists stand, renumbered since the last `compute` (`remap_bodies`).
    Renumbered,
    /// Bodies without lists (added, or filling a slot of `remap_bodies`) get theirs; the
    /// others keep theirs (`ContactSystem::add_bodies`).
    Add,
    /// Every list built anew.
    Full,
}

/// The contact pipeline: walls, material coefficients, neighbour lists, contact histories.
///
/// # Neighbour lists: full rebuilds and incremental updates
/// Each body `i` has a build position `built_at[i]` [m], where its lists were made. The lists
/// stand while every body lies within `skin/2` of its own `built_at` (`lists_due`); once one
/// does not, every list is built anew at the current centres (a full rebuild). Bodies removed
/// or renumbered (`remap_bodies`) do not rebuild: their pairs and wall lists are dropped, the
/// others renumbered (the pair list re-sorted if the order changed, so it stays in the
/// canonical order of a full build). A body added to standing lists (`add_bodies`) gets
/// `built_at[k]` = its centre now, its wall list made there, and the pairs `(i, k)` with
/// `|built_at[i] - built_at[k]| < rb_i + rb_k + skin`: the cut of a full build, evaluated at the
/// build positions of both (the grid of the last full rebuild, `PairGrid`, kept with it, and a
/// hashed grid of the bodies added since, `BuiltGrid`, find them without visiting the other
/// bodies).
///
/// Why no contact is missed, whatever the build times. Take two bodies i and j at any step
/// before the next full rebuild, and let b_i, b_j be their build positions. The later of the
/// two builds tested the pair at (b_i, b_j); if it was not listed, `|b_i - b_j| >= rb_i + rb_j +
/// skin`. Both bodies are still within `skin/2` of their own build position (otherwise the
/// lists were rebuilt), so `|x_i - x_j| >= |b_i - b_j| - |x_i - b_i| - |x_j - b_j| >= rb_i + rb_j`:
/// their bounding spheres do not overlap and no sub-sphere pair can touch. A wall triangle
/// left out of body i's list was farther than `rb_i + skin/2` from b_i, so it is still farther
/// than `rb_i` (walls are static). Renumbering changes no position and no cut. The argument
/// never compares the two build times: mixed build times are as safe as one.
///
/// Results do not depend on the lists beyond that: a step's forces come only from touching
/// pairs, summed in ascending pair order, and each body's wall touches are found from its
/// candidate triangles by a rule that depends only on the touching ones (sorted by overlap,
/// ties by triangle index: `wall_contact`), so lists of other build times give the same bits
/// as a full rebuild at every change (`set_full_rebuilds`, the reference of the tests).
pub struct ContactSystem {
    params: ContactParams,
    n_classes: usize,
    coeffs: Vec<PairCoefficients>,
    wall: WallMesh,
    wall_class: Vec<u16>,
    wall_grid: Option<WallGrid>,
    pairs: PairList,
    wall_lists: WallLists,
    /// Bodies with a non-empty wall candidate list, ascending.
    wall_bodies: Vec<u32>,
    built_at: Vec<Vec3>,
    /// Whether the lists (`pairs`, `wall_lists`, `built_at`) describe the bodies, apart from
    /// `unbuilt` and bodies beyond `built_at.len()`; false: the next `compute` rebuilds all.
    lists_valid: bool,
    /// Slots below `built_at.len()` that `remap_bodies` gave to bodies without lists, ascending.
    unbuilt: Vec<u32>,
    /// The lists were renumbered since the last `compute` (reported as `lists_updated`).
    renumbered: bool,
    /// Bodies given their lists by the last `add_bodies` (ascending): their bounding radii are
    /// checked by the next `compute`.
    fresh: Vec<u32>,
    /// The pair grid of the last full rebuild (its bodies at their build positions) and a
    /// grid of the bodies added since, for `add_bodies`.
    pair_grid: Option<PairGrid>,
    added_grid: Option<BuiltGrid>,
    /// `pair_grid` holds the bodies of the lists but those of `added_grid` (false after an
    /// import: the first addition makes it from `built_at`).
    grids_ready: bool,
    /// Rebuild every list at every change of the bodies, as before incremental updates
    /// ([`ContactSystem::set_full_rebuilds`]).
    full_rebuilds: bool,
    pair_history: HistoryTable<PairKey, Vec3>,
    wall_history: HistoryTable<WallKey, WallMemory>,
    events: Vec<WallContactEvent>,
    /// Per-chunk scratch, reused: a step allocates only when a chunk outgrows its buffers.
    pair_chunks: Vec<PairChunk>,
    wall_chunks: Vec<WallChunk>,
    rebuilds: usize,
    /// Incremental list updates so far (bodies added or renumbered without a full rebuild).
    updates: usize,
    /// What a [`ContactSystem::prebuild`] since the last `compute` did, which that `compute`
    /// then reports.
    prebuilt: Option<ListPlan>,
    /// A [`ContactSystem::will_rebuild`] since the last `compute` found the lists current: the
    /// next `compute` does not check them again.
    checked_current: bool,
    /// Per body, whether it is a ghost (a copy of a body another rank owns,
    /// [`ContactSystem::set_ghosts`]); empty: none is.
    ghost: Vec<bool>,
    /// Gap bounds of the candidate pairs (`pair_gaps`).
    gaps: PairGaps,
}

impl ContactSystem {
    /// Sets up the pipeline for `walls`, with the wall material class of each patch index
    /// `patch_class[patch]`, the particle and wall materials in `materials` (all pairs that can
    /// meet must have interactions) and the tuning `params`.
    pub fn new(walls: Vec<WallTriangle>, patch_class: &[u16], materials: &MaterialTable, params: ContactParams) -> Result<Self, ContactError> {
        if !(params.skin.is_finite() && params.skin > 0.0) {
            return Err(ContactError::BadParam { key: "skin", value: params.skin, hint: "must be a finite length > 0 m" });
        }
        if params.rolling_omega_eps.is_nan() || params.rolling_omega_eps <= 0.0 {
            return Err(ContactError::BadParam { key: "rolling_omega_eps", value: params.rolling_omega_eps, hint: "must be > 0 rad/s" });
        }
        let coeffs = materials.coefficient_matrix()?;
        let n_classes = materials.len();
        let mut wall_class = Vec::with_capacity(walls.len());
        for t in &walls {
            let class = patch_class.get(t.patch as usize).copied().unwrap_or(u16::MAX) as usize;
            if class >= n_classes {
                return Err(ContactError::BadClass { what: "wall patch", index: t.patch as usize, class, len: n_classes });
            }
            wall_class.push(class as u16);
        }
        Ok(ContactSystem {
            params,
            n_classes,
            coeffs,
            wall: WallMesh::new(walls),
            wall_class,
            wall_grid: None,
            pairs: PairList::default(),
            wall_lists: WallLists::default(),
            wall_bodies: Vec::new(),
            built_at: Vec::new(),
            lists_valid: false,
            unbuilt: Vec::new(),
            renumbered: false,
            fresh: Vec::new(),
            pair_grid: None,
            added_grid: None,
            grids_ready: false,
            // For benchmarks of whole runs only (docs/contacts.md): the reference path.
            full_rebuilds: std::env::var_os("ERODEM_FULL_LIST_REBUILDS").is_some_and(|v| v == "1"),
            pair_history: HistoryTable::default(),
            wall_history: HistoryTable::default(),
            events: Vec::new(),
            pair_chunks: Vec::new(),
            wall_chunks: Vec::new(),
            rebuilds: 0,
            updates: 0,
            prebuilt: None,
            checked_current: false,
            ghost: Vec::new(),
            // For benchmarks of whole runs only: the path without gap bounds.
            gaps: PairGaps::new(std::env::var_os("ERODEM_NO_PAIR_GAPS").is_some_and(|v| v == "1")),
        })
    }

    /// Marks the ghost bodies of the next [`ContactSystem::compute`] (`mask[i]`, one entry per
    /// body, or empty for none; `dem::partition`): a ghost takes part in particle-particle
    /// contacts but has no wall contact (no force, event or history), a pair whose lower body
    /// is a ghost is not counted in `particle_contacts` and `new_pair_contacts` (the rank that
    /// owns the lower body counts it), and the caller discards the forces on ghosts.
    pub fn set_ghosts(&mut self, mask: &[bool]) {
        self.ghost.clear();
        if mask.iter().any(|&g| g) {
            self.ghost.extend_from_slice(mask);
        }
    }

    #[inline]
    fn is_ghost(&self, i: usize) -> bool {
        self.ghost.get(i).copied().unwrap_or(false)
    }

    /// The wall contacts of the last step, ordered by (body, sphere).
    pub fn wall_events(&self) -> &[WallContactEvent] {
        &self.events
    }

    /// The Verlet skin of the neighbour lists [m].
    pub fn skin(&self) -> f64 {
        self.params.skin
    }

    /// The wall mesh with its topology.
    pub fn wall_mesh(&self) -> &WallMesh {
        &self.wall
    }

    /// Number of full neighbour-list builds so far.
    pub fn rebuilds(&self) -> usize {
        self.rebuilds
    }

    /// Computes all contact forces and torques of the step and **adds** them to `force` [N] and
    /// `torque` [N m] (per body, about its centre of mass, world frame). `dt` [s] is the step the
    /// tangential displacements grow by. Wall contacts are then in [`ContactSystem::wall_events`].
    pub fn compute(&mut self, b: &BodyView, dt: f64, force: &mut [Vec3], torque: &mut [Vec3]) -> Result<StepStats, ContactError> {
        b.check()?;
        let n = b.len();
        for (what, got) in [("force", force.len()), ("torque", torque.len())] {
            if got != n {
                return Err(ContactError::Shape { what, got, expected: n });
            }
        }
        if let Some((i, &c)) = b.material.iter().enumerate().find(|(_, &c)| c as usize >= self.n_classes) {
            return Err(ContactError::BadClass { what: "body", index: i, class: c as usize, len: self.n_classes });
        }
        let t0 = std::time::Instant::now();
        let prebuilt = self.prebuilt.take();
        if prebuilt.is_some() && self.built_at.len() != n {
            return Err(ContactError::Shape { what: "body centres of the prebuilt lists", got: self.built_at.len(), expected: n });
        }
        // The caller's `will_rebuild` found the lists current for these centres: no second pass.
        let checked = std::mem::take(&mut self.checked_current) && self.built_at.len() == n;
        let plan = match prebuilt {
            Some(p) => p,
            None if checked => ListPlan::Current,
            None => self.lists_due(b.position),
        };
        // Bounding radii are checked at rebuilds (amortised) and for added bodies: a too small
        // one hides contacts. Lists prebuilt in full were vouched for by the caller.
        let need = |i: usize| b.spheres(i).map(|a| (b.sphere_position[a] - b.position[i]).norm() + b.sphere_radius[a]).fold(0.0, f64::max);
        let too_small = |i: usize| need(i) > b.bounding_radius[i] * (1.0 + 1e-9);
        let bad = match (plan, prebuilt) {
            (ListPlan::Full, None) => (0..n).into_par_iter().find_first(|&i| too_small(i)),
            _ => None,
        };
        if let Some(i) = bad {
            return Err(ContactError::BoundingRadius { body: i, given: b.bounding_radius[i], needed: need(i) });
        }
        if prebuilt.is_none() {
            self.apply_plan(plan, b.position, b.bounding_radius);
        }
        if let Some(&i) = self.fresh.iter().find(|&&i| too_small(i as usize)) {
            let i = i as usize;
            return Err(ContactError::BoundingRadius { body: i, given: b.bounding_radius[i], needed: need(i) });
        }
        self.fresh.clear();
        self.renumbered = false;
        let rebuilt = plan == ListPlan::Full;
        let lists_updated = matches!(plan, ListPlan::Add | ListPlan::Renumbered);

        let t1 = std::time::Instant::now();
        // Fixed-size chunks of the sorted candidate list: each chunk's contacts come out in key
        // order, so its history lookups walk a cursor instead of searching the whole table.
        let mut pair_chunks = std::mem::take(&mut self.pair_chunks);
        // One thread: the pairs in order into one buffer, and each touching pair's sum added to
        // its two bodies at once. That is the order of the scatter below (ascending pairs), so
        // the results are those of any other thread count, bit for bit, without writing every
        // sum out and reading it back (the scatter and the history copy were a fifth of a
        // settled 32,000 bed: memory traffic); the buffer's histories, all of them in key order,
        // then become the table.
        let serial = rayon::current_num_threads() == 1;
        // Gap bounds of clump pairs (`pair_gaps`), kept beside the list in its order.
        let use_gaps = !self.gaps.off && !b.orientation.is_empty();
        let mut gaps = if use_gaps {
            self.gaps.pairs.sync(&self.pairs.pairs, plan == ListPlan::Current);
            std::mem::take(&mut self.gaps.pairs.entries)
        } else {
            self.gaps.clear();
            Vec::new()
        };
        if serial {
            pair_chunks.resize_with(1, PairChunk::default);
            let buf = &mut pair_chunks[0];
            buf.hist.clear();
            buf.sums.clear();
            buf.new_pairs = 0;
            let mut cursor = 0;
            for (k, &(i, j)) in self.pairs.pairs.iter().enumerate() {
                self.body_pair(b, i as usize, j as usize, dt, &mut cursor, buf, gaps.get_mut(k));
                if let Some(s) = buf.sums.pop() {
                    let (i, j) = (s.i as usize, s.j as usize);
                    force[i] += s.force;
                    torque[i] += s.torque_i;
                    force[j] -= s.force;
                    torque[j] += s.torque_j;
                }
            }
        } else {
            pair_chunks.resize_with(self.pairs.pairs.len().div_ceil(PAIR_CHUNK), PairChunk::default);
            type Work<'a> = ((&'a [(u32, u32)], &'a mut PairChunk), &'a mut [PairGap]);
            let run = |((chunk, buf), gap): Work| {
                buf.hist.clear();
                buf.sums.clear();
                buf.new_pairs = 0;
                let mut cursor = match chunk.first() {
                    Some(&(i, j)) => self.pair_history.lower_bound(&PairKey { body_i: i, body_j: j, sphere_i: 0, sphere_j: 0 }),
                    None => 0,
                };
                for (k, &(i, j)) in chunk.iter().enumerate() {
                    self.body_pair(b, i as usize, j as usize, dt, &mut cursor, buf, gap.get_mut(k));
                }
            };
            let chunks = self.pairs.pairs.par_chunks(PAIR_CHUNK).zip(pair_chunks.par_iter_mut());
            if use_gaps {
                chunks.zip(gaps.par_chunks_mut(PAIR_CHUNK)).for_each(run);
            } else {
                chunks.for_each(|c| run((c, &mut [])));
            }
        }
        if use_gaps {
            self.gaps.pairs.entries = gaps;
        }
        for c in pair_chunks.iter_mut() {
            self.gaps.skipped += std::mem::take(&mut c.skipped);
            self.gaps.tested += std::mem::take(&mut c.tested);
        }
        let t2 = std::time::Instant::now();
        let mut wall_chunks = std::mem::take(&mut self.wall_chunks);
        if self.wall.is_empty() {
            wall_chunks.clear();
        } else {
            // Fixed chunks of the bodies that have wall candidates, in ascending order.
            wall_chunks.resize_with(self.wall_bodies.len().div_ceil(WALL_CHUNK), WallChunk::default);
            let mut gaps = if use_gaps {
                self.gaps.walls.sync(&self.wall_bodies, plan == ListPlan::Current);
                std::mem::take(&mut self.gaps.walls.entries)
            } else {
                Vec::new()
            };
            let run = |((chunk, out), gap): ((&[u32], &mut WallChunk), &mut [WallGap])| {
                out.events.clear();
                out.hist.clear();
                out.sums.clear();
                let mut cursor = match chunk.first() {
                    Some(&i) => self.wall_history.lower_bound(&WallKey { body: i, sphere: 0, feature: 0 }),
                    None => 0,
                };
                for (k, &i) in chunk.iter().enumerate() {
                    if !self.is_ghost(i as usize) {
                        self.body_walls(b, i as usize, dt, &mut cursor, out, gap.get_mut(k));
                    }
                }
            };
            let chunks = self.wall_bodies.par_chunks(WALL_CHUNK).zip(wall_chunks.par_iter_mut());
            if use_gaps {
                chunks.zip(gaps.par_chunks_mut(WALL_CHUNK)).for_each(run);
                self.gaps.walls.entries = gaps;
            } else {
                chunks.for_each(|c| run((c, &mut [])));
            }
            for c in wall_chunks.iter_mut() {
                self.gaps.wall_skipped += std::mem::take(&mut c.skipped);
                self.gaps.wall_tested += std::mem::take(&mut c.tested);
            }
        }
        let t3 = std::time::Instant::now();
        // Scatter the touching pairs in ascending pair order: every body receives its pairs'
        // contributions in that order whatever the split, so the sums do not depend on the
        // threads. Each task owns a range of bodies and scans the whole (compact) list.
        // (One thread added them in the pair loop already.)
        if !serial {
            let per_task = n.div_ceil(rayon::current_num_threads().max(1)).max(1);
            let chunks_ref = &pair_chunks;
            force.par_chunks_mut(per_task).zip(torque.par_chunks_mut(per_task)).enumerate().for_each(|(c, (fs, ts))| {
                let lo = c * per_task;
                let len = fs.len();
                for s in chunks_ref.iter().flat_map(|c| c.sums.iter()) {
                    let (i, j) = (s.i as usize, s.j as usize);
                    if let Some(k) = i.checked_sub(lo).filter(|&k| k < len) {
                        fs[k] += s.force;
                        ts[k] += s.torque_i;
                    }
                    if let Some(k) = j.checked_sub(lo).filter(|&k| k < len) {
                        fs[k] -= s.force;
                        ts[k] += s.torque_j;
                    }
                }
            });
        }
        let n_pair: usize = if self.ghost.is_empty() {
            pair_chunks.iter().map(|c| c.hist.len()).sum()
        } else {
            pair_chunks.iter().flat_map(|c| c.hist.iter()).filter(|(k, _)| !self.is_ghost(k.body_i as usize)).count()
        };
        // Pair results come out in key order (sorted pairs, sub-spheres ascending). Refilled
        // before t4 so that its time counts as particle contacts, not walls.
        if serial {
            // The old entries come back into the buffer, which the next step clears.
            self.pair_history.swap_entries(&mut pair_chunks[0].hist);
        } else {
            self.pair_history.refill_from_slices(pair_chunks.iter().map(|c| &c.hist[..]));
        }
        let t4 = std::time::Instant::now();
        let mut n_wall = 0;
        for c in &wall_chunks {
            for &(i, f, t) in &c.sums {
                force[i as usize] += f;
                torque[i as usize] += t;
            }
            n_wall += c.events.len();
        }
        let mut stats = StepStats {
            neighbour_seconds: (t1 - t0).as_secs_f64(),
            particle_seconds: (t2 - t1).as_secs_f64() + (t4 - t3).as_secs_f64(),
            wall_seconds: (t3 - t2).as_secs_f64(),
            particle_contacts: n_pair,
            wall_contacts: n_wall,
            new_pair_contacts: pair_chunks.iter().map(|c| c.new_pairs).sum(),
            rebuilt,
            lists_updated,
        };
        self.pair_chunks = pair_chunks;
        self.events.clear();
        for c in &wall_chunks {
            self.events.extend_from_slice(&c.events);
        }
        self.wall_history.refill_from_slices(wall_chunks.iter().map(|c| &c.hist[..]));
        self.wall_chunks = wall_chunks;
        stats.wall_seconds += t4.elapsed().as_secs_f64();
        Ok(stats)
    }

    #[inline]
    fn coeff(&self, a: u16, c: u16) -> &PairCoefficients {
        &self.coeffs[a as usize * self.n_classes + c as usize]
    }

    /// The contacts of candidate pair (i, j): their sum, if any, is pushed to `buf.sums`.
    /// The contacts of candidate pair (i, j); `gap`: its gap bound (`pair_gaps`), tested
    /// before and renewed after its sub-spheres are (clump pairs only).
    #[allow(clippy::too_many_arguments)]
    fn body_pair(&self, b: &BodyView, i: usize, j: usize, dt: f64, cursor: &mut usize, buf: &mut PairChunk, gap: Option<&mut PairGap>) {
        let (si, sj) = (b.spheres(i), b.spheres(j));
        if si.len() == 1 && sj.len() == 1 {
            // Two single spheres (the dense decks): the spheres' own distance test decides
            // alone, before the pair's coefficients and reduced mass are looked up (about half
            // the candidates of a bed do not touch). The hull test of the other path is looser
            // (a bounding radius holds its sphere, a capsule too: `hulls_overlap`), so skipping
            // it changes no result.
            let (a, bb) = (si.start, sj.start);
            let rs = b.sphere_radius[a] + b.sphere_radius[bb];
            let d2 = (b.sphere_position[a] - b.sphere_position[bb]).norm_squared();
            if d2 >= rs * rs || d2 == 0.0 {
                return;
            }
            let ctx = PairContext { b, i, j, c: self.coeff(b.material[i], b.material[j]), m_star: harmonic(b.mass[i], b.mass[j]), dt };
            let mut sum = PairSum { i: i as u32, j: j as u32, ..PairSum::default() };
            let mut continued = false;
            let PairChunk { hist, sums, new_pairs, .. } = buf;
            // A lone contact of two centred spheres: its arms lie along the normal, so the
            // effective mass is m* in both damping models.
            let touch = sphere_touch(b, a, bb, 0, 0, rs, d2);
            self.sphere_contact(&ctx, &touch, ctx.m_star, cursor, &mut sum, hist, &mut continued);
            *new_pairs += usize::from(!continued && !self.is_ghost(i));
            sums.push(sum);
            return;
        }
        let (xi, xj) = (b.position[i], b.position[j]);
        let (rbi, rbj) = (b.bounding_radius[i], b.bounding_radius[j]);
        let capsules = b.capsules();
        if !hulls_overlap(b.position, b.bounding_radius, capsules, i, j) {
            return;
        }
        // The sub-spheres cannot touch while the pair's motion since its gap bound stays below
        // it (`pair_gaps`: no result changes).
        let orient = gap.map(|g| (g, &b.orientation[i], &b.orientation[j]));
        if let Some((g, qi, qj)) = &orient {
            if g.holds(&xi, &xj, qi, qj, rbi, rbj) {
                buf.skipped += 1;
                return;
            }
        }
        buf.tested += 1;
        let track = orient.is_some();
        // With a bound to renew: the smallest sub-sphere gap (from `skin` down: larger gaps
        // need not be known to the last bit), from the sphere pairs compared and, for a sphere
        // outside the other body's hull, its gap to that hull (a sphere b inside hull H gives
        // |p_a - p_b| - r_a - r_b >= dist(p_a, H) - r_a: the hull holds b's sphere).
        let mut lower = self.params.skin;
        let mut touching = false;
        let outside_gap = |p: &Vec3, r: f64, k: usize, x: &Vec3, rb: f64| match capsules {
            Some(c) => point_segment_distance2(p, x, &c.axis[k]).sqrt() - c.radius[k] - r,
            None => (p - x).norm() - rb - r,
        };
        let ctx = PairContext { b, i, j, c: self.coeff(b.material[i], b.material[j]), m_star: harmonic(b.mass[i], b.mass[j]), dt };
        let PairChunk { hist, sums, new_pairs, lens, touches, .. } = buf;
        touches.clear();
        // Multi-sphere bodies: only spheres of j inside i's bounding sphere can touch i (the
        // lens where the bounding spheres overlap); list them once instead of testing all pairs.
        let use_lens = sj.len() > 1;
        lens.clear();
        // With capsules, the tighter hull filters the spheres instead (same order kept, so
        // the sums are those of the unfiltered loops).
        let inside = |p: &Vec3, r: f64, k: usize, x: &Vec3, rb: f64| match capsules {
            Some(c) => sphere_in_capsule(p, r, x, &c.axis[k], c.radius[k]),
            None => (p - x).norm_squared() < (rb + r) * (rb + r),
        };
        let renew = |g: Option<(&mut PairGap, &crate::math::Quat, &crate::math::Quat)>, lower: f64| {
            if let Some((g, qi, qj)) = g {
                g.store(&xi, &xj, qi, qj, rbi, rbj, lower);
            }
        };
        if use_lens {
            for bb in sj.clone() {
                let (p, r) = (b.sphere_position[bb], b.sphere_radius[bb]);
                if inside(&p, r, i, &xi, rbi) {
                    lens.push(bb as u32);
                } else if track {
                    lower = lower.min(outside_gap(&p, r, i, &xi, rbi));
                }
            }
            if lens.is_empty() {
                renew(orient, lower);
                return;
            }
        }
        let n_lens = lens.len();
        for a in si.clone() {
            let (pa, ra) = (b.sphere_position[a], b.sphere_radius[a]);
            // Only spheres of i inside j's hull can touch j.
            if !inside(&pa, ra, j, &xj, rbj) {
                if track {
                    lower = lower.min(outside_gap(&pa, ra, j, &xj, rbj));
                }
                continue;
            }
            let count = if use_lens { n_lens } else { sj.len() };
            // One loop over two index sources (the lens list or all of j's spheres).
            #[allow(clippy::needless_range_loop)]
            for k in 0..count {
                let bb = if use_lens { lens[k] as usize } else { sj.start + k };
                let rs = ra + b.sphere_radius[bb];
                let d2 = (pa - b.sphere_position[bb]).norm_squared();
                if d2 < rs * rs {
                    touching = true;
                    if d2 != 0.0 {
                        touches.push(sphere_touch(b, a, bb, (a - si.start) as u32, (bb - sj.start) as u32, rs, d2));
                    }
                } else if track && d2 < (rs + lower) * (rs + lower) {
                    lower = lower.min(d2.sqrt() - rs);
                }
            }
        }
        renew(orient, if touching { f64::NEG_INFINITY } else { lower });
        if touches.is_empty() {
            return;
        }
        // Second pass, in the same (key) order: forces with the damping of the group (a lone
        // contact is its own group: the effective mass at its point).
        let mode = self.params.clump_damping;
        let group = (mode == ClumpDamping::Group && touches.len() > 1).then(|| {
            let mut g = StiffnessGroup::new(xi);
            for t in touches.iter_mut() {
                t.stiffness = 2.0 * ctx.c.e_star * (t.r_star * t.overlap).sqrt();
                g.add(&t.point, &t.normal, t.stiffness);
            }
            g
        });
        let inverse_mass = |c: &Vec3, n: &Vec3| 1.0 / ctx.m_star + b.rotational_inverse_mass(i, c, n) + b.rotational_inverse_mass(j, c, n);
        let mut sum = PairSum { i: i as u32, j: j as u32, ..PairSum::default() };
        let mut continued = false;
        for t in touches.iter() {
            let m_star = match (&group, mode) {
                (_, ClumpDamping::PerSphere) => ctx.m_star,
                (None, _) => 1.0 / inverse_mass(&t.point, &t.normal),
                (Some(g), _) => {
                    let (k, c) = g.along(&t.normal);
                    damping_mass(inverse_mass(&c, &t.normal), t.stiffness, k)
                }
            };
            self.sphere_contact(&ctx, t, m_star, cursor, &mut sum, hist, &mut continued);
        }
        *new_pairs += usize::from(!continued && !self.is_ghost(i));
        sums.push(sum);
    }

    /// The contact `t` of body `ctx.i`'s sphere against body `ctx.j`'s, damped with the
    /// effective mass `m_star` [kg]: the kernel's force and torques are added to `sum`, the
    /// history to `hist`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn sphere_contact(&self, ctx: &PairContext, t: &SphereTouch, m_star: f64, cursor: &mut usize, sum: &mut PairSum, hist: &mut Vec<(PairKey, Vec3)>, continued: &mut bool) {
        let PairContext { b, i, j, c, dt, .. } = *ctx;
        let (a, bb) = (t.a as usize, t.bb as usize);
        let (xi, xj) = (b.position[i], b.position[j]);
        let (arm_i, arm_j) = (t.point - xi, t.point - xj);
        let (wi, wj) = (b.angular_velocity[i], b.angular_velocity[j]);
        let v_rel = (b.velocity[i] + wi.cross(&arm_i)) - (b.velocity[j] + wj.cross(&arm_j));
        let key = PairKey { body_i: i as u32, body_j: j as u32, sphere_i: t.la, sphere_j: t.lb };
        let old = self.pair_history.seek(cursor, &key).copied();
        *continued |= old.is_some();
        let mut disp = old.unwrap_or_else(Vec3::zeros);
        let k = hertz_mindlin(
            c,
            &KernelInput {
                normal: t.normal,
                overlap: t.overlap,
                r_star: t.r_star,
                m_star,
                relative_velocity: v_rel,
                relative_omega: wi - wj,
                rolling_omega_eps: self.params.rolling_omega_eps,
                dt,
            },
            &mut disp,
        );
        hist.push((key, disp));
        sum.force += k.force;
        // Rolling arms |cp - x|: a sphere centred on its body's centre has them in closed form
        // (ra - overlap/2 along the normal), which saves two square roots per contact.
        let (pa, pb) = (b.sphere_position[a], b.sphere_position[bb]);
        let (ra, rb) = (b.sphere_radius[a], b.sphere_radius[bb]);
        let (len_i, len_j) = if pa == xi && pb == xj { (ra - 0.5 * t.overlap, rb - 0.5 * t.overlap) } else { (arm_i.norm(), arm_j.norm()) };
        sum.torque_i += arm_i.cross(&k.force) + k.rolling_torque_per_arm * len_i;
        sum.torque_j += arm_j.cross(&(-k.force)) - k.rolling_torque_per_arm * len_j;
    }
}

/// The geometry of spheres `a` and `bb` (local indices `la`, `lb`), which overlap: `rs` is the
/// sum of their radii, `d2 > 0` the squared distance of their centres (`rs² > d2`).
#[inline(always)]
fn sphere_touch(b: &BodyView, a: usize, bb: usize, la: u32, lb: u32, rs: f64, d2: f64) -> SphereTouch {
    let (pa, pb) = (b.sphere_position[a], b.sphere_position[bb]);
    let (ra, rb) = (b.sphere_radius[a], b.sphere_radius[bb]);
    let dist = d2.sqrt();
    // One division, not three.
    let normal = (pa - pb) * (1.0 / dist);
    let overlap = rs - dist;
    // Contact point: middle of the overlap zone along the line of centres.
    let point = pb + normal * (rb - 0.5 * overlap);
    SphereTouch { a: a as u32, bb: bb as u32, la, lb, normal, overlap, point, r_star: harmonic(ra, rb), stiffness: 0.0 }
}
