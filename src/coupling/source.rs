//! Particles to fluid: void fraction, implicit drag coefficient and explicit momentum source
//! per cell (PHYSICS.md "Particles to fluid", paper Eq. 24).
//!
//! The fluid solver adds `-fvm::Sp(Ksl/rho, U) + Sexp/rho` to its momentum equation. With the
//! drag on body p written F_d = K_p (u_p - v_p), K_p = |F_d|/|w| (kg/s), the force the bodies
//! exert on the fluid in cell c is
//!   sum_p w_pc [ -K_p u_c + K_p v_p + K_p (u_w,p - u_p) - F_other,p ],
//! where u_w,p = sum_c w_pc u_c is the weighted cell velocity and u_p the (interpolated) fluid
//! velocity the drag was computed with. The implicit part is -Ksl u_c; everything else is Sexp.
//! The correction K_p (u_w,p - u_p) makes the force on the fluid equal minus the sum of the
//! fluid forces on the bodies to round-off, whatever the interpolation (at the velocity field
//! the sources were computed from).
//!
//! `F_other` holds the fluid forces on the body other than drag that the fluid's equations do
//! not already contain: lift and virtual mass. The pressure-gradient force -V_p grad p is not in
//! it: its reaction, summed over a cell, is (1 - alpha) grad p, which the fluid solvers hold in
//! their pressure term, -alpha grad p instead of -grad p (docs/coupling.md "Pressure"; the same
//! equations as the paper's Eq. 2 with that part of F_s written there). Buoyancy from the
//! hydrostatic field (pimpleFoam's p holds no gravity) is not fed back: in the volume-averaged
//! equations it cancels against the fluid's own weight, which pimpleFoam leaves out.

use super::void_fraction::{CellLocator, CellWeights};
use crate::math::Vec3;

/// Per-cell sums over the DEM sub-steps of one fluid step.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceAccumulator {
    /// Solid volume per cell (m³), summed over sub-steps.
    solid: Vec<f64>,
    /// sum of w K (kg/s).
    k: Vec<f64>,
    /// sum of w (K v_p + K (u_w - u_p) - F_other) (N).
    explicit: Vec<Vec3>,
    samples: usize,
}

/// One body's contribution in one sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyExchange {
    /// Body volume (m³).
    pub volume: f64,
    /// Implicit drag coefficient K = |F_d|/|w| (kg/s).
    pub drag_coefficient: f64,
    /// Body velocity v_p (m/s).
    pub velocity: Vec3,
    /// Fluid velocity at the body that the drag was computed with (m/s).
    pub fluid_velocity: Vec3,
    /// Lift + virtual mass on the body (N); not drag, not the pressure-gradient force (the
    /// fluid's -alpha grad p holds its reaction), not gravity or hydrostatic buoyancy.
    pub other_force: Vec3,
}

/// The coupling fields handed to the fluid solver, per cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingFields {
    /// Void fraction (-).
    pub alpha: Vec<f64>,
    /// Implicit drag coefficient per volume (kg m⁻³ s⁻¹).
    pub ksl: Vec<f64>,
    /// Explicit momentum source per volume (N/m³).
    pub sexp: Vec<Vec3>,
}

impl SourceAccumulator {
    pub fn new(n_cells: usize) -> Self {
        Self { solid: vec![0.0; n_cells], k: vec![0.0; n_cells], explicit: vec![Vec3::zeros(); n_cells], samples: 0 }
    }

    /// Starts a new fluid step.
    pub fn clear(&mut self) {
        self.solid.iter_mut().for_each(|v| *v = 0.0);
        self.k.iter_mut().for_each(|v| *v = 0.0);
        self.explicit.iter_mut().for_each(|v| *v = Vec3::zeros());
        self.samples = 0;
    }

    /// Marks the end of one sub-step's deposits (sources are averaged over sub-steps).
    pub fn end_sub_step(&mut self) {
        self.samples += 1;
    }

    /// Adds one body in the current sub-step; `cell_velocity` is the fluid's cell velocity
    /// field (m/s) used for u_w.
    pub fn deposit(&mut self, weights: &CellWeights, body: &BodyExchange, cell_velocity: &[Vec3]) {
        self.deposit_for(weights, body, cell_velocity, 1.0);
    }

