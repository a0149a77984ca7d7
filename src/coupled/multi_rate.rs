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
//! At the start of a fluid step (time t0) every body i is at x0 in orientation R0, with
//! velocity v0, the stored force F0 of its current state (acceleration a0 = F0 / m, the added
//! mass folded in as the step pipeline does) and the stored torque T0. One Verlet step of any
//! length h <= H from that state puts it at x(h) = x0 + h v0 + h²/2 a0 and turns it by an angle
//! of at most θ_i(h) (`cover::Spin::angle`: the kick's angular momentum |pi0| + h/2 |T0| through
//! the integrator's drift rotations, increasing in h): the coarse path is known the moment the
//! step begins, and it is the same path whatever length the step is ended at.
//!
//! Each template has a *cover* (`cover::Cover`): a few balls (body-frame centre c_k, radius
//! r_k; an Ar 2 clump's eight slabs along its axis, 0.53 mm at most against its 1.10 mm bounding
//! radius), each sub-sphere inside one. A point at body offset c moves by at most θ |c| from
//! where R0 puts it when the body turns by θ (chord <= arc), so at every h in [0, h_e] each
//! sub-sphere of body i is inside one of its *grown* balls, centred at x(h) + R0 c_k with radius
//! r_k + θ_i(h_e) |c_k|. The bounding sphere (radius rb_i, centre x(h)) holds every sub-sphere
//! in any orientation too; each test below accepts when either the bounding spheres or the
//! grown balls clear, the bounding spheres first (the cheap test). Body i goes coarse ("free")
//! when
//! 1. the coarse step resolves its response to the fluid: H <= c tau_i with
//!    tau_i = (m + m_a) / K_i, K_i the drag law's implicit coefficient at x0 in the current
//!    fields (its Re correction included) and c = `coupling.relaxationFraction` (default 0.05);
//! 2. along the whole path, h in [0, H], its bounding sphere or else every ball grown over H
//!    stays farther than its radius from every wall triangle, and its centre stays out of the
//!    injector's deferral box (`Injector::deferral_box`: the inlet patch's box grown by three
//!    bounding radii and twice the gap, which holds the centre of every body the injector's
//!    placement test can see; its sub-spheres then stay out of the keep-out box that holds every
//!    new body, `Injector::keep_out_box`);
//! 3. it had no wall contact in the last step, and at t0 (the exact orientations) no ball of
//!    its cover overlaps one of another body's;
//! 4. for every other free body j, for all h in [0, H]: the bounding spheres are apart, or else
//!    every pair of grown balls is apart (each pair's offset paths x_i(h) + R_i0 c_k and
//!    x_j(h) + R_j0 c_l tested by `paths_apart`: |d0 + h dv| - H²/2 |da| over h in [0, H]);
//! 5. for every fine body j, at the first DEM step dt: j's next position x_j(t0 + dt) is known
//!    exactly from its state (x + dt (v + dt/2 F/m), the integrator's own kick-drift) and its
//!    next orientation is within θ_j(dt) of R_j0 (the same bound: the fine step is one Verlet
//!    step of length dt); its bounding sphere there is apart from i's at x_i(dt), or else every
//!    ball of j grown over dt from every ball of i grown over dt.
//!
//! A body failing 4 or 5 is made fine, which can only shrink the free set; the tests are
//! repeated until nothing changes. Every comparison keeps a margin of [`MARGIN`] for round-off.
//!
//! # The wake check, and why no contact is missed
//! After each fine step k (time t_{k+1}), each fine body j's position at t_{k+2} and a bound
//! on its orientation are known exactly, as in 5. Any free body i with j's bounding sphere there
//! within reach of i's at x_i((k+2) dt) and, grown as in 5 (i's balls by θ_i((k+2) dt), j's by
//! θ_j(dt)), a ball of j touching a ball of i, is woken: its coarse step is ended at
//! h' = (k+1) dt (one Verlet step of that length from its start state: it is then at x(h') on
//! its path, with the forces of that state), it deposits its exchange for those k+1
//! sub-steps, and it joins the step pipeline as a fine body. A woken body's own next position
//! is checked against the remaining free bodies in the same way, until no more wake.
//!
//! Claim: no sub-sphere of a free body overlaps a wall triangle or another body's sub-sphere at
//! any DEM step time t_k of the fluid step, so it has no contact to miss, and every contact
//! starts between bodies of the step pipeline, which resolves it at dt. Every sub-sphere is
//! inside its bounding sphere and inside a grown ball at every h, so a bounding sphere or grown
//! balls that touch nothing mean that no sub-sphere does. Proof, by induction over k: walls
//! and the keep-out box by 2 (the path is tested for all h, the fine step times among them);
//! two free bodies by 4; a free body i and a fine body j: at t_1 by 5, and at t_{k+2} because
//! the check after step k woke i unless the bounding spheres or the grown balls were apart
//! there. A body injected at t_{k+1} is inside the keep-out box, which no free sub-sphere
//! enters, and the injector placed it as on the exact path (no free centre in its view). A
//! woken body is at x(h') on its path at t_{k+1}, in the orientation of a step of length h',
//! where by the induction it overlaps nothing, and from there on it is a fine body. The
//! contact system makes a contact (and keeps a contact history) only between overlapping
//! sub-spheres, so none is missed. ∎ `MultiRate::set_verify` tests this claim by brute force.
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

