//! The engine of one rank of a parallel run with `parallel { particles decomposed; }` in
//! `constant/demProperties` (docs/parallel.md, "The decomposed particles"): each rank owns the
//! bodies whose centre lies in its cells and exchanges migrants and ghosts with the others
//! after every DEM sub-step (`dem::partition`).
//!
//! Per fluid step, on every rank:
//! 1. the fluid fields of the rank's halo arrive from their owners ([`halo`], one all-to-all:
//!    the cells its owned bodies can sample or deposit into during the step, besides its own),
//!    or with `parallel { fluid gathered; }` every cell's are all-gathered as in the replicated
//!    mode (`parallel::Gathered`);
//! 2. the serial engine's step ([`CoupledDem::step_with`]) on this rank's bodies and its
//!    ghosts, with one exchange (pack, all-to-all, unpack) after each DEM sub-step; at the
//!    first step the forces of the initial state are computed with every body, then the world
//!    keeps its own (`Partition::adopt`) and the first exchange brings the ghosts. Ghosts get no
//!    fluid force, record, drag sample or deposit (`FoamFluid::set_ghosts`): their owners'
//!    count;
//! 3. the deposits of this rank's bodies (solid volume, sum of w K and explicit sums, in the
//!    undecomposed numbering) fall in any rank's cells: each rank sends every other rank its
//!    non-zero sums in that rank's cells, and each rank adds, per own cell, the ranks'
//!    contributions in rank order (its own in its place). alpha_f, K_sl and S_exp follow from
//!    the summed solid and sums as in the serial engine; they differ from it only by the
//!    grouping of the sum over bodies (round-off);
//! 4. the balance line's totals are summed over the ranks (one all-gather of 8 doubles);
//! 5. injection on the rank owning the inlet patch's cells, with every body that can defer a
//!    new one there as its own or a ghost (`Partition::reach_box`); the outflow check at the
//!    serial run's steps, decided together in the exchange (`schedule`).
//!
//! 6. with `fluidStep` updates, a body that migrates mid-step takes its held cell weights (with
//!    their cells' fluid velocities) and its held fluid record to its new owner, which goes on
//!    with them (`HeldWeights::put`, `FoamFluid::put_held_record`; docs/parallel.md, "Held
//!    weights and forces").
//!
//! Write times gather the serial output and the serial restart state of all bodies on rank 0
//! (`state`); a restart reads it on every rank and keeps each rank's share. Rank 0's line per
//! fluid step counts the bodies by rank and the migrations so far (summed in the balance's
//! all-gather).
//!
//! Refused (each names its key): `coupling.multiRate on`, `coupling.voidFractionSmoothing` > 0,
//! and `injection` whose inlet patch's cells belong to more than one rank.

use std::path::Path;

use super::dem::{Balance, CoupledDem, GatheredOutput, HeldWeights, StepHook};
use super::engine::{CoupledEngine, CouplingFields, EngineError, FluidState};
use super::parallel::{undecomposed_case, Comm, Decomposition, Exchange, Gathered, HEADER, PER_CELL};
use crate::contact::{PairKey, WallKey};
use crate::coupling::source::SourceAccumulator;
use crate::dem::engine::Injection;
use crate::dem::partition::{body_record, wire, BodyRecord, ExchangeReport, Held, Partition, RecordKind};
use crate::dem::{DemConfig, DemRun, FoamFluid, ParallelFluid};
use crate::math::Vec3;

pub mod halo;
mod schedule;
mod state;
mod totals;

pub use halo::{HaloPlan, HaloReach};
use schedule::OutflowSchedule;

/// 8-byte words per cell in a deposit message: the cell (u64), its solid volume, sum of w K
/// and explicit sum (3 doubles).
const DEPOSIT: usize = 6;

/// Exchange totals of a run on this rank (sums of [`ExchangeReport`]s).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ExchangeTotals {
    pub exchanges: u64,
    pub migrated_out: u64,
    pub migrated_in: u64,
    pub ghosts_added: u64,
    pub ghosts_dropped: u64,
    pub histories_moved: u64,
}

impl ExchangeTotals {
    fn add(&mut self, r: &ExchangeReport) {
        self.exchanges += 1;
        self.migrated_out += r.migrated_out as u64;
        self.migrated_in += r.migrated_in as u64;
        self.ghosts_added += r.ghosts_added as u64;
        self.ghosts_dropped += r.ghosts_dropped as u64;
        self.histories_moved += r.histories_moved as u64;
    }
}

