//! The step pipeline ([`DemPipeline`]) that advances the DEM state ([`DemWorld`], in
//! `super::world`).
//!
//! One step of length dt (velocity Verlet with NO_SQUISH rotation, `particles::integrator`);
//! the forces stored in the world belong to its current state on entry:
//! 1. outflow: after a step at which bodies had been added or removed, or some body had moved
//!    more than skin/2 since the last such step (`DemPipeline::schedule_outflow`: every body has
//!    then moved less than skin/2 since it was last located), each body is located from its last
//!    cell; bodies whose centre left through an outlet are removed and counted, those that left
//!    elsewhere are removed, reported and counted as lost;
//! 2. kick(dt/2), drift(dt) (one pass);
//! 3. injection (new bodies appended, so no contact history moves);
//! 4. forces: cleared, gravity m g, the fluid hook ([`BodyForces`]), sub-sphere world positions,
//!    contacts (`ContactSystem::compute`), wall events into [`WallErosion`](crate::erosion::WallErosion), the added mass of
//!    the virtual-mass force folded into the translational force;
//! 5. kick(dt/2), the torque turned to the body frame by the rotation matrices of step 4;
//! 6. bodies with a non-finite state are removed with a message and a count.
//!
//! The pipeline owns only scratch memory, reused from step to step; in a step without
//! injection or removal nothing is allocated.

use std::time::Instant;

use rayon::prelude::*;

use super::config::InjectionVelocity;
use super::fluid::BodyForces;
use super::{DemError, Injector};
pub use super::world::{DemWorld, DetachedBodies, BEND_PASSED, BEND_UNSEEN, BEND_UPSTREAM, INJECTED_AT_REST_MESSAGES};
use crate::contact::body_view::Capsules;
use crate::contact::{BodyView, StepStats};
use crate::coupling::ParticleShape;
use crate::erosion::{Impact, WallContactSample};
use crate::math::{Mat3, Quat, Vec3};
use crate::particles::{integrator, BodyInit, BodySet, ClumpTemplate};

/// One particle type: its spheres, the shape the fluid forces see, its material class.
#[derive(Debug, Clone)]
pub struct BodyTemplate {
    /// The sub-spheres in the body frame and the mass properties.
    pub clump: ClumpTemplate,
    /// Fluid-force shape (d_v, sphericity, volume).
    pub shape: ParticleShape,
    /// Material class in the contact system's material table.
    pub material: u16,
}

/// Injection state: the injector, which template it creates and with which velocity.
#[derive(Debug, Clone)]
pub struct Injection {
    pub injector: Injector,
    pub template: u32,
    pub velocity: InjectionVelocity,
}

/// Tuning values of a step (one `Copy` struct).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemParams {
    /// DEM time step (s).
    pub dt: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: Vec3,
}

/// What one step did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// The contact pipeline's counts and time split.
    pub contacts: StepStats,
    /// Bodies injected this step.
    pub injected: usize,
    /// Bodies removed this step (outflow, lost, non-finite).
    pub removed: usize,
}

/// The capsule along body z that holds spheres `centres` [m] of `radii` [m]: half-length
/// max |z| and radius max(sqrt(x² + y²) + r) [m] (a sphere whose centre lies within the
/// segment's span is within its radial distance of the segment).
fn capsule_of(centres: &[Vec3], radii: &[f64]) -> (f64, f64) {
    let half = centres.iter().map(|c| c.z.abs()).fold(0.0, f64::max);
    let radius = centres.iter().zip(radii).map(|(c, r)| c.x.hypot(c.y) + r).fold(0.0, f64::max);
    (half, radius)
}

/// World-frame capsule half-axes: orientation applied to (0, 0, half-length) [m], for every
/// body or, with `only`, for the marked ones (the others keep stale values nobody reads).
fn capsule_axes(axis: &mut [Vec3], half: &[f64], orientation: &[Quat], only: Option<&[bool]>) {
    axis.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, a)| {
        if only.is_none_or(|m| m[i]) {
            *a = orientation[i] * Vec3::new(0.0, 0.0, half[i]);
        }
    });
}

/// Virtual mass: (m + m_a) dv/dt = F, so the integrator (which divides by m) gets
/// F m/(m + m_a): `force[i]` scaled so, with `mass(i)` [kg] and `added_mass[i]` [kg] (0: none).
pub fn fold_added_mass(force: &mut [Vec3], mass: impl Fn(usize) -> f64 + Sync, added_mass: &[f64]) {
    force.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, f)| {
        let ma = added_mass[i];
        if ma > 0.0 {
            let m = mass(i);
            *f *= m / (m + ma);
        }
    });
}

