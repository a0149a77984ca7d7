//! [`DeflatedPcg`]: OpenFOAM-style PCG with a deflated (two-level) preconditioner over a
//! piecewise-constant coarse space, the pressure solver `deflatedPCG` of coupling-lib
//! (`coupling-lib/src/deflatedPCG.{H,C}`), written to do what the C++ does operation by
//! operation so that a case's `solver deflatedPCG;` means the same in both fluids.
//!
//! The method is "A-DEF2" of Tang, Nabben, Vuik & Erlangga (2009), J. Sci. Comput. 39, 340-370
//! (deflation after Nicolaides 1987 and Saad et al. 2000): with `Z` the cell → aggregate basis
//! (1 where the cell belongs to the aggregate), `E = Zᵀ A Z`, `Q = Z E⁻¹ Zᵀ` and `M⁻¹` DIC,
//! - start: `x₀ = x + Q (b − A x)` (then `Zᵀ r₀ = 0`);
//! - preconditioner: `z = M⁻¹ r + Q (r − A M⁻¹ r)`;
//! - PCG's own recurrences otherwise; `r` stays the true residual `b − A x`, so the normalised
//!   residual, `tolerance` and `relTol` are PCG's (the normalisation from the incoming `x`).
//!
//! The projected variant (`p −= Q A z`, "DEF1/DEF2") iterates on a singular operator and diverged
//! at round-off on the coarse elbow in the C++ (deflatedPCG.C); A-DEF2 is non-singular.
//!
//! Why: the elbow's pressure lives on a pipe 35 diameters long with one fixed-value boundary
//! (the outlet), so its slowest error modes are smooth along the pipe; plain DIC-PCG needs
//! hundreds of iterations to resolve them, the coarse space removes them exactly.
//!
//! What is cached (built once per mesh and `coarseCells`, [`DeflatedPcg::new`]): the
//! aggregates, the coarse matrix's reverse Cuthill-McKee ordering and envelope, and where each
//! cell's diagonal and each face's coefficient land in it. Per solve: `E` assembled and
//! factorised as `L D Lᵀ` (no pivoting: `E` is definite when `A` is).
//!
//! Aggregation ([`Aggregates::pairwise`]): OpenFOAM takes the first level of GAMG's
//! `faceAreaPair` agglomeration with at most `coarseCells` cells. Here the same kind of
//! pairwise matching is repeated level by level: each unmatched cell, in cell order, pairs with
//! its unmatched neighbour of largest face weight; a cell with no unmatched neighbour joins the
//! aggregate of its strongest matched neighbour (as `pairGAMGAgglomeration`); coarse face weights
//! are the sums of the fine ones. The weights are the coefficients of the unit-diffusivity
//! Laplacian `|S_f| δ_f` ([`laplacian_weights`]; faceAreaPair uses `|S_f|`-based weights): they
//! depend only on the mesh, so the aggregates can be cached, where the pressure matrix's own
//! coefficients change every step. The aggregates differ from OpenFOAM's in detail (so the
//! iteration counts differ), not in kind. Every aggregate is connected: cells are only ever
//! merged with a neighbour, at every level.
//!
//! Deterministic for any number of threads: the coarse operations are serial, the fine ones
//! those of [`super::krylov::pcg`] (fixed-chunk reductions).

use super::fv::FvGeometry;
use super::krylov::{par_zip_apply, pcg_core, Preconditioner, SolveStats, SolverControls};
use super::ldu::{LduMatrix, LduTopology};

/// `coarseCells` when a `deflatedPCG` entry does not give it (as the C++).
pub const DEFAULT_COARSE_CELLS: usize = 2000;
/// Largest `coarseCells` accepted (as the C++: above this the dense-ish coarse solve costs more
/// than it saves).
pub const MAX_COARSE_CELLS: usize = 100_000;

