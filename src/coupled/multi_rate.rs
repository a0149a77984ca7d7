//! Multi-rate sub-stepping of the coupled DEM engine (`coupling { multiRate on; }`).
//!
//! Within a fluid step of length H = dt_f the exact path advances every body by N DEM steps of
//! dt = H / N. Most bodies of a dilute pipe flow touch nothing during a fluid step; for them the
//! DEM step resolves nothing but their response to the fluid, whose time scale (the drag
//! relaxation time tau_p, tens of ms for the elbow's clumps) is far longer than H. This module
//! lets those bodies take one velocity-Verlet step of length H ("coarse") while the others take
//! the N fine steps, and proves that no contact is missed.
//!
//! # The rule
//! At the start of a fluid step (time t0) every body i is at x0, with velocity v0 and the stored
//! force F0 of its current state (acceleration a0 = F0 / m, the added mass folded in as the
//! step pipeline does). One Verlet step of any length h <= H from that state puts it at
//! x(h) = x0 + h v0 + h²/2 a0: the coarse path is known the moment the step begins, and it is
//! the same path whatever length the step is ended at. Body i goes coarse ("free") when
//! 1. the coarse step resolves its response to the fluid: H <= c tau_i with
//!    tau_i = (m + m_a) / K_i, K_i the drag law's implicit coefficient at x0 in the current
//!    fields (its Re correction included) and c = `coupling.relaxationFraction` (default 0.05);
//! 2. its bounding sphere (radius rb_i: every sub-sphere is inside it in every orientation, so
//!    rotation need not be tracked) stays farther than rb_i from every wall triangle along the
//!    whole path x(h), h in [0, H], and out of the injector's keep-out box (where new bodies
//!    appear; `Injector::keep_out_box`);
//! 3. it had no wall contact in the last step and its bounding sphere overlaps no other body's
//!    at t0;
//! 4. for every other free body j: |x_i(h) - x_j(h)| > rb_i + rb_j for all h in [0, H]
//!    (tested by a lower bound: |d0 + h dv| - H²/2 |da| over h in [0, H], d = x_i - x_j);
//! 5. for every fine body j: |x_j(t0 + dt) - x_i(dt)| > rb_i + rb_j, with x_j(t0 + dt) the fine
//!    body's next position, known exactly from its state (x + dt (v + dt/2 F/m), the
//!    integrator's own kick-drift).
//!
//! A body failing 4 or 5 is made fine, which can only shrink the free set; the tests are
//! repeated until nothing changes. Every comparison keeps a margin of [`MARGIN`] for round-off.
//!
//! # The wake check, and why no contact is missed
//! After each fine step k (time t_{k+1}), each fine body j's position at t_{k+2} is known
//! exactly, as in 5. Any free body i with |x_j(t_{k+2}) - x_i((k+2) dt)| <= rb_i + rb_j is
//! woken: its coarse step is ended at h' = (k+1) dt (one Verlet step of that length from its
//! start state: it is then at x(h') on its path, with the forces of that state), it deposits
//! its exchange for those k+1 sub-steps, and it joins the step pipeline as a fine body. A woken
//! body's own next position is checked against the remaining free bodies in the same way, until
//! no more wake.
//!
//! Claim: a free body's bounding sphere overlaps nothing at any DEM step time t_k of the fluid
//! step, so it has no contact to miss, and every contact starts between bodies of the step
//! pipeline, which resolves it at dt. Proof, by induction over k: walls and the keep-out box by
//! 2 (the path is tested for all h, the fine step times among them); two free bodies by 4;
//! a free body i and a fine body j: at t_1 by 5, and at t_{k+2} because the check after step k
//! woke i unless |x_j(t_{k+2}) - x_i((k+2) dt)| > rb_i + rb_j. A body injected at t_{k+1} is
//! inside the keep-out box, which no free path enters. A woken body is at x(h') on its path
//! at t_{k+1}, where by the induction it overlaps nothing, and from there on it is a fine body.
//! The contact system tests sub-spheres only after their bounding spheres overlap, so bounding
//! spheres that do not overlap mean no contact. ∎
//!
//! # What the coarse step changes
//! - The fluid force on a free body is evaluated at x0 and at x(H) only; in between it is held
//!   (velocity Verlet). In a uniform flow the slip velocity of Verlet with a velocity-dependent
//!   drag relaxes by (1 - h/(2 tau))² per step against exp(-h/tau): the terminal velocity is
//!   exact and a relaxing slip carries a relative error of about (h/tau)/4 <= c/4 (1.25 % at
//!   the default c). `tests/multi_rate.rs` measures it.
//! - A free body's exchange with the fluid (K_sl, S_exp) is that of its end state, deposited
//!   with the weight of the N sub-steps it stands for (`SourceAccumulator::deposit_for`), with
//!   the cell weights of its end position (`weightUpdate` applies to fine bodies only).
//! - Statistics: the mean drag counts a free body's drag as the trapezoid of its start and end
//!   values, for each of the N sub-steps; collisions and erosion are unchanged (a free body has
//!   none).

