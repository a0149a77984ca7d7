//! `ClumpTemplate`: the spheres of one particle shape in its body frame (centroid at the origin,
//! principal axes along x, y, z), with the mass properties of their union.
//!
//! A cylinder clump is built in two steps: `clump_layout` fixes where the N spheres sit (layers
//! of rings), then three continuous parameters (common sphere radius r, outer ring radius rho_o,
//! end-layer position z_o) are fitted by Newton's method so the union has the cylinder's volume
//! and both principal moments (axial and transverse). Mass and inertia are then the cylinder's to
//! the quadrature error; the surface, which can only be bumpy, is what is left to compare.

use super::clump_layout::LayerLayout;
use super::ideal_shape::IdealShape;
use super::mass_properties::{MassProperties, DEFAULT_BANDS};
use super::projected_area::{area_equivalent_diameter, projected_area, ProjectedAreaTable, DEFAULT_ROWS};
use super::sphere_union::union_integrals;
use super::ParticleError;
use crate::math::{Mat3, Vec3};

/// Table 1 of the paper: spheres per clump for Ar = 1, 2, 3, 4.
pub const TABLE1_COUNTS: [(f64, usize); 4] = [(1.0, 1), (2.0, 143), (3.0, 207), (4.0, 296)];

/// Largest sphere count accepted: the build costs O(N²) cap tests per quadrature.
pub const MAX_SPHERES: usize = 5000;

/// The spheres of one particle shape, in the body frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ClumpTemplate {
    /// The shape the clump stands for (cylinder axis = body z).
    pub shape: IdealShape,
    /// Sphere centres in the body frame (m): centroid at the origin, principal axes = x, y, z.
    pub centres: Vec<Vec3>,
    /// Sphere radii (m).
    pub radii: Vec<f64>,
    /// Radius of the smallest sphere about the centroid containing all spheres (m).
    pub bounding_radius: f64,
    /// Mass properties of the union in the body frame (per unit density).
    pub mass_properties: MassProperties,
}

impl ClumpTemplate {
    /// Spheres per clump by default: Table 1 for Ar = 1..4, otherwise round(72 Ar) (the table's
    /// mean of 72 spheres per diameter of length); [`Self::sphere_count_note`] says which.
    pub fn default_sphere_count(aspect_ratio: f64) -> usize {
        Self::table1_count(aspect_ratio).unwrap_or_else(|| (72.0 * aspect_ratio).round().max(1.0) as usize)
    }

    /// The Table 1 count for `aspect_ratio` (within 1e-9), `None` for any other ratio.
    fn table1_count(aspect_ratio: f64) -> Option<usize> {
        TABLE1_COUNTS.iter().find(|(ar, _)| (ar - aspect_ratio).abs() < 1e-9).map(|&(_, n)| n)
    }

    /// `None` when [`Self::default_sphere_count`] takes its count from Table 1; otherwise the
    /// sentence to print, with the count used and why (so an aspect ratio outside the table
    /// never gets its sphere count silently).
    pub fn sphere_count_note(aspect_ratio: f64) -> Option<String> {
        if Self::table1_count(aspect_ratio).is_some() {
            return None;
        }
        let table: Vec<String> = TABLE1_COUNTS.iter().map(|(ar, n)| format!("Ar {ar}: {n}")).collect();
        Some(format!(
            "aspect ratio {aspect_ratio} is not in the paper's Table 1 ({}): the clump gets round(72 x {aspect_ratio}) = {} spheres (the table's mean of 72 spheres per diameter of length)",
            table.join(", "),
            Self::default_sphere_count(aspect_ratio)
        ))
    }

    /// A single sphere of diameter `diameter` (m): the paper's Ar = 1 particle.
    pub fn sphere(diameter: f64) -> Result<ClumpTemplate, ParticleError> {
        check_diameter(diameter)?;
        Self::from_spheres(IdealShape::Sphere { diameter }, vec![Vec3::zeros()], vec![0.5 * diameter])
    }