/// Keeps the entries `k` of `v` with `keep[k]`, in order.
pub(super) fn retain_marked<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut k = 0;
    v.retain(|_| {
        k += 1;
        keep[k - 1]
    });
}

/// Scratch memory of the step pipeline.
#[derive(Debug, Default)]
pub struct DemPipeline {
    layout_bodies: usize,
    layout_valid: bool,
    /// The layout still describes bodies `0..layout_bodies`: since it was made, bodies were
    /// only appended (the injection), so `refresh_layout` extends it.
    layout_prefix_valid: bool,
    sphere_start: Vec<u32>,
    sphere_body: Vec<u32>,
    sphere_local: Vec<u32>,
    sphere_position: Vec<Vec3>,
    sphere_radius: Vec<f64>,
    mass: Vec<f64>,
    bounding_radius: Vec<f64>,
    /// Per body: capsule half-length along body z [m] and radius [m] (from its template), and
    /// the capsule's half-axis in the world frame this step (`BodyView::capsule_axis`).
    capsule_half_length: Vec<f64>,
    capsule_radius: Vec<f64>,
    capsule_axis: Vec<Vec3>,
    material: Vec<u16>,
    /// Per body, 1 / principal moments of inertia [1/(kg m²)] (empty with `centred_spheres`),
    /// for the effective mass of off-centre contacts (`contact::group_damping`).
    inverse_inertia: Vec<Vec3>,
    rotation: Vec<Mat3>,
    /// Every template is one sphere at its centre of mass: the sphere positions are the body
    /// positions and no rotation matrix is stored (the closing kick rebuilds it).
    centred_spheres: bool,
    omega: Vec<Vec3>,
    added_mass: Vec<f64>,
    touch_now: Vec<bool>,
    shapes: Vec<ParticleShape>,
    /// Bodies whose sub-spheres the contact system reads between list rebuilds.
    active: Vec<bool>,
    active_valid: bool,
    /// Bodies of the current neighbour lists (`ContactSystem::mark_list_bodies`), whose
    /// capsule axes the step computes; `pair_bodies_valid` is false once the lists changed.
    pair_bodies: Vec<bool>,
    pair_bodies_valid: bool,
    /// Place every sub-sphere every step, bounding spheres only ([`DemPipeline::set_unfiltered`]).
    place_all: bool,
    located: Vec<u32>,
    removal: Vec<usize>,
    locate_due: bool,
    /// Body centres [m] at the last step that scheduled the outflow check, and whether bodies
    /// were added or removed since ([`DemPipeline::schedule_outflow`]).
    outflow_from: Vec<Vec3>,
    bodies_added_or_removed: bool,
}

impl DemPipeline {
    /// An empty pipeline (scratch grows on the first step).
    pub fn new() -> Self {
        Self::default()
    }

    /// With `true`, every sub-sphere of every body is placed at every step, instead of only
    /// those the contacts read, and body pairs are filtered by their bounding spheres alone,
    /// without the capsules (the default, `false`, uses both shortcuts): for tests and
    /// benchmarks, as the reference the default must equal bit for bit.
    pub fn set_unfiltered(&mut self, on: bool) {
        self.place_all = on;
    }

    /// Bodies whose sub-spheres the last step placed (all of them with
    /// [`DemPipeline::set_unfiltered`]; single spheres at their centre are never placed, and
    /// count the bodies whose omega was turned).
    pub fn placed_bodies(&self) -> usize {
        self.active.iter().filter(|&&a| a).count()
    }

    /// Whether the next step starts by locating the bodies ([`DemPipeline::schedule_outflow`]);
    /// restart files save it.
    pub fn locate_due(&self) -> bool {
        self.locate_due
    }

    /// What decides the next outflow checks (restart files save it): the centres [m] at the
    /// last step that scheduled one, and whether bodies were added or removed since.
    pub fn outflow_schedule(&self) -> (&[Vec3], bool) {
        (&self.outflow_from, self.bodies_added_or_removed)
    }

    /// Whether the step that ends now is followed by the outflow check (module doc, step 1):
    /// when bodies were added or removed since the last such step, or some body lies more than
    /// skin/2 (`skin` [m]) from its centre [m] then. These are the steps at which lists rebuilt
    /// at every change of the bodies would be rebuilt (`ContactSystem::set_full_rebuilds`):
    /// every body has moved less than skin/2 since it was last located, so the walk from its
    /// last cell is short and a body that left the mesh is found within skin/2 of its exit.
    /// The schedule does not depend on how the lists were changed (rebuilt or updated), so
    /// neither do the removals.
    fn schedule_outflow(&mut self, position: &[Vec3], skin: f64) -> bool {
        let lim = 0.25 * skin * skin;
        let due = std::mem::take(&mut self.bodies_added_or_removed)
            || self.outflow_from.len() != position.len()
            || position.par_iter().zip(self.outflow_from.par_iter()).any(|(p, q)| (p - q).norm_squared() > lim);
        if due {
            self.outflow_from.clear();
            self.outflow_from.extend_from_slice(position);
        }
        due
    }

