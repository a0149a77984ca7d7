//! `constant/demProperties`: every input of a DEM run, read with OpenFOAM's dictionary syntax.
//! Every key, its unit and its default are documented in `docs/dem.md`; unknown keys are
//! rejected with the file and line, so a misspelt key is never silently ignored.

use std::path::Path;

use crate::contact::{ClumpDamping, InteractionParams, Material};
use crate::coupling::void_fraction::VolumeScheme;
use crate::coupling::{BuoyancyMode, DragLaw, ForceModels, GanserK1, LiftModel, SampledVelocity, VoidageCorrection};
use crate::erosion::{ArchardWear, FinnieErosion};
use crate::foam::{read_dictionary, Dictionary, Entry, FoamError, Token};
use crate::math::{vec3, Quat, Vec3};

use super::DemError;

/// Particle shape of `particles { shape ...; }`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeKind {
    /// A single sphere of diameter `diameter`.
    Sphere,
    /// A cylinder of diameter `diameter` and length `aspectRatio × diameter`, as a clump.
    Cylinder,
}

/// `particles { ... }`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSpec {
    pub shape: ShapeKind,
    /// Sphere or cylinder diameter d (m).
    pub diameter: f64,
    /// L/d of a cylinder (-).
    pub aspect_ratio: f64,
    /// Spheres per clump; `None` = Table 1's count.
    pub clump_spheres: Option<usize>,
    /// Particle material (G Pa, nu -, rho kg/m³).
    pub material: Material,
}

/// `wall { ... }`.
#[derive(Debug, Clone, PartialEq)]
pub struct WallSpec {
    /// Wall patches for contacts; `None` = every patch of type `wall`.
    pub patches: Option<Vec<String>>,
    /// Wall material (G Pa, nu -, rho kg/m³; density for erosion rates).
    pub material: Material,
}

/// One entry of `initialParticles`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialParticle {
    /// Centre of mass (m).
    pub position: Vec3,
    /// Velocity (m/s).
    pub velocity: Vec3,
    /// Angular velocity, world frame (rad/s).
    pub angular_velocity: Vec3,
    /// Orientation, body to world.
    pub orientation: Quat,
}

/// `erosion { ... }`.
#[derive(Debug, Clone, PartialEq)]
pub struct ErosionSpec {
    pub archard: ArchardWear,
    pub finnie: FinnieErosion,
    /// Patches whose faces accumulate erosion; `None` = the contact wall patches.
    pub patches: Option<Vec<String>>,
}

/// Velocity of injected bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InjectionVelocity {
    /// A given vector (m/s).
    Given(Vec3),
    /// The fluid velocity at the insertion point.
    Fluid,
}

/// `injection { ... }`.
#[derive(Debug, Clone, PartialEq)]
pub struct InjectionSpec {
    pub patch: String,
    /// kg/s.
    pub mass_flow_rate: f64,
    pub velocity: InjectionVelocity,
    pub seed: u64,
}

/// `fluid { ... }`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FluidSpec {
    /// No fluid (default).
    None,
    /// A uniform, steady fluid.
    Uniform {
        /// Fluid velocity (m/s).
        u: Vec3,
        /// Density (kg/m³).
        rho: f64,
        /// Dynamic viscosity (Pa s).
        mu: f64,
        /// The force models; gravity off (the engine applies m g), `g` = the run's gravity.
        models: ForceModels,
    },
    /// The fluid OpenFOAM hands over each fluid step (`type openfoam;`, the default with
    /// `engine dem;`): only the coupled engine (`coupled::CoupledDem`) can run it; density and
    /// viscosity come from the solver.
    OpenFoam {
        /// The force models; gravity off (the engine applies m g), `g` = the run's gravity.
        models: ForceModels,
        /// The cell velocity the bodies sample (`velocity cell|faceReconstructed;`, default
        /// `cell`; `coupling::face_reconstruction`).
        velocity: SampledVelocity,
    },
}