/// The engine of one rank (module doc).
pub struct DecomposedEngine {
    dem: CoupledDem,
    decomposition: Decomposition,
    comm: Comm,
    gathered: Gathered,
    partition: Partition,
    /// The engine's output, undecomposed numbering (this rank's cells valid).
    global_out: CouplingFields,
    totals: ExchangeTotals,
    /// The fluid halo's exchange plan (`parallel { fluid halo; }`); `None`: all-gathered.
    halo: Option<HaloPlan>,
    /// The owner of each cell (undecomposed numbering).
    cell_rank: Vec<u32>,
    /// The bodies each rank owned at the end of the last fluid step (empty before the first).
    rank_counts: Vec<u64>,
    /// This rank's messages of the current step, for rank 0 (ranks other than 0).
    pending: Vec<String>,
    /// The rank that injects (it owns the inlet patch's cells); `None`: no injection.
    injector_rank: Option<u32>,
    /// The cells meeting the injector's deferral box, where it places bodies (the injecting
    /// rank's halo holds them and their stencils).
    injection_cells: Vec<u32>,
    /// The case's injection on the ranks that do not inject (its state is restored with a
    /// restart, whose signature names it).
    idle_injection: Option<Injection>,
    schedule: OutflowSchedule,
}

/// What the decomposed mode does not do yet, as an error naming the key.
fn refuse(path: &Path, key: &str, why: &str) -> EngineError {
    EngineError::Config(format!("{}: `{key}` with `parallel {{ particles decomposed; }}`: {why}; use `particles replicated;` (docs/parallel.md)", path.display()))
}

impl DecomposedEngine {
    /// Builds rank `rank`'s engine for the processor directory `processor_dir` of a case
    /// decomposed into `n_ranks` subdomains.
    pub fn new(processor_dir: &Path, rank: usize, n_ranks: usize, exchange: Box<dyn Exchange>) -> Result<Self, EngineError> {
        if n_ranks == 0 || rank >= n_ranks {
            return Err(EngineError::Config(format!("rank {rank} of {n_ranks} ranks: need rank < n_ranks")));
        }
        let case = undecomposed_case(processor_dir, rank)?;
        let n_cells = super::case::cell_count(&case)?;
        let decomposition = Decomposition::read(&case, n_ranks, n_cells)?;
        let config = DemConfig::read(&case).map_err(|e| EngineError::Config(e.to_string()))?;
        let path = case.join("constant/demProperties");
        let c = &config.coupling;
        if c.multi_rate {
            return Err(refuse(&path, "coupling.multiRate", "not built yet; set `multiRate off;`"));
        }
        if config.parallel_fluid == ParallelFluid::Halo
            && matches!(config.fluid, crate::dem::config::FluidSpec::OpenFoam { velocity: crate::coupling::face_reconstruction::SampledVelocity::FaceReconstructed, .. })
        {
            return Err(refuse(
                &path,
                "fluid.velocity faceReconstructed",
                "not with the fluid halo (the reconstruction of a halo cell's stencil needs a second layer of cells); use `parallel { fluid gathered; }` or `velocity cell;`",
            ));
        }
        if c.void_fraction_smoothing > 0.0 {
            return Err(refuse(&path, "coupling.voidFractionSmoothing", "not built yet (the smoothing spreads solid across the subdomains); set it to 0"));
        }
        let mut dem = CoupledDem::new(&case, n_cells)?;
        dem.set_quiet(rank != 0);
        dem.forward_messages(rank != 0);
        let mut cell_rank = vec![0u32; n_cells];
        for (k, cells) in decomposition.cells.iter().enumerate() {
            for &c in cells {
                cell_rank[c as usize] = k as u32;
            }
        }
        let run = dem.run();
        let max_bounding_radius = run.world.templates.iter().map(|t| t.clump.bounding_radius).fold(0.0, f64::max);
        let skin = run.world.contacts.skin();
        let mut partition = Partition::new(&run.mesh, cell_rank.clone(), rank as u32, n_ranks as u32, max_bounding_radius, skin).map_err(|e| EngineError::Config(format!("{}: {e}", case.display())))?;
        // Injection (docs/parallel.md, "Injection"): the rank owning the inlet patch's cells
        // injects, and every body that can defer a new one is there, its own or a ghost.
        let mut injection_cells = Vec::new();
        let injector_rank = match &run.world.injection {
            Some(inj) => {
                let name = inj.injector.patch().to_string();
                let k = run.mesh.patch_index(&name).map_err(|e| EngineError::Config(format!("{}: injection: {e}", path.display())))?;
                let mut ranks: Vec<u32> = run.mesh.patches()[k].faces().map(|f| partition.owner_of_cell(run.mesh.owner()[f]).unwrap_or(0)).collect();
                ranks.sort_unstable();
                ranks.dedup();
                if ranks.len() != 1 {
                    return Err(EngineError::Config(format!(
                        "{}: `injection` with `parallel {{ particles decomposed; }}`: the cells of the inlet patch `{name}` belong to ranks {ranks:?} of the decomposition (system/decomposeParDict); one rank must own them all (one subdomain holds the inlet), or use `particles replicated;` (docs/parallel.md)",
                        path.display()
                    )));
                }
                let (lo, hi) = inj.injector.deferral_box(0.5 * skin);
                partition.reach_box(&run.mesh, ranks[0], lo, hi);
                injection_cells = halo::cells_meeting_box(&run.mesh, lo, hi);
                Some(ranks[0])
            }
            None => None,
        };
        let idle_injection = if injector_rank.is_some_and(|r| r != rank as u32) { dem.run_and_fluid_mut().0.world.injection.take() } else { None };
        let cells: Vec<usize> = decomposition.cells.iter().map(Vec::len).collect();
        dem.log(format_args!(
            "erodem: particles decomposed over {n_ranks} ranks (docs/parallel.md): each rank advances the bodies of its cells (cells per rank {cells:?}){}",
            injector_rank.map_or(String::new(), |r| format!("; rank {r} injects"))
        ));
        let mut engine = Self {
            dem,
            decomposition,
            comm: Comm::new(rank, n_ranks, exchange),
            gathered: Gathered::new(n_cells),
            partition,
            global_out: CouplingFields::new(n_cells),
            totals: ExchangeTotals::default(),
            halo: None,
            cell_rank,
            rank_counts: Vec::new(),
            pending: Vec::new(),
            injector_rank,
            injection_cells,
            idle_injection,
            schedule: OutflowSchedule::default(),
        };
        if config.parallel_fluid == ParallelFluid::Halo {
            engine.set_halo_reach(HaloReach::new(engine.dem.run().world.contacts.skin(), max_bounding_radius));
        }
        Ok(engine)
    }