mod cover;
mod verify;

use std::collections::HashMap;

use rayon::prelude::*;

use cover::{balls_apart, place, Cover, Placed, Spin};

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

/// The pieces' longest chord (m) for cover balls, when PIECE's fail: a ball over a piece is
/// larger by half its chord, which near a wall is most of a lying clump's clearance.
const FINE_PIECE: f64 = 0.05e-3;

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

/// The path of a cover ball placed at `b` on body path `p`, its radius grown by its arm times
/// `chord` (the rotation bound over the path: cover doc).
fn ball_path(p: &Path, b: &Placed, chord: f64) -> Path {
    Path { x0: p.x0 + b.offset, v0: p.v0, a0: p.a0, rb: b.radius + b.arm * chord }
}

/// A body's two covers: its bounding sphere (one ball at the centre, arm 0: no rotation moves
/// it) and its placed cover balls. Either holds every sub-sphere at every time of the step, so
/// two bodies are apart when some choice of one cover each is (the bounding spheres first:
/// the cheap test; end to end, an elongated clump's bounding sphere reaches less far than its
/// balls, side by side much farther).
fn covers<'a>(rb: &'a [Placed; 1], balls: &'a [Placed]) -> [&'a [Placed]; 2] {
    [rb, balls]
}

fn bounding(rb: f64) -> [Placed; 1] {
    [Placed { offset: Vec3::zeros(), radius: rb, arm: 0.0 }]
}

/// Whether some choice of cover of a and of b passes `apart`.
fn any_cover(a: [&[Placed]; 2], b: [&[Placed]; 2], apart: impl Fn(&[Placed], &[Placed]) -> bool) -> bool {
    a.iter().any(|x| b.iter().any(|y| apart(x, y)))
}

/// Rule 4 with the covers: for some choice of cover each, every pair of grown balls' paths
/// apart over [0, h_end].
fn covers_apart(p: &Path, a: [&[Placed]; 2], chord_a: f64, q: &Path, b: [&[Placed]; 2], chord_b: f64, h_end: f64) -> bool {
    any_cover(a, b, |a, b| {
        a.iter().all(|x| {
            let px = ball_path(p, x, chord_a);
            b.iter().all(|y| paths_apart(&px, &ball_path(q, y, chord_b), h_end))
        })
    })
}

/// Whether the centre path `p` (radius 0) stays out of the box `keep_out` over [0, h]: one ball
/// over the whole path, then pieces of at most PIECE.
fn centre_outside(keep_out: Option<(Vec3, Vec3)>, p: &Path, h: f64, cover: &mut Vec<(Vec3, f64)>) -> bool {
    let Some((lo, hi)) = keep_out else { return true };
    let pieces = ((p.length_bound(h) / PIECE).ceil() as usize).clamp(1, 1024);
    [1, pieces].into_iter().any(|k| {
        p.cover(h, k, cover);
        cover.iter().all(|(c, r)| point_box_distance2(c, &lo, &hi) > r * r)
    })
}

