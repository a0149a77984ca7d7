//! The fluid OpenFOAM hands over each fluid step, as a [`BodyForces`] hook of the step pipeline
//! (demProperties `fluid { type openfoam; forces { ... } }`, the default with `engine dem;`).
//!
//! Each fluid step the coupled engine passes the cell fields to [`FoamFluid::update`]
//! ([`FluidFields`]: least-squares gradients and limiter bounds, docs/sampling.md). Each DEM
//! sub-step the pipeline asks for the forces: every body is located from the cell it was in at
//! the previous call (`Mesh::locate_from`), the fields are sampled at its centre and
//! `coupling::fluid_forces` gives drag, lift, virtual mass, pressure gradient and buoyancy.
//! With [`ForceUpdate::FluidStep`] a body's forces are computed at its first sub-step of the
//! fluid step and held for the others. What each body exchanged with the fluid in the last
//! call is kept in [`FoamFluid::records`] (ordered as the bodies were, by ascending id), for the
//! momentum source of the fluid (`coupling::source`).
//!
//! A body whose centre is in no cell (it is leaving; the pipeline's outflow removes it at its
//! next check) gets no fluid force and exchanges nothing.

use std::sync::Arc;

use rayon::prelude::*;

use super::config::ForceUpdate;
use super::fluid::{body_fluid_forces, BodyForces, FluidStepSums, PreparedShapes};
use super::DemError;
use crate::coupling::sampling::{FluidFields, FluidFieldsInput};
use crate::coupling::source::BodyExchange;
use crate::coupling::{FluidForces, FluidSample, ForceModels, ParticleShape};
use crate::math::Vec3;
use crate::mesh::Mesh;
use crate::particles::BodySet;

/// One body's fluid forces and exchange in the last [`BodyForces::add_forces`] call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyRecord {
    /// Stable body id (`BodySet::ids`).
    pub id: u64,
    /// Cell holding the centre (`u32::MAX`: outside the mesh, nothing exchanged).
    pub cell: u32,
    /// Fluid force added to the body (N): drag, lift, virtual mass (explicit part), pressure
    /// gradient, buoyancy.
    pub force: Vec3,
    /// Added mass of the virtual-mass force (kg).
    pub added_mass: f64,
    /// |F_drag| (N), for the run statistics.
    pub drag: f64,
    /// The part of the fluid force whose reaction the fluid gets (N): drag + lift + explicit
    /// virtual mass + dynamic pressure gradient (not buoyancy).
    pub coupled_force: Vec3,
    /// What the fluid gets back (`coupling::source::SourceAccumulator::deposit`).
    pub exchange: BodyExchange,
    /// Where the body was when `cell` was last searched (m), and the radius around it within
    /// which `cell` still holds it ([`Mesh::inside_clearance`]; 0: search at every call).
    anchor: Vec3,
    clearance: f64,
}

impl BodyRecord {
    /// A record of a body's fluid forces and exchange (as [`FoamFluid::held_record`] gives
    /// it; a decomposed run's wire format), with no search anchor.
    pub fn held(id: u64, cell: u32, force: Vec3, added_mass: f64, drag: f64, coupled_force: Vec3, exchange: BodyExchange) -> Self {
        BodyRecord { id, cell, force, added_mass, drag, coupled_force, exchange, anchor: Vec3::zeros(), clearance: 0.0 }
    }

    /// A record that holds only a body's id and the cell that last held it (`u32::MAX`:
    /// unknown), for [`FoamFluid::with_records`]: the hook searches the body's cell from it.
    pub fn hint(id: u64, cell: u32) -> Self {
        BodyRecord { cell, ..outside(id, 0.0, Vec3::zeros()) }
    }
}

/// The cells whose fluid fields a rank of a decomposed run holds (`coupled::decomposed`, its
/// fluid halo, docs/parallel.md "The fluid halo"): a body sampled in a cell whose stencil is
/// not all held, or depositing into a cell not held, is an error naming the particle and the
/// cell, never a sample of stale values.
#[derive(Debug, Clone, PartialEq)]
pub struct FluidCells {
    /// The rank (for the messages).
    pub rank: usize,
    /// Per cell (undecomposed numbering): its fields are this rank's or received.
    pub held: Vec<bool>,
    /// Per cell: it and every cell of its sampling stencil (the least-squares neighbours and
    /// the limiter's point neighbours, `SamplingStencil::limiter_cells`) are held.
    pub sampleable: Vec<bool>,
}