/// What can go wrong building or running the deflated solver.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeflationError {
    /// `coarseCells` outside `1..=MAX_COARSE_CELLS`.
    #[error("deflatedPCG: coarseCells {0} is outside 1..100000")]
    CoarseCells(usize),
    /// The weights do not match the mesh.
    #[error("deflatedPCG: {found} face weights where the mesh has {expected} internal faces")]
    Weights {
        /// Weights given.
        found: usize,
        /// Internal faces of the mesh.
        expected: usize,
    },
    /// The pairwise agglomeration could not reduce the mesh to `coarseCells` aggregates.
    #[error("deflatedPCG: the pairwise agglomeration stopped at {aggregates} aggregates, above coarseCells {coarse_cells} (the mesh has that many cells with no neighbour to merge with): raise coarseCells or use PCG")]
    Stalled {
        /// Aggregates reached.
        aggregates: usize,
        /// Aggregates asked for.
        coarse_cells: usize,
    },
    /// A zero or non-finite pivot in `E = Zᵀ A Z`.
    #[error("deflatedPCG: the coarse matrix of {aggregates} aggregates is singular; the pressure matrix is not definite (use PCG)")]
    Singular {
        /// Size of the coarse matrix.
        aggregates: usize,
    },
}

/// The face weights the aggregation matches on: the coefficient `|S_f| δ_f` (m) of each
/// internal face in the unit-diffusivity Laplacian of `geo`.
pub fn laplacian_weights(geo: &FvGeometry) -> Vec<f64> {
    (0..geo.n_internal).map(|f| geo.mag_sf[f] * geo.delta_coeffs[f]).collect()
}

/// Cells grouped into connected aggregates (the columns of the deflation basis `Z`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Aggregates {
    /// Aggregate of every cell, `0..count`.
    pub of_cell: Vec<u32>,
    /// Number of aggregates.
    pub count: usize,
    /// Pairwise levels it took.
    pub levels: usize,
}

/// A weighted undirected graph as a list of edges `(i, j, w)`, `i < j`, sorted, unique.
type Edges = Vec<(u32, u32, f64)>;

impl Aggregates {
    /// Repeated pairwise matching of the cells of `topo` by strongest face weight (`weights`,
    /// one per internal face, see [`laplacian_weights`]) until at most `coarse_cells` aggregates
    /// remain (the module comment gives the rule). A mesh of at most `coarse_cells` cells keeps
    /// one aggregate per cell.
    pub fn pairwise(topo: &LduTopology, weights: &[f64], coarse_cells: usize) -> Result<Self, DeflationError> {
        if coarse_cells == 0 || coarse_cells > MAX_COARSE_CELLS {
            return Err(DeflationError::CoarseCells(coarse_cells));
        }
        if weights.len() != topo.n_faces() {
            return Err(DeflationError::Weights {
                found: weights.len(),
                expected: topo.n_faces(),
            });
        }
        let n = topo.n;
        let mut of_cell: Vec<u32> = (0..n as u32).collect();
        let mut count = n;
        let mut levels = 0;
        let mut edges: Edges = (0..topo.n_faces())
            .map(|f| {
                let (a, b) = (topo.owner[f], topo.neighbour[f]);
                (a.min(b), a.max(b), weights[f].abs())
            })
            .collect();
        edges = merge_edges(edges);
        while count > coarse_cells {
            let (map, n_coarse) = pair_level(count, &edges);
            if n_coarse == count {
                return Err(DeflationError::Stalled {
                    aggregates: count,
                    coarse_cells,
                });
            }
            for a in of_cell.iter_mut() {
                *a = map[*a as usize];
            }
            let coarse: Edges = edges
                .iter()
                .filter_map(|&(i, j, w)| {
                    let (a, b) = (map[i as usize], map[j as usize]);
                    (a != b).then(|| (a.min(b), a.max(b), w))
                })
                .collect();
            edges = merge_edges(coarse);
            count = n_coarse;
            levels += 1;
        }
        Ok(Self { of_cell, count, levels })
    }
}

/// Sorts edges by `(i, j)` (stable: equal keys keep their order, so the sums are deterministic)
/// and sums the weights of repeated ones.
fn merge_edges(mut e: Edges) -> Edges {
    e.sort_by_key(|&(i, j, _)| (i, j));
    let mut out: Edges = Vec::with_capacity(e.len());
    for (i, j, w) in e {
        match out.last_mut() {
            Some(last) if last.0 == i && last.1 == j => last.2 += w,
            _ => out.push((i, j, w)),
        }
    }
    out
}

