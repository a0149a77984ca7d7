//! The coupled engine of one rank of a parallel run (`mpirun -np N demPimpleFoam -parallel`,
//! docs/parallel.md).
//!
//! `decomposePar` splits the fluid's mesh into `processor<k>/`; each rank's fluid hands over its
//! own cells' fields. This slice **replicates the particles**: every rank builds the same engine
//! on the undecomposed case (`<case>/constant/polyMesh`, one folder above the processor
//! directory), the ranks all-gather their fluid fields into the undecomposed cell numbering
//! (each rank's `constant/polyMesh/cellProcAddressing` maps its cells to it), every rank
//! advances the same particles on the same fields, and each returns its own cells' alpha_f,
//! K_sl and S_exp. The particles therefore follow exactly the serial engine on the gathered
//! fields; the fluid runs decomposed. With `parallel { particles decomposed; }` in
//! demProperties, [`engine_for_rank`] builds `coupled::decomposed::DecomposedEngine` instead,
//! which divides the particles by subdomain (ownership, migration, ghosts; docs/parallel.md)
//! through the same exchange; both share [`Comm`] and the fluid all-gather [`Gathered`].
//!
//! - Rank 0 writes every output and the log lines (time folders of the undecomposed case, `postProcessing/`);
//!   the others write nothing. The restart state is the undecomposed case's
//!   `<time>/uniform/erodem/`, which every rank reads: a run restarts exactly, with any N.
//! - At each write time the ranks compare a checksum of their particle state
//!   ([`CoupledEngine::state_checksum`]); a difference is an error naming the ranks (a bug, or
//!   a platform that is not deterministic), not a silently wrong answer.
//! - The exchanges go through the caller's collective all-to-all ([`Exchange`]); the time
//!   spent in it (waiting on the other ranks included) is [`CoupledEngine::comm_seconds`].

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::engine::{select_engine, CoupledEngine, CouplingFields, EngineError, FluidState};

/// The caller's collective all-to-all of byte buffers: `send[k]` goes to rank `k`; the result's
/// entry `r` is what rank `r` sent to this rank. Every rank calls it at the same point.
pub trait Exchange: Send {
    fn all_to_all(&mut self, send: &[&[u8]]) -> Result<Vec<Vec<u8>>, String>;
}

/// The decomposition as the particle side needs it: for every rank, the undecomposed cell of
/// each of its cells (`processor<k>/constant/polyMesh/cellProcAddressing`).
#[derive(Debug, Clone)]
pub struct Decomposition {
    /// Cells of the undecomposed mesh.
    pub n_cells: usize,
    /// `cells[k][i]`: the undecomposed cell of rank k's cell i.
    pub cells: Vec<Vec<u32>>,
}

impl Decomposition {
    /// Reads `case/processor<k>/constant/polyMesh/cellProcAddressing` for k < `n_ranks`, and
    /// checks that they cover the `n_cells` cells of the undecomposed mesh once each and that
    /// the case has exactly `n_ranks` processor folders.
    pub fn read(case: &Path, n_ranks: usize, n_cells: usize) -> Result<Self, EngineError> {
        let config = |m: String| EngineError::Config(m);
        let extra = case.join(format!("processor{n_ranks}"));
        if extra.is_dir() {
            return Err(config(format!(
                "{}: the case is decomposed into more subdomains than the {n_ranks} rank(s) of this run; run with mpirun -np equal to numberOfSubdomains (system/decomposeParDict), or decomposePar -force again",
                extra.display()
            )));
        }
        let mut cells = Vec::with_capacity(n_ranks);
        let mut seen = vec![false; n_cells];
        for k in 0..n_ranks {
            let path = case.join(format!("processor{k}")).join("constant/polyMesh/cellProcAddressing");
            if !path.is_file() && !path.with_extension("gz").is_file() {
                return Err(config(format!("{}: not found; decompose the case with decomposePar for {n_ranks} subdomains", path.display())));
            }
            let list = crate::foam::read_labels(&path).map_err(|e| config(e.to_string()))?;
            for (i, &c) in list.iter().enumerate() {
                let Some(slot) = seen.get_mut(c as usize) else {
                    return Err(config(format!(
                        "{}: entry {i} is cell {c}, but the undecomposed mesh ({}) has {n_cells} cells: the processor folders belong to another mesh; decomposePar -force",
                        path.display(),
                        case.join("constant/polyMesh").display()
                    )));
                };
                if std::mem::replace(slot, true) {
                    return Err(config(format!("{}: cell {c} (entry {i}) is also in another subdomain", path.display())));
                }
            }
            cells.push(list);
        }
        if let Some(missing) = seen.iter().position(|&s| !s) {
            return Err(config(format!(
                "{}: cell {missing} of the undecomposed mesh is in no subdomain of processor0..processor{}: the processor folders belong to another mesh; decomposePar -force",
                case.display(),
                n_ranks - 1
            )));
        }
        Ok(Self { n_cells, cells })
    }

