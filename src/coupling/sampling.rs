//! The fluid fields at a particle: cell values from the fluid solver, interpolated to a point by
//! a limited linear reconstruction (docs/sampling.md).
//!
//! Once per mesh, [`SamplingStencil`] precomputes per cell the least-squares gradient vectors
//! (OpenFOAM's `leastSquares` weighting 1/|d|²) and the limiter's neighbourhood (the cells that
//! share a point with the cell). Once per fluid step, [`FluidFields::update`] takes the fields
//! as OpenFOAM hands them over the C ABI (flat `&[f64]`, 3 per cell for vectors, 1 for scalars)
//! and computes every component's gradient and its local bounds, in parallel over cells. Then
//!
//!   value(p) = clamp(value_c + grad_c · (p - centre_c), min, max)
//!
//! per component, min and max taken over the cell and its point neighbours: no new extrema.

use rayon::prelude::*;

use super::face_reconstruction::{FaceReconstruction, SampledVelocity};
use super::inputs::FluidSample;
use crate::math::{Mat3, Vec3};
use crate::mesh::Mesh;

/// Errors of building the stencil or updating the fields.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SamplingError {
    #[error("fluid field `{field}`: {got} values for {n_cells} cells, expected {per_cell} per cell ({expected})")]
    Length { field: &'static str, got: usize, n_cells: usize, per_cell: usize, expected: usize },
    #[error("fluid field `{field}`: value {value} at index {index} (cell {cell}) is not finite")]
    NonFinite { field: &'static str, index: usize, cell: usize, value: f64 },
    #[error("cell {cell} has no usable neighbours or boundary faces for a least-squares gradient (its stencil spans fewer than 3 directions); check the mesh with checkMesh")]
    DegenerateCell { cell: usize },
    #[error("cell {cell} is out of range: the mesh has {n_cells} cells")]
    CellOutOfRange { cell: usize, n_cells: usize },
}

/// Patch types whose boundary faces enter the gradient as zero-gradient (mirror) points: the
/// field has no normal gradient there by construction.
fn is_constraint(kind: &str) -> bool {
    matches!(kind, "empty" | "symmetry" | "symmetryPlane" | "wedge")
}

/// One cell's gradient stencil: other cells, their least-squares vectors, whether it fell back.
type CellStencil = (Vec<u32>, Vec<Vec3>, bool);

/// Smallest / largest eigenvalue ratio below which a cell's stencil counts as degenerate.
const CONDITION_FLOOR: f64 = 1e-9;

/// Mesh geometry of the interpolation: least-squares vectors and limiter neighbourhoods.
#[derive(Debug, Clone)]
pub struct SamplingStencil {
    centres: Vec<Vec3>,
    /// Cell c's gradient stencil: `ls_cells[ls_offsets[c]..ls_offsets[c+1]]` with the vectors
    /// `ls_vectors` (1/m) so that grad_c = sum_k ls_vectors_k (phi_k - phi_c).
    ls_offsets: Vec<u32>,
    ls_cells: Vec<u32>,
    ls_vectors: Vec<Vec3>,
    /// Cell c's points `cell_points[cp_offsets[c]..cp_offsets[c+1]]` and point p's cells
    /// `point_cells[pc_offsets[p]..pc_offsets[p+1]]`: the limiter bounds of a cell are the
    /// bounds over its points of the bounds over their cells, i.e. over every cell that shares
    /// a point with it (two short passes instead of one over about 27 cells).
    cp_offsets: Vec<u32>,
    cell_points: Vec<u32>,
    pc_offsets: Vec<u32>,
    point_cells: Vec<u32>,
    /// Cells whose stencil fell back to zero-gradient points on every boundary face.
    fallback_cells: usize,
}

impl SamplingStencil {
    /// Builds the stencil of `mesh`. Face neighbours always enter; boundary faces of `empty`,
    /// `symmetry`, `symmetryPlane` and `wedge` patches enter as zero-gradient points (face centre
    /// with the cell's own value). Other boundary faces (walls, inlets, outlets), whose values
    /// the C ABI does not hand over, are left out: the gradient is one-sided there, still exact
    /// for linear fields. A cell whose stencil then spans fewer than 3 directions also takes
    /// its other boundary faces as zero-gradient points.
    pub fn new(mesh: &Mesh) -> Result<Self, SamplingError> {
        let n = mesh.n_cells();
        let centres = mesh.cell_centres().to_vec();
        let fc = mesh.face_centres();
        let patch_constraint: Vec<bool> = mesh.patches().iter().map(|p| is_constraint(&p.kind)).collect();
        let per_cell: Vec<Result<CellStencil, SamplingError>> = (0..n)
            .into_par_iter()
            .map(|c| {
                let xc = centres[c];
                let mut cells = Vec::new();
                let mut ds = Vec::new();
                let mut mirror = Vec::new();
                let mut other_boundary = Vec::new();
                for &f in mesh.cell_faces(c) {
                    let f = f as usize;
                    match mesh.across(f, c) {
                        Some(nb) => {
                            cells.push(nb as u32);
                            ds.push(centres[nb] - xc);
                        }
                        None => {
                            let constraint = mesh.face_patch(f).is_some_and(|p| patch_constraint[p]);
                            if constraint {
                                mirror.push(fc[f] - xc)
                            } else {
                                other_boundary.push(fc[f] - xc)
                            }
                        }
                    }
                }
                let moment = |ds: &[Vec3], extra: &[Vec3]| {
                    ds.iter().chain(extra).fold(Mat3::zeros(), |g, d| g + d * d.transpose() / d.norm_squared())
                };
                let mut g = moment(&ds, &mirror);
                let mut fallback = false;
                if !well_conditioned(&g) {
                    mirror.extend(other_boundary);
                    g = moment(&ds, &mirror);
                    fallback = true;
                }
                if !well_conditioned(&g) {
                    return Err(SamplingError::DegenerateCell { cell: c });
                }
                let inv = g.try_inverse().ok_or(SamplingError::DegenerateCell { cell: c })?;
                let vectors = ds.iter().map(|d| inv * d / d.norm_squared()).collect();
                Ok((cells, vectors, fallback))
            })
            .collect();
        let mut ls_offsets = Vec::with_capacity(n + 1);
        ls_offsets.push(0u32);
        let (mut ls_cells, mut ls_vectors, mut fallback_cells) = (Vec::new(), Vec::new(), 0);
        for r in per_cell {
            let (cells, vectors, fallback) = r?;
            ls_cells.extend(cells);
            ls_vectors.extend(vectors);
            ls_offsets.push(ls_cells.len() as u32);
            fallback_cells += fallback as usize;
        }
        let (cp_offsets, cell_points, pc_offsets, point_cells) = point_cell_maps(mesh);
        Ok(Self { centres, ls_offsets, ls_cells, ls_vectors, cp_offsets, cell_points, pc_offsets, point_cells, fallback_cells })
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.centres.len()
    }

    /// Cells whose gradient had to use zero-gradient points on wall / inlet / outlet faces
    /// because their neighbours alone span fewer than 3 directions (0 on a hex mesh).
    pub fn fallback_cells(&self) -> usize {
        self.fallback_cells
    }

    /// Number of mesh points.
    pub fn n_points(&self) -> usize {
        self.pc_offsets.len() - 1
    }

    fn points_of(&self, c: usize) -> &[u32] {
        &self.cell_points[self.cp_offsets[c] as usize..self.cp_offsets[c + 1] as usize]
    }

    fn cells_of(&self, p: usize) -> &[u32] {
        &self.point_cells[self.pc_offsets[p] as usize..self.pc_offsets[p + 1] as usize]
    }

    /// The limiter neighbourhood of cell `c`: `c` and every cell sharing a point with it
    /// (sorted).
    pub fn limiter_cells(&self, c: usize) -> Vec<u32> {
        let mut cells: Vec<u32> = self.points_of(c).iter().flat_map(|&p| self.cells_of(p as usize).iter().copied()).collect();
        cells.sort_unstable();
        cells.dedup();
        cells
    }

    /// Least-squares gradients (per unit of the field / m) of a field of `nc` components per
    /// cell and the per-component bounds over each cell's limiter neighbourhood, into `lin`
    /// (`nc` per cell, with the cell values).
    fn gradients(&self, values: &[f64], nc: usize, lin: &mut [Linear], point_bounds: &mut [(f64, f64)]) {
        point_bounds.par_chunks_mut(nc).enumerate().for_each(|(p, b)| {
            b.fill((f64::INFINITY, f64::NEG_INFINITY));
            for &c in self.cells_of(p) {
                let o = c as usize * nc;
                for k in 0..nc {
                    let v = values[o + k];
                    b[k] = (b[k].0.min(v), b[k].1.max(v));
                }
            }
        });
        let point_bounds = &*point_bounds;
        lin.par_chunks_mut(nc).enumerate().for_each(|(c, l)| {
            // One pass over each stencil for all components (the indirect loads dominate).
            let own = &values[c * nc..(c + 1) * nc];
            for (l, &v) in l.iter_mut().zip(own) {
                *l = Linear { value: v, grad: Vec3::zeros(), lo: v, hi: v };
            }
            let (a, b) = (self.ls_offsets[c] as usize, self.ls_offsets[c + 1] as usize);
            for i in a..b {
                let o = self.ls_cells[i] as usize * nc;
                let w = self.ls_vectors[i];
                for k in 0..nc {
                    l[k].grad += w * (values[o + k] - own[k]);
                }
            }
            for &p in self.points_of(c) {
                let b = &point_bounds[p as usize * nc..(p as usize + 1) * nc];
                for k in 0..nc {
                    l[k].lo = l[k].lo.min(b[k].0);
                    l[k].hi = l[k].hi.max(b[k].1);
                }
            }
        });
    }
}

/// Ratio of the smallest to the largest eigenvalue of a symmetric positive semi-definite matrix
/// above [`CONDITION_FLOOR`].
fn well_conditioned(g: &Mat3) -> bool {
    let e = g.symmetric_eigen().eigenvalues;
    let (mn, mx) = (e.min(), e.max());
    mx > 0.0 && mn > CONDITION_FLOOR * mx
}

/// Cell -> points and point -> cells maps (compressed rows; each row sorted and unique).
fn point_cell_maps(mesh: &Mesh) -> (Vec<u32>, Vec<u32>, Vec<u32>, Vec<u32>) {
    let n_points = mesh.points().len();
    let n = mesh.n_cells();
    let per_cell: Vec<Vec<u32>> = (0..n)
        .into_par_iter()
        .map(|c| {
            let mut pts: Vec<u32> =
                mesh.cell_faces(c).iter().flat_map(|&f| mesh.faces().face(f as usize).iter().copied()).collect();
            pts.sort_unstable();
            pts.dedup();
            pts
        })
        .collect();
    let mut pc_offsets = vec![0u32; n_points + 1];
    for pts in &per_cell {
        for &p in pts {
            pc_offsets[p as usize + 1] += 1;
        }
    }
    for i in 0..n_points {
        pc_offsets[i + 1] += pc_offsets[i];
    }
    let mut fill = pc_offsets[..n_points].to_vec();
    let mut point_cells = vec![0u32; pc_offsets[n_points] as usize];
    // Cells visited in increasing order: each point's row comes out sorted.
    for (c, pts) in per_cell.iter().enumerate() {
        for &p in pts {
            point_cells[fill[p as usize] as usize] = c as u32;
            fill[p as usize] += 1;
        }
    }
    let mut cp_offsets = Vec::with_capacity(n + 1);
    cp_offsets.push(0u32);
    let mut cell_points = Vec::new();
    for pts in per_cell {
        cell_points.extend(pts);
        cp_offsets.push(cell_points.len() as u32);
    }
    (cp_offsets, cell_points, pc_offsets, point_cells)
}

/// One component of a cell field in one cell: what its limited linear reconstruction needs,
/// side by side (one or two cache lines per sample instead of four scattered loads).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Linear {
    value: f64,
    grad: Vec3,
    lo: f64,
    hi: f64,
}

