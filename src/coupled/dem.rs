//! The DEM engine behind the C handle: `engine dem;` in `constant/demProperties`.
//!
//! One fluid step of length dt_f (docs/coupling.md, "The DEM engine"):
//! 1. the fluid fields go into [`FoamFluid`] (gradients and limiter bounds, once);
//! 2. N DEM sub-steps of dt_p = dt_f / N (`DemPipeline::step`, the fluid hook samples the
//!    fields at each body); after each, every body's exchange with the fluid (drag coefficient,
//!    velocity, non-drag fluid force) is spread over cells with its [`CellWeights`] into the
//!    [`SourceAccumulator`];
//! 3. K_sl and S_exp are the averages over the sub-steps; alpha_f comes from the bodies' final
//!    positions.
//!
//! The per-body records of the hook are matched to the bodies by id after each sub-step, so a
//! body removed at the end of a sub-step (non-finite state) deposits nothing and indices never
//! mix; removals at the start of a sub-step (outflow) and injections happen before the forces
//! are evaluated, so the records already match those bodies.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rayon::prelude::*;

use super::engine::{CoupledEngine, CouplingFields, EngineError, FluidState};
use super::multi_rate::{Advanced, MultiRate};
use crate::coupling::sampling::FluidFieldsInput;
use crate::coupling::source::SourceAccumulator;
use crate::coupling::smoothing::VoidFractionSmoother;
use crate::coupling::void_fraction::{CellLocator, CellWeights, VolumeScheme};
use crate::dem::output::{write_erosion, DemOutput};
use crate::dem::{build_world, read_state, write_state, ForceUpdate, CouplingSpec, DemConfig, DemError, DemRun, FluidSpec, FoamFluid};
use crate::math::Vec3;
use crate::mesh::Mesh;

mod held;
pub(super) use held::HeldWeights;

/// The bodies (in id order), statistics and erosion totals of all ranks of a decomposed run,
/// gathered on rank 0 for a write time (`coupled::decomposed`).
pub(super) struct GatheredOutput {
    pub bodies: crate::particles::BodySet,
    pub stats: crate::dem::DemStatistics,
    pub erosion: crate::erosion::WallErosion,
}

/// Where the engine keeps its restart state inside a time directory: `dem.state`
/// (`dem::restart`) and [`ENGINE_FILE`].
pub const RESTART_DIR: &str = "uniform/erodem";

/// The engine's own restart entries (a dictionary): `startTime`, the time the erosion
/// accumulation started (s).
pub const ENGINE_FILE: &str = "engine";

fn particle(e: DemError) -> EngineError {
    EngineError::Particle(e.to_string())
}

/// What a decomposed parallel run (`coupled::parallel`, `parallel { particles decomposed; }`)
/// adds to [`CoupledDem`]'s fluid step; the serial engine runs with [`Serial`], which adds
/// nothing.
pub(super) trait StepHook {
    /// After the forces of the initial state were computed with every body (the first step):
    /// keep this rank's bodies and fetch the ghosts.
    fn primed(&mut self, _run: &mut DemRun, _fluid: &mut FoamFluid) -> Result<(), EngineError> {
        Ok(())
    }
    /// After each DEM sub-step's deposits: migrants and ghosts. `weights`: the held cell
    /// weights with `weightUpdate fluidStep` (a migrant carries its own to its new owner).
    fn after_sub_step(&mut self, _run: &mut DemRun, _fluid: &mut FoamFluid, _weights: Option<HeldWeights<'_>>) -> Result<(), EngineError> {
        Ok(())
    }
    /// After the last sub-step, before the fields are formed: the sources and solid volume of
    /// this rank's bodies become those of all bodies in this rank's cells.
    fn combine(&mut self, _sources: &mut SourceAccumulator, _solid: &mut [f64]) -> Result<(), EngineError> {
        Ok(())
    }
    /// Sums `v` over the ranks (the balance line's totals).
    fn sum(&mut self, v: [f64; 8]) -> Result<[f64; 8], EngineError> {
        Ok(v)
    }
}

/// The serial engine's [`StepHook`]: nothing added.
pub(super) struct Serial;

impl StepHook for Serial {}

