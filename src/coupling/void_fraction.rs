//! Void fraction alpha_f from the clumps' sub-sphere volumes (PHYSICS.md "Particles to fluid").
//!
//! Each clump's volume is spread over its sub-spheres in proportion to their own volumes (the
//! union's volume, not the sum of the overlapping spheres, is what is spread), and each
//! sub-sphere's share over the cells it occupies:
//! - `Centre`: all of it to the cell holding the sphere's centre;
//! - `Divided`: 29 sample points of equal volume (the centre, and two shells of 14 directions:
//!   the 8 cube corners and 6 face normals, at the radii that halve each shell's volume), each
//!   carrying 1/29 of the share to the cell that holds it, as CFDEM's "divided" scheme does. A
//!   point outside the mesh (a sphere touching the wall) gives its share to the centre's cell,
//!   so the solid volume in the mesh is conserved exactly.
//!
//! The same per-cell weights carry the body's forces to the fluid ([`super::source`]).

use crate::math::Vec3;

/// What the deposit needs of a mesh: cell volumes and point location from a nearby cell.
pub trait CellLocator: Sync {
    fn n_cells(&self) -> usize;
    /// Volume of a cell (m³).
    fn cell_volume(&self, cell: usize) -> f64;
    /// The cell holding `p`, searching from `hint` (a cell near `p`); `None` outside the mesh.
    fn locate_near(&self, p: &Vec3, hint: usize) -> Option<usize>;
    /// Whether `locate_near(q, cell)` is `cell` for every q within `radius` of `centre`
    /// (conservative: `false` when unsure). Default `false`.
    fn holds_ball(&self, _cell: usize, _centre: &Vec3, _radius: f64) -> bool {
        false
    }
}

/// How a sphere's volume is spread over cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VolumeScheme {
    /// All to the cell of the sphere's centre.
    Centre,
    /// 29 equal-volume sample points (for spheres that are not small against the cells).
    #[default]
    Divided,
}

impl VolumeScheme {
    /// Names accepted in demProperties (`voidFraction { scheme divided; }`).
    pub const NAMES: [&'static str; 2] = ["centre", "divided"];

    pub fn from_name(name: &str) -> Result<Self, String> {
        match name {
            "centre" => Ok(Self::Centre),
            "divided" => Ok(Self::Divided),
            _ => Err(format!("unknown void fraction scheme `{name}`; valid: {}", Self::NAMES.join(", "))),
        }
    }
}

/// Offsets (in sphere radii) of the 29 divided-scheme points; each carries 1/29 of the volume.
fn divided_offsets() -> [Vec3; 29] {
    // Volume fractions: core [0, 1/29], shell 1 [1/29, 15/29], shell 2 [15/29, 1]; each shell's
    // points sit at the radius that halves the shell's volume.
    let r1 = ((1.0 + 15.0) / 2.0 / 29.0f64).cbrt();
    let r2 = ((15.0 + 29.0) / 2.0 / 29.0f64).cbrt();
    let s = 1.0 / 3f64.sqrt();
    let mut dirs = Vec::with_capacity(14);
    for &x in &[-s, s] {
        for &y in &[-s, s] {
            for &z in &[-s, s] {
                dirs.push(Vec3::new(x, y, z));
            }
        }
    }
    for k in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut d = Vec3::zeros();
            d[k] = sign;
            dirs.push(d);
        }
    }
    let mut out = [Vec3::zeros(); 29];
    for (i, d) in dirs.iter().enumerate() {
        out[1 + i] = d * r1;
        out[15 + i] = d * r2;
    }
    out
}

/// Per-cell weights of one body (summing to 1): the cells its volume and forces go to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellWeights {
    /// (cell, weight), cells unique and sorted.
    pub cells: Vec<(u32, f64)>,
}

impl CellWeights {
    fn add(&mut self, cell: usize, w: f64) {
        match self.cells.binary_search_by_key(&(cell as u32), |&(c, _)| c) {
            Ok(i) => self.cells[i].1 += w,
            Err(i) => self.cells.insert(i, (cell as u32, w)),
        }
    }

    /// Weights of a body made of `spheres` (world centre, radius, cell of the centre), its
    /// volume shared in proportion to r³. Spheres whose centre is outside the mesh (`None`)
    /// give their share to the other spheres; `None` if every centre is outside.
    pub fn of_body(
        locator: &impl CellLocator,
        scheme: VolumeScheme,
        spheres: impl Iterator<Item = (Vec3, f64, Option<usize>)> + Clone,
    ) -> Option<Self> {
        let total: f64 = spheres.clone().filter(|s| s.2.is_some()).map(|s| s.1.powi(3)).sum();
        if !(total > 0.0) {
            return None;
        }
        let offsets = divided_offsets();
        let mut w = CellWeights::default();
        for (centre, radius, cell) in spheres {
            let Some(cell) = cell else { continue };
            let share = radius.powi(3) / total;
            match scheme {
                VolumeScheme::Centre => w.add(cell, share),
                // A sphere inside its cell puts all 29 points there: one add, no point location.
                VolumeScheme::Divided if locator.holds_ball(cell, &centre, radius) => w.add(cell, share),
                VolumeScheme::Divided => {
                    let part = share / 29.0;
                    for off in &offsets {
                        let p = centre + off * radius;
                        let c = locator.locate_near(&p, cell).unwrap_or(cell);
                        w.add(c, part);
                    }
                }
            }
        }
        Some(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The divided points are an equal-volume quadrature of the sphere: their mean of r² must
    /// be close to the sphere's (3/5 r²) — a check that the shells sit where they should
    /// (the 29-point rule is 2% off, which matters nothing for spreading volume).
    #[test]
    fn divided_points_are_volume_weighted() {
        let pts = divided_offsets();
        let mean_r2 = pts.iter().map(|p| p.norm_squared()).sum::<f64>() / 29.0;
        assert!((mean_r2 - 0.6).abs() / 0.6 < 0.03, "{mean_r2}");
        let centroid: Vec3 = pts.iter().sum::<Vec3>() / 29.0;
        assert!(centroid.norm() < 1e-15);
        assert!(pts.iter().all(|p| p.norm() < 1.0));
    }

    #[test]
    fn scheme_names() {
        assert_eq!(VolumeScheme::from_name("divided"), Ok(VolumeScheme::Divided));
        let err = VolumeScheme::from_name("engulfed").unwrap_err();
        assert!(err.contains("centre, divided"), "{err}");
    }
}

impl CellLocator for crate::mesh::Mesh {
    fn n_cells(&self) -> usize {
        crate::mesh::Mesh::n_cells(self)
    }

    fn cell_volume(&self, cell: usize) -> f64 {
        self.cell_volumes()[cell]
    }

    fn locate_near(&self, p: &Vec3, hint: usize) -> Option<usize> {
        self.locate_from(p, hint)
    }

    fn holds_ball(&self, cell: usize, centre: &Vec3, radius: f64) -> bool {
        self.contains_ball(cell, centre, radius)
    }
}