/// One cell field of `nc` components with its gradients and limiter bounds.
#[derive(Debug, Clone)]
pub struct CellField {
    nc: usize,
    values: Vec<f64>,
    /// Per cell and component: value, gradient, limiter bounds.
    lin: Vec<Linear>,
    /// Scratch: per point and component, the bounds over the point's cells.
    point_bounds: Vec<(f64, f64)>,
}

impl CellField {
    /// A zero field of `components` per cell (1 scalar, 3 vector) on the stencil's cells.
    pub fn zeros(components: usize, stencil: &SamplingStencil) -> Self {
        let m = components * stencil.n_cells();
        Self {
            nc: components,
            values: vec![0.0; m],
            lin: vec![Linear::default(); m],
            point_bounds: vec![(0.0, 0.0); components * stencil.n_points()],
        }
    }

    /// Replaces the cell values (checked: length `nc × n_cells`, finite) and recomputes the
    /// gradients and bounds.
    pub fn update(&mut self, field: &'static str, stencil: &SamplingStencil, values: &[f64]) -> Result<(), SamplingError> {
        self.check(field, stencil, values)?;
        self.values.copy_from_slice(values);
        stencil.gradients(&self.values, self.nc, &mut self.lin, &mut self.point_bounds);
        Ok(())
    }