    /// Forgets the layout after bodies were moved into or out of the world by its caller
    /// (the multi-rate engine, `coupled::multi_rate`): the next step rebuilds the per-body
    /// arrays, and the contact system updates its lists (`DemWorld::remove_bodies` and
    /// `DemWorld::attach_bodies` remap its histories and lists).
    pub fn bodies_changed(&mut self) {
        self.layout_valid = false;
        self.layout_prefix_valid = false;
        self.bodies_added_or_removed = true;
    }

    /// Makes the next step remake the per-body and per-sphere arrays from scratch instead of
    /// extending or compacting them as bodies are added or removed: for tests, the reference
    /// of that upkeep (nothing else changes).
    pub fn forget_layout(&mut self) {
        self.layout_valid = false;
        self.layout_prefix_valid = false;
    }

    /// Makes the next step start by locating every body (the outflow check), as after a list
    /// rebuild: for bodies moved by the caller that may have left the mesh.
    pub fn request_locate(&mut self) {
        self.locate_due = true;
    }

    /// Sets whether the next step starts with the outflow check, in place of the pipeline's
    /// own schedule: for the decomposed mode (`coupled::decomposed`), whose ranks decide it
    /// together so that it is the serial run's.
    pub fn set_locate_due(&mut self, due: bool) {
        self.locate_due = due;
    }

    /// Forgets every cached layout after the world was replaced (a restart), keeping only
    /// `locate_due` and the outflow schedule ([`DemPipeline::outflow_schedule`]) from the run
    /// that wrote it: the next steps then do what that run's did.
    pub fn reset_for_restored(&mut self, locate_due: bool, outflow_from: Vec<Vec3>, bodies_added_or_removed: bool) {
        self.layout_valid = false;
        self.layout_prefix_valid = false;
        self.active_valid = false;
        self.locate_due = locate_due;
        self.outflow_from = outflow_from;
        self.bodies_added_or_removed = bodies_added_or_removed;
    }

    /// Computes the forces of the world's current state (before the first step) and checks
    /// that no body starts overlapping a wall or another body: the error names them.
    pub fn prime(&mut self, w: &mut DemWorld, p: &DemParams, fluid: &mut dyn BodyForces) -> Result<StepStats, DemError> {
        self.layout_valid = false;
        self.layout_prefix_valid = false;
        let stats = self.forces(w, p, fluid, false)?;
        // As a rebuild in `prime` would (the first build, or one due after a restart), without
        // an outflow check at the first step.
        self.schedule_outflow(&w.bodies.position, w.contacts.skin());
        let mut walls: Vec<String> = Vec::new();
        for e in w.contacts.wall_events() {
            let s = format!("particle {} touches wall face {} by {:.3e} m", e.body, e.face, e.overlap);
            if walls.last().is_none_or(|l| !l.starts_with(&format!("particle {} ", e.body))) {
                walls.push(s);
            }
        }
        let pairs = if stats.particle_contacts > 0 { self.overlapping_pairs(&w.bodies.position) } else { Vec::new() };
        if !walls.is_empty() || !pairs.is_empty() {
            let mut msg = String::from("particles start overlapping (move them apart or shrink them):");
            for s in walls.iter().take(20) {
                msg.push_str(&format!("\n  {s}"));
            }
            for (i, j, d) in pairs.iter().take(20) {
                msg.push_str(&format!("\n  particles {i} and {j} overlap by {d:.3e} m"));
            }
            let more = walls.len().saturating_sub(20) + pairs.len().saturating_sub(20);
            if more > 0 {
                msg.push_str(&format!("\n  ... and {more} more"));
            }
            return Err(DemError::Overlap(msg));
        }
        w.wall_touch.iter_mut().for_each(|t| *t = false);
        w.stats.particles = w.owned_bodies();
        Ok(stats)
    }

