//! Conservative smoothing of the solid volume fraction (`coupling { voidFractionSmoothing L; }`).
//!
//! Why: the coupled solver's pressure equation carries the source ∂α/∂t (docs/coupling.md).
//! With 1 mm particles in 1.6 mm cells, a sub-sphere's volume jumps from cell to cell as it
//! moves (the 29 points of `divided` quantise it) and injection drops whole clumps into the
//! inlet cells, so ∂α/∂t is a field of cell-sized dipoles of amplitude ~ε/Δt that the pressure
//! solver must resolve to its tolerance. Spreading the solid volume over a few particle
//! diameters (as a particle's volume is physically spread in the volume average of the
//! paper's Eq. 1-2) removes that grid-scale noise and keeps the mean field.
//!
//! What: the solid fraction ε = 1 - α diffuses for a pseudo-time T = L²/2 with diffusivity 1 m²/s
//! (so a point source becomes a Gaussian of standard deviation L in each direction), explicit
//! Euler on the face graph of the mesh, in n equal pseudo-steps τ = T/n:
//!
//! s_c ← s_c + τ Σ_f g_f (ε_nb - ε_c),   g_f = |S_f| / |x_nb - x_c|,   s_c = ε_c V_c
//!
//! over the internal faces only. Each face moves the same amount out of one cell and into the
//! other, so Σ_c s_c (the particles' volume) is unchanged to round-off; no solid crosses a
//! boundary face (walls, inlet, outlet), so none leaves the mesh. τ is chosen so that
//! τ Σ_f g_f / V_c ≤ 1/2 in every cell: each new ε is then a convex combination of old ones,
//! so ε stays within [min ε, max ε] (α never falls below its unsmoothed minimum, never above 1).

use crate::mesh::Mesh;

/// Precomputed diffusion operator of [`smooth_solid_fraction`] on one mesh.
#[derive(Debug, Clone)]
pub struct VoidFractionSmoother {
    /// Smoothing length L (m): the standard deviation, per direction, of the kernel a point
    /// source is spread into.
    length: f64,
    /// Internal faces as (owner, neighbour, τ g_f) (m³, the pseudo-step folded in).
    faces: Vec<(u32, u32, f64)>,
    /// Pseudo-steps n.
    sweeps: usize,
    /// Cell volumes (m³).
    volumes: Vec<f64>,
    /// Scratch: ε per cell.
    eps: Vec<f64>,
}

impl VoidFractionSmoother {
    /// The smoother of `mesh` for length `length` (m, > 0 and finite; the caller checks).
    /// The pseudo-step count is n = ceil(L² / (2 τ_max)), τ_max = min_c V_c / (2 Σ_f g_f).
    pub fn new(mesh: &Mesh, length: f64) -> Self {
        let (owner, neighbour) = (mesh.owner(), mesh.neighbour());
        let (centres, areas, volumes) = (mesh.cell_centres(), mesh.face_areas(), mesh.cell_volumes());
        let mut g_sum = vec![0.0; mesh.n_cells()];
        let mut g = Vec::with_capacity(neighbour.len());
        for (f, (&o, &n)) in owner.iter().zip(neighbour).enumerate() {
            let gf = areas[f].norm() / (centres[n as usize] - centres[o as usize]).norm();
            g_sum[o as usize] += gf;
            g_sum[n as usize] += gf;
            g.push(gf);
        }
        let tau_max = volumes
            .iter()
            .zip(&g_sum)
            .filter(|(_, &s)| s > 0.0)
            .map(|(v, s)| 0.5 * v / s)
            .fold(f64::INFINITY, f64::min);
        let total = 0.5 * length * length;
        let sweeps = if tau_max.is_finite() { (total / tau_max).ceil().max(1.0) as usize } else { 0 };
        let tau = if sweeps > 0 { total / sweeps as f64 } else { 0.0 };
        let faces = owner.iter().zip(neighbour).zip(&g).map(|((&o, &n), &gf)| (o, n, tau * gf)).collect();
        Self { length, faces, sweeps, volumes: volumes.to_vec(), eps: vec![0.0; mesh.n_cells()] }
    }

    /// Smoothing length L (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Pseudo-steps per smoothing.
    pub fn sweeps(&self) -> usize {
        self.sweeps
    }

    /// Smooths the solid volume per cell `solid` (m³, one per cell) in place: Σ solid is kept
    /// to round-off, no value leaves the range of the input fractions ε = solid / V.
    pub fn smooth_solid_volume(&mut self, solid: &mut [f64]) {
        if solid.iter().all(|&s| s == 0.0) {
            return; // nothing to spread (and bit-identical output for a particle-free run)
        }
        for (e, (s, v)) in self.eps.iter_mut().zip(solid.iter().zip(&self.volumes)) {
            *e = s / v;
        }
        for _ in 0..self.sweeps {
            for &(o, n, k) in &self.faces {
                let q = k * (self.eps[n as usize] - self.eps[o as usize]);
                solid[o as usize] += q;
                solid[n as usize] -= q;
            }
            for (e, (s, v)) in self.eps.iter_mut().zip(solid.iter().zip(&self.volumes)) {
                *e = s / v;
            }
        }
    }
}