/// The coupled DEM engine (see the module doc).
pub struct CoupledDem {
    case: PathBuf,
    run: DemRun,
    fluid: FoamFluid,
    coupling: CouplingSpec,
    sources: SourceAccumulator,
    /// Solid volume per cell (m³) at the bodies' final positions.
    solid: Vec<f64>,
    /// `coupling.voidFractionSmoothing` > 0: spreads `solid` before alpha_f is formed.
    smoother: Option<VoidFractionSmoother>,
    /// Fluid cell velocities of the current fluid step (m/s), for the source's u_w.
    cell_velocity: Vec<Vec3>,
    output: Option<DemOutput>,
    /// Forces of the initial state computed with the fluid (at the first step).
    primed: bool,
    /// Time of the state read by `restart` (s): output files are continued from it, not
    /// replaced.
    restarted: Option<f64>,
    /// Fluid steps taken by this engine.
    steps: u64,
    /// Time the erosion accumulation started (s): the first fluid time, or the restart's.
    start_time: Option<f64>,
    /// Sum over the sub-steps of the last fluid step of the coupled fluid forces on the bodies
    /// that deposited (N), and the sub-step count.
    coupled_force_sum: Vec3,
    last_sub_steps: u32,
    /// Cell weights of the previous sub-step by body id (ascending), for `weightUpdate fluidStep`.
    weight_ids: Vec<u64>,
    weights: Vec<Option<CellWeights>>,
    /// Reused buffers of `deposit`: the next weights, records matched by id, held weights
    /// matched by id.
    spare_weights: Vec<Option<CellWeights>>,
    matched: Vec<Option<usize>>,
    held: Vec<Option<usize>>,
    /// Per cell: its velocity this fluid step came with a migrant's held weights (a decomposed
    /// run; [`HeldWeights::put`]), cleared at the next fluid step.
    carried: Vec<bool>,
    /// Sum over the sub-steps of the last fluid step of the implicit virtual-mass forces
    /// -m_a dv/dt on the bodies that deposited (N; part of `coupled_force_sum`).
    added_mass_force_sum: Vec3,
    /// Wall-clock seconds spent in [`Self::deposit`] since the engine was built (s).
    deposit_seconds: f64,
    /// `coupling.multiRate`: bodies free of every possible contact take one coarse step per
    /// fluid step (`multi_rate`).
    multi_rate: Option<MultiRate>,
    /// The templates' fluid-force shapes.
    shapes: Vec<crate::coupling::ParticleShape>,
    /// No log lines (the ranks other than 0 of a parallel run, which replicate rank 0's).
    quiet: bool,
    /// A quiet engine leaves the world's messages for the caller ([`Self::forward_messages`]).
    forward: bool,
    last_balance: Balance,
}

/// The totals of a fluid step's balance line: the force on the fluid sum_c V_c (S_exp - K_sl
/// u_c) and the mean coupled force on the bodies (N), whose sum is round-off when the exchange
/// is right; the solid volume sum_c (1 - alpha_f) V_c and the bodies' volume (m³).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Balance {
    pub on_fluid: Vec3,
    pub on_bodies: Vec3,
    pub solid: f64,
    pub bodies: f64,
}

impl CoupledDem {
    /// Reads `case/constant/demProperties` and `case/constant/polyMesh` and builds the run;
    /// `n_cells` is the cell count the C ABI reported (checked against the mesh).
    pub fn new(case: &Path, n_cells: usize) -> Result<Self, EngineError> {
        let config = DemConfig::read(case).map_err(|e| EngineError::Config(e.to_string()))?;
        let path = case.join("constant").join("demProperties");
        let (models, velocity) = match config.fluid {
            FluidSpec::OpenFoam { models, velocity } => (models, velocity),
            FluidSpec::Uniform { .. } | FluidSpec::None => {
                return Err(EngineError::Config(format!(
                    "{}: `engine dem;` takes its fluid from OpenFOAM: `fluid {{ type openfoam; forces {{ ... }} }}` (or no `type`); `uniform` and `none` are for `erodem dem` only",
                    path.display()
                )))
            }
        };
        let run = build_world(case, &config).map_err(|e| EngineError::Config(e.to_string()))?;
        if run.mesh.n_cells() != n_cells {
            return Err(EngineError::Config(format!(
                "{}: the mesh has {} cells but the owner file states {n_cells}; re-run the mesher",
                case.join("constant/polyMesh").display(),
                run.mesh.n_cells()
            )));
        }
        let mut fluid = FoamFluid::new(run.mesh.clone(), models, config.coupling.force_update).map_err(|e| EngineError::Config(e.to_string()))?;
        fluid.fields.set_velocity(&run.mesh, velocity).map_err(|e| EngineError::Config(format!("{}: fluid.velocity: {e}", path.display())))?;
        let shapes = run.world.templates.iter().map(|t| t.shape).collect();
        Ok(Self {
            case: case.to_path_buf(),
            sources: SourceAccumulator::new(n_cells),
            solid: vec![0.0; n_cells],
            smoother: (config.coupling.void_fraction_smoothing > 0.0).then(|| VoidFractionSmoother::new(&run.mesh, config.coupling.void_fraction_smoothing)),
            cell_velocity: vec![Vec3::zeros(); n_cells],
            coupling: config.coupling,
            run,
            fluid,
            output: None,
            primed: false,
            restarted: None,
            steps: 0,
            start_time: None,
            coupled_force_sum: Vec3::zeros(),
            last_sub_steps: 0,
            weight_ids: Vec::new(),
            weights: Vec::new(),
            spare_weights: Vec::new(),
            matched: Vec::new(),
            held: Vec::new(),
            carried: vec![false; n_cells],
            added_mass_force_sum: Vec3::zeros(),
            deposit_seconds: 0.0,
            multi_rate: config.coupling.multi_rate.then(|| MultiRate::new(config.coupling.relaxation_fraction)),
            shapes,
            quiet: false,
            forward: false,
            last_balance: Balance::default(),
        })
    }

    /// The case directory.
    pub fn case(&self) -> &Path {
        &self.case
    }

    /// The DEM run (state, pipeline, configuration).
    pub fn run(&self) -> &DemRun {
        &self.run
    }

    /// The contact system, mutable: for benchmarks and tests that switch its shortcuts off
    /// (`ContactSystem::set_pair_gaps`), the reference path.
    pub fn contacts_mut(&mut self) -> &mut crate::contact::ContactSystem {
        &mut self.run.world.contacts
    }