    /// Pairs of bodies (index, index, deepest overlap in m) whose sub-spheres overlap.
    fn overlapping_pairs(&self, centres: &[Vec3]) -> Vec<(usize, usize, f64)> {
        let list = crate::contact::neighbour::build_pair_list(centres, &self.bounding_radius, 0.0);
        let xs = if self.centred_spheres { centres } else { &self.sphere_position[..] };
        let mut out = Vec::new();
        for &(i, j) in &list.pairs {
            let (i, j) = (i as usize, j as usize);
            let mut deepest: f64 = 0.0;
            for a in self.sphere_start[i] as usize..self.sphere_start[i + 1] as usize {
                for b in self.sphere_start[j] as usize..self.sphere_start[j + 1] as usize {
                    let d = self.sphere_radius[a] + self.sphere_radius[b] - (xs[a] - xs[b]).norm();
                    deepest = deepest.max(d);
                }
            }
            if deepest > 0.0 {
                out.push((i.min(j), i.max(j), deepest));
            }
        }
        out.sort_by_key(|a| (a.0, a.1));
        out
    }

    /// Advances the world by one step of `p.dt` (see the module doc).
    pub fn step(&mut self, w: &mut DemWorld, p: &DemParams, fluid: &mut dyn BodyForces) -> Result<StepReport, DemError> {
        let dt = p.dt;
        let t0 = Instant::now();
        let mut removed = 0;
        if self.locate_due {
            removed += self.outflow(w);
        }
        let t1 = Instant::now();
        integrator::kick_drift(&mut w.bodies, 0.5 * dt, dt);
        let t2 = Instant::now();
        let injected = self.inject(w, fluid, dt)?;
        let t3 = Instant::now();
        let contacts = self.forces(w, p, fluid, true)?;
        let locate_next = self.schedule_outflow(&w.bodies.position, w.contacts.skin());
        let t4 = Instant::now();
        // `forces` built the rotation matrices of the orientations after the drift, one per body
        // (single spheres: the kick rebuilds them alike). The closing kick checks that every
        // state is finite in the same pass.
        let finite = if self.centred_spheres && self.layout_bodies == w.bodies.len() {
            integrator::kick_rotating(&mut w.bodies, 0.5 * dt)
        } else if self.rotation.len() == w.bodies.len() {
            integrator::kick_rotated(&mut w.bodies, 0.5 * dt, &self.rotation)
        } else {
            integrator::kick(&mut w.bodies, 0.5 * dt);
            false
        };
        let t5 = Instant::now();
        if !finite {
            removed += self.remove_non_finite(w);
        }
        w.track_bend_crossings();
        self.locate_due = locate_next;
        w.time += dt;
        let owned = w.owned_bodies();
        let s = &mut w.stats;
        s.time = w.time;
        s.steps += 1;
        s.particles = owned;
        s.fine_body_steps += owned as u64;
        s.fine_body_time += dt * owned as f64;
        s.particle_contacts_now = contacts.particle_contacts;
        s.wall_contacts_now = contacts.wall_contacts;
        s.particle_particle_collisions += contacts.new_pair_contacts as u64;
        s.rebuilds += contacts.rebuilt as u64;
        s.list_updates += contacts.lists_updated as u64;
        s.seconds.integration += (t2 - t1).as_secs_f64() + (t5 - t4).as_secs_f64();
        s.seconds.bookkeeping += (t1 - t0).as_secs_f64() + (t3 - t2).as_secs_f64() + t5.elapsed().as_secs_f64();
        Ok(StepReport { contacts, injected, removed })
    }

    /// Locates every body from its last cell; removes those that left (module doc).
    fn outflow(&mut self, w: &mut DemWorld) -> usize {
        let Some(of) = &w.outflow else { return 0 };
        self.located.resize(w.bodies.len(), u32::MAX);
        self.located
            .par_iter_mut()
            .zip(w.bodies.position.par_iter().zip(w.cell.par_iter()))
            .with_min_len(512)
            .for_each(|(out, (x, &c))| *out = of.locate(x, c).unwrap_or(u32::MAX));
        self.removal.clear();
        for (i, &c) in self.located.iter().enumerate() {
            // A ghost keeps its owner's cell: its owner locates it. A ghost of no cell is a body
            // its owner found outside the mesh at the last exchange and removes now (it has not
            // moved since, and the ranks check the outflow at the same steps,
            // `coupled::decomposed`): removed here too, uncounted.
            if w.is_ghost(i) {
                if w.cell[i] == u32::MAX {
                    self.removal.push(i);
                }
                continue;
            }
            if c != u32::MAX {
                w.cell[i] = c;
                continue;
            }
            let x = w.bodies.position[i];
            let patch = of.exit_patch(w.cell[i], &x);
            let name = patch.map_or("(unknown)".to_string(), |k| of.mesh.patches()[k].name.clone());
            if patch.is_some_and(|k| of.is_outlet[k]) {
                w.stats.left_through_outlets += 1;
                *w.stats.left_by_patch.entry(name).or_insert(0) += 1;
            } else {
                w.stats.lost += 1;
                w.messages.push(format!(
                    "t = {:.6e} s: particle {} at ({:.6e}, {:.6e}, {:.6e}) m left the mesh through patch `{name}`, which is not an outlet: removed and counted as lost",
                    w.time, w.bodies.ids[i], x.x, x.y, x.z
                ));
            }
            self.removal.push(i);
        }
        self.locate_due = false;
        let n = self.removal.len();
        if n > 0 {
            let removal = std::mem::take(&mut self.removal);
            w.remove_bodies(&removal);
            self.drop_from_layout(&removal);
            self.removal = removal;
            self.bodies_added_or_removed = true;
        }
        n
    }