    /// [`Self::deposit`] of a body that stands for `count` sub-steps of the current fluid step
    /// with one exchange (the multi-rate engine's coarse steps, `coupled::multi_rate`): its
    /// terms are added `count` times (× 1 is [`Self::deposit`], bit for bit).
    pub fn deposit_for(&mut self, weights: &CellWeights, body: &BodyExchange, cell_velocity: &[Vec3], count: f64) {
        let u_w: Vec3 = weights.cells.iter().map(|&(c, w)| cell_velocity[c as usize] * w).sum();
        let k = body.drag_coefficient;
        let explicit = body.velocity * k + (u_w - body.fluid_velocity) * k - body.other_force;
        for &(c, w) in &weights.cells {
            let c = c as usize;
            let w = w * count;
            self.solid[c] += w * body.volume;
            self.k[c] += w * k;
            self.explicit[c] += explicit * w;
        }
    }

    /// Per-volume fields, averaged over the sub-steps deposited so far (one sample if none
    /// were marked). `alpha` is not clamped: a cell over-full of solid (alpha < 0) is an error
    /// the caller reports with [`CouplingFields::overfull_cells`].
    pub fn finish(&self, locator: &impl CellLocator) -> CouplingFields {
        let n = self.samples.max(1) as f64;
        let volume = |c: usize| locator.cell_volume(c);
        CouplingFields {
            alpha: (0..self.solid.len()).map(|c| 1.0 - self.solid[c] / n / volume(c)).collect(),
            ksl: (0..self.k.len()).map(|c| self.k[c] / n / volume(c)).collect(),
            sexp: (0..self.explicit.len()).map(|c| self.explicit[c] / n / volume(c)).collect(),
        }
    }

    /// Cell `c`'s sums so far: solid volume (m³), sum of w K (kg/s), explicit sum (N).
    pub fn cell_sums(&self, c: usize) -> (f64, f64, Vec3) {
        (self.solid[c], self.k[c], self.explicit[c])
    }

    /// Replaces cell `c`'s sums (a decomposed parallel run's totals over the ranks,
    /// `coupled::parallel`).
    pub fn set_cell_sums(&mut self, c: usize, solid: f64, k: f64, explicit: Vec3) {
        (self.solid[c], self.k[c], self.explicit[c]) = (solid, k, explicit);
    }

    /// Total solid volume deposited per sub-step (m³).
    pub fn solid_volume(&self) -> f64 {
        self.solid.iter().sum::<f64>() / self.samples.max(1) as f64
    }
}

impl CouplingFields {
    /// Cells with alpha below `min_alpha` (e.g. 0: more solid than the cell holds).
    pub fn overfull_cells(&self, min_alpha: f64) -> Vec<usize> {
        self.alpha.iter().enumerate().filter(|(_, &a)| a < min_alpha).map(|(c, _)| c).collect()
    }