    /// The DEM run and the fluid hook, mutable: for the decomposed mode's own changes of the
    /// world (the injecting rank, the exchange after a restart).
    pub(super) fn run_and_fluid_mut(&mut self) -> (&mut DemRun, &mut FoamFluid) {
        (&mut self.run, &mut self.fluid)
    }

    /// The multi-rate state (`coupling.multiRate on`), `None` on the exact path.
    pub fn multi_rate(&self) -> Option<&MultiRate> {
        self.multi_rate.as_ref()
    }

    /// The multi-rate state, mutable (e.g. [`MultiRate::set_verify`] in tests).
    pub fn multi_rate_mut(&mut self) -> Option<&mut MultiRate> {
        self.multi_rate.as_mut()
    }

    /// The fluid hook (fields of the last step, per-body records of the last sub-step).
    pub fn fluid(&self) -> &FoamFluid {
        &self.fluid
    }

    /// The fluid hook, to change: a decomposed run's ghosts and fluid halo, and the reference
    /// paths of tests and benchmarks.
    pub fn fluid_mut(&mut self) -> &mut FoamFluid {
        &mut self.fluid
    }

    /// Whether the forces of the initial state were computed (after the first fluid step).
    pub(super) fn is_primed(&self) -> bool {
        self.primed
    }

    /// DEM sub-steps for a fluid step of `dt` (s): `coupling.subSteps`, else
    /// ceil(dt / timeStep) (a ratio within 1e-9 of an integer counts as that integer).
    pub fn sub_steps(&self, dt: f64) -> u32 {
        match self.coupling.sub_steps {
            Some(n) => n,
            None => ((dt / self.run.config.time_step) * (1.0 - 1e-9)).ceil().max(1.0) as u32,
        }
    }

    /// Mean over the sub-steps of the last fluid step of the summed fluid forces on the bodies
    /// whose reaction went to the fluid through K_sl and S_exp (drag, lift, the whole virtual
    /// mass m_a (Du_f/Dt - dv/dt); N; not the pressure-gradient force, whose reaction is the
    /// fluid's -alpha grad p). The force on the fluid,
    /// sum_c V_c (S_exp - K_sl u_c), is minus this.
    pub fn mean_coupled_force(&self) -> Vec3 {
        self.coupled_force_sum / self.last_sub_steps.max(1) as f64
    }

    /// The implicit virtual-mass part of [`Self::mean_coupled_force`]: mean over the sub-steps
    /// of the last fluid step of sum -m_a dv/dt (N), dv/dt the acceleration the pipeline gave
    /// each body at that sub-step.
    pub fn mean_added_mass_force(&self) -> Vec3 {
        self.added_mass_force_sum / self.last_sub_steps.max(1) as f64
    }

    /// Wall-clock seconds spent spreading the bodies' exchange over cells after each sub-step
    /// (matching records to bodies, cell weights, sources) since the engine was built (s);
    /// `benches/coupled_engine.rs` prints it next to the pipeline's `TimeSplit`.
    pub fn deposit_seconds(&self) -> f64 {
        self.deposit_seconds
    }