use std::collections::HashMap;

use rayon::prelude::*;

use crate::contact::neighbour::{cell_of, WallGrid};
use crate::contact::triangle::{closest_point_on_triangle, point_box_distance2};
use crate::contact::WallMesh;
use crate::coupling::ParticleShape;
use crate::dem::engine::{fold_added_mass, DetachedBodies};
use crate::dem::{BodyRecord, DemError, DemWorld, FluidStepSums, FoamFluid};
use crate::dem::fluid::BodyForces;
use crate::math::Vec3;
use crate::particles::{integrator, BodySet};

/// Round-off margin of every distance test (m): positions of order 1 m carry errors of 1e-16 m,
/// and the path formula differs from the integrator's arithmetic by a few ulps.
pub const MARGIN: f64 = 1e-9;

/// Longest chord (m) of the pieces a path is cut into for the wall test near a wall.
const PIECE: f64 = 0.25e-3;

/// A body's coarse path from its state at the step's start: x(h) = x0 + h v0 + h²/2 a0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Path {
    pub x0: Vec3,
    pub v0: Vec3,
    pub a0: Vec3,
    /// Bounding radius (m).
    pub rb: f64,
}

impl Path {
    /// Position at h (s) after the start.
    #[inline]
    pub fn at(&self, h: f64) -> Vec3 {
        self.x0 + self.v0 * h + self.a0 * (0.5 * h * h)
    }

    /// The axis-aligned box (lo, hi) of the path over [0, h_end], grown by rb + MARGIN: each
    /// coordinate's extremes are at the ends or at the parabola's vertex.
    pub fn bounds(&self, h_end: f64) -> (Vec3, Vec3) {
        let (mut lo, mut hi) = (self.x0, self.x0);
        let e = self.at(h_end);
        lo = lo.inf(&e);
        hi = hi.sup(&e);
        for k in 0..3 {
            if self.a0[k] != 0.0 {
                let h = -self.v0[k] / self.a0[k];
                if h > 0.0 && h < h_end {
                    let x = self.at(h)[k];
                    lo[k] = lo[k].min(x);
                    hi[k] = hi[k].max(x);
                }
            }
        }
        let grow = Vec3::repeat(self.rb + MARGIN);
        (lo - grow, hi + grow)
    }

    /// Balls (centre, radius) that hold the bounding sphere at every point of the path over
    /// [0, h_end], cut into `pieces` equal times: each ball is at its piece's chord midpoint
    /// with radius rb + chord/2 + |a0| δ²/8 (δ the piece's time; the parabola leaves the chord
    /// by at most |a0| δ²/8) + MARGIN.
    fn cover(&self, h_end: f64, pieces: usize, out: &mut Vec<(Vec3, f64)>) {
        out.clear();
        let delta = h_end / pieces as f64;
        let sag = self.a0.norm() * delta * delta / 8.0;
        let mut a = self.x0;
        for k in 1..=pieces {
            let b = self.at(delta * k as f64);
            out.push(((a + b) * 0.5, self.rb + 0.5 * (b - a).norm() + sag + MARGIN));
            a = b;
        }
    }

    /// An upper bound of the path's length over [0, h_end] (m).
    fn length_bound(&self, h_end: f64) -> f64 {
        h_end * self.v0.norm() + 0.5 * h_end * h_end * self.a0.norm()
    }
}