/// Compressed adjacency of `n` nodes from an edge list: (offsets, neighbours, weights).
fn adjacency(n: usize, edges: &[(u32, u32, f64)]) -> (Vec<usize>, Vec<u32>, Vec<f64>) {
    let mut deg = vec![0usize; n + 1];
    for &(i, j, _) in edges {
        deg[i as usize + 1] += 1;
        deg[j as usize + 1] += 1;
    }
    for k in 0..n {
        deg[k + 1] += deg[k];
    }
    let mut fill = deg.clone();
    let (mut nb, mut wt) = (vec![0u32; 2 * edges.len()], vec![0.0; 2 * edges.len()]);
    for &(i, j, w) in edges {
        for (a, b) in [(i, j), (j, i)] {
            let k = &mut fill[a as usize];
            nb[*k] = b;
            wt[*k] = w;
            *k += 1;
        }
    }
    (deg, nb, wt)
}

/// One level of pairwise matching: node → coarse node, and the number of coarse nodes.
fn pair_level(n: usize, edges: &[(u32, u32, f64)]) -> (Vec<u32>, usize) {
    const FREE: u32 = u32::MAX;
    let (off, nb, wt) = adjacency(n, edges);
    let mut map = vec![FREE; n];
    let mut nc = 0u32;
    for i in 0..n {
        if map[i] != FREE {
            continue;
        }
        // The strongest unmatched neighbour, else the strongest matched one (first wins ties).
        let (mut free, mut taken) = (None::<(usize, f64)>, None::<(usize, f64)>);
        for k in off[i]..off[i + 1] {
            let (j, w) = (nb[k] as usize, wt[k]);
            let slot = if map[j] == FREE { &mut free } else { &mut taken };
            if slot.is_none_or(|(_, b)| w > b) {
                *slot = Some((j, w));
            }
        }
        match (free, taken) {
            (Some((j, _)), _) => {
                map[i] = nc;
                map[j] = nc;
                nc += 1;
            }
            (None, Some((j, _))) => map[i] = map[j],
            (None, None) => {
                map[i] = nc;
                nc += 1;
            }
        }
    }
    (map, nc as usize)
}

/// A symmetric matrix in envelope (profile) storage, rows renumbered by reverse Cuthill-McKee
/// so that the envelope of the pipe's nearly one-dimensional aggregate graph stays narrow,
/// factorised in place as `L D Lᵀ` (unit `L` below the diagonal, `D` on it; no fill outside
/// the envelope). A port of `CoarseMatrix` in deflatedPCG.C.
#[derive(Debug, Clone)]
struct Envelope {
    n: usize,
    /// Node → row.
    perm: Vec<usize>,
    /// Row → first column of its envelope.
    first: Vec<usize>,
    /// Row → offset of its first column in `a` (`n + 1` entries).
    start: Vec<usize>,
    a: Vec<f64>,
    scratch: Vec<f64>,
}

impl Envelope {
    /// The ordering and envelope of the graph of `n` nodes with edges `edges` (`i < j`, unique).
    fn new(n: usize, edges: &[(u32, u32, f64)]) -> Self {
        let (off, nb, _) = adjacency(n, edges);
        let adj = |i: usize| &nb[off[i]..off[i + 1]];
        let deg = |i: usize| off[i + 1] - off[i];
        let mut level = vec![usize::MAX; n];
        // The last node of a breadth-first search from s (deepest level, last reached).
        let mut bfs_last = |s: usize| {
            level.fill(usize::MAX);
            level[s] = 0;
            let mut q = vec![s];
            let mut h = 0;
            while h < q.len() {
                let v = q[h];
                h += 1;
                for &w in adj(v) {
                    if level[w as usize] == usize::MAX {
                        level[w as usize] = level[v] + 1;
                        q.push(w as usize);
                    }
                }
            }
            q[q.len() - 1]
        };
        let mut order = Vec::with_capacity(n);
        let mut seen = vec![false; n];
        for s0 in 0..n {
            if seen[s0] {
                continue;
            }
            // Cuthill-McKee from a pseudo-peripheral node of the component.
            let s1 = bfs_last(s0);
            let s = bfs_last(s1);
            let head = order.len();
            order.push(s);
            seen[s] = true;
            let mut h = head;
            while h < order.len() {
                let v = order[h];
                h += 1;
                let mut next: Vec<usize> = adj(v).iter().map(|&w| w as usize).filter(|&w| !seen[w]).collect();
                next.sort_by_key(|&w| (deg(w), w));
                for w in next {
                    seen[w] = true;
                    order.push(w);
                }
            }
        }
        order.reverse();
        let mut perm = vec![0; n];
        for (r, &v) in order.iter().enumerate() {
            perm[v] = r;
        }
        let mut first: Vec<usize> = (0..n).collect();
        for &(i, j, _) in edges {
            let (r, c) = (perm[i as usize], perm[j as usize]);
            let (r, c) = (r.max(c), r.min(c));
            first[r] = first[r].min(c);
        }
        let mut start = vec![0; n + 1];
        for r in 0..n {
            start[r + 1] = start[r] + (r - first[r] + 1);
        }
        let len = start[n];
        Self {
            n,
            perm,
            first,
            start,
            a: vec![0.0; len],
            scratch: vec![0.0; n],
        }
    }