    /// Checks `values` as [`Self::update`] would take them: length `nc × n_cells`, finite.
    pub fn check(&self, field: &'static str, stencil: &SamplingStencil, values: &[f64]) -> Result<(), SamplingError> {
        let n = stencil.n_cells();
        if values.len() != self.nc * n {
            return Err(SamplingError::Length { field, got: values.len(), n_cells: n, per_cell: self.nc, expected: self.nc * n });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(SamplingError::NonFinite { field, index, cell: index / self.nc, value: values[index] });
        }
        Ok(())
    }

    /// The cell value of component `k` of cell `c`.
    #[inline]
    pub fn cell_value(&self, c: usize, k: usize) -> f64 {
        self.values[c * self.nc + k]
    }

    /// Least-squares gradient of component `k` in cell `c` (field unit / m).
    #[inline]
    pub fn gradient(&self, c: usize, k: usize) -> Vec3 {
        self.lin[c * self.nc + k].grad
    }

    /// Component `k` at point `p` in cell `c`: limited linear reconstruction.
    #[inline]
    pub fn at(&self, stencil: &SamplingStencil, c: usize, k: usize, p: &Vec3) -> f64 {
        self.at_offset(c, k, &(p - stencil.centres[c]))
    }

    /// Component `k` in cell `c` at the offset `d` = p - centre_c (m) from the cell centre:
    /// [`Self::at`] for callers that sample several fields at one point.
    #[inline]
    pub fn at_offset(&self, c: usize, k: usize, d: &Vec3) -> f64 {
        let l = &self.lin[c * self.nc + k];
        let v = l.value + l.grad.dot(d);
        v.clamp(l.lo, l.hi)
    }