/// Whether two paths over [0, h_end] keep their bounding spheres apart (rule 4 of the module
/// doc): the smallest |d0 + h dv| over [0, h_end] less h_end²/2 |da| exceeds rb_i + rb_j.
pub fn paths_apart(p: &Path, q: &Path, h_end: f64) -> bool {
    let d0 = p.x0 - q.x0;
    let dv = p.v0 - q.v0;
    let da = p.a0 - q.a0;
    let vv = dv.norm_squared();
    let h = if vv > 0.0 { (-d0.dot(&dv) / vv).clamp(0.0, h_end) } else { 0.0 };
    let closest = (d0 + dv * h).norm() - 0.5 * h_end * h_end * da.norm();
    closest > p.rb + q.rb + MARGIN
}

/// Uniform grid of boxes (sorted (cell, item) entries, and each cell's range of them).
#[derive(Debug, Clone, Default)]
struct BoxGrid {
    cell: f64,
    entries: Vec<([i64; 3], u32)>,
    ranges: HashMap<[i64; 3], (u32, u32)>,
}

impl BoxGrid {
    fn new(cell: f64, boxes: impl Iterator<Item = (u32, (Vec3, Vec3))>) -> Self {
        let mut entries = Vec::new();
        for (item, (lo, hi)) in boxes {
            let (a, b) = (cell_of(&lo, cell), cell_of(&hi, cell));
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    for z in a[2]..=b[2] {
                        entries.push(([x, y, z], item));
                    }
                }
            }
        }
        entries.sort_unstable();
        let mut ranges = HashMap::new();
        let mut k = 0;
        while k < entries.len() {
            let key = entries[k].0;
            let end = k + entries[k..].iter().take_while(|e| e.0 == key).count();
            ranges.insert(key, (k as u32, end as u32));
            k = end;
        }
        Self { cell, entries, ranges }
    }

    /// Items registered in the cells that the box (lo, hi) touches (with repeats).
    fn query(&self, lo: &Vec3, hi: &Vec3, mut f: impl FnMut(u32)) {
        let (a, b) = (cell_of(lo, self.cell), cell_of(hi, self.cell));
        for x in a[0]..=b[0] {
            for y in a[1]..=b[1] {
                for z in a[2]..=b[2] {
                    if let Some(&(a, b)) = self.ranges.get(&[x, y, z]) {
                        self.entries[a as usize..b as usize].iter().for_each(|e| f(e.1));
                    }
                }
            }
        }
    }

    /// Every pair (i < j) of items sharing a cell, sorted, without repeats.
    fn pairs(&self) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        let mut k = 0;
        while k < self.entries.len() {
            let key = self.entries[k].0;
            let end = k + self.entries[k..].iter().take_while(|e| e.0 == key).count();
            for a in k..end {
                for b in a + 1..end {
                    let (i, j) = (self.entries[a].1, self.entries[b].1);
                    out.push((i.min(j), i.max(j)));
                }
            }
            k = end;
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}

/// The static walls, for rule 2: which paths stay clear of every triangle.
#[derive(Debug, Clone)]
struct Walls {
    /// Triangles near each point, for balls of radius up to its reach.
    grid: WallGrid,
    /// Per mesh cell, a lower bound of the distance from its centre to every wall triangle (m):
    /// the exact distance where it is below [`Walls::CAP`], else the cap. A ball (x, r) is clear
    /// when `distance[c] - |x - x_c| > r` for any cell c (the triangle inequality), so most
    /// balls away from the walls are decided by one subtraction.
    distance: Vec<f64>,
    centres: Vec<Vec3>,
}

impl Walls {
    /// Cap of the per-cell distances (m): larger than any ball of a path over one fluid step
    /// plus a cell's size in the pipes of interest; a ball that does not fit under it is
    /// decided by the grid.
    const CAP: f64 = 8e-3;

    fn new(mesh: &WallMesh, reach: f64, cell_centres: &[Vec3]) -> Self {
        let grid = WallGrid::new(mesh, reach);
        let coarse = WallGrid::new(mesh, Self::CAP);
        let distance = cell_centres
            .par_iter()
            .with_min_len(256)
            .map(|c| {
                coarse.near(c).iter().map(|&t| (closest_point_on_triangle(c, &mesh.triangles[t as usize].vertices).0 - c).norm()).fold(Self::CAP, f64::min)
            })
            .collect();
        Self { grid, distance, centres: cell_centres.to_vec() }
    }