/// The OpenFOAM fluid of the current fluid step, sampled at the bodies.
pub struct FoamFluid {
    mesh: Arc<Mesh>,
    /// Cell fields of the current fluid step with their gradients and bounds.
    pub fields: FluidFields,
    /// Force models (gravity off: the pipeline applies m g).
    pub models: ForceModels,
    /// Fluid density (kg/m³) and dynamic viscosity (Pa s) of the current fluid step.
    pub rho: f64,
    pub mu: f64,
    /// When the forces are evaluated.
    pub force_update: ForceUpdate,
    records: Vec<BodyRecord>,
    /// `models` prepared for each template's shape.
    prepared: PreparedShapes,
    /// Reused buffers of `add_forces`: the records being built, and the previous record of
    /// each body when matched by id.
    spare: Vec<BodyRecord>,
    previous: Vec<Option<usize>>,
    /// Whether the records of the current fluid step may be held (FluidStep mode).
    holding: bool,
    updated: bool,
    /// Ids of the ghost bodies (ascending; `dem::partition`): another rank owns them and
    /// computes their fluid force, so here they get none, no record of an exchange (cell
    /// `u32::MAX`: nothing deposited) and no drag sample. Empty: no ghosts.
    ghost_ids: Vec<u64>,
    /// The reference path: search every body's cell at every call, never skipping it inside
    /// its clearance ([`FoamFluid::set_search_every_call`]).
    search_every_call: bool,
    /// Bodies whose cell was searched, and whose search was skipped, since the hook was made.
    searches: u64,
    searches_skipped: u64,
    /// The cells whose fields are held (a decomposed run's halo); `None`: all.
    fluid_cells: Option<std::sync::Arc<FluidCells>>,
}

/// A body outside the mesh: no force, no exchange.
fn outside(id: u64, volume: f64, velocity: Vec3) -> BodyRecord {
    let exchange = BodyExchange { volume, drag_coefficient: 0.0, velocity, fluid_velocity: velocity, other_force: Vec3::zeros() };
    BodyRecord {
        id,
        cell: u32::MAX,
        force: Vec3::zeros(),
        added_mass: 0.0,
        drag: 0.0,
        coupled_force: Vec3::zeros(),
        exchange,
        anchor: Vec3::zeros(),
        clearance: 0.0,
    }
}

impl FoamFluid {
    /// The hook for `mesh` (builds the sampling stencil once) with `models`; no fields yet.
    pub fn new(mesh: Arc<Mesh>, models: ForceModels, force_update: ForceUpdate) -> Result<Self, DemError> {
        let fields = FluidFields::new(&mesh).map_err(|e| DemError::Case(format!("fluid sampling: {e}")))?;
        let models = ForceModels { gravity: false, ..models };
        models.check()?;
        Ok(Self {
            mesh,
            fields,
            models,
            rho: 998.2,
            mu: 1.003e-3,
            force_update,
            records: Vec::new(),
            prepared: PreparedShapes::default(),
            spare: Vec::new(),
            previous: Vec::new(),
            holding: false,
            updated: false,
            ghost_ids: Vec::new(),
            search_every_call: false,
            searches: 0,
            searches_skipped: 0,
            fluid_cells: None,
        })
    }

    /// With `true`, every body's cell is searched at every call (`Mesh::locate_from`), as
    /// before the clearance skip: the reference path the skip is checked against (the same
    /// cells, so the same results bit for bit; tests/fluid_hook_search.rs).
    pub fn set_search_every_call(&mut self, on: bool) {
        self.search_every_call = on;
    }

    /// Bodies whose cell was searched, and whose search was skipped inside their clearance,
    /// over all calls so far.
    pub fn search_counts(&self) -> (u64, u64) {
        (self.searches, self.searches_skipped)
    }

    /// Takes the fields of a new fluid step (kinematic p and grad p, as OpenFOAM's
    /// incompressible solvers keep them), density `rho` (kg/m³) and dynamic viscosity `mu`
    /// (Pa s). Held forces of the previous fluid step are released.
    pub fn update(&mut self, input: &FluidFieldsInput, rho: f64, mu: f64) -> Result<(), DemError> {
        self.fields.update(input).map_err(|e| DemError::Case(format!("fluid fields: {e}")))?;
        self.rho = rho;
        self.mu = mu;
        self.holding = false;
        self.updated = true;
        Ok(())
    }

