//! `erodem clump`: builds a clump template and prints its mass properties as JSON.

use super::CliError;
use crate::math::Vec3;
use crate::output::vtk::{write_vtp_file, Encoding, PointArray, PointValues};
use crate::particles::ClumpTemplate;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `erodem clump`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Aspect ratio L/d of the cylinder (1 = the paper's sphere).
    #[arg(long, allow_hyphen_values = true)]
    pub aspect_ratio: f64,
    /// Cylinder diameter d (m).
    #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
    pub diameter: f64,
    /// Number of spheres (default: the paper's Table 1, 1 / 143 / 207 / 296 for Ar = 1..4).
    #[arg(long, allow_hyphen_values = true)]
    pub spheres: Option<usize>,
    /// Particle density (kg/m³).
    #[arg(long, default_value_t = 3000.0, allow_hyphen_values = true)]
    pub density: f64,
    /// Also write the spheres to this VTK PolyData file (.vtp) for ParaView.
    #[arg(long)]
    pub vtk: Option<PathBuf>,
}

/// The JSON printed by `erodem clump`; all values SI.
#[derive(Debug, Serialize)]
pub struct ClumpReport {
    /// `sphere` or `cylinder`.
    pub shape: &'static str,
    pub aspect_ratio: f64,
    /// m
    pub diameter: f64,
    /// m
    pub length: f64,
    pub spheres: usize,
    /// Where the sphere count comes from: `given` (--spheres), `table1` (the paper's Table 1)
    /// or `72 x Ar` (an aspect ratio outside Table 1: round(72 Ar)).
    pub spheres_from: &'static str,
    /// Volume of the union of the spheres (m³).
    pub volume: f64,
    /// Volume of the ideal shape (m³).
    pub volume_ideal: f64,
    /// kg
    pub mass: f64,
    /// kg/m³
    pub density: f64,
    /// Principal moments about body x, y, z (z = cylinder axis), kg m².
    pub principal_inertia: [f64; 3],
    /// The ideal shape's principal moments, kg m².
    pub principal_inertia_ideal: [f64; 3],
    /// Volume-equivalent diameter (m).
    pub d_v: f64,
    /// Surface area of the union (m²).
    pub surface_area: f64,
    /// Surface area of the ideal shape (m²).
    pub surface_area_ideal: f64,
    /// π d_v² / area of the clump.
    pub sphericity: f64,
    /// π d_v² / area of the ideal shape.
    pub sphericity_ideal: f64,
    /// Radius of the bounding sphere about the centroid (m).
    pub bounding_radius: f64,
    /// Smallest and largest sphere radius (m).
    pub sphere_radius: [f64; 2],
    /// Largest distance of the clump surface from the axis and from the mid-plane (m).
    pub envelope: [f64; 2],
    /// Estimated quadrature errors: volume (m³), principal inertia (kg m²), area (m²).
    pub quadrature_error: [f64; 3],
}

/// Builds the template the arguments describe.
pub fn template(args: &Args) -> Result<ClumpTemplate, CliError> {
    let sphere = (args.aspect_ratio - 1.0).abs() < 1e-12 && args.spheres.unwrap_or(1) == 1;
    let t = if sphere {
        ClumpTemplate::sphere(args.diameter)
    } else {
        let n = args.spheres.unwrap_or_else(|| ClumpTemplate::default_sphere_count(args.aspect_ratio));
        ClumpTemplate::cylinder(args.diameter, args.aspect_ratio, n)
    };
    t.map_err(|e| CliError::new(format!("--aspect-ratio/--diameter/--spheres: {e}")))
}

/// The report for a template at a density (kg/m³).
pub fn report(args: &Args, t: &ClumpTemplate) -> ClumpReport {
    let mp = &t.mass_properties;
    let rho = args.density;
    let arr = |v: Vec3| [v.x, v.y, v.z];
    let (shape, length) = match t.shape {
        crate::particles::IdealShape::Sphere { diameter } => ("sphere", diameter),
        crate::particles::IdealShape::Cylinder { length, .. } => ("cylinder", length),
    };
    let (re, ze) = t.envelope();
    ClumpReport {
        shape,
        aspect_ratio: args.aspect_ratio,
        diameter: args.diameter,
        length,
        spheres: t.len(),
        spheres_from: match (args.spheres, ClumpTemplate::sphere_count_note(args.aspect_ratio)) {
            (Some(_), _) => "given",
            (None, None) => "table1",
            (None, Some(_)) => "72 x Ar",
        },
        volume: mp.volume,
        volume_ideal: t.shape.volume(),
        mass: t.mass(rho),
        density: rho,
        principal_inertia: arr(t.principal_inertia(rho)),
        principal_inertia_ideal: arr(t.shape.principal_moments() * rho),
        d_v: mp.volume_equivalent_diameter(),
        surface_area: mp.surface_area,
        surface_area_ideal: t.shape.surface_area(),
        sphericity: mp.sphericity(),
        sphericity_ideal: t.shape.sphericity(),
        bounding_radius: t.bounding_radius,
        sphere_radius: [
            t.radii.iter().copied().fold(f64::INFINITY, f64::min),
            t.radii.iter().copied().fold(0.0, f64::max),
        ],
        envelope: [re, ze],
        quadrature_error: [mp.error.volume, mp.error.inertia * rho, mp.error.surface_area],
    }
}

/// Runs `erodem clump`.
pub fn run(args: &Args) -> Result<(), CliError> {
    if !(args.density.is_finite() && args.density > 0.0) {
        return Err(CliError::new(format!("--density must be a positive density in kg/m³, got {}", args.density)));
    }
    let t = template(args)?;
    if args.spheres.is_none() {
        if let Some(note) = ClumpTemplate::sphere_count_note(args.aspect_ratio) {
            eprintln!("erodem clump: {note}; pass --spheres N to choose another");
        }
    }
    if let Some(path) = &args.vtk {
        let arrays = [PointArray { name: "radius", values: PointValues::Scalars(&t.radii) }];
        write_vtp_file(path, &t.centres, &arrays, Encoding::Ascii).map_err(|e| CliError::new(format!("--vtk: {e}")))?;
    }
    let json = serde_json::to_string_pretty(&report(args, &t)).map_err(|e| CliError::new(e.to_string()))?;
    println!("{json}");
    Ok(())
}