    /// Whether no triangle of `mesh` comes within `r` of `c` (`None`: it cannot say, r is
    /// beyond the grid's reach and the cell bound), with `cell` (`u32::MAX`: none) a cell near
    /// `c` for the distance bound.
    fn ball_clear(&self, mesh: &WallMesh, c: &Vec3, r: f64, cell: u32) -> Option<bool> {
        if let Some(&d) = self.distance.get(cell as usize) {
            if d - (c - self.centres[cell as usize]).norm() > r + MARGIN {
                return Some(true);
            }
        }
        if r > self.grid.reach {
            return None;
        }
        Some(self.grid.near(c).iter().all(|&t| {
            let (q, _) = closest_point_on_triangle(c, &mesh.triangles[t as usize].vertices);
            (q - c).norm_squared() > r * r
        }))
    }
}

/// What one window (fluid step) holds.
#[derive(Debug, Default)]
struct Window {
    /// Free bodies at the window's start (their coarse state is taken from this).
    free: Option<DetachedBodies>,
    paths: Vec<Path>,
    /// |F_drag| of each free body at the start (N).
    drag0: Vec<f64>,
    woken: Vec<bool>,
    grid: BoxGrid,
    /// Window length H and DEM step dt (s).
    h: f64,
    dt: f64,
}

/// Bodies that ended a coarse step: their state, their fluid records (for the deposit), the
/// sub-steps they stand for.
pub struct Advanced {
    pub bodies: DetachedBodies,
    pub records: Vec<BodyRecord>,
    pub sub_steps: u32,
    /// The hook's sums for the statistics (one evaluation per body, at the end state).
    pub sums: FluidStepSums,
    /// |F_drag| of each body at the start of its coarse step (N): with its end value
    /// (`records[i].drag`) the trapezoid of its drag over the step, which the mean drag counts
    /// for each of its sub-steps (the exact path samples it at every sub-step).
    pub start_drag: Vec<f64>,
}

/// Multi-rate state of the coupled engine (see the module doc).
#[derive(Debug)]
pub struct MultiRate {
    fraction: f64,
    walls: Option<Walls>,
    window: Window,
    added_mass: Vec<f64>,
    /// Seconds spent here (classification, wake checks, moving bodies; not the fluid forces).
    pub seconds: f64,
    /// With [`Self::set_verify`]: after every DEM step, each free body's bounding sphere on its
    /// path is tested by brute force against every body of the step pipeline and the walls.
    verify: bool,
    /// Free bodies found overlapping something by that test (the module doc proves none).
    pub violations: u64,
    /// Why the bodies of the last fluid step stayed on the DEM step (see [`FineReasons`]).
    pub reasons: FineReasons,
    /// Scratch of the wake check: positions (and bounding radii) to check, free bodies hit.
    probes: Vec<(Vec3, f64)>,
    hit: Vec<usize>,
}

/// Bodies kept on the DEM step at the start of the last fluid step, by the first rule of the
/// module doc that kept them there (each body counted once).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FineReasons {
    /// Wall contact in the last step (rule 3).
    pub wall_contact: usize,
    /// The path comes within the bounding radius of a wall, or enters the injector's keep-out
    /// box (rule 2).
    pub walls: usize,
    /// dt_f > c tau_p, or no drag could be evaluated (outside the mesh) (rule 1).
    pub relaxation: usize,
    /// Another body could be reached within the fluid step (rules 3-5: overlapping bounding
    /// spheres, paths that may meet, a fine body's next position).
    pub neighbours: usize,
}

/// Bounding radius of template `k` (m), a hair larger than the template's, as the pipeline's.
fn rb_template(w: &DemWorld, k: u32) -> f64 {
    w.templates[k as usize].clump.bounding_radius * (1.0 + 1e-12)
}

fn rb_of(w: &DemWorld, i: usize) -> f64 {
    rb_template(w, w.bodies.template[i])
}

fn path_of(b: &BodySet, i: usize, rb: f64) -> Path {
    let inv_m = b.inertia[b.template[i] as usize].inverse_mass();
    Path { x0: b.position[i], v0: b.velocity[i], a0: b.force[i] * inv_m, rb }
}