    fn inject(&mut self, w: &mut DemWorld, fluid: &dyn BodyForces, dt: f64) -> Result<usize, DemError> {
        let Some(inj) = &mut w.injection else { return Ok(0) };
        let new = inj.injector.step(dt, &w.bodies.position);
        let (template, velocity) = (inj.template, inj.velocity);
        w.stats.injection_deferred = inj.injector.deferred;
        w.stats.injected = inj.injector.injected;
        for b in &new {
            let v = match velocity {
                InjectionVelocity::Given(v) => v,
                InjectionVelocity::Fluid => match fluid.velocity_at(&b.position) {
                    Some(v) => v,
                    None => {
                        // Injected at rest, said and counted (DemStatistics::injected_at_rest).
                        w.stats.injected_at_rest += 1;
                        if w.stats.injected_at_rest <= INJECTED_AT_REST_MESSAGES {
                            let x = b.position;
                            w.messages.push(format!(
                                "t = {:.6e} s: injection `velocity fluid`: no fluid velocity at ({:.6e}, {:.6e}, {:.6e}) m (the point is in no cell, outside this rank's fluid halo, or the fluid has no fields yet): particle {} injected at rest{}",
                                w.time, x.x, x.y, x.z, w.bodies.next_id(),
                                if w.stats.injected_at_rest == INJECTED_AT_REST_MESSAGES { "; further ones are only counted (statistics.json `injected_at_rest`)" } else { "" }
                            ));
                        }
                        Vec3::zeros()
                    }
                },
            };
            w.add_body(BodyInit { template, position: b.position, orientation: b.orientation, velocity: v, angular_velocity: Vec3::zeros() })?;
        }
        if !new.is_empty() {
            self.layout_valid = false;
            self.bodies_added_or_removed = true;
        }
        Ok(new.len())
    }

    /// Takes the bodies at `removed` (indices before the removal) out of the layout, as
    /// `DemWorld::remove_bodies` takes them out of the world: the next `refresh_layout` then
    /// has nothing to remake (a layout that does not describe the bodies is remade instead).
    fn drop_from_layout(&mut self, removed: &[usize]) {
        self.layout_valid = false;
        let n = self.layout_bodies;
        if !self.layout_prefix_valid || self.sphere_start.len() != n + 1 {
            self.layout_prefix_valid = false;
            return;
        }
        let mut keep = vec![true; n];
        for &i in removed {
            if i < n {
                keep[i] = false;
            }
        }
        retain_marked(&mut self.mass, &keep);
        retain_marked(&mut self.bounding_radius, &keep);
        retain_marked(&mut self.capsule_half_length, &keep);
        retain_marked(&mut self.material, &keep);
        // Empty with single centred spheres.
        if self.capsule_radius.len() == n {
            retain_marked(&mut self.capsule_radius, &keep);
        }
        if self.inverse_inertia.len() == n {
            retain_marked(&mut self.inverse_inertia, &keep);
        }
        // Spheres: those of kept bodies, renumbered to the kept bodies' new indices.
        let mut new_index = vec![u32::MAX; n];
        let mut next = 0u32;
        for (i, &kp) in keep.iter().enumerate() {
            if kp {
                new_index[i] = next;
                next += 1;
            }
        }
        let mut w = 0;
        for s in 0..self.sphere_body.len() {
            let b = new_index[self.sphere_body[s] as usize];
            if b != u32::MAX {
                self.sphere_body[w] = b;
                self.sphere_local[w] = self.sphere_local[s];
                self.sphere_radius[w] = self.sphere_radius[s];
                w += 1;
            }
        }
        self.sphere_body.truncate(w);
        self.sphere_local.truncate(w);
        self.sphere_radius.truncate(w);
        let mut start = Vec::with_capacity(next as usize + 1);
        start.push(0u32);
        for i in 0..n {
            if keep[i] {
                start.push(start.last().copied().unwrap_or(0) + self.sphere_start[i + 1] - self.sphere_start[i]);
            }
        }
        self.sphere_start = start;
        self.layout_bodies = next as usize;
    }