/// When the coupled engine evaluates the fluid forces (`coupling { forceUpdate ...; }`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ForceUpdate {
    /// Once per fluid step, at a body's first DEM sub-step of the step, then held (`fluidStep`).
    FluidStep,
    /// At every DEM sub-step, from the fluid of the current fluid step (`subStep`, default).
    #[default]
    SubStep,
}

impl ForceUpdate {
    /// Names accepted by `forceUpdate`.
    pub const NAMES: [&'static str; 2] = ["fluidStep", "subStep"];
}

/// `coupling { subSteps N; forceUpdate ...; voidFraction ...; }`: how the coupled engine
/// (`engine dem;`) steps the particles within one fluid step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingSpec {
    /// DEM sub-steps per fluid step N (dt_p = dt_f / N); `None`: ceil(dt_f / timeStep).
    pub sub_steps: Option<u32>,
    /// When the fluid forces are evaluated.
    pub force_update: ForceUpdate,
    /// When the cell weights that carry a body's exchange to the fluid are computed
    /// (`weightUpdate`): every sub-step (default), or at a body's first sub-step of the fluid
    /// step and held (the last sub-step, which gives alpha_f, always recomputes them).
    pub weight_update: ForceUpdate,
    /// How a body's volume and forces are spread over cells.
    pub void_fraction: VolumeScheme,
    /// `voidFractionSmoothing L` (m): the solid volume of alpha_f is spread by a conservative
    /// diffusion with kernel standard deviation L (`coupling::smoothing`); 0 (default): off.
    pub void_fraction_smoothing: f64,
    /// `multiRate on` (default off): bodies that cannot touch anything within a fluid step
    /// advance by one step of the fluid step's length (`coupled::multi_rate`, docs/coupling.md
    /// "Multi-rate sub-stepping"); the others by the DEM step.
    pub multi_rate: bool,
    /// `relaxationFraction c` (-, default [`DEFAULT_RELAXATION_FRACTION`]): with `multiRate`,
    /// a body takes the coarse step only while it is at most c tau_p, tau_p its drag
    /// relaxation time (m + m_a)/K.
    pub relaxation_fraction: f64,
}

impl Default for CouplingSpec {
    fn default() -> Self {
        Self {
            sub_steps: None,
            force_update: ForceUpdate::default(),
            weight_update: ForceUpdate::default(),
            void_fraction: VolumeScheme::default(),
            void_fraction_smoothing: 0.0,
            multi_rate: false,
            relaxation_fraction: DEFAULT_RELAXATION_FRACTION,
        }
    }
}

/// Default of `coupling.relaxationFraction`: a coarse step of at most 0.05 tau_p, whose error
/// in a slip velocity's relaxation is about c/4 = 1.25 % (docs/coupling.md).
pub const DEFAULT_RELAXATION_FRACTION: f64 = 0.05;