/// A fine body's position after its next DEM step of `dt`: the integrator's kick-drift,
/// x + dt (v + dt/2 F/m).
fn next_position(b: &BodySet, i: usize, dt: f64) -> Vec3 {
    let inv_m = b.inertia[b.template[i] as usize].inverse_mass();
    b.position[i] + (b.velocity[i] + b.force[i] * (0.5 * dt * inv_m)) * dt
}

impl MultiRate {
    /// With relaxation fraction `fraction` (`coupling.relaxationFraction`).
    pub fn new(fraction: f64) -> Self {
        Self { fraction, walls: None, window: Window::default(), added_mass: Vec::new(), seconds: 0.0, verify: false, violations: 0, reasons: FineReasons::default(), probes: Vec::new(), hit: Vec::new() }
    }

    /// Turns on the brute-force test of the module doc's claim after every DEM step (for
    /// tests: it costs free bodies × pipeline bodies per step); violations are counted in
    /// [`Self::violations`].
    pub fn set_verify(&mut self, on: bool) {
        self.verify = on;
    }

    /// The brute-force test (see [`Self::set_verify`]) after DEM step k of the window: every
    /// free body, at its path point of that time, against every pipeline body's bounding sphere
    /// and every wall triangle near it.
    pub fn check(&mut self, world: &DemWorld, k: usize) {
        let Some(free) = &self.window.free else { return };
        if !self.verify {
            return;
        }
        let h = self.window.dt * (k + 1) as f64;
        let mesh = world.contacts.wall_mesh();
        let walls = self.walls.as_ref().expect("built by begin");
        for i in (0..free.len()).filter(|&i| !self.window.woken[i]) {
            let p = &self.window.paths[i];
            let x = p.at(h);
            let hits_body = (0..world.bodies.len()).any(|j| (world.bodies.position[j] - x).norm() <= rb_of(world, j) + p.rb);
            let hits_wall = walls.ball_clear(mesh, &x, p.rb, u32::MAX) != Some(true);
            if hits_body || hits_wall {
                self.violations += 1;
            }
        }
    }

    /// The seconds spent here since the last call (see [`Self::seconds`]), and resets them.
    pub fn take_seconds(&mut self) -> f64 {
        std::mem::take(&mut self.seconds)
    }

    /// Bodies now free (outside the step pipeline).
    pub fn free_bodies(&self) -> usize {
        self.window.free.as_ref().map_or(0, |f| f.len() - self.window.woken.iter().filter(|&&w| w).count())
    }

    /// Rule 2 for body i's path: the cover balls against the walls and the keep-out box.
    fn path_clear(&self, mesh: &WallMesh, keep_out: Option<(Vec3, Vec3)>, p: &Path, h: f64, cell: u32, cover: &mut Vec<(Vec3, f64)>) -> bool {
        let Some(walls) = &self.walls else { return false };
        // One ball over the whole path first (most bodies are far from every wall); near a
        // wall, pieces of at most PIECE.
        let pieces_for = |len: f64| ((len / PIECE).ceil() as usize).clamp(1, 256);
        let len = p.length_bound(h);
        for pieces in [1, pieces_for(len)] {
            p.cover(h, pieces, cover);
            let clear = cover.iter().all(|(c, r)| {
                let boxed = keep_out.is_some_and(|(lo, hi)| point_box_distance2(c, &lo, &hi) <= r * r);
                !boxed && walls.ball_clear(mesh, c, *r, cell) == Some(true)
            });
            if clear {
                return true;
            }
            if pieces > 1 || len <= PIECE {
                return false;
            }
        }
        false
    }