    /// Ranks of the decomposition.
    pub fn n_ranks(&self) -> usize {
        self.cells.len()
    }

    /// Copies the coupling fields of rank `rank`'s cells out of `global` (undecomposed
    /// numbering) into `out` (the rank's numbering).
    pub fn scatter(&self, rank: usize, global: &CouplingFields, out: &mut CouplingFields) {
        for (i, &c) in self.cells[rank].iter().enumerate() {
            let c = c as usize;
            out.alpha[i] = global.alpha[c];
            out.ksl[i] = global.ksl[c];
            out.sexp[3 * i..3 * i + 3].copy_from_slice(&global.sexp[3 * c..3 * c + 3]);
        }
    }
}

/// Doubles per cell in the gathered fluid state: U (3), p, grad p (3), curl U (3), DU/Dt (3),
/// alpha.
pub(super) const PER_CELL: usize = 14;
/// Doubles of the header of a rank's fluid message: time, dt, rho, nu.
pub(super) const HEADER: usize = 4;

/// One rank's side of the collective exchanges: the caller's all-to-all, timed.
pub(super) struct Comm {
    pub(super) rank: usize,
    pub(super) n_ranks: usize,
    exchange: Box<dyn Exchange>,
    /// Seconds inside the exchange since the last reset.
    pub(super) seconds: f64,
}

impl Comm {
    pub(super) fn new(rank: usize, n_ranks: usize, exchange: Box<dyn Exchange>) -> Self {
        Self { rank, n_ranks, exchange, seconds: 0.0 }
    }

    pub(super) fn all_to_all(&mut self, send: &[Vec<u8>]) -> Result<Vec<Vec<u8>>, EngineError> {
        let send: Vec<&[u8]> = send.iter().map(Vec::as_slice).collect();
        self.exchange_slices(&send)
    }

    fn exchange_slices(&mut self, send: &[&[u8]]) -> Result<Vec<Vec<u8>>, EngineError> {
        let start = Instant::now();
        let recv = self.exchange.all_to_all(send).map_err(|e| EngineError::Particle(format!("rank {}: the exchange between ranks failed: {e}", self.rank)));
        self.seconds += start.elapsed().as_secs_f64();
        let recv = recv?;
        if recv.len() != self.n_ranks {
            return Err(EngineError::Particle(format!("rank {}: the exchange returned {} buffers for {} ranks", self.rank, recv.len(), self.n_ranks)));
        }
        Ok(recv)
    }

    /// The same message to every rank, and what each sent.
    /// The same buffer goes to every rank without a copy per rank.
    pub(super) fn all_gather(&mut self, message: Vec<u8>) -> Result<Vec<Vec<u8>>, EngineError> {
        let send = vec![message.as_slice(); self.n_ranks];
        self.exchange_slices(&send)
    }
}

/// The all-gathered fluid fields in the undecomposed numbering, reused every step.
pub(super) struct Gathered {
    u: Vec<f64>,
    p: Vec<f64>,
    grad_p: Vec<f64>,
    curl_u: Vec<f64>,
    dudt: Vec<f64>,
    alpha: Vec<f64>,
}