/// Everything `constant/demProperties` holds.
#[derive(Debug, Clone, PartialEq)]
pub struct DemConfig {
    /// DEM time step (s); 0 when not given (allowed only with `engine dem;` and
    /// `coupling.subSteps`, where dt_p = dt_f / subSteps).
    pub time_step: f64,
    /// End time (s); infinite when not given (allowed only with `engine dem;`, whose end is
    /// controlDict's).
    pub end_time: f64,
    /// `engine` of demProperties (the coupled solver's engine), if given.
    pub engine: Option<String>,
    /// `coupling { ... }` (read with `engine dem;`).
    pub coupling: CouplingSpec,
    /// Gravitational acceleration (m/s²).
    pub gravity: Vec3,
    pub particles: ParticleSpec,
    pub wall: WallSpec,
    pub particle_particle: InteractionParams,
    pub particle_wall: InteractionParams,
    pub initial: Vec<InitialParticle>,
    /// Output interval (s).
    pub output_interval: f64,
    pub erosion: ErosionSpec,
    pub injection: Option<InjectionSpec>,
    /// Patches through which bodies leave normally.
    pub outlets: Vec<String>,
    pub fluid: FluidSpec,
    /// Verlet skin of the neighbour lists [m] (`neighbourSkin`); `None`: 0.1 particle
    /// diameters. Lists are rebuilt once a body has moved half of it.
    pub neighbour_skin: Option<f64>,
    /// How clump contacts are damped (`interactions.clumpDamping`: `group`, the default, or
    /// `perSphere`, the paper's multi-sphere model).
    pub clump_damping: ClumpDamping,
    /// `parallel { particles replicated|decomposed; }` (read with `engine dem;`): how a
    /// parallel run's ranks share the particles (docs/parallel.md); ignored by a serial run.
    pub parallel_particles: ParallelParticles,
    /// `parallel { fluid gathered|halo; }` (read with `engine dem;`): which cells' fluid fields
    /// a decomposed run's ranks receive each fluid step (docs/parallel.md, "The fluid halo");
    /// `halo` by default with `particles decomposed;`, `gathered` (the only choice) with
    /// `particles replicated;`.
    pub parallel_fluid: ParallelFluid,
}

/// `parallel.fluid`: every rank receives every cell's fluid fields (`gathered`), or only
/// those of its halo (`halo`: the cells its bodies can sample or deposit into during a fluid
/// step; only with `particles decomposed;`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ParallelFluid {
    #[default]
    Gathered,
    Halo,
}

impl ParallelFluid {
    /// Names accepted by `parallel.fluid`.
    pub const NAMES: [&'static str; 2] = ["gathered", "halo"];
}

/// `parallel.particles`: every rank advances every body (`replicated`, the default), or each
/// rank owns the bodies of its cells and exchanges migrants and ghosts after every DEM step
/// (`decomposed`; docs/parallel.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ParallelParticles {
    #[default]
    Replicated,
    Decomposed,
}

impl ParallelParticles {
    /// Names accepted by `parallel.particles`.
    pub const NAMES: [&'static str; 2] = ["replicated", "decomposed"];
}

const TOP_KEYS: &[&str] =
    &["timeStep", "endTime", "gravity", "particles", "wall", "interactions", "initialParticles", "output", "erosion", "injection", "outlets", "fluid", "engine", "coupling", "neighbourSkin", "parallel"];

/// A positive finite number from an optional entry, else the default.
fn positive(d: &Dictionary, key: &str, default: Option<f64>, unit: &str) -> Result<f64, FoamError> {
    match d.get(key) {
        Some(e) => {
            let v = e.as_scalar()?;
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(e.error(format!("must be a finite value > 0 {unit}, got {v}")))
            }
        }
        None => default.map_or_else(|| d.scalar(key), Ok),
    }
}

fn in_range(d: &Dictionary, key: &str, default: f64, ok: impl Fn(f64) -> bool, what: &str) -> Result<f64, FoamError> {
    match d.get(key) {
        Some(e) => {
            let v = e.as_scalar()?;
            if ok(v) {
                Ok(v)
            } else {
                Err(e.error(format!("{what}, got {v}")))
            }
        }
        None => Ok(default),
    }
}

fn material(d: Option<&Dictionary>, extra: &[&str], default: Material) -> Result<Material, FoamError> {
    let Some(d) = d else { return Ok(default) };
    let mut keys = vec!["shearModulus", "poissonsRatio", "density"];
    keys.extend_from_slice(extra);
    d.reject_unknown(&keys)?;
    Ok(Material {
        shear_modulus: positive(d, "shearModulus", Some(default.shear_modulus), "Pa")?,
        poissons_ratio: in_range(d, "poissonsRatio", default.poissons_ratio, |v| v > -1.0 && v < 0.5, "must lie in (-1, 0.5)")?,
        density: positive(d, "density", Some(default.density), "kg/m3")?,
    })
}