    /// A 3-component field in cell `c` at the offset `d` = p - centre_c (m).
    #[inline]
    pub fn vector_at_offset(&self, c: usize, d: &Vec3) -> Vec3 {
        Vec3::new(self.at_offset(c, 0, d), self.at_offset(c, 1, d), self.at_offset(c, 2, d))
    }

    /// Component `k` at `p` without the limiter (the plain linear reconstruction).
    #[inline]
    pub fn at_unlimited(&self, stencil: &SamplingStencil, c: usize, k: usize, p: &Vec3) -> f64 {
        let l = &self.lin[c * self.nc + k];
        l.value + l.grad.dot(&(p - stencil.centres[c]))
    }

    /// A 3-component field at `p` in cell `c`.
    #[inline]
    pub fn vector_at(&self, stencil: &SamplingStencil, c: usize, p: &Vec3) -> Vec3 {
        Vec3::new(self.at(stencil, c, 0, p), self.at(stencil, c, 1, p), self.at(stencil, c, 2, p))
    }
}

/// The fluid fields of one fluid step, per cell, as OpenFOAM hands them over (SI units,
/// incompressible: p and grad p kinematic).
#[derive(Debug, Clone, Copy)]
pub struct FluidFieldsInput<'a> {
    /// U (m/s), 3 per cell.
    pub u: &'a [f64],
    /// Kinematic pressure p/rho (m²/s²), 1 per cell.
    pub p: &'a [f64],
    /// Kinematic pressure gradient grad(p)/rho (m/s²), 3 per cell.
    pub grad_p: &'a [f64],
    /// Vorticity curl U (1/s), 3 per cell.
    pub curl_u: &'a [f64],
    /// Material derivative DU/Dt (m/s²), 3 per cell.
    pub du_dt: &'a [f64],
    /// Fluid volume fraction alpha_f (-), 1 per cell.
    pub alpha: &'a [f64],
}

/// The fluid of the current fluid step, ready to be sampled at particle positions.
#[derive(Debug, Clone)]
pub struct FluidFields {
    stencil: SamplingStencil,
    /// U (m/s).
    pub u: CellField,
    /// Kinematic p (m²/s²).
    pub p: CellField,
    /// Kinematic grad p (m/s²).
    pub grad_p: CellField,
    /// curl U (1/s).
    pub curl_u: CellField,
    /// DU/Dt (m/s²).
    pub du_dt: CellField,
    /// alpha_f (-).
    pub alpha: CellField,
    /// With `velocity faceReconstructed`: the reconstruction that `u` is computed by from the
    /// handed-over U, and its buffer; `None`: `u` is the handed-over U.
    reconstruction: Option<(FaceReconstruction, Vec<f64>)>,
}