impl Gathered {
    pub(super) fn new(n_cells: usize) -> Self {
        Self { u: vec![0.0; 3 * n_cells], p: vec![0.0; n_cells], grad_p: vec![0.0; 3 * n_cells], curl_u: vec![0.0; 3 * n_cells], dudt: vec![0.0; 3 * n_cells], alpha: vec![1.0; n_cells] }
    }

    /// All-gathers every rank's `fluid` (one collective) and returns the whole fluid state;
    /// an error when the ranks' headers (time, dt, rho, nu) differ.
    pub(super) fn gather<'a>(&'a mut self, comm: &mut Comm, decomposition: &Decomposition, fluid: &FluidState<'_>) -> Result<FluidState<'a>, EngineError> {
        let recv = comm.all_gather(pack(fluid, None))?;
        for (r, bytes) in recv.iter().enumerate() {
            let header = self.unpack(comm.rank, &decomposition.cells[r], r, bytes)?;
            same_step(comm.rank, r, &header, fluid)?;
        }
        Ok(self.state(decomposition.n_cells, fluid))
    }

    /// The halo exchange of the decomposed mode (`decomposed::halo`, one collective): sends
    /// rank k the fields of this rank's cells `send[k]` (its own numbering), receives rank k's
    /// cells `recv[k]` (undecomposed numbering, in rank k's order) and keeps its own; the other
    /// cells keep what they held (the fluid hook never samples them: `dem::FluidCells`). An
    /// error when the ranks' headers differ or a message's length is not its cells'.
    pub(super) fn exchange_halo<'a>(&'a mut self, comm: &mut Comm, decomposition: &Decomposition, send: &[Vec<u32>], recv: &[Vec<u32>], fluid: &FluidState<'_>) -> Result<FluidState<'a>, EngineError> {
        let me = comm.rank;
        let out: Vec<Vec<u8>> = (0..comm.n_ranks).map(|k| if k == me { pack(fluid, None) } else { pack(fluid, Some(&send[k])) }).collect();
        let got = comm.all_to_all(&out)?;
        for (r, bytes) in got.iter().enumerate() {
            let cells = if r == me { &decomposition.cells[me] } else { &recv[r] };
            let header = self.unpack(me, cells, r, bytes)?;
            same_step(me, r, &header, fluid)?;
        }
        Ok(self.state(decomposition.n_cells, fluid))
    }

    fn state<'a>(&'a self, n_cells: usize, fluid: &FluidState<'_>) -> FluidState<'a> {
        FluidState {
            time: fluid.time,
            dt: fluid.dt,
            n_cells,
            u: &self.u,
            p: &self.p,
            grad_p: &self.grad_p,
            curl_u: &self.curl_u,
            dudt: &self.dudt,
            alpha: &self.alpha,
            rho: fluid.rho,
            nu: fluid.nu,
        }
    }

    /// Unpacks rank `r`'s message (its cells `cells`) into the gathered fields; returns its
    /// header.
    fn unpack(&mut self, me: usize, cells: &[u32], r: usize, bytes: &[u8]) -> Result<[f64; HEADER], EngineError> {
        let expected = 8 * (HEADER + PER_CELL * cells.len());
        if bytes.len() != expected {
            return Err(EngineError::Particle(format!(
                "rank {me}: the fluid fields of rank {r} are {} bytes, expected {expected} ({} cells of processor{r}/constant/polyMesh/cellProcAddressing, or of its part of this rank's halo): the ranks disagree about the decomposition or the halo",
                bytes.len(),
                cells.len()
            )));
        }
        let mut values = bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("chunks of 8")));
        let mut next = || values.next().expect("length checked");
        let header = [next(), next(), next(), next()];
        for &c in cells {
            let c = c as usize;
            for k in 0..3 {
                self.u[3 * c + k] = next();
            }
            self.p[c] = next();
            for k in 0..3 {
                self.grad_p[3 * c + k] = next();
            }
            for k in 0..3 {
                self.curl_u[3 * c + k] = next();
            }
            for k in 0..3 {
                self.dudt[3 * c + k] = next();
            }
            self.alpha[c] = next();
        }
        Ok(header)
    }
}