fn interaction(d: Option<&Dictionary>, default: InteractionParams) -> Result<InteractionParams, FoamError> {
    let Some(d) = d else { return Ok(default) };
    d.reject_unknown(&["restitution", "friction", "rollingFriction"])?;
    Ok(InteractionParams {
        restitution: in_range(d, "restitution", default.restitution, |v| v > 0.0 && v <= 1.0, "must lie in (0, 1]")?,
        friction: in_range(d, "friction", default.friction, |v| v.is_finite() && v >= 0.0, "must be >= 0")?,
        rolling_friction: in_range(d, "rollingFriction", default.rolling_friction, |v| v.is_finite() && v >= 0.0, "must be >= 0")?,
    })
}

fn names(d: &Dictionary, key: &str) -> Result<Option<Vec<String>>, FoamError> {
    Ok(match d.get(key) {
        Some(e) => Some(e.as_words()?.into_iter().map(str::to_string).collect()),
        None => None,
    })
}

/// The rotation taking body z (the cylinder axis) onto `axis`.
fn orientation_from_axis(e: &Entry, axis: Vec3) -> Result<Quat, FoamError> {
    let n = axis.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(e.error("axis must be a non-zero direction (x y z)"));
    }
    let z = Vec3::z();
    Ok(Quat::rotation_between(&z, &(axis / n)).unwrap_or_else(|| Quat::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI)))
}

fn initial_particle(d: &Dictionary) -> Result<InitialParticle, FoamError> {
    d.reject_unknown(&["position", "velocity", "angularVelocity", "orientation", "axis"])?;
    let finite = |key: &str, v: Vec3| -> Result<Vec3, FoamError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(v)
        } else {
            Err(d.entry(key)?.error("must be finite"))
        }
    };
    let position = finite("position", d.vector("position")?)?;
    let velocity = finite("velocity", d.opt_vector("velocity")?.unwrap_or_else(Vec3::zeros))?;
    let angular_velocity = finite("angularVelocity", d.opt_vector("angularVelocity")?.unwrap_or_else(Vec3::zeros))?;
    let orientation = match (d.get("orientation"), d.get("axis")) {
        (Some(e), Some(_)) => return Err(e.error("give either `orientation (qw qx qy qz)` or `axis (x y z)`, not both")),
        (Some(e), None) => {
            let q = e.as_scalars()?;
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if q.len() != 4 || !(n.is_finite() && n > 0.0) {
                return Err(e.error("expected a non-zero quaternion of 4 numbers (qw qx qy qz)"));
            }
            Quat::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
        }
        (None, Some(e)) => orientation_from_axis(e, e.as_vector()?)?,
        (None, None) => Quat::identity(),
    };
    Ok(InitialParticle { position, velocity, angular_velocity, orientation })
}