    /// Offset in `a` of the entry of nodes `i`, `j` (either order).
    fn slot(&self, i: usize, j: usize) -> usize {
        let (r, c) = (self.perm[i], self.perm[j]);
        let (r, c) = (r.max(c), r.min(c));
        self.start[r] + (c - self.first[r])
    }

    /// `L D Lᵀ` in place; false on a zero or non-finite pivot.
    fn factorise(&mut self) -> bool {
        let (v, first, start) = (&mut self.scratch, &self.first, &self.start);
        let a = &mut self.a;
        for j in 0..self.n {
            // Row j: L_jk for k in [first_j, j), then D_j (subtractions in column order).
            let fj = first[j];
            let row_j = start[j] - fj;
            for k in fj..j {
                let (fk, row_k) = (first[k], start[k] - first[k]);
                let lo = fj.max(fk);
                let s = v[lo..k]
                    .iter()
                    .zip(&a[row_k + lo..row_k + k])
                    .fold(a[row_j + k], |s, (vm, akm)| s - vm * akm);
                v[k] = s; // L_jk D_k
                a[row_j + k] = s / a[row_k + k];
            }
            let d = a[row_j + fj..row_j + j]
                .iter()
                .zip(&v[fj..j])
                .fold(a[row_j + j], |d, (ljk, vk)| d - ljk * vk);
            if !(d.abs() > 0.0 && d.is_finite()) {
                return false;
            }
            a[row_j + j] = d;
        }
        true
    }

    /// `x := E⁻¹ x`, `x` indexed by node.
    fn solve(&mut self, x: &mut [f64]) {
        let (y, a, first, start) = (&mut self.scratch, &self.a, &self.first, &self.start);
        for (xi, &r) in x.iter().zip(&self.perm) {
            y[r] = *xi;
        }
        // L z = y, then D w = z, then Lᵀ u = w.
        for r in 0..self.n {
            let row = start[r] - first[r];
            y[r] = a[row + first[r]..row + r]
                .iter()
                .zip(&y[first[r]..r])
                .fold(y[r], |s, (l, yc)| s - l * yc);
        }
        for (r, yr) in y.iter_mut().enumerate() {
            *yr /= a[start[r] + r - first[r]];
        }
        for r in (0..self.n).rev() {
            let row = start[r] - first[r];
            let (lo, hi) = y.split_at_mut(r);
            let yr = hi[0];
            for (yc, l) in lo[first[r]..].iter_mut().zip(&a[row + first[r]..row + r]) {
                *yc -= l * yr;
            }
        }
        for (xi, &r) in x.iter_mut().zip(&self.perm) {
            *xi = y[r];
        }
    }
}

/// The deflated PCG solver for one mesh and one `coarseCells`: what depends only on the mesh,
/// built once; [`DeflatedPcg::solve`] per linear solve.
#[derive(Debug, Clone)]
pub struct DeflatedPcg {
    coarse_cells: usize,
    aggregates: Aggregates,
    coarse: Envelope,
    /// Offset in the envelope of each cell's diagonal.
    cell_slot: Vec<usize>,
    /// Offset in the envelope of each internal face's coefficient.
    face_slot: Vec<usize>,
    /// Whether both cells of the face are in one aggregate (its upper and lower both land on
    /// that aggregate's diagonal).
    face_inside: Vec<bool>,
    mu: Vec<f64>,
}