    /// Builds the fluid halo of `reach` (every rank must use the same). [`Self::new`] uses
    /// the rule's ([`HaloReach::new`]); a smaller one is for tests of the halo's checks.
    pub fn set_halo_reach(&mut self, reach: HaloReach) {
        let run = self.dem.run();
        let plan = HaloPlan::new(&run.mesh, self.dem.fluid().fields.stencil(), &self.decomposition, &self.cell_rank, self.comm.rank, reach, &self.dem.inlet_cells(), self.injector_rank.map(|r| (r as usize, self.injection_cells.as_slice())));
        self.dem.fluid_mut().set_fluid_cells(Some(std::sync::Arc::new(plan.cells.clone())));
        self.halo = Some(plan);
    }

    /// Replaces the cells the fluid hook takes as held (the halo's exchange unchanged): for
    /// tests of the deposit's check, with a mask that claims more cells sampleable than held.
    #[doc(hidden)]
    pub fn set_fluid_cells_for_test(&mut self, cells: crate::dem::FluidCells) {
        self.dem.fluid_mut().set_fluid_cells(Some(std::sync::Arc::new(cells)));
    }

    /// The fluid halo's plan (`None` with `parallel { fluid gathered; }`).
    pub fn halo(&self) -> Option<&HaloPlan> {
        self.halo.as_ref()
    }

    /// Bytes of fluid fields this rank receives from the others per fluid step: with the
    /// halo, and with the all-gather.
    pub fn fluid_bytes(&self) -> (Option<usize>, usize) {
        let (me, n) = (self.comm.rank, self.comm.n_ranks);
        let gathered = 8 * (PER_CELL * (self.decomposition.n_cells - self.decomposition.cells[me].len()) + HEADER * (n - 1));
        (self.halo.as_ref().map(|h| h.received_bytes(me, PER_CELL, HEADER)), gathered)
    }

    /// The engine of this rank's bodies and ghosts (undecomposed numbering).
    pub fn dem(&self) -> &CoupledDem {
        &self.dem
    }

    /// The decomposition of the bodies.
    pub fn partition(&self) -> &Partition {
        &self.partition
    }

    /// The exchanges of migrants and ghosts so far.
    pub fn exchange_totals(&self) -> ExchangeTotals {
        self.totals
    }

    /// The bodies each rank owned at the end of the last fluid step (empty before the first),
    /// summed in the balance's all-gather: what rank 0's `erodem: particles` line prints.
    pub fn rank_counts(&self) -> &[u64] {
        &self.rank_counts
    }

    /// The rank that injects (`None`: no injection).
    pub fn injector_rank(&self) -> Option<u32> {
        self.injector_rank
    }

    /// The totals of the last fluid step's balance, over all ranks.
    pub fn balance(&self) -> Balance {
        self.dem.balance()
    }
}

impl DecomposedEngine {
    /// The log line of the fluid exchange, once: cells and bytes per rank.
    fn log_halo(&self) {
        let n = self.comm.n_ranks;
        let gathered = |k: usize| 8 * (PER_CELL * (self.decomposition.n_cells - self.decomposition.cells[k].len()) + HEADER * (n - 1));
        let mb = |b: usize| b as f64 / 1e6;
        let line = match &self.halo {
            Some(h) => {
                let per_rank: Vec<String> = (0..n).map(|k| format!("{}+{} ({:.3} MB, all-gather {:.3} MB)", h.sizes[k].0, h.sizes[k].1, mb(h.received_bytes(k, PER_CELL, HEADER)), mb(gathered(k)))).collect();
                format!("erodem: fluid halo: per rank own+halo cells and bytes received per fluid step: {}", per_rank.join(", "))
            }
            None => format!("erodem: fluid all-gathered (`parallel {{ fluid gathered; }}`): {:.3} MB received per rank per fluid step", mb(gathered(0))),
        };
        crate::output::log_line(format_args!("{line}"));
    }
}