fn fluid_models(d: Option<&Dictionary>, gravity: Vec3) -> Result<ForceModels, DemError> {
    let mut m = ForceModels { gravity: false, g: gravity, ..ForceModels::default() };
    let Some(d) = d else { return Ok(m) };
    d.reject_unknown(&["drag", "ganserK1", "voidage", "lift", "virtualMass", "virtualMassCoefficient", "pressureGradient", "buoyancy"])?;
    let named = |key: &str, err: crate::coupling::CouplingError| -> DemError {
        match d.entry(key) {
            Ok(e) => DemError::Foam(e.error(err.to_string())),
            Err(e) => DemError::Foam(e),
        }
    };
    if let Some(w) = d.opt_word("drag")? {
        m.drag = DragLaw::from_name(w).map_err(|e| named("drag", e))?;
    }
    if let Some(w) = d.opt_word("ganserK1")? {
        let k1 = GanserK1::from_name(w).map_err(|e| named("ganserK1", e))?;
        if !matches!(m.drag, DragLaw::Ganser(_)) {
            // `with_ganser_k1` leaves other laws alone: the option would be dropped unseen.
            return Err(DemError::Foam(d.entry("ganserK1")?.error(format!(
                "`ganserK1 {w};` is an option of `drag Ganser;`, but the drag law is `{}`{}; remove ganserK1 or set `drag Ganser;`",
                m.drag.name(),
                if d.get("drag").is_none() { " (the default)" } else { "" }
            ))));
        }
        m.drag = m.drag.with_ganser_k1(k1);
    }
    if let Some(w) = d.opt_word("voidage")? {
        m.voidage = VoidageCorrection::from_name(w).map_err(|e| named("voidage", e))?;
    }
    if let Some(w) = d.opt_word("lift")? {
        m.lift = LiftModel::from_name(w).map_err(|e| named("lift", e))?;
    }
    if let Some(b) = d.opt_bool("virtualMass")? {
        m.virtual_mass = b;
    }
    m.c_vm = in_range(d, "virtualMassCoefficient", m.c_vm, |v| v.is_finite() && v >= 0.0, "must be >= 0")?;
    if let Some(b) = d.opt_bool("pressureGradient")? {
        m.pressure_gradient = b;
    }
    if let Some(w) = d.opt_word("buoyancy")? {
        m.buoyancy = BuoyancyMode::from_name(w).map_err(|e| named("buoyancy", e))?;
    }
    m.check().map_err(|e| DemError::Foam(d.error_here(e.to_string())))?;
    Ok(m)
}

fn coupling_spec(c: &Dictionary) -> Result<CouplingSpec, DemError> {
    c.reject_unknown(&["subSteps", "forceUpdate", "weightUpdate", "voidFraction", "voidFractionSmoothing", "multiRate", "relaxationFraction"])?;
    let sub_steps = match c.get("subSteps") {
        Some(e) => {
            let n = e.as_label()?;
            if !(1..=1_000_000).contains(&n) {
                return Err(e.error(format!("must be an integer in 1..1000000 (DEM steps per fluid step), got {n}")).into());
            }
            Some(n as u32)
        }
        None => None,
    };
    let update = |key: &str| -> Result<ForceUpdate, DemError> {
        match c.opt_word(key)? {
            None | Some("subStep") => Ok(ForceUpdate::SubStep),
            Some("fluidStep") => Ok(ForceUpdate::FluidStep),
            Some(w) => Err(c.entry(key)?.error(format!("unknown `{w}`; valid: {}", ForceUpdate::NAMES.join(", "))).into()),
        }
    };
    let (force_update, weight_update) = (update("forceUpdate")?, update("weightUpdate")?);
    let void_fraction = match c.opt_word("voidFraction")? {
        None => VolumeScheme::default(),
        Some(w) => VolumeScheme::from_name(w).map_err(|m| c.entry("voidFraction").map(|e| e.error(m)).unwrap_or_else(|e| e))?,
    };
    let void_fraction_smoothing = match c.get("voidFractionSmoothing") {
        None => 0.0,
        Some(e) => {
            let l = e.as_scalar()?;
            if !(l.is_finite() && (0.0..=1.0).contains(&l)) {
                return Err(e.error(format!("must be a length in m in 0..1 (0: off; a few particle diameters, e.g. 2e-3), got {l}")).into());
            }
            l
        }
    };
    let multi_rate = c.opt_bool("multiRate")?.unwrap_or(false);
    let relaxation_fraction = match c.get("relaxationFraction") {
        None => DEFAULT_RELAXATION_FRACTION,
        Some(e) if !multi_rate => return Err(e.error("is read only with `multiRate on;`".to_string()).into()),
        Some(e) => {
            let f = e.as_scalar()?;
            if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                return Err(e.error(format!("must be a fraction of the relaxation time in (0, 1] (default {DEFAULT_RELAXATION_FRACTION}), got {f}")).into());
            }
            f
        }
    };
    Ok(CouplingSpec { sub_steps, force_update, weight_update, void_fraction, void_fraction_smoothing, multi_rate, relaxation_fraction })
}

trait ErrorHere {
    fn error_here(&self, message: String) -> FoamError;
}