/// An error unless rank `r`'s header (time, dt, rho, nu) is this rank's `fluid`'s, bit for bit.
fn same_step(me: usize, r: usize, header: &[f64; HEADER], fluid: &FluidState<'_>) -> Result<(), EngineError> {
    let mine = [fluid.time, fluid.dt, fluid.rho, fluid.nu];
    if header.iter().zip(&mine).any(|(a, b)| a.to_bits() != b.to_bits()) {
        return Err(EngineError::Particle(format!(
            "rank {me}: rank {r} steps from t = {:e} s by {:e} s with rho {}, nu {}, this rank from t = {:e} s by {:e} s with rho {}, nu {}: the ranks are out of step",
            header[0], header[1], header[2], header[3], mine[0], mine[1], mine[2], mine[3]
        )));
    }
    Ok(())
}

/// Packs this rank's fluid state (header, then [`PER_CELL`] doubles per cell) of every cell,
/// or of the cells `cells` (this rank's numbering) in their order.
fn pack(fluid: &FluidState<'_>, cells: Option<&[u32]>) -> Vec<u8> {
    let n = cells.map_or(fluid.n_cells, <[u32]>::len);
    let mut bytes = Vec::with_capacity(8 * (HEADER + PER_CELL * n));
    let mut put = |v: f64| bytes.extend_from_slice(&v.to_le_bytes());
    for v in [fluid.time, fluid.dt, fluid.rho, fluid.nu] {
        put(v);
    }
    for k in 0..n {
        let i = cells.map_or(k, |c| c[k] as usize);
        for &v in &fluid.u[3 * i..3 * i + 3] {
            put(v);
        }
        put(fluid.p[i]);
        for field in [fluid.grad_p, fluid.curl_u, fluid.dudt] {
            for &v in &field[3 * i..3 * i + 3] {
                put(v);
            }
        }
        put(fluid.alpha[i]);
    }
    bytes
}

/// The engine of one rank (module doc): the serial engine on the undecomposed case, fed with
/// the all-gathered fluid fields.
pub struct ReplicatedEngine {
    inner: Box<dyn CoupledEngine>,
    decomposition: Decomposition,
    comm: Comm,
    gathered: Gathered,
    /// The inner engine's output, undecomposed numbering.
    global_out: CouplingFields,
}

impl ReplicatedEngine {
    /// Builds rank `rank`'s engine for the processor directory `processor_dir` of a case
    /// decomposed into `n_ranks` subdomains (module doc).
    pub fn new(processor_dir: &Path, rank: usize, n_ranks: usize, exchange: Box<dyn Exchange>) -> Result<Self, EngineError> {
        if n_ranks == 0 || rank >= n_ranks {
            return Err(EngineError::Config(format!("rank {rank} of {n_ranks} ranks: need rank < n_ranks")));
        }
        let case = undecomposed_case(processor_dir, rank)?;
        let decomposition = Decomposition::read(&case, n_ranks, super::case::cell_count(&case)?)?;
        let mut inner = select_engine(&case)?;
        inner.set_quiet(rank != 0);
        if rank == 0 {
            crate::output::log_line(format_args!("erodem: particles replicated on {n_ranks} ranks (docs/parallel.md): every rank advances all particles on the gathered fluid fields"));
        }
        let n_cells = inner.n_cells();
        Ok(Self { inner, decomposition, comm: Comm::new(rank, n_ranks, exchange), gathered: Gathered::new(n_cells), global_out: CouplingFields::new(n_cells) })
    }

    /// The serial engine every rank runs.
    pub fn inner(&self) -> &dyn CoupledEngine {
        self.inner.as_ref()
    }
}