    /// One fluid step ([`CoupledEngine::step`]) with `hook`'s additions.
    pub(super) fn step_with(&mut self, fluid: &FluidState<'_>, out: &mut CouplingFields, hook: &mut dyn StepHook) -> Result<(), EngineError> {
        let input = FluidFieldsInput { u: fluid.u, p: fluid.p, grad_p: fluid.grad_p, curl_u: fluid.curl_u, du_dt: fluid.dudt, alpha: fluid.alpha };
        // The sampler keeps p and grad p kinematic, as OpenFOAM hands them over; mu = rho nu.
        self.fluid.update(&input, fluid.rho, fluid.rho * fluid.nu).map_err(particle)?;
        for (c, u) in self.cell_velocity.iter_mut().enumerate() {
            *u = Vec3::new(fluid.u[3 * c], fluid.u[3 * c + 1], fluid.u[3 * c + 2]);
        }
        self.carried.iter_mut().for_each(|c| *c = false);
        self.start_time.get_or_insert(fluid.time);
        let n = self.sub_steps(fluid.dt);
        let run = &mut self.run;
        run.params.dt = fluid.dt / n as f64;
        // The particles' clock follows the fluid's (their own sum of sub-steps drifts by ulps).
        run.world.time = fluid.time;
        if !self.primed {
            // The forces of the initial state, now with the fluid (build_world had none).
            run.pipeline.prime(&mut run.world, &run.params, &mut self.fluid).map_err(particle)?;
            self.primed = true;
            hook.primed(&mut self.run, &mut self.fluid)?;
        }
        self.sources.clear();
        self.coupled_force_sum = Vec3::zeros();
        self.added_mass_force_sum = Vec3::zeros();
        if self.coupling.weight_update != ForceUpdate::FluidStep {
            self.weight_ids.clear();
            self.weights.clear();
        } else if self.weights.is_empty() && !self.run.world.bodies.is_empty() {
            self.prime_weights();
        }
        self.last_sub_steps = n;
        self.solid.iter_mut().for_each(|s| *s = 0.0);
        if let Some(mr) = &mut self.multi_rate {
            let run = &mut self.run;
            if mr.begin(&mut run.world, &mut self.fluid, &self.shapes, run.mesh.cell_centres(), fluid.dt, run.params.dt).map_err(particle)? > 0 {
                run.pipeline.bodies_changed();
            }
        }
        for k in 0..n {
            let run = &mut self.run;
            run.pipeline.step(&mut run.world, &run.params, &mut self.fluid).map_err(particle)?;
            let t = std::time::Instant::now();
            self.deposit(k + 1 == n)?;
            self.deposit_seconds += t.elapsed().as_secs_f64();
            self.drain_messages();
            let held = (self.coupling.weight_update == ForceUpdate::FluidStep).then(|| HeldWeights {
                ids: &mut self.weight_ids,
                weights: &mut self.weights,
                cell_velocity: &mut self.cell_velocity,
                carried: &mut self.carried,
                held_cells: self.fluid.fluid_cells_shared(),
            });
            hook.after_sub_step(&mut self.run, &mut self.fluid, held)?;
            if let Some(mr) = &mut self.multi_rate {
                mr.check(&self.run.world, k as usize);
            }
            if k + 1 < n {
                if let Some(mr) = &mut self.multi_rate {
                    let woken = mr.wake(&self.run.world, &mut self.fluid, &self.shapes, self.run.params.gravity, k as usize).map_err(particle)?;
                    for adv in &woken {
                        self.run.world.stats.woken += adv.bodies.len() as u64;
                        self.deposit_free(adv, false);
                        self.attach(adv);
                    }
                }
            }
        }
        if let Some(mr) = &mut self.multi_rate {
            let free = mr.free_bodies();
            let why = mr.reasons;
            let ended = mr.end(&mut self.fluid, &self.shapes, self.run.params.gravity, n).map_err(particle)?;
            let seconds = mr.take_seconds();
            if let Some(adv) = ended {
                self.deposit_free(&adv, true);
                self.attach(&adv);
            }
            let w = &mut self.run.world;
            w.track_bend_crossings();
            w.stats.particles = w.bodies.len();
            w.stats.seconds.multi_rate += seconds;
            // The progress line of the step sizes (issue 14 §6).
            let w = &self.run.world;
            let s = &w.stats;
            let total = s.coarse_body_time + s.fine_body_time;
            self.log(format_args!(
                "erodem: multi-rate t = {:.6e} s: {free} of {} particles took the coarse step of {:.3e} s ({:.1} %; on the DEM step for wall contact {}, walls near {}, relaxation time {}, neighbours {}); run: {:.1} % of particle time on the coarse step, {} woken early",
                fluid.time + fluid.dt,
                w.bodies.len(),
                fluid.dt,
                if w.bodies.is_empty() { 0.0 } else { 100.0 * free as f64 / w.bodies.len() as f64 },
                why.wall_contact,
                why.walls,
                why.relaxation,
                why.neighbours,
                if total > 0.0 { 100.0 * s.coarse_body_time / total } else { 0.0 },
                s.woken
            ));
        }
        let w = &mut self.run.world;
        w.time = fluid.time + fluid.dt;
        w.stats.time = w.time;
        self.steps += 1;

        hook.combine(&mut self.sources, &mut self.solid)?;
        let mesh = self.run.mesh.clone();
        let fields = self.sources.finish(&*mesh);
        if let Some(s) = self.smoother.as_mut() {
            // Output only: the same solid volume, spread over ~L (coupling::smoothing).
            s.smooth_solid_volume(&mut self.solid);
        }
        for c in 0..self.solid.len() {
            out.alpha[c] = 1.0 - self.solid[c] / mesh.cell_volume(c);
            out.ksl[c] = fields.ksl[c];
            out.sexp[3 * c..3 * c + 3].copy_from_slice(fields.sexp[c].as_slice());
        }
        self.log_balances(out, hook)?;
        let w = &self.run.world;
        let overfull: Vec<usize> = out.alpha.iter().enumerate().filter(|(_, &a)| a <= 0.0).map(|(c, _)| c).collect();
        if let Some(&c) = overfull.first() {
            return Err(EngineError::Particle(format!(
                "t = {:e} s: {} cell(s) hold more solid than their volume (alpha_f <= 0), first cell {c} (alpha_f {:.4}, volume {:.3e} m3); use `coupling {{ voidFraction divided; }}`, a coarser mesh or fewer particles",
                w.time,
                overfull.len(),
                out.alpha[c],
                mesh.cell_volume(c)
            )));
        }
        Ok(())
    }

    fn mesh(&self) -> &Arc<Mesh> {
        &self.run.mesh
    }

