//! The fluid halo of the decomposed mode (`parallel { fluid halo; }`, the default with
//! `particles decomposed;`; docs/parallel.md, "The fluid halo"): each rank receives, each fluid
//! step, only the fields of the cells its owned bodies can sample or deposit into, besides its
//! own cells, in place of every cell's fields (`parallel::Gathered::gather`).
//!
//! **The rule.** With cell bounding spheres (centre C_c, farthest point ρ_c, as
//! `dem::partition`'s reach), cells c and d are within `r` of each other when
//! `|C_c - C_d| <= ρ_c + ρ_d + r`. Rank A's halo is
//! - every cell within `deposit = skin/2 + b_max` of one of A's cells (b_max the largest body
//!   bounding radius), and
//! - every cell sharing a point with a cell within `sample = skin/2` of one of A's cells (the
//!   sampling stencil: least-squares face neighbours and the limiter's point neighbours).
//!
//! **Proof that it suffices.** The fields are read in two places (docs/sampling.md,
//! docs/void-fraction.md): the fluid force of an owned body samples, in the cell d holding its
//! centre, d's value, gradient (from d's face neighbours) and limiter bounds (over the cells
//! sharing a point with d); the deposit's u_w reads the velocity of every cell a sub-sphere's
//! divided-scheme point falls in. Ghosts do neither (`FoamFluid::set_ghosts`). Let i be owned by
//! A during a sub-step. It became A's at the exchange before that sub-step (or at
//! `Partition::adopt`), which located its centre x in one of A's cells c, and checked that the
//! sub-step's half-kick and drift move it by at most skin/2 (`Partition::pack`). Its force is
//! evaluated, and its deposit made, at the drifted centre x' (`|x' - x| <= skin/2`), so x' is
//! in a cell d with `|C_d - C_c| <= |C_d - x'| + |x' - x| + |x - C_c| <= ρ_d + skin/2 + ρ_c`:
//! d is within `sample` of c, and d's stencil is in the halo. Every divided point lies within
//! its sphere, inside the body's bounding sphere: `|p - x'| <= b_i <= b_max`, so its cell e
//! has `|C_e - C_c| <= ρ_e + b_max + skin/2 + ρ_c`: within `deposit` of c, in the halo. A body
//! that migrates to B at an exchange is located in one of B's cells there, so the same
//! argument holds with B for the next sub-step: every rank's halo is built around its own
//! cells, not around its bodies, and is fixed for the run (computed once from the mesh).
//! A body in no cell samples and deposits nothing. Rank 0's halo also holds the inlet patch's
//! cells, whose velocities its write times read (`CoupledDem::inlet_cells`), and the injecting
//! rank's holds every cell meeting the injector's deferral box with the cells of its stencil,
//! so that `injection { velocity fluid; }` samples held fields wherever it places a body
//! (inside that box, `Injector::deferral_box`); a sample outside what a rank holds is `None`
//! from `FoamFluid::velocity_at`, never a stale value.
//!
//! The proof rests on the drift check; the code does not rely on it: a body sampled in a cell
//! whose stencil is not all held, or depositing into a cell not held, is an error naming the
//! particle and the cell (`dem::FluidCells`), never a sample of stale values.
//!
//! **The exchange.** Every rank computes every rank's halo (the same arithmetic on the same
//! mesh and decomposition), so rank r sends rank k, each fluid step, the fields of its cells in
//! k's halo in its own cell order (`send[k]`), and rank k knows which undecomposed cells they
//! are (`recv[r]`) without an index on the wire.

use std::collections::HashMap;

use crate::coupled::parallel::Decomposition;
use crate::coupling::sampling::SamplingStencil;
use crate::dem::partition::cell_bounding_radii as bounding_radii;
use crate::dem::FluidCells;
use crate::math::Vec3;
use crate::mesh::Mesh;

/// The distances of the rule (module doc), in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HaloReach {
    /// How far from a rank's cells a body's centre can be when it is sampled: skin/2.
    pub sample: f64,
    /// How far from a rank's cells a deposit point can be: skin/2 + b_max.
    pub deposit: f64,
    /// Whether the sampling stencil's layer (the cells sharing a point with a sampled cell)
    /// is added; `false` only to test that the checks catch a halo too thin.
    pub stencil_layer: bool,
}

impl HaloReach {
    /// The rule's distances for neighbour-list skin `skin` and largest body bounding radius
    /// `max_bounding_radius` (m).
    pub fn new(skin: f64, max_bounding_radius: f64) -> Self {
        Self { sample: 0.5 * skin, deposit: 0.5 * skin + max_bounding_radius, stencil_layer: true }
    }
}

/// One rank's plan of the halo exchange (module doc).
#[derive(Debug, Clone)]
pub struct HaloPlan {
    /// `send[k]`: this rank's cells (its own numbering, ascending) in rank k's halo; empty for
    /// this rank.
    pub send: Vec<Vec<u32>>,
    /// `recv[k]`: the undecomposed cells of rank k in this rank's halo, in rank k's order; empty
    /// for this rank.
    pub recv: Vec<Vec<u32>>,
    /// Per rank: its own cells and the cells it receives.
    pub sizes: Vec<(usize, usize)>,
    /// What this rank holds, for the checks of the fluid hook.
    pub cells: FluidCells,
}

/// Ranks as bit sets, `words` u64 per cell.
struct RankSets {
    words: usize,
    bits: Vec<u64>,
}

impl RankSets {
    fn new(n_cells: usize, n_ranks: usize) -> Self {
        let words = n_ranks.div_ceil(64);
        Self { words, bits: vec![0; n_cells * words] }
    }