/// The decomposed mode's additions to the serial fluid step.
struct Hook<'a> {
    comm: &'a mut Comm,
    partition: &'a mut Partition,
    totals: &'a mut ExchangeTotals,
    /// The bodies this rank owns after the last exchange.
    owned: u64,
    /// See [`DecomposedEngine`]'s fields.
    rank_counts: &'a mut Vec<u64>,
    pending: &'a mut Vec<String>,
    schedule: &'a mut OutflowSchedule,
}

impl Hook<'_> {
    fn particle(&self, e: impl std::fmt::Display) -> EngineError {
        EngineError::Particle(format!("rank {}: {e}", self.comm.rank))
    }

    /// One exchange of migrants and ghosts (pack, all-to-all, unpack); the fluid hook learns
    /// the new ghosts. After a step (`start` = None) the ranks decide in it whether the next
    /// step checks the outflow (`schedule`); the first exchange (after the priming or a
    /// restart) starts the schedule with `start`, the pipeline's own decision then. `weights`:
    /// the held cell weights (`weightUpdate fluidStep`), which each migrant carries to its new
    /// owner, who continues with them, as with its held fluid record (`forceUpdate fluidStep`,
    /// `FoamFluid::held_record`).
    fn exchange(&mut self, run: &mut DemRun, fluid: &mut FoamFluid, start: Option<bool>, mut weights: Option<HeldWeights<'_>>) -> Result<(), EngineError> {
        let flags = if start.is_none() && self.schedule.local_due(&run.world) { wire::FLAG_OUTFLOW_DUE } else { 0 };
        let held = |id: u64| Held { weights: weights.as_ref().and_then(|w| w.get(id)), fluid: fluid.held_record(id) };
        let send = self.partition.pack_held(&mut run.world, &run.params, flags, &held).map_err(|e| self.particle(e))?;
        let recv = self.comm.all_to_all(&send)?;
        let recv: Vec<&[u8]> = recv.iter().map(Vec::as_slice).collect();
        let report = self.partition.unpack(&mut run.world, &mut run.pipeline, &recv).map_err(|e| self.particle(e))?;
        for (id, h) in self.partition.take_arrived_held() {
            if let Some(w) = weights.as_mut() {
                w.put(id, h.weights);
            }
            if let Some(r) = h.fluid {
                fluid.put_held_record(r);
            }
        }
        self.totals.add(&report);
        fluid.set_ghosts(&run.world.bodies.ids, &run.world.ghost);
        self.owned = run.world.owned_bodies() as u64;
        // A quiet rank's messages of the sub-step (left by `CoupledDem::forward_messages`).
        self.pending.append(&mut run.world.messages);
        match start {
            Some(due) => self.schedule.start(&run.world, due),
            None => self.schedule.decided(&run.world, report.flags & wire::FLAG_OUTFLOW_DUE != 0),
        }
        run.pipeline.set_locate_due(self.schedule.due());
        Ok(())
    }
}

