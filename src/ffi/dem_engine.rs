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
use crate::coupling::sampling::FluidFieldsInput;
use crate::coupling::source::SourceAccumulator;
use crate::coupling::void_fraction::{CellLocator, CellWeights, VolumeScheme};
use crate::dem::output::{write_erosion, DemOutput};
use crate::dem::foam_fluid::match_ids;
use crate::dem::{build_world, CouplingSpec, DemConfig, DemError, DemRun, FluidSpec, FoamFluid};
use crate::math::Vec3;
use crate::mesh::Mesh;

/// Where the engine keeps its restart state inside a time directory.
pub const RESTART_DIR: &str = "uniform/erodem";

fn particle(e: DemError) -> EngineError {
    EngineError::Particle(e.to_string())
}

/// The coupled DEM engine (see the module doc).
pub struct DemEngine {
    case: PathBuf,
    run: DemRun,
    fluid: FoamFluid,
    coupling: CouplingSpec,
    sources: SourceAccumulator,
    /// Solid volume per cell (m³) at the bodies' final positions.
    solid: Vec<f64>,
    /// Fluid cell velocities of the current fluid step (m/s), for the source's u_w.
    cell_velocity: Vec<Vec3>,
    output: Option<DemOutput>,
    /// Forces of the initial state computed with the fluid (at the first step).
    primed: bool,
    /// State read by `restart`: output files are continued, not replaced.
    restarted: bool,
    /// Fluid steps taken by this engine.
    steps: u64,
    /// Time the erosion accumulation started (s): the first fluid time, or the restart's.
    start_time: Option<f64>,
}

impl DemEngine {
    /// Reads `case/constant/demProperties` and `case/constant/polyMesh` and builds the run;
    /// `n_cells` is the cell count the C ABI reported (checked against the mesh).
    pub fn new(case: &Path, n_cells: usize) -> Result<Self, EngineError> {
        let config = DemConfig::read(case).map_err(|e| EngineError::Config(e.to_string()))?;
        let path = case.join("constant").join("demProperties");
        let models = match config.fluid {
            FluidSpec::OpenFoam { models } => models,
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
        let fluid = FoamFluid::new(run.mesh.clone(), models, config.coupling.force_update).map_err(|e| EngineError::Config(e.to_string()))?;
        Ok(Self {
            case: case.to_path_buf(),
            sources: SourceAccumulator::new(n_cells),
            solid: vec![0.0; n_cells],
            cell_velocity: vec![Vec3::zeros(); n_cells],
            coupling: config.coupling,
            run,
            fluid,
            output: None,
            primed: false,
            restarted: false,
            steps: 0,
            start_time: None,
        })
    }

    /// The DEM run (state, pipeline, configuration).
    pub fn run(&self) -> &DemRun {
        &self.run
    }

    /// The fluid hook (fields of the last step, per-body records of the last sub-step).
    pub fn fluid(&self) -> &FoamFluid {
        &self.fluid
    }

    /// DEM sub-steps for a fluid step of `dt` (s): `coupling.subSteps`, else
    /// ceil(dt / timeStep) (a ratio within 1e-9 of an integer counts as that integer).
    pub fn sub_steps(&self, dt: f64) -> u32 {
        match self.coupling.sub_steps {
            Some(n) => n,
            None => ((dt / self.run.config.time_step) * (1.0 - 1e-9)).ceil().max(1.0) as u32,
        }
    }

    fn mesh(&self) -> &Arc<Mesh> {
        &self.run.mesh
    }

    /// Spreads each body's exchange of the last sub-step over cells (`last`: also its volume,
    /// for alpha_f at the final positions).
    fn deposit(&mut self, last: bool) {
        let w = &self.run.world;
        let b = &w.bodies;
        let records = self.fluid.records();
        let matched = match_ids(&b.ids, records);
        let mesh = &**self.mesh();
        let scheme = self.coupling.void_fraction;
        let weights: Vec<Option<CellWeights>> = (0..b.len())
            .into_par_iter()
            .with_min_len(16)
            .map(|i| {
                let r = &records[matched[i]?];
                if r.cell == u32::MAX {
                    return None;
                }
                body_weights(mesh, scheme, &w.templates[b.template[i] as usize].clump, &b.position[i], &b.orientation[i], r.cell as usize)
            })
            .collect();
        // Deposited in body order: independent of the thread count.
        for (i, wt) in weights.iter().enumerate() {
            let (Some(wt), Some(j)) = (wt, matched[i]) else { continue };
            let ex = &records[j].exchange;
            self.sources.deposit(wt, ex, &self.cell_velocity);
            if last {
                for &(c, f) in &wt.cells {
                    self.solid[c as usize] += f * ex.volume;
                }
            }
        }
        self.sources.end_sub_step();
    }

    fn drain_messages(&mut self) {
        for m in self.run.world.messages.drain(..) {
            eprintln!("erodem: {m}");
        }
    }
}

/// Cell weights of a body (clump `clump` at `x` with orientation `q`) whose centre is in
/// `cell`: each sub-sphere located from that cell.
fn body_weights(mesh: &Mesh, scheme: VolumeScheme, clump: &crate::particles::ClumpTemplate, x: &Vec3, q: &crate::math::Quat, cell: usize) -> Option<CellWeights> {
    let r = q.to_rotation_matrix();
    let spheres = clump.centres.iter().zip(&clump.radii).map(move |(l, &radius)| {
        let c = x + r * l;
        (c, radius, mesh.locate_near(&c, cell))
    });
    CellWeights::of_body(mesh, scheme, spheres)
}

impl CoupledEngine for DemEngine {
    fn n_cells(&self) -> usize {
        self.solid.len()
    }

