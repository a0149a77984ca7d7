//! The cell velocity reconstructed from face-interpolated velocities: the velocity the
//! particles sample with `fluid { velocity faceReconstructed; }` (docs/sampling.md
//! "Face-reconstructed velocity").
//!
//! Per face f the velocity u_f is the linear interpolation of the two cells' U (OpenFOAM's
//! `linear` weights); on a boundary face it is zero on a `wall` patch (no-slip; a moving wall
//! is not known here) and the owner cell's U on every other patch (inlets, outlets, empty,
//! symmetry: the value the C ABI does not hand over). Then per cell c
//!
//!   u_c = (Σ_f S_f S_f^T / |S_f|)^-1 Σ_f S_f (u_f · S_f) / |S_f|
//!
//! over the cell's faces: OpenFOAM's `fvc::reconstruct` of the interpolated flux
//! u_f · S_f. A profile c + a (-1)^k along a uniform stack of layers has face values c, so
//! the reconstruction removes that mode (docs/validation.md, the odd-even finding); a linear
//! field is reproduced in every cell whose faces pair up symmetrically about its centre
//! (a box cell) and whose faces are all internal.

use super::sampling::SamplingError;
use crate::math::{Mat3, Vec3};
use crate::mesh::Mesh;

/// Which cell velocity the particles sample (`fluid { velocity cell|faceReconstructed; }`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SampledVelocity {
    /// OpenFOAM's cell-centred U as handed over (default).
    #[default]
    Cell,
    /// The reconstruction from face-interpolated U ([`FaceReconstruction`]).
    FaceReconstructed,
}

impl SampledVelocity {
    /// Names accepted by `velocity`.
    pub const NAMES: [&'static str; 2] = ["cell", "faceReconstructed"];

    /// The mode of a `velocity` word, `None` for an unknown one.
    pub fn from_name(w: &str) -> Option<Self> {
        match w {
            "cell" => Some(Self::Cell),
            "faceReconstructed" => Some(Self::FaceReconstructed),
            _ => None,
        }
    }
}

/// How a boundary face's velocity is taken.
#[derive(Debug, Clone, Copy, PartialEq)]
enum BoundaryValue {
    /// Zero (a `wall` patch: no-slip).
    Zero,
    /// The owner cell's U.
    Owner,
}

/// Mesh geometry of the reconstruction, built once per mesh.
#[derive(Debug, Clone)]
pub struct FaceReconstruction {
    /// Per internal face: owner, neighbour, owner weight w (u_f = w u_o + (1 - w) u_n) and
    /// S_f / |S_f|^(1/2) (so that the contribution is s (u_f · s), with s s^T = S S^T / |S|).
    internal: Vec<(u32, u32, f64, Vec3)>,
    /// Per boundary face: owner, how its value is taken, S_f / |S_f|^(1/2).
    boundary: Vec<(u32, BoundaryValue, Vec3)>,
    /// Per cell: (Σ_f S_f S_f^T / |S_f|)^-1 (1/m²).
    inverse: Vec<Mat3>,
}

impl FaceReconstruction {
    /// The reconstruction of `mesh`. A cell whose face tensor is singular (its faces span
    /// fewer than 3 directions: not a closed cell) is an error naming it.
    pub fn new(mesh: &Mesh) -> Result<Self, SamplingError> {
        let n = mesh.n_cells();
        let (owner, neighbour) = (mesh.owner(), mesh.neighbour());
        let (fc, sf, cc) = (mesh.face_centres(), mesh.face_areas(), mesh.cell_centres());
        let scaled = |f: usize| sf[f] / sf[f].norm().sqrt();
        let mut tensor = vec![Mat3::zeros(); n];
        let mut internal = Vec::with_capacity(mesh.n_internal_faces());
        for f in 0..mesh.n_internal_faces() {
            let (o, nb) = (owner[f] as usize, neighbour[f] as usize);
            // OpenFOAM's surfaceInterpolation::makeWeights: the distances along S_f.
            let (dof, dnf) = (sf[f].dot(&(fc[f] - cc[o])).abs(), sf[f].dot(&(cc[nb] - fc[f])).abs());
            let w = if dof + dnf > 0.0 { dnf / (dof + dnf) } else { 0.5 };
            let s = scaled(f);
            let t = s * s.transpose();
            tensor[o] += t;
            tensor[nb] += t;
            internal.push((o as u32, nb as u32, w, s));
        }
        let mut boundary = Vec::with_capacity(mesh.n_faces() - mesh.n_internal_faces());
        for (p, patch) in mesh.patches().iter().enumerate() {
            let value = if patch.kind == "wall" { BoundaryValue::Zero } else { BoundaryValue::Owner };
            for f in patch.faces() {
                debug_assert_eq!(mesh.face_patch(f), Some(p));
                let s = scaled(f);
                tensor[owner[f] as usize] += s * s.transpose();
                boundary.push((owner[f], value, s));
            }
        }
        let inverse = tensor
            .iter()
            .enumerate()
            .map(|(c, t)| t.try_inverse().filter(|i| i.iter().all(|v| v.is_finite())).ok_or(SamplingError::DegenerateCell { cell: c }))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { internal, boundary, inverse })
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.inverse.len()
    }

