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

/// Radius (in sphere radii) of the divided scheme's inner shell (the 14 points of
/// `divided_offsets()[1..15]`); the core point is `divided_offsets()[0]`, the sphere's centre.
fn inner_shell_radius() -> f64 {
    ((1.0 + 15.0) / 2.0 / 29.0f64).cbrt()
}

/// Relative margin on [`inner_shell_radius`] for the ball that must hold the inner points: far
/// above the rounding of centre + offset · radius (a few 1e-16).
const INNER_BALL_MARGIN: f64 = 1e-9;

/// Offsets (in sphere radii) of the 29 divided-scheme points; each carries 1/29 of the volume.
fn divided_offsets() -> [Vec3; 29] {
    // Volume fractions: core [0, 1/29], shell 1 [1/29, 15/29], shell 2 [15/29, 1]; each shell's
    // points sit at the radius that halves the shell's volume.
    let r1 = inner_shell_radius();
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
        // r * r * r: the value `powi(3)` gives (r (r r), the same two products), without its
        // library call.
        let cube = |r: f64| r * r * r;
        let total: f64 = spheres.clone().filter(|s| s.2.is_some()).map(|s| cube(s.1)).sum();
        if !(total > 0.0) {
            return None;
        }
        let offsets = divided_offsets();
        let inner = inner_shell_radius() * (1.0 + INNER_BALL_MARGIN);
        let mut w = CellWeights::default();
        for (centre, radius, cell) in spheres {
            let Some(cell) = cell else { continue };
            let share = cube(radius) / total;
            match scheme {
                VolumeScheme::Centre => w.add(cell, share),
                // A sphere inside its cell puts all 29 points there: one add, no point location.
                VolumeScheme::Divided if locator.holds_ball(cell, &centre, radius) => w.add(cell, share),
                VolumeScheme::Divided => {
                    let part = share / 29.0;
                    // The core point is the centre, in `cell`; the inner shell's 14 points are in
                    // `cell` too when a ball about them is. Only the others are located (the
                    // same cells, added in the same order, as locating all 29).
                    let inner_in_cell = locator.holds_ball(cell, &centre, inner * radius);
                    for (k, off) in offsets.iter().enumerate() {
                        let c = if k == 0 || (k < 15 && inner_in_cell) {
                            cell
                        } else {
                            locator.locate_near(&(centre + off * radius), cell).unwrap_or(cell)
                        };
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

    /// The weights with the short cuts (the core point taken as the centre's cell, the inner
    /// shell's 14 points as the cell when a ball about them is inside it) are bit for bit those
    /// of locating all 29 points one by one (the scheme as written before the short cuts), on a
    /// warped box mesh, for spheres all over it: inside a cell, astride faces, touching the
    /// boundary.
    #[test]
    fn short_cuts_give_the_weights_of_locating_every_point() {
        use crate::mesh::{block::box_mesh, Mesh};
        let (size, n) = (Vec3::new(0.012, 0.01, 0.008), [6, 5, 4]);
        let mut data = box_mesh(Vec3::zeros(), size, n, "wall");
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for p in data.points.iter_mut() {
            if (0..3).all(|k| p[k] > 1e-9 && p[k] < size[k] - 1e-9) {
                *p += Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 8e-4;
            }
        }
        let mesh = Mesh::new(data).expect("a valid warped box");
        let reference = |spheres: &[(Vec3, f64, Option<usize>)]| {
            let total: f64 = spheres.iter().filter(|s| s.2.is_some()).map(|s| s.1.powi(3)).sum();
            let mut w = CellWeights::default();
            for &(centre, radius, cell) in spheres {
                let Some(cell) = cell else { continue };
                let share = radius.powi(3) / total;
                if mesh.contains_ball(cell, &centre, radius) {
                    w.add(cell, share);
                    continue;
                }
                for off in &divided_offsets() {
                    let c = mesh.locate_from(&(centre + off * radius), cell).unwrap_or(cell);
                    w.add(c, share / 29.0);
                }
            }
            w
        };
        let (mut inner_taken, mut bodies) = (0, 0);
        for _ in 0..400 {
            let x = Vec3::new(rnd() * size.x, rnd() * size.y, rnd() * size.z);
            let spheres: Vec<(Vec3, f64, Option<usize>)> = (0..5)
                .map(|k| {
                    let c = x + Vec3::new(2e-4 * k as f64, 1e-4 * k as f64, 0.0);
                    let r = 1e-4 + 3e-4 * rnd();
                    (c, r, mesh.locate(&c))
                })
                .collect();
            if spheres.iter().all(|s| s.2.is_none()) {
                continue;
            }
            let got = CellWeights::of_body(&mesh, VolumeScheme::Divided, spheres.iter().copied()).expect("a sphere inside");
            assert_eq!(got, reference(&spheres), "spheres {spheres:?}");
            bodies += 1;
            let inner = inner_shell_radius() * (1.0 + INNER_BALL_MARGIN);
            inner_taken += spheres.iter().filter(|s| s.2.is_some_and(|c| !mesh.contains_ball(c, &s.0, s.1) && mesh.contains_ball(c, &s.0, inner * s.1))).count();
        }
        assert!(bodies > 300 && inner_taken > 100, "{bodies} bodies, inner shell short cut taken {inner_taken} times");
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