    fn n_particles(&self) -> usize {
        self.run.world.bodies.len()
    }

    fn time(&self) -> f64 {
        self.run.world.time
    }

    fn step(&mut self, fluid: &FluidState<'_>, out: &mut CouplingFields) -> Result<(), EngineError> {
        let input = FluidFieldsInput { u: fluid.u, p: fluid.p, grad_p: fluid.grad_p, curl_u: fluid.curl_u, du_dt: fluid.dudt, alpha: fluid.alpha };
        // The sampler keeps p and grad p kinematic, as OpenFOAM hands them over; mu = rho nu.
        self.fluid.update(&input, fluid.rho, fluid.rho * fluid.nu).map_err(particle)?;
        for (c, u) in self.cell_velocity.iter_mut().enumerate() {
            *u = Vec3::new(fluid.u[3 * c], fluid.u[3 * c + 1], fluid.u[3 * c + 2]);
        }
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
        }
        self.sources.clear();
        self.solid.iter_mut().for_each(|s| *s = 0.0);
        for k in 0..n {
            let run = &mut self.run;
            run.pipeline.step(&mut run.world, &run.params, &mut self.fluid).map_err(particle)?;
            self.deposit(k + 1 == n);
            self.drain_messages();
        }
        let w = &mut self.run.world;
        w.time = fluid.time + fluid.dt;
        w.stats.time = w.time;
        self.steps += 1;

        let mesh = self.run.mesh.clone();
        let fields = self.sources.finish(&*mesh);
        for c in 0..self.solid.len() {
            out.alpha[c] = 1.0 - self.solid[c] / mesh.cell_volume(c);
            out.ksl[c] = fields.ksl[c];
            out.sexp[3 * c..3 * c + 3].copy_from_slice(fields.sexp[c].as_slice());
        }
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

    fn write(&mut self, time_name: &str) -> Result<(), EngineError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| EngineError::Io { path: path.clone(), source }
        };
        if self.output.is_none() {
            let out = if self.restarted { DemOutput::append(&self.case) } else { DemOutput::create(&self.case) };
            self.output = Some(out.map_err(particle)?);
        }
        if let Some(out) = &mut self.output {
            out.write(&self.run.world).map_err(particle)?;
        }
        let start = self.start_time.unwrap_or(self.run.world.time);
        let duration = self.run.world.time - start;
        write_erosion(&mut self.run, &self.case, time_name, duration, "erodem").map_err(particle)?;
        let dir = self.case.join(time_name).join(RESTART_DIR);
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let engine = dir.join("engine");
        std::fs::write(&engine, format!("startTime {};\n", crate::foam::format_scalar(start))).map_err(io(&engine))?;
        Ok(())
    }

    fn restart(&mut self, time_name: &str) -> Result<(), EngineError> {
        if self.steps > 0 {
            return Err(EngineError::Config(format!("restart from `{time_name}` after {} steps: restart only before the first step", self.steps)));
        }
        let dir = self.case.join(time_name).join(RESTART_DIR);
        if !dir.is_dir() {
            let initial = self.run.world.bodies.len();
            eprintln!("erodem: no restart state in {}: starting fresh with {initial} particle(s) from initialParticles", dir.display());
            return Ok(());
        }
        Err(EngineError::Config(format!("{}: restart state not supported yet (this build cannot read it); start from a time without uniform/erodem", dir.display())))
    }
}
