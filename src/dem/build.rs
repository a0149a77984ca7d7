//! A DEM run built from a case: `constant/polyMesh` (walls, outlets, inlet) and
//! `constant/demProperties` ([`DemConfig`]).

use std::path::Path;
use std::sync::Arc;

use super::config::{DemConfig, FluidSpec, ShapeKind};
use super::engine::{BodyTemplate, DemParams, DemPipeline, DemWorld, Injection, StepReport};
use super::fluid::{BodyForces, NoFluid, UniformFluid};
use super::outflow::Outflow;
use super::statistics::DemStatistics;
use super::{DemError, Injector, InjectorSettings};
use crate::contact::{ContactParams, ContactSystem, MaterialTable};
use crate::coupling::ParticleShape;
use crate::erosion::{WallErosion, WallFaceIndex};
use crate::foam::PolyMeshData;
use crate::mesh::{Mesh, WallFace, WallSelection};
use crate::math::Vec3;
use crate::particles::{BodyInertia, BodyInit, BodySet, ClumpTemplate};

/// Everything a DEM run needs: the state, the pipeline, the step parameters, the fluid hook.
pub struct DemRun {
    pub world: DemWorld,
    pub pipeline: DemPipeline,
    pub params: DemParams,
    pub fluid: Box<dyn BodyForces>,
    pub config: DemConfig,
    pub mesh: Arc<Mesh>,
    /// The tracked wall faces, in the order of `world.face_index` (areas for erosion rates).
    pub erosion_faces: Vec<WallFace>,
    /// Whether the erosion profile warnings were shown already (once per run).
    pub erosion_warned: bool,
    /// `world.erosion.untracked_samples` when last reported in the log (reported again only
    /// when it grew).
    pub untracked_reported: u64,
    /// Bulk flow velocity U (m/s) and fluid dynamic viscosity mu (Pa s) for the run's Stokes
    /// number in summary.json: |U| of a uniform fluid; the coupled engine sets it from the
    /// inlet flux at each write; `None` leaves St out.
    pub stokes_flow: Option<(f64, f64)>,
}

impl DemRun {
    /// One step (see `DemPipeline::step`).
    pub fn step(&mut self) -> Result<StepReport, DemError> {
        self.pipeline.step(&mut self.world, &self.params, self.fluid.as_mut())
    }
}

/// The particle template that `particles { ... }` describes, with its fluid-force shape.
pub fn particle_template(config: &DemConfig) -> Result<(ClumpTemplate, ParticleShape), DemError> {
    let p = &config.particles;
    Ok(match p.shape {
        ShapeKind::Sphere => (ClumpTemplate::sphere(p.diameter)?, ParticleShape::sphere(p.diameter)),
        ShapeKind::Cylinder => {
            let n = p.clump_spheres.unwrap_or_else(|| ClumpTemplate::default_sphere_count(p.aspect_ratio));
            let t = ClumpTemplate::cylinder(p.diameter, p.aspect_ratio, n)?;
            // Drag sees the clump's volume and the ideal cylinder's sphericity (docs/particles.md),
            // and for Ganser `projectedArea` the ideal cylinder's projected area at the body's
            // orientation (docs/fluid-forces.md).
            let volume = t.mass_properties.volume;
            let shape = ParticleShape { d_v: t.mass_properties.volume_equivalent_diameter(), phi: t.shape.sphericity(), volume, d_n: None, ideal: Some(t.shape) };
            (t, shape)
        }
    })
}

/// A cylinder clump's principal moments (kg m²) with the two transverse ones (body x and y; z
/// is the cylinder's axis) replaced by their mean when they differ by less than 1e-4: the
/// filling's rings of equally spaced spheres make the union transversely isotropic up to the
/// overlaps between rings, and the measured differences (2e-7 to 9e-6 relative for Ar 2-4 and
/// 10 to 296 spheres) are of the size of the quadrature's own error estimate (6e-6 for Ar 2,
/// 143 spheres; docs/particles.md). Equal moments make the clump a symmetric top, whose free
/// rotation the integrator follows exactly in two rotations instead of five.
pub fn transversely_isotropic(principal: Vec3) -> Vec3 {
    let (a, b) = (principal.x, principal.y);
    if (a - b).abs() < 1e-4 * a.max(b) {
        let m = 0.5 * (a + b);
        Vec3::new(m, m, principal.z)
    } else {
        principal
    }
}

/// Builds the run for the case at `case` with `config` and primes it (forces of the initial
/// state; particles that start overlapping are an error naming them).
pub fn build_world(case: &Path, config: &DemConfig) -> Result<DemRun, DemError> {
    build_world_from_mesh(Mesh::read(case)?, config)
}