impl DeflatedPcg {
    /// The aggregates of `topo` for at most `coarse_cells` aggregates (matched on `weights`,
    /// one per internal face: [`laplacian_weights`]) and the coarse matrix's structure.
    pub fn new(topo: &LduTopology, weights: &[f64], coarse_cells: usize) -> Result<Self, DeflationError> {
        let aggregates = Aggregates::pairwise(topo, weights, coarse_cells)?;
        let agg = &aggregates.of_cell;
        let edges = merge_edges(
            (0..topo.n_faces())
                .filter_map(|f| {
                    let (a, b) = (agg[topo.owner[f] as usize], agg[topo.neighbour[f] as usize]);
                    (a != b).then(|| (a.min(b), a.max(b), 0.0))
                })
                .collect(),
        );
        let coarse = Envelope::new(aggregates.count, &edges);
        let cell_slot = agg.iter().map(|&a| coarse.slot(a as usize, a as usize)).collect();
        let (mut face_slot, mut face_inside) = (Vec::with_capacity(topo.n_faces()), Vec::with_capacity(topo.n_faces()));
        for f in 0..topo.n_faces() {
            let (a, b) = (agg[topo.owner[f] as usize] as usize, agg[topo.neighbour[f] as usize] as usize);
            face_slot.push(coarse.slot(a, b));
            face_inside.push(a == b);
        }
        let mu = vec![0.0; aggregates.count];
        Ok(Self {
            coarse_cells,
            aggregates,
            coarse,
            cell_slot,
            face_slot,
            face_inside,
            mu,
        })
    }

    /// The `coarseCells` this was built for.
    pub fn coarse_cells(&self) -> usize {
        self.coarse_cells
    }

    /// The aggregates (the deflation space).
    pub fn aggregates(&self) -> &Aggregates {
        &self.aggregates
    }

    /// Entries of the coarse matrix's envelope (its storage, a measure of the coarse solve's cost).
    pub fn envelope_len(&self) -> usize {
        self.coarse.a.len()
    }