    /// Per-body and per-sphere arrays that only change when bodies are added or removed: made
    /// anew, or extended by the bodies appended since (`layout_prefix_valid`).
    fn refresh_layout(&mut self, w: &DemWorld) {
        let b = &w.bodies;
        let n = b.len();
        let from = if self.layout_prefix_valid && self.layout_bodies <= n && self.sphere_start.len() == self.layout_bodies + 1 { self.layout_bodies } else { 0 };
        if from == 0 {
            self.sphere_start.clear();
            self.sphere_body.clear();
            self.sphere_local.clear();
            self.sphere_radius.clear();
            self.mass.clear();
            self.bounding_radius.clear();
            self.capsule_half_length.clear();
            self.capsule_radius.clear();
            self.material.clear();
            self.inverse_inertia.clear();
            self.sphere_start.push(0);
        }
        for i in from..n {
            let t = &w.templates[b.template[i] as usize];
            for (k, &r) in t.clump.radii.iter().enumerate() {
                self.sphere_body.push(i as u32);
                self.sphere_local.push(k as u32);
                self.sphere_radius.push(r);
            }
            self.sphere_start.push(self.sphere_body.len() as u32);
            self.mass.push(b.inertia[b.template[i] as usize].mass);
            self.inverse_inertia.push(b.inertia[b.template[i] as usize].inverse_principal());
            // A hair larger than the template's, so rounding in the world positions never
            // puts a sphere outside it.
            self.bounding_radius.push(t.clump.bounding_radius * (1.0 + 1e-12));
            let (half, radius) = capsule_of(&t.clump.centres, &t.clump.radii);
            self.capsule_half_length.push(half);
            self.capsule_radius.push(radius * (1.0 + 1e-12));
            self.material.push(t.material);
        }
        // c + R 0 = c: single spheres at their centre of mass need neither placement nor a
        // stored matrix.
        self.centred_spheres = w.templates.iter().all(|t| t.clump.centres.len() == 1 && t.clump.centres[0] == Vec3::zeros());
        let (ns, nr) = if self.centred_spheres { (0, 0) } else { (self.sphere_body.len(), n) };
        self.sphere_position.resize(ns, Vec3::zeros());
        if self.centred_spheres {
            self.capsule_radius.clear();
            self.inverse_inertia.clear();
        }
        self.capsule_axis.resize(self.capsule_radius.len(), Vec3::zeros());
        self.rotation.resize(nr, Mat3::identity());
        self.omega.resize(n, Vec3::zeros());
        self.added_mass.resize(n, 0.0);
        self.shapes = w.templates.iter().map(|t| t.shape).collect();
        self.layout_bodies = n;
        self.layout_valid = true;
        self.layout_prefix_valid = true;
        self.active_valid = false;
    }