    /// Spreads each body's exchange of the last sub-step over cells (`last`: also its volume,
    /// for alpha_f at the final positions).
    ///
    /// Nothing is allocated per sub-step once the buffers have grown (issue 6 §3b): records
    /// and held weights are matched to the bodies by index when their ids agree (no body
    /// injected or removed since), by one merge walk into reused buffers otherwise; held
    /// weights are moved, not cloned; only the bodies without usable weights are weighted.
    ///
    /// With a decomposed run's fluid halo ([`FoamFluid::fluid_cells`]) a weight in a cell
    /// whose velocity (for u_w) is not held is an error naming the particle and the cell.
    fn deposit(&mut self, last: bool) -> Result<(), EngineError> {
        let w = &self.run.world;
        let b = &w.bodies;
        let records = self.fluid.records();
        let by_index = records.len() <= b.len() && records.iter().zip(&b.ids).all(|(r, &id)| r.id == id);
        if !by_index {
            match_into(&b.ids, records.iter().map(|r| r.id), &mut self.matched);
        }
        // Held weights (weightUpdate fluidStep): those at the body's position at the start of
        // the fluid step (the previous step's final weights, or its first sub-step's for a
        // body new in this step), except at the last sub-step, whose weights give alpha_f at
        // the final positions.
        let hold = self.coupling.weight_update == ForceUpdate::FluidStep && !last;
        let mut weights = std::mem::take(&mut self.spare_weights);
        weights.clear();
        if hold && self.weight_ids == b.ids {
            weights.append(&mut self.weights);
        } else if hold {
            match_into(&b.ids, self.weight_ids.iter().copied(), &mut self.held);
            weights.extend(self.held.iter().map(|k| k.and_then(|k| self.weights[k].take())));
        } else {
            weights.resize(b.len(), None);
        }
        let matched = &self.matched;
        let record = |i: usize| if by_index { records.get(i) } else { matched[i].map(|j| &records[j]) };
        let mesh = &**self.mesh();
        let scheme = self.coupling.void_fraction;
        weights.par_iter_mut().enumerate().with_min_len(16).for_each(|(i, wt)| {
            let Some(r) = record(i) else {
                *wt = None;
                return;
            };
            if r.cell == u32::MAX {
                *wt = None;
            } else if wt.is_none() {
                *wt = body_weights(mesh, scheme, &w.templates[b.template[i] as usize].clump, &b.position[i], &b.orientation[i], r.cell as usize);
            }
        });
        // Deposited in body order: independent of the thread count.
        let mut to = ExchangeSums { sources: &mut self.sources, solid: &mut self.solid, coupled: &mut self.coupled_force_sum, added_mass: &mut self.added_mass_force_sum, cell_velocity: &self.cell_velocity };
        let held = self.fluid.fluid_cells();
        for (i, wt) in weights.iter().enumerate() {
            let (Some(wt), Some(r)) = (wt, record(i)) else { continue };
            if let Some(f) = held {
                if let Some(&(c, _)) = wt.cells.iter().find(|&&(c, _)| !f.held[c as usize] && !self.carried[c as usize]) {
                    let x = b.position[i];
                    return Err(EngineError::Particle(format!(
                        "rank {}: particle {} at ({:e}, {:e}, {:e}) m deposits into cell {c}, outside this rank's fluid halo (docs/parallel.md, \"The fluid halo\"): a bug of the halo's reach, or use `parallel {{ fluid gathered; }}`",
                        f.rank, b.ids[i], x.x, x.y, x.z
                    )));
                }
            }
            to.add(wt, r, b.inertia[b.template[i] as usize].mass, b.force[i], 1.0, last);
        }
        self.sources.end_sub_step();
        self.weight_ids.clone_from(&self.run.world.bodies.ids);
        self.spare_weights = std::mem::replace(&mut self.weights, weights);
        Ok(())
    }

    /// Spreads the exchange of bodies that ended a coarse step (`multi_rate`) over cells, each
    /// standing for its `sub_steps` sub-steps with the exchange of its end state and the cell
    /// weights of its end position (`last`: also its volume, for alpha_f), as [`Self::deposit`]
    /// does for one sub-step; and counts their steps and drag in the statistics.
    fn deposit_free(&mut self, adv: &Advanced, last: bool) {
        let t = std::time::Instant::now();
        let w = &self.run.world;
        let b = &adv.bodies.bodies;
        let mesh = &*self.run.mesh;
        let scheme = self.coupling.void_fraction;
        let weights: Vec<Option<CellWeights>> = (0..b.len())
            .into_par_iter()
            .with_min_len(16)
            .map(|i| {
                let cell = adv.records[i].cell;
                if cell == u32::MAX {
                    return None;
                }
                body_weights(mesh, scheme, &w.templates[b.template[i] as usize].clump, &b.position[i], &b.orientation[i], cell as usize)
            })
            .collect();
        let count = adv.sub_steps as f64;
        // Deposited in body order: independent of the thread count.
        let mut to = ExchangeSums { sources: &mut self.sources, solid: &mut self.solid, coupled: &mut self.coupled_force_sum, added_mass: &mut self.added_mass_force_sum, cell_velocity: &self.cell_velocity };
        for (i, (wt, r)) in weights.iter().zip(&adv.records).enumerate() {
            let Some(wt) = wt else { continue };
            to.add(wt, r, b.inertia[b.template[i] as usize].mass, b.force[i], count, last);
        }
        let wedge = self.run.world.bend.map(|g| g.wedge());
        let s = &mut self.run.world.stats;
        if adv.sums.bodies > 0 {
            // The trapezoid of each body's drag over its coarse step, once per sub-step it
            // stands for (the exact path samples it at every sub-step), in body order; in the
            // bend's mean when its end position is in the bend.
            let trapezoid: f64 = adv.records.iter().zip(&adv.start_drag).map(|(r, &d0)| 0.5 * (d0 + r.drag)).sum();
            s.drag_sum += count * trapezoid;
            s.drag_samples += adv.sub_steps as u64 * adv.sums.bodies as u64;
            if let Some(wedge) = &wedge {
                for (i, (r, &d0)) in adv.records.iter().zip(&adv.start_drag).enumerate() {
                    if wedge.contains(&b.position[i]) {
                        s.bend_drag_sum += count * 0.5 * (d0 + r.drag);
                        s.bend_drag_samples += adv.sub_steps as u64;
                    }
                }
            }
        }
        s.coarse_body_steps += b.len() as u64;
        s.coarse_body_time += count * self.run.params.dt * b.len() as f64;
        self.deposit_seconds += t.elapsed().as_secs_f64();
    }