    /// The paper's particle of aspect ratio `aspect_ratio` with its Table 1 count: a sphere for
    /// Ar = 1, otherwise a cylinder clump.
    pub fn paper_particle(diameter: f64, aspect_ratio: f64) -> Result<ClumpTemplate, ParticleError> {
        if (aspect_ratio - 1.0).abs() < 1e-12 {
            return Self::sphere(diameter);
        }
        Self::cylinder(diameter, aspect_ratio, Self::default_sphere_count(aspect_ratio))
    }

    /// A cylinder of diameter `diameter` (m) and length `aspect_ratio * diameter` filled with
    /// exactly `spheres` spheres.
    pub fn cylinder(diameter: f64, aspect_ratio: f64, spheres: usize) -> Result<ClumpTemplate, ParticleError> {
        check_diameter(diameter)?;
        if !(aspect_ratio.is_finite() && aspect_ratio > 0.0) {
            return Err(ParticleError::AspectRatio(aspect_ratio));
        }
        if spheres == 0 {
            return Err(ParticleError::SphereCount);
        }
        if spheres > MAX_SPHERES {
            return Err(ParticleError::TooManySpheres(spheres));
        }
        let length = aspect_ratio * diameter;
        let shape = IdealShape::Cylinder { diameter, length };
        let layout = LayerLayout::for_count(spheres, diameter, length);
        let p = fit_layout(&layout, &shape);
        let centres = layout.centres(p.rho_o, p.z_o);
        let radii = vec![p.r; centres.len()];
        Self::from_spheres(shape, centres, radii)
    }