    /// Starts a fluid step of length `h` with DEM step `dt`: decides which bodies go free
    /// (rules 1-5 of the module doc) and takes them out of `world`. `shapes` are the
    /// templates' fluid shapes.
    pub fn begin(&mut self, world: &mut DemWorld, fluid: &mut FoamFluid, shapes: &[ParticleShape], mesh_centres: &[Vec3], h: f64, dt: f64) -> Result<usize, DemError> {
        let t0 = std::time::Instant::now();
        self.window = Window { h, dt, ..Window::default() };
        self.reasons = FineReasons::default();
        let n = world.bodies.len();
        if n == 0 || h <= dt * (1.0 + 1e-12) {
            self.seconds += t0.elapsed().as_secs_f64();
            return Ok(0);
        }
        if self.walls.is_none() {
            let rb_max = world.templates.iter().map(|t| t.clump.bounding_radius).fold(0.0, f64::max);
            // Reach of the grid: the balls of the pieces near a wall.
            let reach = rb_max * (1.0 + 1e-9) + 0.5 * PIECE + 1e-4;
            self.walls = Some(Walls::new(world.contacts.wall_mesh(), reach, mesh_centres));
        }
        fluid.prepare(shapes)?;
        let keep_out = world.injection.as_ref().map(|i| i.injector.keep_out_box());
        let b = &world.bodies;
        let rb: Vec<f64> = (0..n).map(|i| rb_of(world, i)).collect();
        let paths: Vec<Path> = (0..n).map(|i| path_of(b, i, rb[i])).collect();
        // Rules 1-3 per body (3's overlap part with the pairs below).
        let mesh = world.contacts.wall_mesh();
        let this = &*self;
        let fraction = self.fraction;
        let (touch, cell) = (&world.wall_touch, &world.cell);
        // 0: may go free; 1 wall contact, 2 walls, 3 relaxation (FineReasons); with the drag
        // magnitude at the start (N), for the mean drag's trapezoid (`Advanced::start_drag`).
        let (rule, drag0): (Vec<u8>, Vec<f64>) = (0..n)
            .into_par_iter()
            .with_min_len(64)
            .map_init(Vec::new, |cover, i| {
                if touch[i] {
                    return Ok((1, 0.0));
                }
                if !this.path_clear(mesh, keep_out, &paths[i], h, cell[i], cover) {
                    return Ok((2, 0.0));
                }
                Ok(match fluid.relaxation_time(b, i, cell[i])? {
                    Some((tau, drag)) if h <= fraction * tau => (0, drag),
                    _ => (3, 0.0),
                })
            })
            .collect::<Result<Vec<_>, DemError>>()?
            .into_iter()
            .unzip();
        let mut free: Vec<bool> = rule.iter().map(|&r| r == 0).collect();
        // Rules 3-5 over the pairs whose boxes share a grid cell.
        let next: Vec<Vec3> = (0..n).map(|i| next_position(b, i, dt)).collect();
        let fine_box = |i: usize| {
            let (x0, x1) = (b.position[i], next[i]);
            let grow = Vec3::repeat(rb[i] + MARGIN);
            (x0.inf(&x1) - grow, x0.sup(&x1) + grow)
        };
        let rb_max = rb.iter().copied().fold(0.0, f64::max);
        let grid = BoxGrid::new(4.0 * rb_max, (0..n).map(|i| (i as u32, if free[i] { paths[i].bounds(h) } else { fine_box(i) })));
        let pairs = grid.pairs();
        loop {
            let mut changed = false;
            for &(i, j) in &pairs {
                let (i, j) = (i as usize, j as usize);
                if !free[i] && !free[j] {
                    continue;
                }
                let sum = rb[i] + rb[j] + MARGIN;
                let overlap_now = (b.position[i] - b.position[j]).norm() <= sum;
                let conflict = overlap_now
                    || match (free[i], free[j]) {
                        (true, true) => !paths_apart(&paths[i], &paths[j], h),
                        (true, false) => (next[j] - paths[i].at(dt)).norm() <= sum,
                        _ => (next[i] - paths[j].at(dt)).norm() <= sum,
                    };
                if conflict {
                    free[i] = false;
                    free[j] = false;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let count = |r: u8| rule.iter().filter(|&&x| x == r).count();
        let indices: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
        self.reasons = FineReasons { wall_contact: count(1), walls: count(2), relaxation: count(3), neighbours: count(0) - indices.len() };
        let k = indices.len();
        if k > 0 {
            let paths: Vec<Path> = indices.iter().map(|&i| paths[i]).collect();
            self.window.drag0 = indices.iter().map(|&i| drag0[i]).collect();
            let detached = world.detach_bodies(&indices);
            self.window.grid = BoxGrid::new(4.0 * rb_max, paths.iter().enumerate().map(|(i, p)| (i as u32, p.bounds(h))));
            self.window.woken = vec![false; k];
            self.window.paths = paths;
            self.window.free = Some(detached);
        }
        self.seconds += t0.elapsed().as_secs_f64();
        Ok(k)
    }

    /// After fine step `k` (0-based) of the window: the free bodies that a fine body of `world`
    /// could reach in the next DEM step, advanced to the end of step k (time (k+1) dt into the
    /// window), and those the woken ones could reach in turn; returned for the deposit (each
    /// set ascending by id), and the caller attaches them to the world.
    pub fn wake(&mut self, world: &DemWorld, fluid: &mut FoamFluid, shapes: &[ParticleShape], gravity: Vec3, k: usize) -> Result<Vec<Advanced>, DemError> {
        let mut out = Vec::new();
        if self.window.free.is_none() {
            return Ok(out);
        }
        let t0 = std::time::Instant::now();
        let dt = self.window.dt;
        let h_next = dt * (k + 2) as f64;
        if h_next > self.window.h * (1.0 + 1e-12) {
            return Ok(out);
        }
        let b = &world.bodies;
        // Where each fine body is after the next DEM step (exact: the integrator's kick-drift).
        // The buffers are reused: this runs after every DEM step.
        let (mut probes, mut hit) = (std::mem::take(&mut self.probes), std::mem::take(&mut self.hit));
        probes.clear();
        probes.extend((0..b.len()).map(|j| (next_position(b, j, dt), rb_of(world, j))));
        self.seconds += t0.elapsed().as_secs_f64();
        loop {
            let t1 = std::time::Instant::now();
            let win = &self.window;
            hit.clear();
            for (p, r) in &probes {
                let grow = Vec3::repeat(r + MARGIN);
                win.grid.query(&(p - grow), &(p + grow), |i| {
                    let i = i as usize;
                    let q = &win.paths[i];
                    if !win.woken[i] && (p - q.at(h_next)).norm() <= r + q.rb + MARGIN {
                        hit.push(i);
                    }
                });
            }
            hit.sort_unstable();
            hit.dedup();
            self.seconds += t1.elapsed().as_secs_f64();
            if hit.is_empty() {
                self.probes = probes;
                self.hit = hit;
                return Ok(out);
            }
            let free = self.window.free.as_ref().expect("checked above");
            let mut set = DetachedBodies::empty_like(&free.bodies);
            for &i in &hit {
                set.push_from(free, i);
                self.window.woken[i] = true;
            }
            let start_drag = hit.iter().map(|&i| self.window.drag0[i]).collect();
            let advanced = self.advance(set, start_drag, fluid, shapes, gravity, dt * (k + 1) as f64, (k + 1) as u32)?;
            // The woken bodies' own next positions, from their new state: whom they reach.
            let a = &advanced.bodies.bodies;
            probes.clear();
            probes.extend((0..a.len()).map(|j| (next_position(a, j, dt), rb_template(world, a.template[j]))));
            out.push(advanced);
        }
    }

    /// Ends the window: the free bodies not woken take their coarse step of the whole window.
    pub fn end(&mut self, fluid: &mut FoamFluid, shapes: &[ParticleShape], gravity: Vec3, sub_steps: u32) -> Result<Option<Advanced>, DemError> {
        let Some(free) = self.window.free.take() else { return Ok(None) };
        let woken = std::mem::take(&mut self.window.woken);
        let drag0 = std::mem::take(&mut self.window.drag0);
        let (set, start_drag) = if woken.iter().any(|&w| w) {
            let mut set = DetachedBodies::empty_like(&free.bodies);
            let mut start = Vec::new();
            for i in (0..free.len()).filter(|&i| !woken[i]) {
                set.push_from(&free, i);
                start.push(drag0[i]);
            }
            (set, start)
        } else {
            (free, drag0)
        };
        if set.is_empty() {
            return Ok(None);
        }
        let h = self.window.h;
        Ok(Some(self.advance(set, start_drag, fluid, shapes, gravity, h, sub_steps)?))
    }

    /// One velocity-Verlet step of length `h` of the free bodies `set` from their start state:
    /// kick(h/2) and drift(h), forces of the new state (gravity, the fluid through the hook
    /// with the free bodies' own records, no contacts: the bodies touch nothing), the added
    /// mass folded in as the step pipeline does, kick(h/2).
    fn advance(&mut self, mut set: DetachedBodies, start_drag: Vec<f64>, fluid: &mut FoamFluid, shapes: &[ParticleShape], gravity: Vec3, h: f64, sub_steps: u32) -> Result<Advanced, DemError> {
        let t0 = std::time::Instant::now();
        let b = &mut set.bodies;
        integrator::kick_drift(b, 0.5 * h, h);
        let n = b.len();
        let (mut force, mut torque) = (std::mem::take(&mut b.force), std::mem::take(&mut b.torque));
        for i in 0..n {
            force[i] = gravity * b.inertia[b.template[i] as usize].mass;
            torque[i] = Vec3::zeros();
        }
        self.added_mass.clear();
        self.added_mass.resize(n, 0.0);
        let t1 = std::time::Instant::now();
        let added_mass = &mut self.added_mass;
        // Records that carry only each body's last cell, as the hook's search hint; every
        // force is evaluated afresh (`with_records`).
        let mut records: Vec<BodyRecord> = b.ids.iter().zip(&set.cell).map(|(&id, &cell)| BodyRecord::hint(id, cell)).collect();
        let sums = fluid.with_records(&mut records, |f| f.add_forces(b, shapes, &mut force, &mut torque, added_mass))?;
        let fluid_seconds = t1.elapsed().as_secs_f64();
        fold_added_mass(&mut force, |i| b.inertia[b.template[i] as usize].mass, &self.added_mass);
        b.force = force;
        b.torque = torque;
        // Non-finite states are found by the pipeline's own check once attached.
        integrator::kick_rotating(b, 0.5 * h);
        for (c, r) in set.cell.iter_mut().zip(&records) {
            if r.cell != u32::MAX {
                *c = r.cell;
            }
        }
        self.seconds += t0.elapsed().as_secs_f64() - fluid_seconds;
        Ok(Advanced { bodies: set, records, sub_steps, sums, start_drag })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn vec3() -> impl Strategy<Value = Vec3> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    fn path() -> impl Strategy<Value = Path> {
        // Positions within 5 mm, speeds up to 10 m/s, accelerations up to 2000 m/s², bounding
        // radii 0.1-1.2 mm: the elbow's clumps and more.
        (vec3(), vec3(), vec3(), 1e-4f64..1.2e-3).prop_map(|(x, v, a, rb)| Path { x0: x * 5e-3, v0: v * 10.0, a0: a * 2000.0, rb })
    }

    proptest! {
        /// Rule 4 is a guarantee: when `paths_apart` says so, the bounding spheres are apart at
        /// every time of [0, H] (checked at 2001 times).
        #[test]
        fn paths_apart_holds_along_the_whole_step(p in path(), q in path(), h in 1e-5f64..1e-3) {
            if paths_apart(&p, &q, h) {
                for k in 0..=2000 {
                    let t = h * k as f64 / 2000.0;
                    prop_assert!((p.at(t) - q.at(t)).norm() > p.rb + q.rb, "touch at t = {t}");
                }
            }
        }

        /// The cover balls hold the bounding sphere at every time of the path, and the bounds
        /// box holds every ball.
        #[test]
        fn cover_and_bounds_hold_the_path(p in path(), h in 1e-5f64..1e-3, pieces in 1usize..20) {
            let mut cover = Vec::new();
            p.cover(h, pieces, &mut cover);
            let (lo, hi) = p.bounds(h);
            for k in 0..=1000 {
                let t = h * k as f64 / 1000.0;
                let x = p.at(t);
                prop_assert!(cover.iter().any(|(c, r)| (x - c).norm() + p.rb <= *r), "t = {t} outside every ball");
                for d in 0..3 {
                    prop_assert!(x[d] - p.rb >= lo[d] && x[d] + p.rb <= hi[d]);
                }
            }
        }
    }

    /// The bound is not vacuous: parallel paths 3 mm apart are apart, crossing ones are not.
    #[test]
    fn paths_apart_decides_simple_cases() {
        let a = Path { x0: Vec3::zeros(), v0: Vec3::new(4.0, 0.0, 0.0), a0: Vec3::zeros(), rb: 1.12e-3 };
        let b = Path { x0: Vec3::new(0.0, 3e-3, 0.0), ..a };
        assert!(paths_apart(&a, &b, 5e-4));
        let c = Path { x0: Vec3::new(3e-3, 0.0, 0.0), v0: Vec3::new(-4.0, 0.0, 0.0), ..a };
        assert!(!paths_apart(&a, &c, 5e-4), "head-on at 8 m/s closes 4 mm in 0.5 ms");
    }
}