    /// Puts bodies that ended a coarse step back into the step pipeline.
    fn attach(&mut self, adv: &Advanced) {
        let run = &mut self.run;
        run.world.attach_bodies(&adv.bodies);
        run.pipeline.bodies_changed();
        if adv.records.iter().any(|r| r.cell == u32::MAX) {
            // Left the mesh: the pipeline's outflow check finds the patch at its next step.
            run.pipeline.request_locate();
        }
    }

    /// Weights of every body at its current position before the first sub-step of a fluid
    /// step with `weightUpdate fluidStep`, when none are held from the previous step (the first
    /// step, or after a restart): the same weights the previous step's last sub-step gave (its
    /// cells located afresh: `locate` and `locate_from` agree), so a restart stays bit-exact.
    fn prime_weights(&mut self) {
        let w = &self.run.world;
        let b = &w.bodies;
        let mesh = &*self.run.mesh;
        let scheme = self.coupling.void_fraction;
        self.weights = (0..b.len())
            .into_par_iter()
            .with_min_len(16)
            .map(|i| {
                let cell = mesh.locate(&b.position[i])?;
                body_weights(mesh, scheme, &w.templates[b.template[i] as usize].clump, &b.position[i], &b.orientation[i], cell)
            })
            .collect();
        self.weight_ids.clone_from(&b.ids);
    }

    /// One log line per fluid step with both balances of the fields just returned (issue 6
    /// §3): the force on the fluid, sum_c V_c (S_exp - K_sl u_c), against minus the mean
    /// coupled force on the bodies, relative to the larger magnitude; the solid volume
    /// sum_c (1 - alpha_f) V_c against the bodies' volume. Both are round-off sized when the
    /// exchange is right; `tests/coupled_elbow.rs` reads them from a real run's log.
    fn log_balances(&mut self, out: &CouplingFields, hook: &mut dyn StepHook) -> Result<(), EngineError> {
        let mesh = &*self.run.mesh;
        let mut on_fluid = Vec3::zeros();
        let mut solid = 0.0;
        for c in 0..out.alpha.len() {
            let v = mesh.cell_volume(c);
            let u = self.cell_velocity[c];
            on_fluid += v * (Vec3::new(out.sexp[3 * c], out.sexp[3 * c + 1], out.sexp[3 * c + 2]) - out.ksl[c] * u);
            solid += (1.0 - out.alpha[c]) * v;
        }
        let on_bodies = self.mean_coupled_force();
        let w = &self.run.world;
        // The bodies this world owns (a decomposed run's ghosts are another rank's).
        let bodies: f64 = (0..w.bodies.len()).filter(|&i| !w.is_ghost(i)).map(|i| w.templates[w.bodies.template[i] as usize].shape.volume).sum();
        // Over the ranks of a decomposed run (serial: as they are).
        let t = hook.sum([on_fluid.x, on_fluid.y, on_fluid.z, on_bodies.x, on_bodies.y, on_bodies.z, solid, bodies])?;
        let (on_fluid, on_bodies, solid, bodies) = (Vec3::new(t[0], t[1], t[2]), Vec3::new(t[3], t[4], t[5]), t[6], t[7]);
        self.last_balance = Balance { on_fluid, on_bodies, solid, bodies };
        let scale = on_fluid.norm().max(on_bodies.norm());
        let momentum = if scale > 0.0 { (on_fluid + on_bodies).norm() / scale } else { 0.0 };
        let volume = if bodies > 0.0 { (solid - bodies).abs() / bodies } else { solid.abs() };
        self.log(format_args!(
            "erodem: balance t = {:.6e} s: force on fluid ({:.6e} {:.6e} {:.6e}) N, on particles ({:.6e} {:.6e} {:.6e}) N, momentum error {momentum:.2e}; solid volume {solid:.6e} m3, particles {bodies:.6e} m3, volume error {volume:.2e}",
            w.time, on_fluid.x, on_fluid.y, on_fluid.z, on_bodies.x, on_bodies.y, on_bodies.z
        ));
        Ok(())
    }

    /// The output of a write time but the restart state: the particle files (`DemOutput`)
    /// and the erosion fields, `faces.csv` and `summary.json` (`write_erosion`). Returns the
    /// time the erosion accumulation started (s).
    fn write_output(&mut self, time_name: &str) -> Result<f64, EngineError> {
        if self.output.is_none() {
            let out = match self.restarted {
                Some(t) => DemOutput::resume(&self.case, t),
                None => DemOutput::create(&self.case),
            };
            self.output = Some(out.map_err(particle)?);
        }
        if let Some(out) = &mut self.output {
            out.write(&self.run.world).map_err(particle)?;
        }
        let start = self.start_time.unwrap_or(self.run.world.time);
        let duration = self.run.world.time - start;
        self.run.stokes_flow = self.inlet_bulk_velocity().map(|u| (u, self.fluid.mu));
        write_erosion(&mut self.run, &self.case, time_name, duration, "erodem").map_err(particle)?;
        Ok(start)
    }