    /// The bodies' forces and exchanges of the last `add_forces` call, in the bodies' order
    /// of that call (ascending id).
    pub fn records(&self) -> &[BodyRecord] {
        &self.records
    }

    /// Sets the ghost bodies of the next calls (`mask[i]` for the body of id `ids[i]`; empty:
    /// none): see the field `ghost_ids`.
    pub fn set_ghosts(&mut self, ids: &[u64], mask: &[bool]) {
        self.ghost_ids.clear();
        self.ghost_ids.extend(ids.iter().zip(mask).filter(|(_, &g)| g).map(|(&id, _)| id));
    }

    /// Restricts sampling to the cells whose fields are held (`None`: every cell).
    pub fn set_fluid_cells(&mut self, cells: Option<std::sync::Arc<FluidCells>>) {
        self.fluid_cells = cells;
    }

    /// The cells whose fields are held (`None`: all).
    pub fn fluid_cells(&self) -> Option<&FluidCells> {
        self.fluid_cells.as_deref()
    }

    /// Body `id`'s record held for the rest of the fluid step (`forceUpdate fluidStep`, after
    /// the step's first forces; a body in a cell), which a decomposed run's migrant carries
    /// to its new owner; `None` otherwise (the next call computes the body's forces afresh).
    pub fn held_record(&self, id: u64) -> Option<BodyRecord> {
        if !(self.holding && self.force_update == ForceUpdate::FluidStep) {
            return None;
        }
        let k = self.records.binary_search_by_key(&id, |r| r.id).ok()?;
        Some(self.records[k]).filter(|r| r.cell != u32::MAX)
    }

    /// Body `id` (a migrant just received) continues the fluid step with the record `r` its
    /// old owner held ([`Self::held_record`]), replacing this hook's; its cell is searched
    /// afresh from `r.cell` at the next call (the same cell either way).
    pub fn put_held_record(&mut self, r: BodyRecord) {
        let r = BodyRecord { anchor: Vec3::zeros(), clearance: 0.0, ..r };
        match self.records.binary_search_by_key(&r.id, |x| x.id) {
            Ok(k) => self.records[k] = r,
            Err(k) => self.records.insert(k, r),
        }
    }

    /// [`Self::fluid_cells`], shared (for a holder that outlives a borrow of the hook).
    pub fn fluid_cells_shared(&self) -> Option<std::sync::Arc<FluidCells>> {
        self.fluid_cells.clone()
    }

    fn is_ghost(&self, id: u64) -> bool {
        !self.ghost_ids.is_empty() && self.ghost_ids.binary_search(&id).is_ok()
    }

    /// Forgets the per-body records (after a restart: the cell hints are searched afresh).
    pub fn clear_records(&mut self) {
        self.records.clear();
        self.holding = false;
    }

    /// Runs `f` with `records` as the hook's per-body records (swapped in, and back out
    /// afterwards, with what `f` left in them), evaluating every force afresh (nothing held
    /// with `forceUpdate fluidStep`): a second set of bodies (the multi-rate engine's bodies in
    /// a coarse step, `coupled::multi_rate`) keeps its own records and cell hints, and the
    /// records of the main set are untouched.
    pub fn with_records<R>(&mut self, records: &mut Vec<BodyRecord>, f: impl FnOnce(&mut Self) -> R) -> R {
        std::mem::swap(&mut self.records, records);
        let holding = std::mem::replace(&mut self.holding, false);
        let r = f(self);
        self.holding = holding;
        std::mem::swap(&mut self.records, records);
        r
    }

    /// Relaxation time tau = (m + m_a) / K (s) of body `i` of `bodies` in the current fields,
    /// K the implicit drag coefficient the drag law gives there (`FluidForces::drag_coefficient`)
    /// and m_a the added mass: the time in which the drag brings the slip velocity to 1/e in a
    /// uniform flow; and |F_drag| (N) there. Located from `hint` (`u32::MAX`: none). `None`
    /// outside the mesh or before the first fields; tau infinite without drag.
    pub fn relaxation_time(&self, bodies: &BodySet, i: usize, hint: u32) -> Result<Option<(f64, f64)>, DemError> {
        if !self.updated {
            return Ok(None);
        }
        let x = bodies.position[i];
        let cell = if hint == u32::MAX { self.mesh.locate(&x) } else { self.mesh.locate_from(&x, hint as usize) };
        let Some(cell) = cell else { return Ok(None) };
        let (_, ff) = self.forces_in(bodies, i, cell)?;
        let m = bodies.inertia[bodies.template[i] as usize].mass + ff.added_mass;
        let tau = if ff.drag_coefficient > 0.0 { m / ff.drag_coefficient } else { f64::INFINITY };
        Ok(Some((tau, ff.drag.norm())))
    }