impl StepHook for Hook<'_> {
    fn primed(&mut self, run: &mut DemRun, fluid: &mut FoamFluid) -> Result<(), EngineError> {
        // The priming took every body, the other ranks' as ghosts of the fluid hook (no fluid
        // force, no drag sample: `DecomposedEngine::step`); the bend's drag statistics counted
        // them, with no drag: taken out.
        let w = &mut run.world;
        if let Some(wedge) = w.bend.map(|g| g.wedge()) {
            for i in 0..w.bodies.len() {
                if self.partition.owner_of_cell(w.cell[i]).unwrap_or(0) != self.partition.rank() && wedge.contains(&w.bodies.position[i]) {
                    w.stats.bend_drag_samples -= 1;
                }
            }
        }
        self.partition.adopt(&mut run.world, &mut run.pipeline);
        let due = run.pipeline.locate_due();
        // No weights held yet: the step's first weights are made after the priming.
        self.exchange(run, fluid, Some(due), None)
    }

    fn after_sub_step(&mut self, run: &mut DemRun, fluid: &mut FoamFluid, weights: Option<HeldWeights<'_>>) -> Result<(), EngineError> {
        self.exchange(run, fluid, None, weights)
    }

    fn combine(&mut self, sources: &mut SourceAccumulator, solid: &mut [f64]) -> Result<(), EngineError> {
        let (me, n) = (self.comm.rank as u32, self.comm.n_ranks);
        let owner = |c: usize| self.partition.owner_of_cell(c as u32).unwrap_or(0);
        // This rank's non-zero sums in the other ranks' cells, in cell order.
        let mut send: Vec<Vec<u8>> = vec![Vec::new(); n];
        for (c, &s) in solid.iter().enumerate() {
            let r = owner(c);
            if r == me {
                continue;
            }
            let (_, k, e) = sources.cell_sums(c);
            if s == 0.0 && k == 0.0 && e == Vec3::zeros() {
                continue;
            }
            let buf = &mut send[r as usize];
            buf.extend_from_slice(&(c as u64).to_le_bytes());
            for v in [s, k, e.x, e.y, e.z] {
                buf.extend_from_slice(&v.to_le_bytes());
            }
        }
        let recv = self.comm.all_to_all(&send)?;
        // Per own cell, the ranks' contributions in rank order (this rank's in its place).
        let mut total: Vec<Option<(f64, f64, Vec3)>> = vec![None; solid.len()];
        for (r, bytes) in recv.iter().enumerate() {
            if r as u32 == me {
                for (c, t) in total.iter_mut().enumerate() {
                    if owner(c) == me {
                        let (_, k, e) = sources.cell_sums(c);
                        let (s0, k0, e0) = t.unwrap_or((0.0, 0.0, Vec3::zeros()));
                        *t = Some((s0 + solid[c], k0 + k, e0 + e));
                    }
                }
                continue;
            }
            if bytes.len() % (8 * DEPOSIT) != 0 {
                return Err(self.particle(format!("the deposits from rank {r} are {} bytes, not a multiple of {}", bytes.len(), 8 * DEPOSIT)));
            }
            for rec in bytes.chunks_exact(8 * DEPOSIT) {
                let word = |k: usize| <[u8; 8]>::try_from(&rec[8 * k..8 * k + 8]).expect("8 bytes");
                let c = u64::from_le_bytes(word(0)) as usize;
                if c >= solid.len() || owner(c) != me {
                    return Err(self.particle(format!("rank {r} sent deposits for cell {c}, which is not this rank's")));
                }
                let v = |k: usize| f64::from_le_bytes(word(k));
                let (s0, k0, e0) = total[c].unwrap_or((0.0, 0.0, Vec3::zeros()));
                total[c] = Some((s0 + v(1), k0 + v(2), e0 + Vec3::new(v(3), v(4), v(5))));
            }
        }
        // Other ranks' cells: nothing here (their owners hold the totals).
        for (c, t) in total.iter().enumerate() {
            let (s, k, e) = t.unwrap_or((0.0, 0.0, Vec3::zeros()));
            let (s_sub, _, _) = sources.cell_sums(c);
            // The accumulator's own solid (summed over sub-steps) is not what alpha_f uses;
            // kept for this rank's cells, zero elsewhere.
            let s_sub = if owner(c) == me { s_sub } else { 0.0 };
            sources.set_cell_sums(c, s_sub, k, e);
            solid[c] = s;
        }
        Ok(())
    }

    /// The balance's totals summed over the ranks ([`sum_over_ranks`], which also carries
    /// each rank's owned count and messages); rank 0 prints the other ranks' messages of the
    /// step prefixed with the rank, then the line of the counts.
    fn sum(&mut self, v: [f64; 8]) -> Result<[f64; 8], EngineError> {
        let pending = std::mem::take(self.pending);
        let RankSums { totals: t, counts, migrations, messages: lines } = sum_over_ranks(self.comm, v, self.owned, self.totals.migrated_in, &pending)?;
        *self.rank_counts = counts;
        if self.comm.rank == 0 {
            for (r, m) in lines {
                crate::output::log_line(format_args!("erodem: rank {r}: {m}"));
            }
            let counts: Vec<String> = self.rank_counts.iter().map(u64::to_string).collect();
            crate::output::log_line(format_args!("erodem: particles {} (ranks {}), migrations so far {migrations}", self.rank_counts.iter().sum::<u64>(), counts.join("/")));
        }
        Ok(t)
    }
}

/// What [`sum_over_ranks`] returns.
#[derive(Debug, PartialEq)]
struct RankSums {
    /// The balance totals summed in rank order.
    totals: [f64; 8],
    /// The owned bodies by rank.
    counts: Vec<u64>,
    /// The migrations so far, summed over the ranks (each counted by its receiver).
    migrations: u64,
    /// The ranks' messages with their ranks, in rank order.
    messages: Vec<(usize, String)>,
}