    /// [`Self::write_output`] of the bodies, statistics and erosion totals `all` gathered from
    /// the ranks of a decomposed run, in place of this world's own (which are back when it
    /// returns, also on error).
    /// Returns the time the erosion accumulation started (s), for the restart state.
    pub(super) fn write_gathered(&mut self, time_name: &str, all: &mut GatheredOutput) -> Result<f64, EngineError> {
        let w = &mut self.run.world;
        std::mem::swap(&mut w.bodies, &mut all.bodies);
        std::mem::swap(&mut w.stats, &mut all.stats);
        std::mem::swap(&mut w.erosion, &mut all.erosion);
        let r = self.write_output(time_name);
        let w = &mut self.run.world;
        std::mem::swap(&mut w.bodies, &mut all.bodies);
        std::mem::swap(&mut w.stats, &mut all.stats);
        std::mem::swap(&mut w.erosion, &mut all.erosion);
        r
    }

    /// The totals of the last fluid step's balance line (over all ranks in a decomposed run).
    pub fn balance(&self) -> Balance {
        self.last_balance
    }

    /// Bulk velocity (m/s) through the injection patch (else a patch named `inlet`): the
    /// area-weighted mean of the inflow component -U·n of the cells owning its faces, in the
    /// fluid of the last step. `None` before the first step or without such a patch.
    fn inlet_bulk_velocity(&self) -> Option<f64> {
        if self.steps == 0 {
            return None;
        }
        let mesh = &*self.run.mesh;
        let patch = self.inlet_patch()?;
        let (mut flux, mut area) = (0.0, 0.0);
        for f in patch.start..patch.start + patch.n_faces {
            let s = mesh.face_areas()[f];
            let u = self.cell_velocity[mesh.owner()[f] as usize];
            flux -= u.dot(&s);
            area += s.norm();
        }
        (area > 0.0).then(|| flux / area)
    }

    /// Whether a quiet engine leaves the world's messages (lost bodies, injection notes) in
    /// `DemWorld::messages` for the caller instead of dropping them (a decomposed run's ranks
    /// other than 0 forward them to rank 0, `coupled::decomposed`). The messages already there
    /// (the build's, the same on every rank) are dropped.
    pub(super) fn forward_messages(&mut self, on: bool) {
        self.forward = on;
        self.run.world.messages.clear();
    }

    /// The injection patch, else a patch named `inlet` (`None`: neither).
    fn inlet_patch(&self) -> Option<&crate::foam::BoundaryPatch> {
        let mesh = &*self.run.mesh;
        let name = self.run.config.injection.as_ref().map_or("inlet", |i| i.patch.as_str());
        let k = mesh.patch_index(name).ok()?;
        Some(&mesh.patches()[k])
    }

    /// The cells whose velocities a write time reads for the inlet's bulk velocity (the
    /// Stokes number of the erosion summary): the owners of the inlet patch's faces. A
    /// decomposed run's rank 0, which writes, holds them in its fluid halo.
    pub(super) fn inlet_cells(&self) -> Vec<u32> {
        let mesh = &*self.run.mesh;
        let Some(patch) = self.inlet_patch() else { return Vec::new() };
        (patch.start..patch.start + patch.n_faces).map(|f| mesh.owner()[f]).collect()
    }

    fn drain_messages(&mut self) {
        if self.quiet && self.forward {
            return;
        }
        let messages = std::mem::take(&mut self.run.world.messages);
        for m in &messages {
            self.log(format_args!("erodem: {m}"));
        }
    }

    /// A log line on stderr, unless the engine is quiet ([`CoupledEngine::set_quiet`]).
    pub(super) fn log(&self, line: std::fmt::Arguments<'_>) {
        if !self.quiet {
            crate::output::log_line(line);
        }
    }
}

/// Where a fluid step's exchanges go: the sources, the solid volume of alpha_f, and the sums of
/// the coupled and implicit virtual-mass forces of the balance line.
struct ExchangeSums<'a> {
    sources: &'a mut SourceAccumulator,
    solid: &'a mut [f64],
    coupled: &'a mut Vec3,
    added_mass: &'a mut Vec3,
    cell_velocity: &'a [Vec3],
}

impl ExchangeSums<'_> {
    /// Adds the exchange `r` of one body (mass `mass` kg, the force `force` N the pipeline left
    /// on it) spread by `wt`, standing for `count` sub-steps (1 on the DEM step, N for a coarse
    /// step); `last`: also its volume, for alpha_f at its final position.
    fn add(&mut self, wt: &CellWeights, r: &crate::dem::BodyRecord, mass: f64, force: Vec3, count: f64, last: bool) {
        let mut ex = r.exchange;
        // The implicit virtual-mass force -m_a dv/dt (issue 4): the pipeline integrates
        // (m + m_a) dv/dt = F, so dv/dt = F m/(m + m_a) / m, the force it left on the body
        // divided by m. Its reaction goes to the fluid with the explicit part's, so the
        // fluid gets minus the whole m_a (Du_f/Dt - dv/dt) (docs/coupling.md).
        let implicit = if r.added_mass > 0.0 { -r.added_mass / mass * force } else { Vec3::zeros() };
        ex.other_force += implicit;
        // × 1.0 is exact: on the DEM step this is the plain deposit, bit for bit.
        self.sources.deposit_for(wt, &ex, self.cell_velocity, count);
        *self.coupled += (r.coupled_force + implicit) * count;
        *self.added_mass += implicit * count;
        if last {
            for &(c, f) in &wt.cells {
                self.solid[c as usize] += f * ex.volume;
            }
        }
    }
}