    /// Whether the fluid's pressure term must be -alpha grad p (the particles feel -V_p grad p,
    /// whose reaction is then that term's (1 - alpha) grad p part, not a source) rather than
    /// -grad p (the pressure-gradient force off).
    pub fn alpha_pressure(&self) -> bool {
        self.models.pressure_gradient
    }

    /// Prepares the force models for `shapes` (done by `add_forces` too): before
    /// [`Self::relaxation_time`] is asked of a body set not yet passed to `add_forces`.
    pub fn prepare(&mut self, shapes: &[ParticleShape]) -> Result<(), DemError> {
        self.prepared.update(&self.models, shapes)?;
        Ok(())
    }

    /// The fluid sampled at body `i` of `bodies`, whose centre is in `cell`, and the forces it
    /// exerts there.
    fn forces_in(&self, bodies: &BodySet, i: usize, cell: usize) -> Result<(FluidSample, FluidForces), DemError> {
        let sample = self.fields.sample(cell, &bodies.position[i], self.rho, self.mu).map_err(|e| DemError::Case(format!("fluid sampling: {e}")))?;
        let ff = body_fluid_forces(self.prepared.forces(), bodies, i, &sample)?;
        Ok((sample, ff))
    }

    /// The forces on body `i` of `bodies` in cell `cell`.
    fn body_record(&self, bodies: &BodySet, shapes: &[ParticleShape], i: usize, cell: Option<usize>) -> Result<BodyRecord, DemError> {
        let k = bodies.template[i] as usize;
        let shape = &shapes[k];
        let (id, v) = (bodies.ids[i], bodies.velocity[i]);
        let Some(cell) = cell else { return Ok(outside(id, shape.volume, v)) };
        if let Some(f) = self.fluid_cells.as_deref().filter(|f| !f.sampleable[cell]) {
            let x = bodies.position[i];
            let missing = self.fields.stencil().limiter_cells(cell).into_iter().find(|&c| !f.held[c as usize]).unwrap_or(cell as u32);
            return Err(DemError::Case(format!(
                "rank {}: particle {id} at ({:e}, {:e}, {:e}) m is sampled in cell {cell}, whose stencil needs the fields of cell {missing}, outside this rank's fluid halo (docs/parallel.md, \"The fluid halo\"): a bug of the halo's reach, or use `parallel {{ fluid gathered; }}`",
                f.rank, x.x, x.y, x.z
            )));
        }
        let (sample, ff) = self.forces_in(bodies, i, cell)?;
        let exchange = BodyExchange {
            volume: shape.volume,
            drag_coefficient: ff.drag_coefficient,
            velocity: v,
            fluid_velocity: sample.u,
            // Lift and the explicit virtual-mass part: the fluid's reaction to them goes into
            // S_exp (docs/void-fraction.md). Buoyancy does not, and neither does the
            // pressure-gradient force -V_p grad p: the fluid's pressure term is -alpha grad p
            // when the particles feel it, face by face in the pressure equation
            // ([`FoamFluid::alpha_pressure`], docs/coupling.md "Pressure").
            other_force: ff.lift + ff.virtual_mass,
        };
        let coupled_force = ff.drag + exchange.other_force;
        Ok(BodyRecord {
            id,
            cell: cell as u32,
            force: ff.fluid_part(),
            added_mass: ff.added_mass,
            drag: ff.drag.norm(),
            coupled_force,
            exchange,
            anchor: Vec3::zeros(),
            clearance: 0.0,
        })
    }
}

/// For each body (ascending ids), the index of the record with the same id in `prev`
/// (ascending ids too), by one merge walk (`BodySet` keeps ids ascending: new bodies get the
/// next id and are appended, removal keeps the order).
pub fn match_ids(ids: &[u64], prev: &[BodyRecord]) -> Vec<Option<usize>> {
    let mut j = 0;
    ids.iter()
        .map(|&id| {
            while j < prev.len() && prev[j].id < id {
                j += 1;
            }
            (j < prev.len() && prev[j].id == id).then_some(j)
        })
        .collect()
}