    /// The reconstructed cell velocities of the cell velocities `u` (3 per cell, m/s) into
    /// `out` (3 per cell). Both must be 3 × n_cells long (the caller checks `u`).
    pub fn reconstruct(&self, u: &[f64], out: &mut [f64]) {
        let n = self.n_cells();
        assert!(u.len() == 3 * n && out.len() == 3 * n, "reconstruct: {} and {} values for {n} cells", u.len(), out.len());
        let at = |c: usize| Vec3::new(u[3 * c], u[3 * c + 1], u[3 * c + 2]);
        let mut sum = vec![Vec3::zeros(); n];
        for &(o, nb, w, s) in &self.internal {
            let (o, nb) = (o as usize, nb as usize);
            let uf = at(o) * w + at(nb) * (1.0 - w);
            let b = s * uf.dot(&s);
            sum[o] += b;
            sum[nb] += b;
        }
        for &(o, value, s) in &self.boundary {
            let o = o as usize;
            if value == BoundaryValue::Owner {
                sum[o] += s * at(o).dot(&s);
            }
        }
        for (c, (inv, b)) in self.inverse.iter().zip(&sum).enumerate() {
            let v = inv * b;
            out[3 * c..3 * c + 3].copy_from_slice(v.as_slice());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::block::box_mesh;

    fn mesh(n: [usize; 3], kind: &str) -> Mesh {
        Mesh::new(box_mesh(Vec3::zeros(), Vec3::new(0.02, 0.03, 0.05), n, kind)).unwrap()
    }

    fn interior(n: [usize; 3]) -> impl Iterator<Item = usize> {
        let [nx, ny, nz] = n;
        (1..nz - 1).flat_map(move |k| (1..ny - 1).flat_map(move |j| (1..nx - 1).map(move |i| i + nx * (j + ny * k))))
    }

    #[test]
    fn names_round_trip() {
        for w in SampledVelocity::NAMES {
            assert!(SampledVelocity::from_name(w).is_some(), "{w}");
        }
        assert_eq!(SampledVelocity::from_name("faces"), None);
        assert_eq!(SampledVelocity::default(), SampledVelocity::Cell);
    }

    /// A uniform box cell's faces pair up about its centre, so the linear interpolation of a
    /// linear field is its exact face value and the reconstruction returns the cell value:
    /// exact to round-off (1e-12 of the field's range) in every cell whose faces are internal.
    #[test]
    fn linear_field_is_reproduced_in_interior_cells() {
        let n = [4, 5, 7];
        let m = mesh(n, "wall");
        let r = FaceReconstruction::new(&m).unwrap();
        let a = Mat3::new(1.0, -2.0, 0.5, 3.0, 0.2, -1.0, 0.7, 4.0, -0.3) * 10.0;
        let b = Vec3::new(0.1, -0.2, 0.3);
        let u: Vec<f64> = m.cell_centres().iter().flat_map(|x| (a * x + b).as_slice().to_vec()).collect();
        let mut out = vec![0.0; u.len()];
        r.reconstruct(&u, &mut out);
        let mut checked = 0;
        for c in interior(n) {
            for k in 0..3 {
                assert!((out[3 * c + k] - u[3 * c + k]).abs() < 1e-12, "cell {c} component {k}: {} vs {}", out[3 * c + k], u[3 * c + k]);
            }
            checked += 1;
        }
        assert_eq!(checked, 2 * 3 * 5);
    }

    /// U = c + a (-1)^k along z (k the layer): every internal z-face has the value c (the mean
    /// of the two layers), the x and y faces the cell's own value, which for the z component
    /// carries no weight (S_f ⟂ z). So the interior cells' U_z is c to round-off (1e-12 of a),
    /// while the cell field alternates by ±a. The x, y components (uniform here) are kept.
    #[test]
    fn odd_even_mode_along_layers_is_removed() {
        let n = [3, 3, 9];
        let m = mesh(n, "patch");
        let r = FaceReconstruction::new(&m).unwrap();
        let (c0, a) = (0.005, 0.0012);
        let nxy = n[0] * n[1];
        let u: Vec<f64> = (0..m.n_cells())
            .flat_map(|c| {
                let k = c / nxy;
                [0.001, -0.002, c0 + a * if k % 2 == 0 { 1.0 } else { -1.0 }]
            })
            .collect();
        let mut out = vec![0.0; u.len()];
        r.reconstruct(&u, &mut out);
        for c in nxy..(n[2] - 1) * nxy {
            assert!((out[3 * c + 2] - c0).abs() < 1e-12 * a, "cell {c}: U_z {} (cell value {})", out[3 * c + 2], u[3 * c + 2]);
            assert!((out[3 * c] - 0.001).abs() < 1e-15 && (out[3 * c + 1] + 0.002).abs() < 1e-15, "cell {c}: {:?}", &out[3 * c..3 * c + 3]);
        }
    }

    /// On a wall the face value is zero: a uniform U parallel to the walls x = 0 and x = L is
    /// kept in the cells beside them (those faces carry nothing of U_z), and its normal
    /// component U_x halves in the cells at the wall (faces 0 and U_x; uniform box: (0 + U_x)/2).
    #[test]
    fn wall_faces_take_zero() {
        let n = [4, 3, 3];
        let m = mesh(n, "wall");
        let r = FaceReconstruction::new(&m).unwrap();
        let u: Vec<f64> = (0..m.n_cells()).flat_map(|_| [0.2, 0.0, 1.0]).collect();
        let mut out = vec![0.0; u.len()];
        r.reconstruct(&u, &mut out);
        let c = n[0] * (1 + n[1]); // i = 0, j = 1, k = 1: at the wall x = 0 only
        assert!((out[3 * c] - 0.1).abs() < 1e-14, "{:?}", &out[3 * c..3 * c + 3]);
        assert!((out[3 * c + 2] - 1.0).abs() < 1e-14, "{:?}", &out[3 * c..3 * c + 3]);
    }
}