    fn set(&mut self, c: usize, r: usize) {
        self.bits[c * self.words + r / 64] |= 1 << (r % 64);
    }

    fn has(&self, c: usize, r: usize) -> bool {
        self.bits[c * self.words + r / 64] >> (r % 64) & 1 == 1
    }

    fn union_into(&mut self, c: usize, other: &RankSets, d: usize) {
        for w in 0..self.words {
            self.bits[c * self.words + w] |= other.bits[d * other.words + w];
        }
    }
}


/// The cells whose bounding spheres meet the box [lo, hi] (m): where the injector can place
/// a body (`Injector::deferral_box`).
pub fn cells_meeting_box(mesh: &Mesh, lo: Vec3, hi: Vec3) -> Vec<u32> {
    let centres = mesh.cell_centres();
    bounding_radii(mesh)
        .iter()
        .enumerate()
        .filter(|&(c, &r)| (lo - centres[c]).sup(&(centres[c] - hi)).sup(&Vec3::zeros()).norm() <= r)
        .map(|(c, _)| c as u32)
        .collect()
}

impl HaloPlan {
    /// The plan of rank `rank` on `mesh` (undecomposed) with its sampling `stencil`, cells
    /// owned by `cell_rank` and listed per rank by `decomposition`; rank 0's halo also holds
    /// the cells `rank0_cells` (what its write times read: the inlet's cells), and rank
    /// `sampled.0`'s the cells `sampled.1` with their stencils (the injecting rank's injection
    /// cells, [`cells_meeting_box`]), so that it can sample there.
    pub fn new(mesh: &Mesh, stencil: &SamplingStencil, decomposition: &Decomposition, cell_rank: &[u32], rank: usize, reach: HaloReach, rank0_cells: &[u32], sampled: Option<(usize, &[u32])>) -> Self {
        let n = mesh.n_cells();
        let n_ranks = decomposition.n_ranks();
        let centres = mesh.cell_centres();
        let radius = bounding_radii(mesh);
        let (sample, deposit) = (reach.sample * (1.0 + 1e-9), reach.deposit.max(reach.sample) * (1.0 + 1e-9));
        // Per cell, the ranks owning a cell within `sample` of it, and within `deposit`, on a
        // hashed grid of the centres (as `Partition::new`).
        let rmax = radius.iter().cloned().fold(0.0, f64::max);
        let h = (2.0 * rmax + deposit).max(f64::MIN_POSITIVE);
        let bin = |x: &Vec3| ((x.x / h).floor() as i64, (x.y / h).floor() as i64, (x.z / h).floor() as i64);
        let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
        for (c, x) in centres.iter().enumerate() {
            grid.entry(bin(x)).or_default().push(c as u32);
        }
        let (mut near_sample, mut near_deposit) = (RankSets::new(n, n_ranks), RankSets::new(n, n_ranks));
        for c in 0..n {
            let (bx, by, bz) = bin(&centres[c]);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(cells) = grid.get(&(bx + dx, by + dy, bz + dz)) else { continue };
                        for &d in cells {
                            let d = d as usize;
                            let r = cell_rank[d] as usize;
                            let gap = (centres[c] - centres[d]).norm() - radius[c] - radius[d];
                            if gap <= deposit {
                                near_deposit.set(c, r);
                            }
                            if gap <= sample {
                                near_sample.set(c, r);
                            }
                        }
                    }
                }
            }
        }
        // Cell e is in rank k's halo when k owns a cell within `deposit` of e, or within
        // `sample` of a cell d sharing a point with e (the relation is symmetric).
        let mut halo = near_deposit;
        for e in 0..n {
            if reach.stencil_layer {
                for d in stencil.limiter_cells(e) {
                    halo.union_into(e, &near_sample, d as usize);
                }
            } else {
                halo.union_into(e, &near_sample, e);
            }
        }
        for &e in rank0_cells {
            halo.set(e as usize, 0);
        }
        if let Some((r, cells)) = sampled {
            for &e in cells {
                halo.set(e as usize, r);
                for d in stencil.limiter_cells(e as usize) {
                    halo.set(d as usize, r);
                }
            }
        }
        let mut send = vec![Vec::new(); n_ranks];
        let mut recv = vec![Vec::new(); n_ranks];
        let mut sizes = vec![(0, 0); n_ranks];
        let mut held = vec![false; n];
        for (k, cells) in decomposition.cells.iter().enumerate() {
            for (i, &e) in cells.iter().enumerate() {
                let e = e as usize;
                for (r, size) in sizes.iter_mut().enumerate() {
                    if r == k {
                        size.0 += 1;
                    } else if halo.has(e, r) {
                        size.1 += 1;
                        if k == rank {
                            send[r].push(i as u32);
                        }
                        if r == rank {
                            recv[k].push(e as u32);
                        }
                    }
                }
                held[e] = k == rank || halo.has(e, rank);
            }
        }
        let sampleable = (0..n).map(|d| held[d] && stencil.limiter_cells(d).iter().all(|&c| held[c as usize])).collect();
        Self { send, recv, sizes, cells: FluidCells { rank, held, sampleable } }
    }

    /// Bytes of fluid fields this rank receives per fluid step from the others (`per_cell`
    /// doubles per cell and `header` doubles per message).
    pub fn received_bytes(&self, rank: usize, per_cell: usize, header: usize) -> usize {
        8 * (per_cell * self.sizes[rank].1 + header * (self.sizes.len() - 1))
    }
}
