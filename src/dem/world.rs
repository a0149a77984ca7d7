//! The DEM state ([`DemWorld`]): bodies, their cells and flags, contacts, erosion, injection,
//! outflow and statistics, and how bodies are added, removed, detached and attached. The step
//! pipeline that advances it is `super::engine`.

use super::engine::{retain_marked, BodyTemplate, Injection};
use super::outflow::Outflow;
use super::statistics::DemStatistics;
use super::DemError;
use crate::contact::ContactSystem;
use crate::erosion::{BendGeometry, WallErosion, WallFaceIndex};
use crate::particles::{BodyInit, BodySet};
/// The whole DEM state, passed to [`DemPipeline::step`](super::DemPipeline::step).
pub struct DemWorld {
    /// Rigid-body state.
    pub bodies: BodySet,
    /// Particle types, indexed by `bodies.template`.
    pub templates: Vec<BodyTemplate>,
    /// Cell that last held each body's centre (`u32::MAX`: not located).
    pub cell: Vec<u32>,
    /// Whether each body touched a wall in the last step (impacts begin when it did not).
    pub wall_touch: Vec<bool>,
    /// Walls, materials, neighbour lists, contact histories.
    pub contacts: ContactSystem,
    /// Tracked wall faces and their erosion totals over the whole run.
    pub face_index: WallFaceIndex,
    pub erosion: WallErosion,
    /// Injection at an inlet patch, if any.
    pub injection: Option<Injection>,
    /// The mesh and its outlets, for outflow; `None` skips outflow detection.
    pub outflow: Option<Outflow>,
    /// The bend whose outlet section counts the particles through the elbow (paper Table 3,
    /// [`DemStatistics::particles_through_elbow`]); `None`: not counted.
    pub bend: Option<BendGeometry>,
    /// Per body, where it is relative to the bend's outlet section ([`BEND_UNSEEN`],
    /// [`BEND_UPSTREAM`], [`BEND_PASSED`]).
    pub bend_state: Vec<u8>,
    /// Counters and the time split.
    pub stats: DemStatistics,
    /// Simulated time (s).
    pub time: f64,
    /// One line per body removed for leaving the mesh elsewhere than an outlet or for a
    /// non-finite state, since the caller last drained it (the CLI prints them).
    pub messages: Vec<String>,
    /// Per body, whether it is a ghost: a copy of a body another rank owns, kept up to date by
    /// `dem::partition`, which takes part in particle-particle contacts only (not integrated
    /// for good, no wall contact or erosion, not located, not counted); empty: no ghosts.
    pub ghost: Vec<bool>,
}

/// Injected bodies at rest for want of a fluid velocity that get a message each; the rest are
/// only counted ([`DemStatistics::injected_at_rest`]).
pub const INJECTED_AT_REST_MESSAGES: u64 = 20;

/// [`DemWorld::bend_state`]: not yet seen upstream of the bend's outlet plane (e.g. placed
/// downstream of it).
pub const BEND_UNSEEN: u8 = 0;
/// Seen upstream of the outlet plane.
pub const BEND_UPSTREAM: u8 = 1;
/// Crossed the outlet section after being upstream: counted once.
pub const BEND_PASSED: u8 = 2;

/// Bodies taken out of a [`DemWorld`] ([`DemWorld::detach_bodies`]) with what the world keeps
/// per body besides the rigid-body state: they are outside the step pipeline until
/// [`DemWorld::attach_bodies`] puts them back.
#[derive(Debug, Clone, Default)]
pub struct DetachedBodies {
    /// Their state, ids ascending (the world's templates).
    pub bodies: BodySet,
    /// Cell that last held each centre (`u32::MAX`: not located).
    pub cell: Vec<u32>,
    /// [`DemWorld::bend_state`] of each.
    pub bend_state: Vec<u8>,
}

impl DetachedBodies {
    /// Appends body `i` of `from`.
    pub fn push_from(&mut self, from: &DetachedBodies, i: usize) {
        self.bodies.push_from(&from.bodies, i);
        self.cell.push(from.cell[i]);
        self.bend_state.push(from.bend_state[i]);
    }

    /// An empty set with the templates of `bodies`.
    pub fn empty_like(bodies: &BodySet) -> Self {
        Self { bodies: bodies.empty_like(), cell: Vec::new(), bend_state: Vec::new() }
    }

    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }
}

impl DemWorld {
    /// Takes the bodies at `indices` (ascending) out of the world, with their cells and bend
    /// states; contact histories are remapped (the caller takes only bodies without contacts).
    pub fn detach_bodies(&mut self, indices: &[usize]) -> DetachedBodies {
        let mut out = DetachedBodies::empty_like(&self.bodies);
        self.bend_state.resize(self.bodies.len(), BEND_UNSEEN);
        for &i in indices {
            out.bodies.push_from(&self.bodies, i);
            out.cell.push(self.cell[i]);
            out.bend_state.push(self.bend_state[i]);
        }
        self.remove_bodies(indices);
        out
    }