/// The engine of rank `rank` of `n_ranks` for `processor_dir`: [`ReplicatedEngine`], or with
/// `engine dem;` and `parallel { particles decomposed; }` in the undecomposed case's
/// `constant/demProperties`, [`super::decomposed::DecomposedEngine`].
pub fn engine_for_rank(processor_dir: &Path, rank: usize, n_ranks: usize, exchange: Box<dyn Exchange>) -> Result<Box<dyn CoupledEngine>, EngineError> {
    if n_ranks == 0 || rank >= n_ranks {
        return Err(EngineError::Config(format!("rank {rank} of {n_ranks} ranks: need rank < n_ranks")));
    }
    let case = undecomposed_case(processor_dir, rank)?;
    if super::case::engine_name(&case, super::engine::ENGINE_NAMES)? == "dem" {
        let config = crate::dem::DemConfig::read(&case).map_err(|e| EngineError::Config(e.to_string()))?;
        if config.parallel_particles == crate::dem::ParallelParticles::Decomposed {
            return Ok(Box::new(super::decomposed::DecomposedEngine::new(processor_dir, rank, n_ranks, exchange)?));
        }
    }
    Ok(Box::new(ReplicatedEngine::new(processor_dir, rank, n_ranks, exchange)?))
}

/// `<case>` of `<case>/processor<rank>`, checked: the folder's name must be the rank's processor
/// folder and the case above it must have its undecomposed mesh.
pub(super) fn undecomposed_case(processor_dir: &Path, rank: usize) -> Result<PathBuf, EngineError> {
    let want = format!("processor{rank}");
    let name = processor_dir.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name != want {
        return Err(EngineError::Config(format!(
            "{}: a parallel run's engine takes its rank's processor directory, here `{want}`",
            processor_dir.display()
        )));
    }
    let case = processor_dir.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
    let mesh = case.join("constant/polyMesh");
    if !mesh.join("owner").is_file() && !mesh.join("owner.gz").is_file() {
        return Err(EngineError::Config(format!(
            "{}: no undecomposed mesh; the particles of a parallel run work on the whole mesh: keep constant/polyMesh of the case when decomposing",
            mesh.display()
        )));
    }
    Ok(case)
}

impl CoupledEngine for ReplicatedEngine {
    fn n_cells(&self) -> usize {
        self.decomposition.cells[self.comm.rank].len()
    }

    fn n_particles(&self) -> usize {
        self.inner.n_particles()
    }

    fn time(&self) -> f64 {
        self.inner.time()
    }

    fn alpha_pressure(&self) -> bool {
        self.inner.alpha_pressure()
    }

    fn comm_seconds(&self) -> f64 {
        self.comm.seconds
    }

    fn ranks(&self) -> (usize, usize) {
        (self.comm.rank, self.comm.n_ranks)
    }

    fn state_checksum(&self) -> u64 {
        self.inner.state_checksum()
    }

    fn step(&mut self, fluid: &FluidState<'_>, out: &mut CouplingFields) -> Result<(), EngineError> {
        self.comm.seconds = 0.0;
        let global = self.gathered.gather(&mut self.comm, &self.decomposition, fluid)?;
        self.inner.step(&global, &mut self.global_out)?;
        self.decomposition.scatter(self.comm.rank, &self.global_out, out);
        Ok(())
    }

    fn write(&mut self, time_name: &str) -> Result<(), EngineError> {
        self.comm.seconds = 0.0;
        let mine = self.inner.state_checksum();
        let recv = self.comm.all_gather(mine.to_le_bytes().to_vec())?;
        let rank = self.comm.rank;
        for (r, bytes) in recv.iter().enumerate() {
            let theirs = <[u8; 8]>::try_from(bytes.as_slice()).map(u64::from_le_bytes).map_err(|_| {
                EngineError::Particle(format!("rank {rank}: rank {r} sent a state checksum of {} bytes, expected 8", bytes.len()))
            })?;
            if theirs != mine {
                return Err(EngineError::Particle(format!(
                    "rank {rank}: at write time {time_name} the particle state of rank {r} (checksum {theirs:016x}) differs from this rank's ({mine:016x}): the replicated engines diverged (docs/parallel.md)"
                )));
            }
        }
        if rank == 0 {
            self.inner.write(time_name)?;
        }
        Ok(())
    }

    fn restart(&mut self, time_name: &str) -> Result<(), EngineError> {
        self.inner.restart(time_name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_processor_folder_must_be_the_ranks() {
        let e = undecomposed_case(Path::new("/tmp/case/processor1"), 0).unwrap_err().to_string();
        assert!(e.contains("processor0"), "{e}");
    }
}