impl BodyForces for FoamFluid {
    fn add_forces(
        &mut self,
        bodies: &BodySet,
        shapes: &[ParticleShape],
        force: &mut [Vec3],
        _torque: &mut [Vec3],
        added_mass: &mut [f64],
    ) -> Result<FluidStepSums, DemError> {
        let n = bodies.len();
        if !self.updated {
            // Before the first fluid step (building the run): no fluid yet.
            added_mass.fill(0.0);
            return Ok(FluidStepSums::default());
        }
        // The previous records by index when their ids are the first bodies' (nothing removed
        // since, maybe bodies injected: appended; the common case), else by one merge walk; the
        // new records go into a reused buffer (no allocation per sub-step).
        let by_index = self.records.len() <= n && self.records.iter().zip(&bodies.ids).all(|(r, &id)| r.id == id);
        if !by_index {
            let previous = match_ids(&bodies.ids, &self.records);
            self.previous.clear();
            self.previous.extend(previous);
        }
        self.prepared.update(&self.models, shapes)?;
        let hold = self.holding && self.force_update == ForceUpdate::FluidStep;
        // Every slot is written below: the buffer is only resized, not refilled (an error
        // leaves it half written, and the records are not used after one).
        let mut next = std::mem::take(&mut self.spare);
        next.resize(n, outside(0, 0.0, Vec3::zeros()));
        let this = &*self;
        next.par_iter_mut().enumerate().with_min_len(64).try_for_each(|(i, slot)| {
            if this.is_ghost(bodies.ids[i]) {
                *slot = outside(bodies.ids[i], 0.0, bodies.velocity[i]);
                return Ok(());
            }
            let prev = if by_index { this.records.get(i) } else { this.previous[i].map(|j| &this.records[j]) };
            let x = bodies.position[i];
            let hint = prev.map_or(u32::MAX, |r| r.cell);
            // Within its clearance of where it was last searched the body is still in that
            // cell (`Mesh::inside_clearance`: the walk would answer it at once), so the search
            // is skipped; the cell, and so every result, is the same either way.
            let (cell, anchor, clearance) = match prev {
                Some(r) if hint != u32::MAX && !this.search_every_call && (x - r.anchor).norm_squared() < r.clearance * r.clearance => {
                    (Some(hint as usize), r.anchor, r.clearance)
                }
                _ => {
                    let cell = if hint == u32::MAX { this.mesh.locate(&x) } else { this.mesh.locate_from(&x, hint as usize) };
                    (cell, x, cell.map_or(0.0, |c| this.mesh.inside_clearance(c, &x)))
                }
            };
            let record = match prev {
                // Held: the force of the body's first sub-step, at its current cell.
                Some(r) if hold && r.cell != u32::MAX => BodyRecord { cell: cell.map_or(u32::MAX, |c| c as u32), ..*r },
                _ => this.body_record(bodies, shapes, i, cell)?,
            };
            *slot = BodyRecord { anchor, clearance, ..record };
            Ok::<(), DemError>(())
        })?;
        self.spare = std::mem::replace(&mut self.records, next);
        self.holding = true;
        // A searched body's anchor is its position now; a skipped one's is older.
        let skipped = self.records.iter().zip(&bodies.position).filter(|(r, x)| r.clearance > 0.0 && r.anchor != **x).count() as u64;
        self.searches_skipped += skipped;
        self.searches += n as u64 - skipped;
        let mut drag = 0.0;
        for (i, r) in self.records.iter().enumerate() {
            force[i] += r.force;
            added_mass[i] = r.added_mass;
            drag += r.drag;
        }
        // Summed in body order: independent of the thread count. Ghosts are not samples.
        let ghosts = if self.ghost_ids.is_empty() { 0 } else { bodies.ids.iter().filter(|&&id| self.is_ghost(id)).count() };
        Ok(FluidStepSums { drag_magnitude: drag, bodies: n - ghosts })
    }

    fn velocity_at(&self, p: &Vec3) -> Option<Vec3> {
        if !self.updated {
            return None;
        }
        let cell = self.mesh.locate(p)?;
        // A decomposed run's halo: fields not held here are not sampled.
        if self.fluid_cells.as_deref().is_some_and(|f| !f.sampleable[cell]) {
            return None;
        }
        Some(self.fields.u.vector_at(self.fields.stencil(), cell, p))
    }

    fn body_drag(&self, i: usize) -> f64 {
        // Before the first fluid step `add_forces` adds nothing and leaves no records.
        if self.updated {
            self.records.get(i).map_or(0.0, |r| r.drag)
        } else {
            0.0
        }
    }
}