/// One all-gather of every rank's balance totals `v`, owned body count `owned`, migrations
/// received so far `migrated_in` and messages `messages`: returns the totals summed in rank
/// order, the counts by rank, the migrations summed and the messages with their ranks.
/// Message: 8 f64, the count (u64), the migrations (u64), the number of messages (u32), each
/// as its length (u32) and UTF-8 text.
fn sum_over_ranks(comm: &mut Comm, v: [f64; 8], owned: u64, migrated_in: u64, messages: &[String]) -> Result<RankSums, EngineError> {
    let mut bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    bytes.extend_from_slice(&owned.to_le_bytes());
    bytes.extend_from_slice(&migrated_in.to_le_bytes());
    bytes.extend_from_slice(&(messages.len() as u32).to_le_bytes());
    for m in messages {
        bytes.extend_from_slice(&(m.len() as u32).to_le_bytes());
        bytes.extend_from_slice(m.as_bytes());
    }
    let recv = comm.all_gather(bytes)?;
    let mut t = [0.0; 8];
    let mut counts = Vec::with_capacity(recv.len());
    let mut lines = Vec::new();
    let mut migrations = 0;
    let me = comm.rank;
    for (r, b) in recv.iter().enumerate() {
        let short = || EngineError::Particle(format!("rank {me}: rank {r} sent {} bytes of balance totals, counts and messages: cut short", b.len()));
        if b.len() < 84 {
            return Err(short());
        }
        for (k, x) in t.iter_mut().enumerate() {
            *x += f64::from_le_bytes(b[8 * k..8 * k + 8].try_into().expect("8 bytes"));
        }
        counts.push(u64::from_le_bytes(b[64..72].try_into().expect("8 bytes")));
        migrations += u64::from_le_bytes(b[72..80].try_into().expect("8 bytes"));
        let n = u32::from_le_bytes(b[80..84].try_into().expect("4 bytes"));
        let mut at = 84;
        for _ in 0..n {
            let len = b.get(at..at + 4).ok_or_else(short)?;
            let len = u32::from_le_bytes(len.try_into().expect("4 bytes")) as usize;
            let text = b.get(at + 4..at + 4 + len).ok_or_else(short)?;
            lines.push((r, String::from_utf8_lossy(text).into_owned()));
            at += 4 + len;
        }
        if at != b.len() {
            return Err(EngineError::Particle(format!("rank {me}: rank {r} sent {} bytes of balance totals, counts and messages, {at} expected", b.len())));
        }
    }
    Ok(RankSums { totals: t, counts, migrations, messages: lines })
}

impl CoupledEngine for DecomposedEngine {
    fn n_cells(&self) -> usize {
        self.decomposition.cells[self.comm.rank].len()
    }

    /// The bodies of all ranks (the sum of [`DecomposedEngine::rank_counts`]; before the first
    /// step, when every rank holds every body, their count).
    fn n_particles(&self) -> usize {
        if self.rank_counts.is_empty() {
            self.dem.run().world.owned_bodies()
        } else {
            self.rank_counts.iter().sum::<u64>() as usize
        }
    }

    fn time(&self) -> f64 {
        self.dem.time()
    }

    fn alpha_pressure(&self) -> bool {
        self.dem.alpha_pressure()
    }

    fn comm_seconds(&self) -> f64 {
        self.comm.seconds
    }

    fn ranks(&self) -> (usize, usize) {
        (self.comm.rank, self.comm.n_ranks)
    }

    fn step(&mut self, fluid: &FluidState<'_>, out: &mut CouplingFields) -> Result<(), EngineError> {
        self.comm.seconds = 0.0;
        if !self.dem.is_primed() {
            // The priming computes the forces of the initial state with every body; the other
            // ranks' bodies take part in the contacts but are sampled by their owners (they may
            // lie outside this rank's halo): ghosts of the fluid hook until the first exchange.
            let w = &self.dem.run().world;
            let other: Vec<bool> = w.cell.iter().map(|&c| self.partition.owner_of_cell(c).unwrap_or(0) != self.partition.rank()).collect();
            let ids = w.bodies.ids.clone();
            self.dem.fluid_mut().set_ghosts(&ids, &other);
            if self.comm.rank == 0 {
                self.log_halo();
            }
        }
        let global = match &self.halo {
            Some(h) => self.gathered.exchange_halo(&mut self.comm, &self.decomposition, &h.send, &h.recv, fluid)?,
            None => self.gathered.gather(&mut self.comm, &self.decomposition, fluid)?,
        };
        let owned = self.dem.run().world.owned_bodies() as u64;
        let mut hook = Hook { comm: &mut self.comm, partition: &mut self.partition, totals: &mut self.totals, owned, rank_counts: &mut self.rank_counts, pending: &mut self.pending, schedule: &mut self.schedule };
        self.dem.step_with(&global, &mut self.global_out, &mut hook)?;
        self.decomposition.scatter(self.comm.rank, &self.global_out, out);
        Ok(())
    }