    /// Step 4 of the module doc. `record` adds the wall contacts to the erosion totals.
    fn forces(&mut self, w: &mut DemWorld, p: &DemParams, fluid: &mut dyn BodyForces, record: bool) -> Result<StepStats, DemError> {
        let dt = p.dt;
        let tl = Instant::now();
        if !self.layout_valid || self.layout_bodies != w.bodies.len() {
            self.refresh_layout(w);
        }
        // The per-body and per-sphere arrays remade after bodies were added or removed count
        // as bookkeeping.
        w.stats.seconds.bookkeeping += tl.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let n = w.bodies.len();
        {
            let g = p.gravity;
            let mass = &self.mass;
            let BodySet { force, torque, .. } = &mut w.bodies;
            force.par_iter_mut().zip(torque.par_iter_mut()).zip(mass.par_iter()).with_min_len(1024).for_each(|((f, t), &m)| {
                *f = g * m;
                *t = Vec3::zeros();
            });
        }
        let sums = {
            let shapes = &self.shapes;
            let BodySet { force, torque, .. } = &mut w.bodies;
            let (mut f, mut t) = (std::mem::take(force), std::mem::take(torque));
            let r = fluid.add_forces(&w.bodies, shapes, &mut f, &mut t, &mut self.added_mass);
            w.bodies.force = f;
            w.bodies.torque = t;
            r?
        };
        if sums.bodies > 0 {
            w.stats.drag_sum += sums.drag_magnitude;
            w.stats.drag_samples += sums.bodies as u64;
            if let Some(g) = &w.bend {
                // In body order, as the whole mean: independent of the thread count.
                let wedge = g.wedge();
                for (i, p) in w.bodies.position.iter().enumerate() {
                    // A ghost's owner samples it.
                    if wedge.contains(p) && !w.is_ghost(i) {
                        w.stats.bend_drag_sum += fluid.body_drag(i);
                        w.stats.bend_drag_samples += 1;
                    }
                }
            }
        }
        let t1 = Instant::now();
        // Lists built and marked before the placement, counted as neighbour time.
        let mut list_seconds = 0.0;
        {
            let b = &w.bodies;
            if self.centred_spheres {
                // Between list rebuilds the contact system reads only the bodies in its lists:
                // the others' omega is not turned (a rebuild turns all).
                if !self.active_valid || w.contacts.will_rebuild(&b.position) {
                    self.active.clear();
                    self.active.resize(n, true);
                }
            } else if self.place_all || (!self.active_valid && !w.contacts.keeps_lists()) {
                // The first step after a new layout without standing lists (the first step, or
                // full rebuilds at every change) places every sphere, and the contact system
                // rebuilds its lists checking every bounding radius against them.
                self.active.clear();
                self.active.resize(n, true);
                self.pair_bodies_valid = false;
                capsule_axes(&mut self.capsule_axis, &self.capsule_half_length, &b.orientation, None);
            } else {
                // Clumps: lists due for a rebuild are built from the centres first; then only
                // the bodies whose sub-spheres the contacts read this step are placed (bounding
                // sphere overlapping another's, or near a wall): a clump in free flight is not.
                // After a new layout (bodies added or removed, standing lists kept) the lists are
                // updated here: the added bodies get theirs, and their spheres are placed so that
                // `compute` checks their bounding radii.
                let tn = Instant::now();
                if !self.active_valid {
                    self.pair_bodies_valid = false;
                }
                if w.contacts.will_rebuild(&b.position) {
                    w.contacts.prebuild(&b.position, &self.bounding_radius);
                    self.pair_bodies_valid = false;
                }
                // Capsule axes only for the bodies of the lists, the only ones the hull tests
                // read (the lists' bodies change only at rebuilds).
                if !self.pair_bodies_valid {
                    w.contacts.mark_list_bodies(n, &mut self.pair_bodies);
                    self.pair_bodies_valid = true;
                }
                capsule_axes(&mut self.capsule_axis, &self.capsule_half_length, &b.orientation, Some(&self.pair_bodies));
                let capsules = Capsules { axis: &self.capsule_axis, radius: &self.capsule_radius };
                w.contacts.mark_reachable_bodies(&b.position, &self.bounding_radius, Some(capsules), &mut self.active);
                for &k in w.contacts.fresh_bodies() {
                    self.active[k as usize] = true;
                }
                list_seconds = tn.elapsed().as_secs_f64();
            }
            let (centres, templates, tpl, active) = (&b.position, &w.templates, &b.template, &self.active);
            // One rotation matrix per body per step: it places the sub-spheres, turns omega to
            // the world frame here and the torque to the body frame in the closing kick. A body
            // the contacts do not read (no sub-sphere placed, omega unread) and without fluid
            // torque ends the step without torque, and the kick skips it: it needs no matrix.
            let torque = &b.torque;
            let rotate = |i: usize, r: &mut Mat3, om: &mut Vec3| {
                if active[i] || torque[i] != Vec3::zeros() {
                    *r = b.orientation[i].to_rotation_matrix().into_inner();
                    *om = *r * b.omega_body[i];
                }
            };
            if self.centred_spheres {
                // Only omega turns, and only for the bodies the contact system reads (the
                // others' entries are stale and unread); the kick rebuilds the same matrix
                // (`kick_rotating`).
                self.omega.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, om)| {
                    if active[i] {
                        *om = b.orientation[i].to_rotation_matrix().into_inner() * b.omega_body[i];
                    }
                });
            } else if templates.len() == 1 {
                // One template: each body owns a fixed-size chunk, filled by one tight loop
                // in the same pass that builds its rotation.
                let local = &templates[0].clump.centres;
                let k = local.len();
                let per_task = (4096 / k).max(1);
                self.sphere_position
                    .par_chunks_mut(per_task * k)
                    .zip(self.rotation.par_chunks_mut(per_task).zip(self.omega.par_chunks_mut(per_task)))
                    .enumerate()
                    .for_each(|(c, (xs, (rs, oms)))| {
                        for (j, ((xs, r), om)) in xs.chunks_mut(k).zip(rs.iter_mut()).zip(oms.iter_mut()).enumerate() {
                            let i = c * per_task + j;
                            rotate(i, r, om);
                            if active[i] {
                                let c = centres[i];
                                for (x, l) in xs.iter_mut().zip(local) {
                                    *x = c + *r * l;
                                }
                            }
                        }
                    });
            } else {
                self.rotation.par_iter_mut().zip(self.omega.par_iter_mut()).enumerate().with_min_len(1024).for_each(|(i, (r, om))| rotate(i, r, om));
                let (rot, sb, sl) = (&self.rotation, &self.sphere_body, &self.sphere_local);
                self.sphere_position.par_iter_mut().enumerate().with_min_len(4096).for_each(|(s, x)| {
                    let i = sb[s] as usize;
                    if active[i] {
                        let c = templates[tpl[i] as usize].clump.centres[sl[s] as usize];
                        *x = centres[i] + rot[i] * c;
                    }
                });
            }
        }
        let t2 = Instant::now();
        let stats = {
            let BodySet { position, velocity, force, torque, orientation, .. } = &mut w.bodies;
            let view = BodyView {
                position,
                velocity,
                angular_velocity: &self.omega,
                mass: &self.mass,
                material: &self.material,
                bounding_radius: &self.bounding_radius,
                sphere_start: &self.sphere_start,
                sphere_position: if self.centred_spheres { position } else { &self.sphere_position },
                sphere_radius: &self.sphere_radius,
                capsule_axis: if self.place_all { &[] } else { &self.capsule_axis },
                capsule_radius: if self.place_all { &[] } else { &self.capsule_radius },
                // Valid for every body the contacts read (placed bodies have their matrix).
                inverse_inertia: &self.inverse_inertia,
                rotation: if self.centred_spheres { &[] } else { &self.rotation },
                orientation: if self.centred_spheres { &[] } else { orientation },
            };
            w.contacts.set_ghosts(&w.ghost);
            w.contacts.compute(&view, dt, force, torque)?
        };
        if self.centred_spheres && (stats.rebuilt || stats.lists_updated) {
            w.contacts.mark_list_bodies(n, &mut self.active);
        }
        self.active_valid = true;
        let t3 = Instant::now();
        self.touch_now.clear();
        self.touch_now.resize(n, false);
        for e in w.contacts.wall_events() {
            let b = e.body as usize;
            let slip = e.tangential_velocity.norm();
            let mut impact = None;
            // One collision per body: its first new contact after a step without wall contact.
            if e.new_contact && !w.wall_touch[b] && !self.touch_now[b] {
                let vn = e.normal_velocity.abs();
                impact = Some(Impact { mass: self.mass[b], speed: (vn * vn + slip * slip).sqrt(), angle: vn.atan2(slip) });
                if record {
                    w.stats.particle_wall_collisions += 1;
                }
            }
            self.touch_now[b] = true;
            if record {
                // E_t = |F_t·v_t| dt: the tangential force is passed as its component along the slip.
                let ft = if slip > 0.0 { e.tangential_force.dot(&e.tangential_velocity).abs() / slip } else { e.tangential_force.norm() };
                let sample = WallContactSample { face: e.face, normal_force: e.normal_force, tangential_force: ft, normal_speed: e.normal_velocity.abs(), slip_speed: slip, impact };
                w.erosion.record(&w.face_index, &sample, dt);
            }
        }
        std::mem::swap(&mut w.wall_touch, &mut self.touch_now);
        if sums.bodies > 0 {
            let mass = &self.mass;
            fold_added_mass(&mut w.bodies.force, |i| mass[i], &self.added_mass);
        }
        let s = &mut w.stats.seconds;
        s.fluid += (t1 - t0).as_secs_f64();
        s.sphere_positions += (t2 - t1).as_secs_f64() - list_seconds;
        s.neighbour += stats.neighbour_seconds + list_seconds;
        s.particle_contacts += stats.particle_seconds;
        s.wall_contacts += stats.wall_seconds;
        s.bookkeeping += t3.elapsed().as_secs_f64();
        Ok(stats)
    }

    /// Removes bodies whose state is not finite (message and count).
    fn remove_non_finite(&mut self, w: &mut DemWorld) -> usize {
        let b = &w.bodies;
        let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
        let any = (0..b.len()).into_par_iter().with_min_len(4096).any(|i| {
            !(finite(&b.position[i]) && finite(&b.velocity[i]) && finite(&b.omega_body[i]) && finite(&b.force[i]) && finite(&b.torque[i]) && b.orientation[i].coords.iter().all(|x| x.is_finite()))
        });
        if !any {
            return 0;
        }
        let bad = b.non_finite();
        for &i in &bad {
            let x = b.position[i];
            w.messages.push(format!(
                "t = {:.6e} s: particle {} at ({:.6e}, {:.6e}, {:.6e}) m has a non-finite state (position, velocity, rotation, force or torque): removed",
                w.time, b.ids[i], x.x, x.y, x.z
            ));
        }
        w.stats.non_finite += bad.len() as u64;
        w.remove_bodies(&bad);
        self.drop_from_layout(&bad);
        self.bodies_added_or_removed = true;
        bad.len()
    }
}