    /// Force of the bodies on the fluid (N) at cell velocities `u`: sum_c V_c (-Ksl u + Sexp).
    pub fn force_on_fluid(&self, locator: &impl CellLocator, u: &[Vec3]) -> Vec3 {
        (0..self.ksl.len()).map(|c| (self.sexp[c] - u[c] * self.ksl[c]) * locator.cell_volume(c)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::void_fraction::VolumeScheme;

    /// A uniform box grid: a real `CellLocator` whose answers are known in closed form.
    struct BoxGrid {
        n: [usize; 3],
        h: f64,
    }

    impl CellLocator for BoxGrid {
        fn n_cells(&self) -> usize {
            self.n.iter().product()
        }
        fn cell_volume(&self, _: usize) -> f64 {
            self.h.powi(3)
        }
        fn locate_near(&self, p: &Vec3, _: usize) -> Option<usize> {
            let mut idx = [0usize; 3];
            for k in 0..3 {
                let i = (p[k] / self.h).floor();
                if i < 0.0 || i >= self.n[k] as f64 {
                    return None;
                }
                idx[k] = i as usize;
            }
            Some(idx[0] + self.n[0] * (idx[1] + self.n[1] * idx[2]))
        }
    }

    fn bodies(grid: &BoxGrid) -> Vec<(Vec<(Vec3, f64, Option<usize>)>, BodyExchange)> {
        // Three bodies: a sphere inside a cell, a sphere astride a cell corner, and a 3-sphere
        // clump touching the domain boundary (some divided points fall outside the mesh).
        let spheres = [
            vec![(Vec3::new(0.0015, 0.0015, 0.0015), 0.0005)],
            vec![(Vec3::new(0.004, 0.004, 0.004), 0.0006)],
            vec![(Vec3::new(0.0003, 0.006, 0.002), 0.0004), (Vec3::new(0.0008, 0.006, 0.002), 0.0005), (Vec3::new(0.0013, 0.006, 0.002), 0.0004)],
        ];
        spheres
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let located: Vec<_> = s.iter().map(|&(c, r)| (c, r, grid.locate_near(&c, 0))).collect();
                let volume = s.iter().map(|&(_, r): &(Vec3, f64)| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)).sum::<f64>() * 0.9;
                let body = BodyExchange {
                    volume,
                    drag_coefficient: 1e-3 * (i + 1) as f64,
                    velocity: Vec3::new(0.5, -0.1 * i as f64, 0.2),
                    fluid_velocity: Vec3::new(1.0 + 0.1 * i as f64, 0.05, -0.02),
                    other_force: Vec3::new(1e-6, 2e-6 * i as f64, -3e-6),
                };
                (located, body)
            })
            .collect()
    }

    /// Solid volume is conserved exactly (round-off) by both schemes, including a clump whose
    /// divided points leave the mesh; and the force on the fluid equals minus the sum of the
    /// drag + other forces on the bodies, with the drag K (u_p - v_p) taken at an interpolated
    /// u_p different from the cell values (issue 4 §3: both to round-off).
    #[test]
    fn volume_and_momentum_balance() {
        let grid = BoxGrid { n: [4, 4, 4], h: 0.002 };
        let u: Vec<Vec3> = (0..grid.n_cells()).map(|c| Vec3::new(1.0 + 0.01 * c as f64, 0.02, -0.003 * c as f64)).collect();
        for scheme in [VolumeScheme::Centre, VolumeScheme::Divided] {
            let mut acc = SourceAccumulator::new(grid.n_cells());
            let mut expected_force = Vec3::zeros();
            let mut expected_volume = 0.0;
            for sub in 0..3 {
                for (spheres, body) in bodies(&grid) {
                    let w = CellWeights::of_body(&grid, scheme, spheres.iter().copied()).unwrap();
                    let sum: f64 = w.cells.iter().map(|c| c.1).sum();
                    assert!((sum - 1.0).abs() < 1e-14);
                    acc.deposit(&w, &body, &u);
                    let drag = (body.fluid_velocity - body.velocity) * body.drag_coefficient;
                    expected_force -= (drag + body.other_force) / 3.0;
                    if sub == 0 {
                        expected_volume += body.volume;
                    }
                }
                acc.end_sub_step();
            }
            let fields = acc.finish(&grid);
            let solid: f64 = fields.alpha.iter().map(|a| (1.0 - a) * grid.cell_volume(0)).sum();
            assert!(((solid - expected_volume) / expected_volume).abs() < 1e-12, "{scheme:?}: {solid} vs {expected_volume}");
            let f = fields.force_on_fluid(&grid, &u);
            assert!((f - expected_force).norm() < 1e-12 * expected_force.norm(), "{scheme:?}: {f} vs {expected_force}");
            assert!(fields.overfull_cells(0.0).is_empty());
        }
    }

    /// The divided scheme spreads a sphere centred on a cell corner over the eight cells about
    /// it. Each shell's 8 cube-corner points go one to each octant; the 6 face-normal points
    /// and the centre lie on cell faces, where the box grid's floor rule gives them to the
    /// upper side: octant (+,+,+) gets 2 + 2·3 + 1 = 9 of the 29 points, the three octants
    /// with one minus sign 2 + 2 = 4 each, the other four octants 2 each (29 in all).
    #[test]
    fn divided_sphere_on_a_corner() {
        let grid = BoxGrid { n: [4, 4, 4], h: 0.002 };
        let c = Vec3::new(0.004, 0.004, 0.004);
        let w = CellWeights::of_body(&grid, VolumeScheme::Divided, [(c, 0.0006f64, grid.locate_near(&c, 0))].into_iter()).unwrap();
        assert_eq!(w.cells.len(), 8);
        let cell = |dx: f64, dy: f64, dz: f64| grid.locate_near(&(c + Vec3::new(dx, dy, dz) * 1e-4), 0).unwrap() as u32;
        for &(id, weight) in &w.cells {
            let minus = [(-1.0, 1.0, 1.0), (1.0, -1.0, 1.0), (1.0, 1.0, -1.0)].iter().filter(|d| cell(d.0, d.1, d.2) == id).count();
            let points = if id == cell(1.0, 1.0, 1.0) { 9.0 } else if minus == 1 { 4.0 } else { 2.0 };
            assert!((weight - points / 29.0).abs() < 1e-14, "cell {id}: {weight} vs {points}/29");
        }
        let cw = CellWeights::of_body(&grid, VolumeScheme::Centre, [(c, 0.0006f64, Some(5))].into_iter()).unwrap();
        assert_eq!(cw.cells, vec![(5, 1.0)]);
        assert!(CellWeights::of_body(&grid, VolumeScheme::Centre, [(c, 0.0006f64, None)].into_iter()).is_none());
    }
}