    /// Solves `A x = b` for the symmetric definite `m` (on the mesh this was built for) from
    /// `x`, with the controls `c` and the smoothing preconditioner `pre` (DIC for `deflatedPCG`
    /// as the elbow case writes it): assembles and factorises `E = Zᵀ A Z`, then A-DEF2 PCG.
    pub fn solve(
        &mut self,
        m: &LduMatrix,
        topo: &LduTopology,
        b: &[f64],
        x: &mut [f64],
        c: &SolverControls,
        pre: Preconditioner,
    ) -> Result<SolveStats, DeflationError> {
        // E = Zᵀ A Z: each diagonal into its aggregate's diagonal, each face's upper and lower
        // into E_IJ (= E_JI), i.e. both into E_II when the face is inside one aggregate.
        let e = &mut self.coarse;
        e.a.fill(0.0);
        for (i, d) in m.diag.iter().enumerate() {
            e.a[self.cell_slot[i]] += d;
        }
        for f in 0..topo.n_faces() {
            e.a[self.face_slot[f]] += if self.face_inside[f] { m.upper[f] + m.lower[f] } else { m.upper[f] };
        }
        if !e.factorise() {
            return Err(DeflationError::Singular {
                aggregates: self.aggregates.count,
            });
        }
        let (e, agg, mu) = (&mut self.coarse, &self.aggregates.of_cell, &mut self.mu);
        // v += Q y = Z E⁻¹ Zᵀ y (the restriction serial, in cell order: deterministic).
        let mut coarse_correct = |v: &mut [f64], y: &[f64]| {
            mu.fill(0.0);
            for (i, yi) in y.iter().enumerate() {
                mu[agg[i] as usize] += yi;
            }
            e.solve(mu);
            let mu = &*mu;
            par_zip_apply(v, |i, vi| *vi += mu[agg[i] as usize]);
        };
        let stats = pcg_core(m, topo, b, x, c, pre, Some(&mut coarse_correct));
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::krylov::pcg;

    /// An `nx × ny` grid of unit cells in OpenFOAM's face order (owner < neighbour, owners
    /// non-decreasing): cell `i + nx j`.
    fn grid(nx: usize, ny: usize) -> LduTopology {
        let n = nx * ny;
        let (mut owner, mut neighbour) = (Vec::new(), Vec::new());
        for c in 0..n {
            if c % nx + 1 < nx {
                owner.push(c as u32);
                neighbour.push(c as u32 + 1);
            }
            if c / nx + 1 < ny {
                owner.push(c as u32);
                neighbour.push((c + nx) as u32);
            }
        }
        let mut rows: Vec<Vec<(u32, u32, bool)>> = vec![Vec::new(); n];
        for f in 0..owner.len() {
            rows[owner[f] as usize].push((f as u32, neighbour[f], true));
            rows[neighbour[f] as usize].push((f as u32, owner[f], false));
        }
        let (mut offsets, mut cols, mut faces, mut is_owner) = (vec![0u32], Vec::new(), Vec::new(), Vec::new());
        for r in rows.iter_mut() {
            r.sort();
            for &(f, c, o) in r.iter() {
                faces.push(f);
                cols.push(c);
                is_owner.push(o);
            }
            offsets.push(cols.len() as u32);
        }
        LduTopology {
            n,
            owner,
            neighbour,
            offsets,
            cols,
            faces,
            is_owner,
            upper_triangular: true,
        }
    }

    /// The 5-point Laplacian of [`grid`] with one fixed-value end (x = 0, coefficient 2 as a
    /// boundary half a cell away), positive definite: a pipe with its outlet at one end.
    /// `kx` scales the faces normal to x (anisotropy).
    fn laplacian(topo: &LduTopology, nx: usize, kx: f64) -> LduMatrix {
        let mut m = LduMatrix::zeros(topo);
        for f in 0..topo.n_faces() {
            let along_x = topo.neighbour[f] == topo.owner[f] + 1;
            let c = if along_x { kx } else { 1.0 };
            m.upper[f] = -c;
            m.lower[f] = -c;
            m.diag[topo.owner[f] as usize] += c;
            m.diag[topo.neighbour[f] as usize] += c;
        }
        for c in (0..topo.n).step_by(nx) {
            m.diag[c] += 2.0 * kx;
        }
        m
    }

    /// A reproducible right-hand side in −1..1.
    fn rhs(n: usize) -> Vec<f64> {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            })
            .collect()
    }

    fn tight() -> SolverControls {
        SolverControls {
            tolerance: 1e-12,
            rel_tol: 0.0,
            max_iter: 5000,
            min_iter: 0,
        }
    }

    #[test]
    fn aggregates_are_connected_cover_every_cell_and_are_few_enough() {
        let (nx, ny) = (60, 20);
        let topo = grid(nx, ny);
        let w = vec![1.0; topo.n_faces()];
        let a = Aggregates::pairwise(&topo, &w, 50).unwrap();
        assert!(a.count <= 50 && a.count >= 25, "{} aggregates", a.count);
        // Halving per level: 1200 → ~600 → ... → ≤ 50 in about five levels.
        assert!((4..=7).contains(&a.levels), "{} levels", a.levels);
        let mut size = vec![0usize; a.count];
        for &g in &a.of_cell {
            size[g as usize] += 1;
        }
        assert!(size.iter().all(|&s| s > 0), "an empty aggregate: {size:?}");
        // Connected: a breadth-first search inside each aggregate reaches all its cells.
        let mut reached = vec![false; topo.n];
        for g in 0..a.count as u32 {
            let s0 = a.of_cell.iter().position(|&x| x == g).unwrap();
            let mut q = vec![s0];
            reached[s0] = true;
            let mut h = 0;
            while h < q.len() {
                let c = q[h];
                h += 1;
                for k in topo.offsets[c] as usize..topo.offsets[c + 1] as usize {
                    let d = topo.cols[k] as usize;
                    if !reached[d] && a.of_cell[d] == g {
                        reached[d] = true;
                        q.push(d);
                    }
                }
            }
            assert_eq!(q.len(), size[g as usize], "aggregate {g} is not connected");
        }
    }

    #[test]
    fn a_mesh_within_coarse_cells_is_solved_directly_by_the_coarse_space() {
        // One aggregate per cell: E = A and Q = A⁻¹, so the deflated start x₀ = Q b is the
        // solution (the envelope L D Lᵀ is then a direct solver of the whole system).
        let (nx, ny) = (30, 7);
        let topo = grid(nx, ny);
        let m = laplacian(&topo, nx, 3.0);
        let b = rhs(topo.n);
        let mut d = DeflatedPcg::new(&topo, &vec![1.0; topo.n_faces()], 1000).unwrap();
        assert_eq!(d.aggregates().count, topo.n);
        let mut x = vec![0.0; topo.n];
        let st = d.solve(&m, &topo, &b, &mut x, &tight(), Preconditioner::Dic).unwrap();
        let mut ax = vec![0.0; topo.n];
        m.mul(&topo, &x, &mut ax);
        let err = ax.iter().zip(&b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
        // Round-off of a direct solve with condition number ~1e3: 1e-12 absolute is ample.
        assert!(err < 1e-12, "|Ax - b| = {err:e}");
        assert!(st.iterations <= 1, "{st:?}");
    }

    #[test]
    fn deflation_reaches_pcgs_solution_in_fewer_iterations_on_a_long_pipe() {
        // 400 × 8: long and thin with one fixed end, the elbow's pressure problem in 2D.
        let (nx, ny) = (400, 8);
        let topo = grid(nx, ny);
        let m = laplacian(&topo, nx, 1.0);
        let b = rhs(topo.n);
        let (mut x0, mut x1) = (vec![0.0; topo.n], vec![0.0; topo.n]);
        let s0 = pcg(&m, &topo, &b, &mut x0, &tight(), Preconditioner::Dic);
        let mut d = DeflatedPcg::new(&topo, &vec![1.0; topo.n_faces()], 100).unwrap();
        let s1 = d.solve(&m, &topo, &b, &mut x1, &tight(), Preconditioner::Dic).unwrap();
        assert!(s0.final_residual < 1e-12 && s1.final_residual < 1e-12, "{s0:?} {s1:?}");
        let scale = x0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let diff = x0.iter().zip(&x1).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max) / scale;
        // Both stop at a normalised residual of 1e-12; the error is that times the condition
        // number (~(400)² here): 1e-7 of max |x| is a safe bound, measured 3e-13.
        assert!(diff < 1e-7, "solutions differ by {diff:e}");
        // Measured: PCG 195, deflated 44 iterations; a third is the claim.
        assert!(3 * s1.iterations < s0.iterations, "PCG {s0:?}, deflated {s1:?}");
        eprintln!("pipe 400x8: PCG {} iterations, deflated {} ({} aggregates), diff {diff:.1e}", s0.iterations, s1.iterations, d.aggregates().count);
    }

    #[test]
    fn deflated_solves_are_bit_identical_on_one_and_two_threads() {
        // 12,000 cells: several of the 2048-cell chunks the reductions sum.
        let (nx, ny) = (600, 20);
        let topo = grid(nx, ny);
        let m = laplacian(&topo, nx, 1.0);
        let b = rhs(topo.n);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut d = DeflatedPcg::new(&topo, &vec![1.0; topo.n_faces()], 200).unwrap();
                let mut x = vec![0.0; topo.n];
                let st = d.solve(&m, &topo, &b, &mut x, &tight(), Preconditioner::Dic).unwrap();
                (x, st)
            })
        };
        let (a, b2) = (run(1), run(2));
        assert_eq!(a.1, b2.1);
        assert!(a.0.iter().zip(&b2.0).all(|(p, q)| p.to_bits() == q.to_bits()));
    }

    #[test]
    fn bad_sizes_stalls_and_singular_coarse_matrices_are_errors() {
        let topo = grid(10, 10);
        let w = vec![1.0; topo.n_faces()];
        assert_eq!(Aggregates::pairwise(&topo, &w, 0), Err(DeflationError::CoarseCells(0)));
        assert_eq!(
            Aggregates::pairwise(&topo, &w, 100_001),
            Err(DeflationError::CoarseCells(100_001))
        );
        assert!(matches!(Aggregates::pairwise(&topo, &w[1..], 10), Err(DeflationError::Weights { .. })));
        // 100 cells with no faces cannot be merged.
        let mut lone = grid(100, 1);
        lone.owner.clear();
        lone.neighbour.clear();
        lone.offsets = vec![0; 101];
        lone.cols.clear();
        lone.faces.clear();
        lone.is_owner.clear();
        assert_eq!(
            Aggregates::pairwise(&lone, &[], 10),
            Err(DeflationError::Stalled {
                aggregates: 100,
                coarse_cells: 10
            })
        );
        let mut d = DeflatedPcg::new(&topo, &w, 10).unwrap();
        let zero = LduMatrix::zeros(&topo);
        let mut x = vec![0.0; topo.n];
        let err = d.solve(&zero, &topo, &vec![1.0; topo.n], &mut x, &tight(), Preconditioner::Dic);
        assert!(matches!(err, Err(DeflationError::Singular { .. })), "{err:?}");
        assert!(x.iter().all(|v| *v == 0.0), "x changed by a failed solve");
    }
}