/// Every body's cover balls placed in its current orientation, and each body's range of them.
fn place_all(b: &BodySet, covers: &[Cover]) -> (Vec<Placed>, Vec<u32>) {
    let mut balls = Vec::new();
    let mut start = vec![0u32];
    for i in 0..b.len() {
        place(&covers[b.template[i] as usize], b.orientation[i].to_rotation_matrix().matrix(), &mut balls);
        start.push(balls.len() as u32);
    }
    (balls, start)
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
    /// Each free body's rotation bound and placed cover balls (`balls[start[i]..start[i + 1]]`).
    spins: Vec<Spin>,
    balls: Vec<Placed>,
    start: Vec<u32>,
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
    /// Each template's cover (built with the walls).
    covers: Vec<Cover>,
    window: Window,
    added_mass: Vec<f64>,
    /// Seconds spent here (classification, wake checks, moving bodies; not the fluid forces).
    pub seconds: f64,
    /// With [`Self::set_verify`]: after every DEM step, each free body's sub-spheres at their
    /// exact positions are tested by brute force against every sub-sphere of the step pipeline
    /// and the walls (`verify`).
    verify: bool,
    /// Free bodies found overlapping something by that test, off their path or outside their
    /// grown cover (the module doc proves none).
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
    /// Both the bounding sphere and a grown cover ball come within their radius of a wall along
    /// the path, or the centre enters the injector's deferral box (rule 2).
    pub walls: usize,
    /// dt_f > c tau_p, or no drag could be evaluated (outside the mesh) (rule 1).
    pub relaxation: usize,
    /// Another body could be reached within the fluid step (rules 3-5: overlapping covers,
    /// paths that may meet, a fine body's next position).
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
        Self { fraction, walls: None, covers: Vec::new(), window: Window::default(), added_mass: Vec::new(), seconds: 0.0, verify: false, violations: 0, reasons: FineReasons::default(), probes: Vec::new(), hit: Vec::new() }
    }

    /// Turns on the brute-force test of the module doc's claim after every DEM step (for
    /// tests: it costs free bodies × (pipeline bodies + sub-spheres) per step); violations are
    /// counted in [`Self::violations`].
    pub fn set_verify(&mut self, on: bool) {
        self.verify = on;
    }

    /// The seconds spent here since the last call (see [`Self::seconds`]), and resets them.
    pub fn take_seconds(&mut self) -> f64 {
        std::mem::take(&mut self.seconds)
    }

    /// Bodies now free (outside the step pipeline).
    pub fn free_bodies(&self) -> usize {
        self.window.free.as_ref().map_or(0, |f| f.len() - self.window.woken.iter().filter(|&&w| w).count())
    }

    /// Rule 2 for one path (a bounding sphere's or a grown cover ball's): balls covering the path
    /// (`Path::cover`) against the walls: one ball over the whole path first (most bodies are
    /// far from every wall), then pieces of at most PIECE, then (with `fine`) of at most
    /// [`FINE_PIECE`], each level tried only when the one before failed.
    fn path_clear(&self, mesh: &WallMesh, p: &Path, h: f64, cell: u32, fine: bool, cover: &mut Vec<(Vec3, f64)>) -> bool {
        let Some(walls) = &self.walls else { return false };
        let len = p.length_bound(h);
        let mut last = 0;
        for piece in [f64::INFINITY, PIECE, if fine { FINE_PIECE } else { PIECE }] {
            let pieces = ((len / piece).ceil() as usize).clamp(1, 1024);
            if pieces <= last {
                continue;
            }
            last = pieces;
            p.cover(h, pieces, cover);
            if cover.iter().all(|(c, r)| walls.ball_clear(mesh, c, *r, cell) == Some(true)) {
                return true;
            }
        }
        false
    }

    /// Rule 2 for a body: its centre's path out of the injector's deferral box
    /// ([`centre_outside`]), and its bounding sphere's path clear of the walls
    /// ([`Self::path_clear`]) or else each of its cover balls' paths, grown by the rotation
    /// bound's `chord` over the path.
    #[allow(clippy::too_many_arguments)]
    fn body_clear(&self, mesh: &WallMesh, keep_out: Option<(Vec3, Vec3)>, p: &Path, balls: &[Placed], chord: f64, h: f64, cell: u32, cover: &mut Vec<(Vec3, f64)>) -> bool {
        centre_outside(keep_out, &Path { rb: 0.0, ..*p }, h, cover)
            && (self.path_clear(mesh, p, h, cell, false, cover) || balls.iter().all(|b| self.path_clear(mesh, &ball_path(p, b, chord), h, cell, true, cover)))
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
            self.covers = world.templates.iter().map(|t| Cover::of(&t.clump)).collect();
        }
        fluid.prepare(shapes)?;
        // The box that holds the centre of every body that can defer or displace a new one: a
        // free body's centre kept out of it is never overlapped by a new body (its sub-spheres
        // stay out of the box of new bodies, `Injector::keep_out_box`), and the injector sees
        // the same bodies as on the exact path.
        let keep_out = world.injection.as_ref().map(|i| i.injector.deferral_box(0.0));
        let b = &world.bodies;
        let rb: Vec<f64> = (0..n).map(|i| rb_of(world, i)).collect();
        let paths: Vec<Path> = (0..n).map(|i| path_of(b, i, rb[i])).collect();
        let spins: Vec<Spin> = (0..n).map(|i| Spin::of(b, i)).collect();
        let (balls, start) = place_all(b, &self.covers);
        let bounds: Vec<[Placed; 1]> = rb.iter().map(|&r| bounding(r)).collect();
        let balls_of = |i: usize| &balls[start[i] as usize..start[i + 1] as usize];
        let covers_of = |i: usize| covers(&bounds[i], balls_of(i));
        // What a ball's arm moves by over the whole path, and over the first DEM step.
        let chord_h: Vec<f64> = spins.iter().map(|s| s.chord(h)).collect();
        let chord_dt: Vec<f64> = spins.iter().map(|s| s.chord(dt)).collect();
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
                if !this.body_clear(mesh, keep_out, &paths[i], balls_of(i), chord_h[i], h, cell[i], cover) {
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
                // Some choice of cover each apart (the bounding spheres first): at t0 in the
                // exact orientations, along the paths grown by the rotation bound over [0, H],
                // and at the first DEM step grown by the bound over dt.
                let overlap_now = !any_cover(covers_of(i), covers_of(j), |a, c| balls_apart(&b.position[i], a, 0.0, &b.position[j], c, 0.0, MARGIN));
                let reach = |f: usize, g: usize| !any_cover(covers_of(f), covers_of(g), |a, c| balls_apart(&paths[f].at(dt), a, chord_dt[f], &next[g], c, chord_dt[g], MARGIN));
                let conflict = overlap_now
                    || match (free[i], free[j]) {
                        (true, true) => !covers_apart(&paths[i], covers_of(i), chord_h[i], &paths[j], covers_of(j), chord_h[j], h),
                        (true, false) => reach(i, j),
                        _ => reach(j, i),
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
            self.window.spins = indices.iter().map(|&i| spins[i]).collect();
            self.window.start = vec![0];
            for &i in &indices {
                self.window.balls.extend_from_slice(balls_of(i));
                self.window.start.push(self.window.balls.len() as u32);
            }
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
        let mut out: Vec<Advanced> = Vec::new();
        if self.window.free.is_none() {
            return Ok(out);
        }
        let dt = self.window.dt;
        let h_next = dt * (k + 2) as f64;
        if h_next > self.window.h * (1.0 + 1e-12) {
            return Ok(out);
        }
        // The buffers are reused: this runs after every DEM step.
        let (mut probes, mut hit, mut scratch) = (std::mem::take(&mut self.probes), std::mem::take(&mut self.hit), Vec::new());
        loop {
            let t1 = std::time::Instant::now();
            // The bodies to probe with: the pipeline's, then those just woken, each at its
            // position after the next DEM step (exact: the integrator's kick-drift).
            let src: &BodySet = out.last().map_or(&world.bodies, |a| &a.bodies.bodies);
            probes.clear();
            probes.extend((0..src.len()).map(|j| (next_position(src, j, dt), rb_template(world, src.template[j]))));
            let win = &self.window;
            hit.clear();
            for (j, (p, r)) in probes.iter().enumerate() {
                let grow = Vec3::repeat(r + MARGIN);
                let mut placed = false;
                win.grid.query(&(p - grow), &(p + grow), |i| {
                    let i = i as usize;
                    let q = &win.paths[i];
                    let x = q.at(h_next);
                    if win.woken[i] || (p - x).norm() > r + q.rb + MARGIN {
                        return;
                    }
                    // The bounding spheres may touch: the covers decide, the free body's grown
                    // by its rotation bound over h_next, the probe's over its next DEM step.
                    if !placed {
                        scratch.clear();
                        place(&self.covers[src.template[j] as usize], src.orientation[j].to_rotation_matrix().matrix(), &mut scratch);
                        placed = true;
                    }
                    let mine = &win.balls[win.start[i] as usize..win.start[i + 1] as usize];
                    let (ci, cj) = (win.spins[i].chord(h_next), Spin::of(src, j).chord(dt));
                    let (bi, bj) = (bounding(q.rb), bounding(*r));
                    if !any_cover(covers(&bi, mine), covers(&bj, &scratch), |a, b| balls_apart(&x, a, ci, p, b, cj, MARGIN)) {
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