/// For each id of `ids` (ascending), its index in `known` (ascending), by one merge walk,
/// into `out` (cleared; its allocation reused).
fn match_into(ids: &[u64], known: impl Iterator<Item = u64>, out: &mut Vec<Option<usize>>) {
    let mut known = known.enumerate().peekable();
    out.clear();
    out.extend(ids.iter().map(|&id| {
        while known.next_if(|&(_, k)| k < id).is_some() {}
        known.next_if(|&(_, k)| k == id).map(|(j, _)| j)
    }));
}

/// Cell weights of a body (clump `clump` at `x` with orientation `q`) whose centre is in
/// `cell`: each sub-sphere located from that cell, once (`CellWeights::of_body` walks its
/// spheres twice: the total r³, then the weights).
fn body_weights(mesh: &Mesh, scheme: VolumeScheme, clump: &crate::particles::ClumpTemplate, x: &Vec3, q: &crate::math::Quat, cell: usize) -> Option<CellWeights> {
    let r = q.to_rotation_matrix();
    let spheres: Vec<(Vec3, f64, Option<usize>)> = clump
        .centres
        .iter()
        .zip(&clump.radii)
        .map(|(l, &radius)| {
            let c = x + r * l;
            (c, radius, mesh.locate_near(&c, cell))
        })
        .collect();
    CellWeights::of_body(mesh, scheme, spheres.iter().copied())
}

impl CoupledEngine for CoupledDem {
    fn n_cells(&self) -> usize {
        self.solid.len()
    }

    fn n_particles(&self) -> usize {
        self.run.world.bodies.len()
    }

    fn alpha_pressure(&self) -> bool {
        self.fluid.alpha_pressure()
    }

    fn time(&self) -> f64 {
        self.run.world.time
    }

    fn set_quiet(&mut self, quiet: bool) {
        self.quiet = quiet;
    }

    fn state_checksum(&self) -> u64 {
        // FNV-1a over the bits of every body's id, position, velocity, orientation and
        // angular velocity, in the body order, and the simulated time.
        let b = &self.run.world.bodies;
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut mix = |bits: u64| {
            for byte in bits.to_le_bytes() {
                h = (h ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        mix(self.run.world.time.to_bits());
        for i in 0..b.len() {
            mix(b.ids[i]);
            let q = b.orientation[i];
            for v in [b.position[i], b.velocity[i], b.omega_body[i]] {
                for k in 0..3 {
                    mix(v[k].to_bits());
                }
            }
            for k in [q.w, q.i, q.j, q.k] {
                mix(k.to_bits());
            }
        }
        h
    }

    fn step(&mut self, fluid: &FluidState<'_>, out: &mut CouplingFields) -> Result<(), EngineError> {
        self.step_with(fluid, out, &mut Serial)
    }

    fn write(&mut self, time_name: &str) -> Result<(), EngineError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| EngineError::Io { path: path.clone(), source }
        };
        let start = self.write_output(time_name)?;
        let dir = self.case.join(time_name).join(RESTART_DIR);
        write_state(&self.run, &dir).map_err(particle)?;
        let engine = dir.join(ENGINE_FILE);
        let text = format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object {ENGINE_FILE}; }}\n// time the erosion accumulation started [s]\nstartTime {};\n",
            crate::foam::format_scalar(start)
        );
        std::fs::write(&engine, text).map_err(io(&engine))?;
        Ok(())
    }

    fn restart(&mut self, time_name: &str) -> Result<(), EngineError> {
        if self.steps > 0 {
            return Err(EngineError::Config(format!("restart from `{time_name}` after {} steps: restart only before the first step", self.steps)));
        }
        let dir = self.case.join(time_name).join(RESTART_DIR);
        if !dir.is_dir() {
            let initial = self.run.world.bodies.len();
            self.log(format_args!("erodem: no restart state in {}: starting fresh with {initial} particle(s) from initialParticles", dir.display()));
            return Ok(());
        }
        let engine = dir.join(ENGINE_FILE);
        let start = crate::foam::read_dictionary(&engine).and_then(|d| d.scalar("startTime")).map_err(|e| EngineError::Config(e.to_string()))?;
        read_state(&mut self.run, &dir).map_err(|e| EngineError::Config(e.to_string()))?;
        // The restored forces belong to the restored state: no priming; the hook's cell hints
        // are searched afresh (the same cells: `locate` and `locate_from` agree).
        self.fluid.clear_records();
        self.primed = true;
        self.restarted = Some(self.run.world.time);
        self.start_time = Some(start);
        self.log(format_args!(
            "erodem: restarted from {}: {} particle(s) at t = {:e} s, erosion accumulated since {start:e} s",
            dir.display(),
            self.run.world.bodies.len(),
            self.run.world.time
        ));
        Ok(())
    }
}