impl ErrorHere for Dictionary {
    fn error_here(&self, message: String) -> FoamError {
        FoamError::Entry { path: self.file().to_path_buf(), line: self.line(), key: "forces".into(), message }
    }
}

impl DemConfig {
    /// Reads `CASE/constant/demProperties`.
    pub fn read(case: &Path) -> Result<DemConfig, DemError> {
        let path = case.join("constant").join("demProperties");
        let dict = read_dictionary(&path)?;
        Self::from_dictionary(&dict)
    }

    /// The configuration of a parsed demProperties dictionary.
    pub fn from_dictionary(d: &Dictionary) -> Result<DemConfig, DemError> {
        d.reject_unknown(TOP_KEYS)?;
        let engine = d.opt_word("engine")?.map(str::to_string);
        let coupled = engine.as_deref() == Some("dem");
        let coupling = match d.opt_sub_dict("coupling")? {
            Some(c) if coupled => coupling_spec(c)?,
            Some(_) => return Err(d.entry("coupling")?.error("`coupling` is read only with `engine dem;` (the coupled solver's DEM engine); remove it or set the engine").into()),
            None => CouplingSpec::default(),
        };
        let (parallel_particles, parallel_fluid) = match d.opt_sub_dict("parallel")? {
            Some(p) if coupled => {
                p.reject_unknown(&["particles", "fluid"])?;
                let particles = match p.opt_word("particles")? {
                    None | Some("replicated") => ParallelParticles::Replicated,
                    Some("decomposed") => ParallelParticles::Decomposed,
                    Some(w) => return Err(p.entry("particles")?.error(format!("unknown `{w}`; valid: {}", ParallelParticles::NAMES.join(", "))).into()),
                };
                let fluid = match (p.opt_word("fluid")?, particles) {
                    (None, ParallelParticles::Decomposed) | (Some("halo"), ParallelParticles::Decomposed) => ParallelFluid::Halo,
                    (None, _) | (Some("gathered"), _) => ParallelFluid::Gathered,
                    (Some("halo"), _) => return Err(p.entry("fluid")?.error("`fluid halo;` needs `particles decomposed;` (replicated particles sample every cell); remove it or decompose the particles").into()),
                    (Some(w), _) => return Err(p.entry("fluid")?.error(format!("unknown `{w}`; valid: {}", ParallelFluid::NAMES.join(", "))).into()),
                };
                (particles, fluid)
            }
            Some(_) => return Err(d.entry("parallel")?.error("`parallel` is read only with `engine dem;` (a parallel run of the coupled solver); remove it or set the engine").into()),
            None => (ParallelParticles::default(), ParallelFluid::default()),
        };
        // With `engine dem;` the fluid solver's controlDict decides the end, and subSteps may
        // replace timeStep (docs/coupling.md, "The DEM engine").
        let time_step = if coupled && coupling.sub_steps.is_some() && d.get("timeStep").is_none() { 0.0 } else { positive(d, "timeStep", None, "s")? };
        let end_time = if coupled && d.get("endTime").is_none() { f64::INFINITY } else { positive(d, "endTime", None, "s")? };
        let gravity = d.opt_vector("gravity")?.unwrap_or(vec3(0.0, 0.0, -9.81));

        let pd = d.opt_sub_dict("particles")?;
        let pmat = material(pd, &["shape", "diameter", "aspectRatio", "clumpSpheres"], Material { shear_modulus: 1e8, poissons_ratio: 0.25, density: 3000.0 })?;
        let empty = Dictionary::new();
        let p = pd.unwrap_or(&empty);
        let shape = match p.opt_word("shape")? {
            None | Some("sphere") => ShapeKind::Sphere,
            Some("cylinder") => ShapeKind::Cylinder,
            Some(w) => return Err(p.entry("shape")?.error(format!("unknown shape `{w}`; valid shapes: sphere, cylinder")).into()),
        };
        let clump_spheres = match p.get("clumpSpheres") {
            Some(e) => {
                let n = e.as_label()?;
                if !(1..=5000).contains(&n) {
                    return Err(e.error(format!("must be an integer in 1..5000, got {n}")).into());
                }
                Some(n as usize)
            }
            None => None,
        };
        let particles = ParticleSpec {
            shape,
            diameter: positive(p, "diameter", Some(1e-3), "m")?,
            aspect_ratio: positive(p, "aspectRatio", Some(2.0), "")?,
            clump_spheres,
            material: pmat,
        };

        let wd = d.opt_sub_dict("wall")?;
        let wall = WallSpec {
            material: material(wd, &["patches"], Material { shear_modulus: 2.5e10, poissons_ratio: 0.32, density: 7800.0 })?,
            patches: match wd {
                Some(w) => names(w, "patches")?,
                None => None,
            },
        };

        let (mut pp, mut pw, mut clump_damping) = (None, None, ClumpDamping::default());
        if let Some(i) = d.opt_sub_dict("interactions")? {
            i.reject_unknown(&["particleParticle", "particleWall", "clumpDamping"])?;
            pp = i.opt_sub_dict("particleParticle")?;
            pw = i.opt_sub_dict("particleWall")?;
            if let Some(e) = i.get("clumpDamping") {
                let w = e.as_word()?;
                clump_damping = ClumpDamping::from_name(w)
                    .ok_or_else(|| e.error(format!("unknown clump damping `{w}`; valid: {}", ClumpDamping::NAMES.join(", "))))?;
            }
        }
        let particle_particle = interaction(pp, InteractionParams { restitution: 0.5, friction: 0.6, rolling_friction: 0.05 })?;
        let particle_wall = interaction(pw, InteractionParams { restitution: 0.5, friction: 0.4, rolling_friction: 0.05 })?;

        let mut initial = Vec::new();
        if let Some(e) = d.get("initialParticles") {
            let items: &[Token] = match e.as_tokens()? {
                [Token::List(items)] => items,
                [Token::Label(_), Token::List(items)] => items,
                _ => return Err(e.error("expected a list of sub-dictionaries `( { position (x y z); ... } ... )`").into()),
            };
            for t in items {
                match t {
                    Token::Dict(pd) => initial.push(initial_particle(pd)?),
                    _ => return Err(e.error("every item of the list must be a sub-dictionary `{ position (x y z); ... }`").into()),
                }
            }
        }

        let output_interval = match d.opt_sub_dict("output")? {
            Some(o) => {
                o.reject_unknown(&["interval"])?;
                positive(o, "interval", Some(end_time / 10.0), "s")?
            }
            None => end_time / 10.0,
        };

        let erosion = match d.opt_sub_dict("erosion")? {
            Some(e) => {
                e.reject_unknown(&["wearCoefficient", "hardness", "finnieFlowStress", "finnieCuttingFraction", "patches"])?;
                let (a, f) = (ArchardWear::default(), FinnieErosion::default());
                ErosionSpec {
                    archard: ArchardWear {
                        wear_coefficient: in_range(e, "wearCoefficient", a.wear_coefficient, |v| v.is_finite() && v >= 0.0, "must be >= 0")?,
                        hardness: positive(e, "hardness", Some(a.hardness), "Pa")?,
                    },
                    finnie: FinnieErosion {
                        flow_stress: positive(e, "finnieFlowStress", Some(f.flow_stress), "Pa")?,
                        cutting_fraction: in_range(e, "finnieCuttingFraction", f.cutting_fraction, |v| (0.0..=1.0).contains(&v), "must lie in [0, 1]")?,
                    },
                    patches: names(e, "patches")?,
                }
            }
            None => ErosionSpec { archard: ArchardWear::default(), finnie: FinnieErosion::default(), patches: None },
        };

        let injection = match d.opt_sub_dict("injection")? {
            Some(i) => {
                i.reject_unknown(&["patch", "massFlowRate", "velocity", "seed"])?;
                let v = i.entry("velocity")?;
                let velocity = match v.as_tokens()? {
                    [Token::Word(w)] if w == "fluid" => InjectionVelocity::Fluid,
                    _ => InjectionVelocity::Given(v.as_vector().map_err(|_| v.error("expected a vector (x y z) in m/s or the word `fluid`"))?),
                };
                let seed = match i.get("seed") {
                    Some(e) => u64::try_from(e.as_label()?).map_err(|_| e.error("must be an integer >= 0"))?,
                    None => 1,
                };
                Some(InjectionSpec {
                    patch: i.word("patch")?.to_string(),
                    mass_flow_rate: in_range(i, "massFlowRate", 0.0, |v| v.is_finite() && v >= 0.0, "must be >= 0 kg/s")?,
                    velocity,
                    seed,
                })
            }
            None => None,
        };
        let outlets = names(d, "outlets")?.unwrap_or_default();
        let neighbour_skin = match d.get("neighbourSkin") {
            Some(_) => Some(positive(d, "neighbourSkin", None, "m")?),
            None => None,
        };

        let fluid = match d.opt_sub_dict("fluid")? {
            Some(f) => {
                f.reject_unknown(&["type", "U", "rho", "mu", "forces", "velocity"])?;
                match f.opt_word("type")?.unwrap_or(if coupled { "openfoam" } else { "none" }) {
                    "none" => FluidSpec::None,
                    "openfoam" => {
                        for key in ["U", "rho", "mu"] {
                            if let Some(e) = f.get(key) {
                                return Err(e.error("not read with `type openfoam`: the velocity comes from OpenFOAM's U, rho and mu from transportProperties (rho, nu); remove it").into());
                            }
                        }
                        let velocity = match f.opt_word("velocity")? {
                            None => SampledVelocity::Cell,
                            Some(w) => match SampledVelocity::from_name(w) {
                                Some(v) => v,
                                None => {
                                    let valid = SampledVelocity::NAMES.join(", ");
                                    return Err(f.entry("velocity")?.error(format!("unknown sampled velocity `{w}`; valid: {valid}")).into());
                                }
                            },
                        };
                        FluidSpec::OpenFoam { models: fluid_models(f.opt_sub_dict("forces")?, gravity)?, velocity }
                    }
                    "uniform" if f.get("velocity").is_some() => {
                        return Err(f.entry("velocity")?.error("only read with `type openfoam` (the uniform fluid has one velocity, `U`); remove it").into())
                    }
                    "uniform" => FluidSpec::Uniform {
                        u: f.opt_vector("U")?.unwrap_or_else(Vec3::zeros),
                        rho: positive(f, "rho", Some(998.2), "kg/m3")?,
                        mu: positive(f, "mu", Some(1.003e-3), "Pa s")?,
                        models: fluid_models(f.opt_sub_dict("forces")?, gravity)?,
                    },
                    w => return Err(f.entry("type")?.error(format!("unknown fluid type `{w}`; valid types: none, uniform, openfoam")).into()),
                }
            }
            None if coupled => FluidSpec::OpenFoam { models: fluid_models(None, gravity)?, velocity: SampledVelocity::Cell },
            None => FluidSpec::None,
        };
        if let (Some(inj), FluidSpec::None) = (&injection, &fluid) {
            if inj.velocity == InjectionVelocity::Fluid {
                return Err(d.entry("injection")?.error("`velocity fluid` needs a fluid; give a vector or a `fluid { type uniform; ... }`").into());
            }
        }
        Ok(DemConfig {
            time_step,
            end_time,
            engine,
            coupling,
            gravity,
            particles,
            wall,
            particle_particle,
            particle_wall,
            initial,
            output_interval,
            erosion,
            injection,
            outlets,
            neighbour_skin,
            clump_damping,
            fluid,
            parallel_particles,
            parallel_fluid,
        })
    }
}