impl FluidFields {
    /// Zero fields on `mesh` (alpha_f = 0 until the first [`update`](Self::update)).
    pub fn new(mesh: &Mesh) -> Result<Self, SamplingError> {
        let stencil = SamplingStencil::new(mesh)?;
        let s = &stencil;
        Ok(Self {
            u: CellField::zeros(3, s),
            p: CellField::zeros(1, s),
            grad_p: CellField::zeros(3, s),
            curl_u: CellField::zeros(3, s),
            du_dt: CellField::zeros(3, s),
            alpha: CellField::zeros(1, s),
            stencil,
            reconstruction: None,
        })
    }

    /// Chooses the velocity `u` holds from the next [`update`](Self::update) on: the cell U as
    /// handed over, or its reconstruction from face-interpolated U
    /// ([`FaceReconstruction`], built here once for `mesh`, the mesh of [`Self::new`]).
    pub fn set_velocity(&mut self, mesh: &Mesh, mode: SampledVelocity) -> Result<(), SamplingError> {
        self.reconstruction = match mode {
            SampledVelocity::Cell => None,
            SampledVelocity::FaceReconstructed => {
                let r = FaceReconstruction::new(mesh)?;
                assert_eq!(r.n_cells(), self.stencil.n_cells(), "set_velocity: not the mesh of FluidFields::new");
                Some((r, vec![0.0; 3 * mesh.n_cells()]))
            }
        };
        Ok(())
    }

    /// The velocity `u` holds.
    pub fn velocity_mode(&self) -> SampledVelocity {
        if self.reconstruction.is_some() {
            SampledVelocity::FaceReconstructed
        } else {
            SampledVelocity::Cell
        }
    }

    /// The stencil (mesh geometry of the interpolation).
    pub fn stencil(&self) -> &SamplingStencil {
        &self.stencil
    }

    /// Takes the fields of a new fluid step and recomputes gradients and bounds (once per fluid
    /// step; parallel over cells). Lengths and finiteness are checked; on an error the fields
    /// checked before it hold the new step's values.
    pub fn update(&mut self, input: &FluidFieldsInput) -> Result<(), SamplingError> {
        let s = &self.stencil;
        match &mut self.reconstruction {
            None => self.u.update("U", s, input.u)?,
            Some((r, buf)) => {
                // Checked as the cell field first, so a bad U is named as such.
                self.u.check("U", s, input.u)?;
                r.reconstruct(input.u, buf);
                self.u.update("U", s, buf)?;
            }
        }
        self.p.update("p", s, input.p)?;
        self.grad_p.update("gradP", s, input.grad_p)?;
        self.curl_u.update("curlU", s, input.curl_u)?;
        self.du_dt.update("DUDt", s, input.du_dt)?;
        self.alpha.update("alpha", s, input.alpha)
    }

    /// The fluid at point `p` inside cell `cell` (from `Mesh::locate`), as the force models take
    /// it: grad p made dynamic (times `rho`, kg/m³), `mu` the dynamic viscosity (Pa s).
    pub fn sample(&self, cell: usize, p: &Vec3, rho: f64, mu: f64) -> Result<FluidSample, SamplingError> {
        let s = &self.stencil;
        if cell >= s.n_cells() {
            return Err(SamplingError::CellOutOfRange { cell, n_cells: s.n_cells() });
        }
        // The offset from the cell centre once for the 13 components.
        let d = p - s.centres[cell];
        Ok(FluidSample {
            u: self.u.vector_at_offset(cell, &d),
            grad_p: FluidSample::kinematic_grad_p(self.grad_p.vector_at_offset(cell, &d), rho),
            curl_u: self.curl_u.vector_at_offset(cell, &d),
            du_dt: self.du_dt.vector_at_offset(cell, &d),
            alpha_f: self.alpha.at_offset(cell, 0, &d),
            rho,
            mu,
        })
    }

    /// Kinematic pressure p/rho (m²/s²) at `p` in `cell`.
    pub fn pressure(&self, cell: usize, p: &Vec3) -> f64 {
        self.p.at(&self.stencil, cell, 0, p)
    }
}