    /// Puts detached bodies back (merged by id, so ids stay ascending), without wall contact
    /// in their last step; contact histories are remapped to the new indices.
    pub fn attach_bodies(&mut self, d: &DetachedBodies) {
        if d.is_empty() {
            return;
        }
        self.bend_state.resize(self.bodies.len(), BEND_UNSEEN);
        let new_index = self.bodies.merge(&d.bodies);
        let n = self.bodies.len();
        let (mut cell, mut touch, mut bend) = (vec![u32::MAX; n], vec![false; n], vec![BEND_UNSEEN; n]);
        for (i, &k) in new_index.iter().enumerate() {
            cell[k as usize] = self.cell[i];
            touch[k as usize] = self.wall_touch[i];
            bend[k as usize] = self.bend_state[i];
        }
        // The detached bodies fill the slots the old ones did not take, in id order.
        let mut taken = vec![false; n];
        new_index.iter().for_each(|&k| taken[k as usize] = true);
        for (slot, j) in (0..n).filter(|&s| !taken[s]).zip(0..d.len()) {
            cell[slot] = d.cell[j];
            bend[slot] = d.bend_state[j];
        }
        self.cell = cell;
        self.wall_touch = touch;
        self.bend_state = bend;
        if !self.ghost.is_empty() {
            // The attached bodies are owned; the caller marks ghosts among them.
            let mut ghost = vec![false; n];
            for (i, &k) in new_index.iter().enumerate() {
                ghost[k as usize] = self.ghost[i];
            }
            self.ghost = ghost;
        }
        let map: Vec<Option<u32>> = new_index.into_iter().map(Some).collect();
        self.contacts.remap_bodies(&map);
    }

    /// Adds a body (its cell is located when the world has a mesh) and returns its id.
    pub fn add_body(&mut self, init: BodyInit) -> Result<u64, DemError> {
        let id = self.bodies.add(init)?;
        let cell = self.outflow.as_ref().and_then(|o| o.locate(&init.position, u32::MAX)).unwrap_or(u32::MAX);
        self.cell.push(cell);
        self.wall_touch.push(false);
        self.bend_state.push(BEND_UNSEEN);
        if !self.ghost.is_empty() {
            self.ghost.push(false);
        }
        Ok(id)
    }

    /// Removes bodies by index and renumbers the contact histories.
    pub fn remove_bodies(&mut self, indices: &[usize]) {
        let n = self.bodies.len();
        let mut drop = vec![false; n];
        for &i in indices {
            if i < n {
                drop[i] = true;
            }
        }
        let mut next = 0u32;
        let map: Vec<Option<u32>> = drop
            .iter()
            .map(|&d| {
                if d {
                    None
                } else {
                    next += 1;
                    Some(next - 1)
                }
            })
            .collect();
        self.bodies.remove(indices);
        let keep: Vec<bool> = drop.iter().map(|d| !d).collect();
        retain_marked(&mut self.cell, &keep);
        retain_marked(&mut self.wall_touch, &keep);
        retain_marked(&mut self.bend_state, &keep);
        if self.ghost.len() == n {
            retain_marked(&mut self.ghost, &keep);
        }
        self.contacts.remap_bodies(&map);
    }

    /// Counts the bodies whose centre crossed the bend's outlet section since the last call,
    /// each body once (docs/dem.md "Particles through the elbow"): a body is upstream while its
    /// centre is behind the outlet plane (the plane through the centre of curvature and the
    /// pipe axis at the bend angle, facing along the flow), and has passed when, having been
    /// upstream, its centre is on or beyond the plane within 1.5 pipe radii of the pipe axis
    /// (the section, with room for a centre pressed against the wall).
    pub fn track_bend_crossings(&mut self) -> u64 {
        let Some(g) = self.bend else { return 0 };
        // A caller that replaced `bodies` without `bend_state`: the others start unseen.
        self.bend_state.resize(self.bodies.len(), BEND_UNSEEN);
        let side = g.axis.cross(&g.start);
        let (c, s) = (g.angle.cos(), g.angle.sin());
        let radial = g.start * c + side * s;
        let tangent = side * c - g.start * s;
        let reach = 1.5 * g.pipe_radius;
        let mut passed = 0;
        for (i, (state, p)) in self.bend_state.iter_mut().zip(&self.bodies.position).enumerate() {
            // A ghost's owner counts it.
            if *state == BEND_PASSED || self.ghost.get(i).copied().unwrap_or(false) {
                continue;
            }
            let q = p - g.centre;
            if q.dot(&tangent) < 0.0 {
                *state = BEND_UPSTREAM;
            } else if *state == BEND_UPSTREAM {
                let (r, h) = (q.dot(&radial) - g.radius, q.dot(&g.axis));
                if r * r + h * h <= reach * reach {
                    *state = BEND_PASSED;
                    passed += 1;
                }
            }
        }
        self.stats.particles_through_elbow += passed;
        passed
    }

    /// Total kinetic energy of the bodies this world owns (all but ghosts) (J).
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.bodies.len()).filter(|&i| !self.is_ghost(i)).map(|i| self.bodies.kinetic_energy(i)).sum()
    }

    /// Whether body `i` is a ghost ([`DemWorld::ghost`]).
    #[inline]
    pub fn is_ghost(&self, i: usize) -> bool {
        self.ghost.get(i).copied().unwrap_or(false)
    }

    /// Number of bodies this world owns (all but ghosts).
    pub fn owned_bodies(&self) -> usize {
        self.bodies.len() - self.ghost.iter().filter(|&&g| g).count()
    }
}