    /// A write time (docs/parallel.md, "Write times"): every rank sends rank 0 its owned
    /// bodies with their contact histories, its statistics and erosion totals, and its restart
    /// extras (three all-to-alls); rank 0 writes the serial engine's output of them
    /// ([`CoupledDem::write_gathered`]) and the serial restart state of all bodies
    /// (`state::gather`, `dem::write_gathered_state`), which a serial or decomposed run with
    /// any N restarts from.
    fn write(&mut self, time_name: &str) -> Result<(), EngineError> {
        self.comm.seconds = 0.0;
        let (rank, n) = (self.comm.rank, self.comm.n_ranks);
        let w = &self.dem.run().world;
        let owned: Vec<bool> = (0..w.bodies.len()).map(|i| !w.is_ghost(i)).collect();
        let mut histories = crate::dem::partition::histories_by_id(w, &owned);
        let records: Vec<BodyRecord> = (0..w.bodies.len())
            .filter(|&i| owned[i])
            .map(|i| {
                let mut r = body_record(w, i, RecordKind::Migrant, w.cell[i]);
                if let Some((p, wl)) = histories.remove(&r.id) {
                    (r.pairs, r.walls) = (p, wl);
                }
                r
            })
            .collect();
        let mut send = vec![Vec::new(); n];
        send[0] = wire::encode(rank as u32, 0, &records);
        let bodies = self.comm.all_to_all(&send)?;
        let outlets = &self.dem.run().config.outlets;
        send[0] = totals::pack(&w.stats, &w.erosion, outlets);
        let counters = self.comm.all_to_all(&send)?;
        let injector = w.injection.as_ref().map(|inj| inj.injector.export_state());
        send[0] = state::pack_extras(w, &self.schedule, injector);
        let extras = self.comm.all_to_all(&send)?;
        if rank != 0 {
            return Ok(());
        }
        let particle = |e: String| EngineError::Particle(format!("rank 0, write time {time_name}: {e}"));
        let mut ranks = Vec::with_capacity(n);
        for (r, (buf, extra)) in bodies.iter().zip(&extras).enumerate() {
            let m = wire::decode(buf).map_err(|e| particle(format!("the bodies of rank {r}: {e}")))?;
            let x = state::unpack_extras(extra, m.records.len()).map_err(|e| particle(format!("rank {r}: {e}")))?;
            ranks.push((m.records, x));
        }
        let n_all: usize = ranks.iter().map(|(r, _)| r.len()).sum();
        let injector = self.injector_rank.map(|r| r as usize);
        let (stats, erosion) = totals::combine(&w.stats, &w.erosion, &counters, n_all, injector, outlets).map_err(particle)?;
        let g = state::gather(w, ranks, stats, erosion, self.schedule.due()).map_err(particle)?;
        let mut out = GatheredOutput { bodies: g.bodies.clone(), stats: g.stats.clone(), erosion: g.erosion.clone() };
        let start = self.dem.write_gathered(time_name, &mut out)?;
        let dir = self.dem.case().join(time_name).join(super::dem::RESTART_DIR);
        crate::dem::write_gathered_state(self.dem.run(), &g, &dir).map_err(|e| particle(e.to_string()))?;
        let engine = dir.join(super::dem::ENGINE_FILE);
        let text = format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object {}; }}\n// time the erosion accumulation started [s]\nstartTime {};\n",
            super::dem::ENGINE_FILE,
            crate::foam::format_scalar(start)
        );
        std::fs::write(&engine, text).map_err(|source| EngineError::Io { path: engine.clone(), source })?;
        Ok(())
    }

    /// A restart (docs/parallel.md, "Restart"): every rank reads the serial state of all
    /// bodies (a serial, replicated or decomposed run's, any N), keeps its share of the
    /// counters (`totals::keep_share`) and its own bodies (`Partition::adopt`), and the first
    /// exchange brings the ghosts; the contact histories of its bodies with the ghosts, which
    /// the adoption dropped with the other ranks' bodies, are put back from the state read.
    fn restart(&mut self, time_name: &str) -> Result<(), EngineError> {
        let dir = self.dem.case().join(time_name).join(super::dem::RESTART_DIR);
        // The signature of the state names the injection: the idle injector is the case's.
        let (run, _) = self.dem.run_and_fluid_mut();
        if let Some(inj) = self.idle_injection.take() {
            run.world.injection = Some(inj);
        }
        let read = self.dem.restart(time_name);
        let rank = self.comm.rank as u32;
        let (run, fluid) = self.dem.run_and_fluid_mut();
        if self.injector_rank.is_some_and(|r| r != rank) {
            self.idle_injection = run.world.injection.take();
        }
        read?;
        if !dir.is_dir() {
            return Ok(());
        }
        let w = &mut run.world;
        totals::keep_share(&mut w.stats, &mut w.erosion, rank as usize, self.injector_rank.map(|r| r as usize));
        // What the adoption drops: the histories and the outflow centres, by id.
        let all = vec![true; w.bodies.len()];
        let histories = crate::dem::partition::histories_by_id(w, &all);
        let (from, pending) = run.pipeline.outflow_schedule();
        let centres: std::collections::HashMap<u64, Vec3> = if from.len() == w.bodies.len() { w.bodies.ids.iter().copied().zip(from.iter().copied()).collect() } else { Default::default() };
        let due = run.pipeline.locate_due();
        self.partition.adopt(&mut run.world, &mut run.pipeline);
        let owned = run.world.owned_bodies() as u64;
        let mut hook = Hook {
            comm: &mut self.comm,
            partition: &mut self.partition,
            totals: &mut self.totals,
            owned,
            rank_counts: &mut self.rank_counts,
            pending: &mut self.pending,
            schedule: &mut self.schedule,
        };
        // No weights held after a restart: the first step makes them (`CoupledDem::prime_weights`).
        hook.exchange(run, fluid, Some(due), None)?;
        self.schedule.restore(centres, pending);
        let w = &mut run.world;
        let ids = &w.bodies.ids;
        let index_of = |id: u64| ids.binary_search(&id).ok();
        let marked: Vec<bool> = (0..ids.len()).map(|i| !w.is_ghost(i)).collect();
        let (mut pairs, mut walls) = (Vec::new(), Vec::new());
        for (i, &id) in ids.iter().enumerate().filter(|&(i, _)| marked[i]) {
            let Some((p, wl)) = histories.get(&id) else { continue };
            for h in p {
                // Each pair once: from its lower id's record when that body is here and owned,
                // else from the other's.
                let (Some(a), Some(b)) = (index_of(h.id_lo), index_of(h.id_hi)) else { continue };
                if h.id_lo == id || !marked[a] {
                    pairs.push((PairKey { body_i: a as u32, body_j: b as u32, sphere_i: h.sphere_lo, sphere_j: h.sphere_hi }, h.displacement));
                }
            }
            walls.extend(wl.iter().map(|h| (WallKey { body: i as u32, sphere: h.sphere, feature: h.feature }, h.memory)));
        }
        pairs.sort_by(|x, y| x.0.cmp(&y.0));
        pairs.dedup_by(|x, y| x.0 == y.0);
        walls.sort_by(|x, y| x.0.cmp(&y.0));
        w.contacts.replace_histories_of(&marked, pairs, walls);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Barrier, Mutex};

    /// An in-process all-to-all of threads (`mail[from][to]`); `cut` shortens rank 1's
    /// buffers by that many bytes.
    struct Hub {
        barrier: Barrier,
        mail: Mutex<Vec<Vec<Vec<u8>>>>,
    }
    struct Rank(Arc<Hub>, usize, usize);
    impl Exchange for Rank {
        fn all_to_all(&mut self, send: &[&[u8]]) -> Result<Vec<Vec<u8>>, String> {
            let cut = if self.1 == 1 { self.2 } else { 0 };
            self.0.mail.lock().unwrap()[self.1] = send.iter().map(|b| b[..b.len() - cut].to_vec()).collect();
            self.0.barrier.wait();
            let recv = (0..send.len()).map(|r| self.0.mail.lock().unwrap()[r][self.1].clone()).collect();
            self.0.barrier.wait();
            Ok(recv)
        }
    }

    fn two_ranks(cut: usize) -> Vec<Result<RankSums, EngineError>> {
        let hub = Arc::new(Hub { barrier: Barrier::new(2), mail: Mutex::new(vec![Vec::new(); 2]) });
        std::thread::scope(|s| {
            let hs: Vec<_> = (0..2)
                .map(|rank| {
                    let hub = hub.clone();
                    s.spawn(move || {
                        let mut comm = Comm::new(rank, 2, Box::new(Rank(hub, rank, cut)));
                        let messages: Vec<String> = if rank == 1 { vec!["t = 1e-3 s: particle 7 lost".into(), "é".into()] } else { Vec::new() };
                        sum_over_ranks(&mut comm, [1.0 + rank as f64; 8], 10 + rank as u64, 3 + rank as u64, &messages)
                    })
                })
                .collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        })
    }

    /// Every rank gets the totals summed, the counts by rank and rank 1's messages with their
    /// rank; a buffer cut short is an error naming the sender.
    #[test]
    fn the_balance_all_gather_carries_the_counts_and_the_messages() {
        for r in two_ranks(0) {
            let RankSums { totals, counts, migrations, messages } = r.unwrap();
            assert_eq!(totals, [3.0; 8]);
            assert_eq!(counts, vec![10, 11]);
            assert_eq!(migrations, 7, "3 + 4 received");
            assert_eq!(messages, vec![(1, "t = 1e-3 s: particle 7 lost".to_string()), (1, "é".to_string())]);
        }
        for cut in [1, 20] {
            for r in two_ranks(cut) {
                let e = r.unwrap_err().to_string();
                assert!(e.contains("rank 1 sent") && e.contains("cut short"), "{e}");
            }
        }
    }
}