/// [`build_world`] for a mesh already in memory (e.g. `mesh::block::box_mesh`).
pub fn build_world_from_mesh(mesh: Mesh, config: &DemConfig) -> Result<DemRun, DemError> {
    let mesh = Arc::new(mesh);
    let selection = match &config.wall.patches {
        Some(names) => WallSelection::Named(names.clone()),
        None => WallSelection::AllWalls,
    };
    let surface = mesh.wall_surface(&selection)?;
    let wall_patches: Vec<usize> = {
        let mut v: Vec<usize> = surface.faces.iter().map(|f| f.patch as usize).collect();
        v.dedup();
        v
    };

    let (clump, shape) = particle_template(config)?;
    let rho = config.particles.material.density;
    let principal = clump.principal_inertia(rho);
    let principal = if config.particles.shape == ShapeKind::Cylinder { transversely_isotropic(principal) } else { principal };
    let inertia = BodyInertia::new(clump.mass(rho), principal)?;
    let mut table = MaterialTable::new(vec![config.particles.material, config.wall.material])?;
    table.set_interaction(0, 0, config.particle_particle)?;
    table.set_interaction(0, 1, config.particle_wall)?;
    // Walls never meet walls; the table wants every pair filled.
    table.set_interaction(1, 1, config.particle_wall)?;
    let patch_class = vec![1u16; mesh.patches().len()];
    // Skin 0.1 d by default: 1e-4 m for the paper's 1 mm particles (the contact module's
    // default), tuned for beds; fast dilute flows rebuild less often with a larger one.
    let params = ContactParams {
        skin: config.neighbour_skin.unwrap_or(0.1 * config.particles.diameter),
        clump_damping: config.clump_damping,
        ..ContactParams::default()
    };
    let contacts = ContactSystem::new(surface.triangles.clone(), &patch_class, &table, params)?;

    let tracked: Vec<usize> = match &config.erosion.patches {
        Some(names) => names.iter().map(|n| mesh.patch_index(n)).collect::<Result<_, _>>()?,
        None => wall_patches.clone(),
    };
    let face_index = WallFaceIndex::new(mesh.patches(), &tracked);
    let erosion = WallErosion::new(face_index.len(), config.erosion.archard, config.erosion.finnie);
    let all_faces = if tracked == wall_patches { surface.faces.clone() } else {
        mesh.wall_surface(&WallSelection::Named(tracked.iter().map(|&k| mesh.patches()[k].name.clone()).collect()))?.faces
    };

    let outflow = Outflow::new(mesh.clone(), &config.outlets)?;
    let injection = match &config.injection {
        Some(spec) => {
            let data = PolyMeshData {
                points: mesh.points().to_vec(),
                faces: mesh.faces().clone(),
                owner: mesh.owner().to_vec(),
                neighbour: mesh.neighbour().to_vec(),
                patches: mesh.patches().to_vec(),
            };
            let settings = InjectorSettings {
                patch: spec.patch.clone(),
                mass_flow_rate: spec.mass_flow_rate,
                body_mass: inertia.mass,
                bounding_radius: clump.bounding_radius,
                gap: 0.02 * config.particles.diameter,
                attempts: 50,
                seed: spec.seed,
            };
            Some(Injection { injector: Injector::new(&data, settings)?, template: 0, velocity: spec.velocity })
        }
        None => None,
    };

    let templates = vec![BodyTemplate { clump, shape, material: 0 }];
    let mut world = DemWorld {
        bodies: BodySet::new(vec![inertia]),
        templates,
        cell: Vec::new(),
        wall_touch: Vec::new(),
        bend_state: Vec::new(),
        bend: crate::erosion::output::detect_bend(&mesh, "bend", "inlet").ok(),
        contacts,
        face_index,
        erosion,
        injection,
        outflow: Some(outflow),
        stats: DemStatistics::default(),
        time: 0.0,
        messages: Vec::new(),
        ghost: Vec::new(),
    };
    if config.particles.shape == ShapeKind::Cylinder && config.particles.clump_spheres.is_none() {
        if let Some(note) = ClumpTemplate::sphere_count_note(config.particles.aspect_ratio) {
            world.messages.push(format!("demProperties particles: {note}; set `clumpSpheres` to choose another"));
        }
    }
    for (k, p) in config.initial.iter().enumerate() {
        world.add_body(BodyInit { template: 0, position: p.position, orientation: p.orientation, velocity: p.velocity, angular_velocity: p.angular_velocity })?;
        if world.cell[k] == u32::MAX {
            let x = p.position;
            return Err(DemError::Case(format!("initialParticles: particle {k} at ({}, {}, {}) m is outside the mesh", x.x, x.y, x.z)));
        }
    }
    world.stats.initial = config.initial.len() as u64;

    let mut fluid: Box<dyn BodyForces> = match config.fluid {
        // The OpenFOAM fluid is the coupled engine's own hook (`coupled::CoupledDem`), set per step.
        FluidSpec::None | FluidSpec::OpenFoam { .. } => Box::new(NoFluid),
        FluidSpec::Uniform { u, rho, mu, models } => Box::new(UniformFluid::new(u, rho, mu, models)?),
    };
    let params = DemParams { dt: config.time_step, gravity: config.gravity };
    let mut pipeline = DemPipeline::new();
    pipeline.prime(&mut world, &params, fluid.as_mut())?;
    let stokes_flow = match config.fluid {
        FluidSpec::Uniform { u, mu, .. } => Some((u.norm(), mu)),
        _ => None,
    };
    Ok(DemRun { world, pipeline, params, fluid, config: config.clone(), mesh, erosion_faces: all_faces, erosion_warned: false, untracked_reported: 0, stokes_flow })
}