    /// A template from given spheres (any frame): moved to the centroid and turned to the
    /// principal axes (the axis closest to the input z stays z).
    pub fn from_spheres(shape: IdealShape, centres: Vec<Vec3>, radii: Vec<f64>) -> Result<ClumpTemplate, ParticleError> {
        if centres.is_empty() || centres.len() != radii.len() {
            return Err(ParticleError::SphereCount);
        }
        for (i, (c, &r)) in centres.iter().zip(&radii).enumerate() {
            if !(c.iter().all(|v| v.is_finite()) && r.is_finite() && r > 0.0) {
                return Err(ParticleError::BadSphere(i));
            }
        }
        let mp = MassProperties::of_spheres(&centres, &radii, DEFAULT_BANDS);
        let rot = mp.principal_axes;
        // One sphere is its own centroid, by symmetry: the banded integration's round-off
        // (~1e-21 m) would otherwise offset it, and the engine takes a sphere exactly at the
        // origin as a single sphere whose position is the body's.
        let centres: Vec<Vec3> = if centres.len() == 1 { vec![Vec3::zeros()] } else { centres.iter().map(|c| rot.transpose() * (c - mp.centroid)).collect() };
        let bounding_radius = centres.iter().zip(&radii).map(|(c, r)| c.norm() + r).fold(0.0, f64::max);
        let inertia = Mat3::from_diagonal(&mp.principal_moments);
        let mass_properties = MassProperties {
            centroid: Vec3::zeros(),
            inertia,
            principal_axes: Mat3::identity(),
            ..mp
        };
        Ok(ClumpTemplate { shape, centres, radii, bounding_radius, mass_properties })
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false: a template has at least one sphere.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Mass (kg) at density `density` (kg/m³).
    pub fn mass(&self, density: f64) -> f64 {
        density * self.mass_properties.volume
    }

    /// Area (m²) of the clump projected onto a plane normal to the body-frame direction `dir`.
    pub fn projected_area(&self, dir: &Vec3) -> f64 {
        projected_area(&self.centres, &self.radii, dir, DEFAULT_ROWS)
    }

    /// Diameter (m) of the circle with the projected area along body-frame `dir` (Ganser's d_n).
    pub fn projected_area_diameter(&self, dir: &Vec3) -> f64 {
        area_equivalent_diameter(self.projected_area(dir))
    }

    /// Projected areas tabulated against the angle to the body z axis (see
    /// [`ProjectedAreaTable`]): 46 angles (2° apart), 8 azimuths, 1000 rows; the interpolation
    /// error is below 1e-3 relative for the default clumps.
    pub fn projected_area_table(&self) -> ProjectedAreaTable {
        ProjectedAreaTable::new(&self.centres, &self.radii, 46, 8, 1000)
    }

    /// How far the union's envelope reaches (m): the largest distance of a sphere surface from
    /// the body z axis, and from the body xy plane. For the ideal cylinder these are d/2 and L/2.
    pub fn envelope(&self) -> (f64, f64) {
        let radial = self.centres.iter().zip(&self.radii).map(|(c, r)| c.xy().norm() + r).fold(0.0, f64::max);
        let axial = self.centres.iter().zip(&self.radii).map(|(c, r)| c.z.abs() + r).fold(0.0, f64::max);
        (radial, axial)
    }

    /// Principal moments of inertia (kg m²) about body x, y, z at density `density` (kg/m³).
    pub fn principal_inertia(&self, density: f64) -> Vec3 {
        self.mass_properties.principal_moments * density
    }
}

fn check_diameter(d: f64) -> Result<(), ParticleError> {
    if d.is_finite() && d > 0.0 { Ok(()) } else { Err(ParticleError::Diameter(d)) }
}

/// Fitted continuous parameters of a layout (m).
#[derive(Debug, Clone, Copy)]
struct LayoutParams {
    r: f64,
    rho_o: f64,
    z_o: f64,
}

/// Relative mismatch of (volume, axial moment, transverse moment) for the given parameters.
fn residuals(layout: &LayerLayout, shape: &IdealShape, p: LayoutParams, bands: usize) -> [f64; 3] {
    let centres = layout.centres(p.rho_o, p.z_o);
    let radii = vec![p.r; centres.len()];
    let mp = MassProperties::from_integrals(&union_integrals(&centres, &radii, bands));
    let target = shape.principal_moments();
    let it = 0.5 * (mp.inertia[(0, 0)] + mp.inertia[(1, 1)]);
    [
        mp.volume / shape.volume() - 1.0,
        mp.inertia[(2, 2)] / target.z - 1.0,
        it / target.x - 1.0,
    ]
}

/// Newton fit of the active parameters to the active targets: r to the volume always, rho_o to
/// the axial moment when the layout has rings, z_o to the transverse moment when it has more
/// than one layer. A fit that does not converge falls back to r alone (volume only).
fn fit_layout(layout: &LayerLayout, shape: &IdealShape) -> LayoutParams {
    let (d, l) = match *shape {
        IdealShape::Cylinder { diameter, length } => (diameter, length),
        IdealShape::Sphere { diameter } => (diameter, diameter),
    };
    let radius = 0.5 * d;
    let rings = layout.rings();
    let nz = layout.layers.len();
    // Nominal spacing and a start where each sphere touches the cylinder from inside.
    let mut p = if rings > 0 {
        let h = radius / (rings as f64 + 0.5);
        let r = 0.75 * h;
        LayoutParams { r, rho_o: radius - 0.8 * r, z_o: (0.5 * l - 0.8 * r).max(0.0) }
    } else {
        let r = 1.05 * radius;
        LayoutParams { r, rho_o: 0.0, z_o: (0.5 * l - r).max(0.1 * l) }
    };
    let mut active: Vec<(usize, usize)> = vec![(0, 0)]; // (parameter, target)
    if rings > 0 {
        active.push((1, 1));
    }
    if nz > 1 {
        active.push((2, 2));
    }
    let get = |p: &LayoutParams, k: usize| [p.r, p.rho_o, p.z_o][k];
    let set = |p: &mut LayoutParams, k: usize, v: f64| match k {
        0 => p.r = v,
        1 => p.rho_o = v,
        _ => p.z_o = v,
    };
    let m = active.len();
    let mut converged = false;
    let mut jac: Option<nalgebra::DMatrix<f64>> = None;
    // Coarse bands to get close, fine bands to finish (the quadrature noise at 96 bands is about
    // 1e-4, at 384 bands about 1e-5).
    for (bands, iterations, tol) in [(96, 20, 3e-4), (384, 3, 1e-6)] {
        let mut f0 = residuals(layout, shape, p, bands);
        let mut fresh = true; // a new Jacobian on the first iteration of each phase
        for _ in 0..iterations {
            let fa: Vec<f64> = active.iter().map(|&(_, t)| f0[t]).collect();
            if fa.iter().all(|v| v.abs() < tol) {
                break;
            }
            // The Jacobian by forward differences at the coarse bands; the fine phase computes it
            // once and reuses it (a chord iteration: the fine quadrature is what costs).
            if bands < 384 || fresh || jac.is_none() {
                fresh = false;
                let step = 1e-3 * d;
                let mut j = nalgebra::DMatrix::<f64>::zeros(m, m);
                for (col, &(k, _)) in active.iter().enumerate() {
                    let mut q = p;
                    set(&mut q, k, get(&p, k) + step);
                    let f1 = residuals(layout, shape, q, bands);
                    for (row, &(_, t)) in active.iter().enumerate() {
                        j[(row, col)] = (f1[t] - f0[t]) / step;
                    }
                }
                jac = Some(j);
            }
            let Some(jm) = jac.clone() else { break };
            let rhs = nalgebra::DVector::from_vec(fa.iter().map(|v| -v).collect());
            let Some(dx) = jm.lu().solve(&rhs) else { break };
            // Damped: no parameter moves by more than a fifth of the diameter in one step, and
            // the step is halved until the residual falls (the coarse Jacobian is noisy).
            let norm = |f: &[f64; 3]| active.iter().map(|&(_, t)| f[t] * f[t]).sum::<f64>();
            let n0 = norm(&f0);
            let mut scale = (0.2 * d / dx.amax().max(1e-300)).min(1.0);
            let mut accepted = false;
            for _ in 0..8 {
                let mut q = p;
                for (col, &(k, _)) in active.iter().enumerate() {
                    let v = get(&p, k) + scale * dx[col];
                    set(&mut q, k, v.max(if k == 0 { 1e-3 * d } else { 0.0 }));
                }
                let fq = residuals(layout, shape, q, bands);
                if norm(&fq) < n0 {
                    p = q;
                    f0 = fq;
                    accepted = true;
                    break;
                }
                scale *= 0.5;
            }
            if !accepted {
                break; // at the quadrature's noise level
            }
        }
        converged = active.iter().all(|&(_, t)| f0[t].abs() < 1e-4);
        if !converged && bands < 384 && active.iter().any(|&(_, t)| f0[t].abs() > 1e-2) {
            break; // far off after the coarse phase: the fine one would not rescue it
        }
    }
    if !converged {
        p = if rings > 0 {
            let h = radius / (rings as f64 + 0.5);
            LayoutParams { r: 0.75 * h, rho_o: radius - 0.75 * h, z_o: (0.5 * l - 0.75 * h).max(0.0) }
        } else {
            LayoutParams { r: radius, rho_o: 0.0, z_o: (0.5 * l - radius).max(0.0) }
        };
        p.r = fit_radius_to_volume(layout, shape, p);
    }
    p
}

/// Bisection of the common radius so the union has the shape's volume (monotone in r).
fn fit_radius_to_volume(layout: &LayerLayout, shape: &IdealShape, p: LayoutParams) -> f64 {
    let (mut lo, mut hi) = (1e-6 * shape.bounding_diameter(), shape.bounding_diameter());
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if residuals(layout, shape, LayoutParams { r: mid, ..p }, 192)[0] < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
