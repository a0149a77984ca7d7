//! Restart files: the whole DEM state of a run, written at an output time and read back into a
//! run built from the same case, so that stepping on from it is bit-identical to a run that
//! never stopped (single thread, or any fixed thread count).
//!
//! One file, `<dir>/dem.state` (the CLI and the coupled engine use `dir = CASE/<time>/uniform/erodem/`):
//! ```text
//! bytes 0..8    magic  "ERODEMST"
//! bytes 8..12   format version, u32 little-endian (FORMAT_VERSION)
//! bytes 12..20  payload length in bytes, u64 little-endian
//! bytes 20..24  CRC-32 (IEEE) of the payload, u32 little-endian
//! bytes 24..    payload: a `StateFile` in postcard (serde; f64 as their 8 bytes, bit-exact)
//! ```
//! The payload holds a signature of the run that wrote it (templates with their sphere counts,
//! mass and inertia, wall triangles, tracked wall faces, the material table); reading it into a
//! run whose signature differs is an error naming the file and what differs. A short, corrupt
//! or foreign file is an error too, never a panic. The file is written to `dem.state.tmp` and
//! renamed, so a run stopped while writing leaves the previous state intact.
//!
//! What is saved: every `BodySet` array (ids, next id, template, position, orientation,
//! velocity, body-frame angular velocity, force and torque: the integrator starts a step with
//! the stored forces), per-body `cell`, `wall_touch` and `bend_state`, the contact histories and
//! the Verlet lists with the positions they were built at (`contact::ContactState`: the rebuild
//! decision and the summation order follow them), the pipeline's `locate_due` and outflow
//! schedule (the centres at the last step that scheduled an outflow check), the erosion
//! totals, `DemStatistics` (with the drag sums), the injector (random stream position, carried
//! fraction, counters) and the time. The case (mesh, demProperties) supplies everything else.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::build::DemRun;
use super::injection::InjectorState;
use super::statistics::DemStatistics;
use super::DemError;
use crate::contact::{ContactState, PairKey, WallKey, WallMemory};
use crate::math::{Quat, Vec3};

/// File name of the state inside the restart directory.
pub const STATE_FILE: &str = "dem.state";
/// First bytes of a state file.
pub const MAGIC: &[u8; 8] = b"ERODEMST";
/// Version of the payload layout; bumped whenever a saved struct changes.
pub const FORMAT_VERSION: u32 = 4;
const HEADER: usize = 24;

/// What can go wrong reading or writing a restart file (each names the file).
#[derive(Debug, thiserror::Error)]
pub enum RestartError {
    #[error("cannot {action} {path}: {source}")]
    Io { action: &'static str, path: PathBuf, #[source] source: std::io::Error },
    #[error("{path} is not an erodem DEM state file (it does not start with \"ERODEMST\")")]
    NotAState { path: PathBuf },
    #[error("{path} has state format version {found}; this erodem reads version {supported} (restart with the erodem that wrote it, or start the run again)")]
    Version { path: PathBuf, found: u32, supported: u32 },
    #[error("{path} is truncated: {got} bytes, {expected} expected (the run that wrote it was probably stopped while writing; restart from an earlier time)")]
    Truncated { path: PathBuf, expected: u64, got: u64 },
    #[error("{path} is corrupt: {what}")]
    Corrupt { path: PathBuf, what: String },
    #[error("{path} was written by a different case or setup: {what}; restart it with the case and demProperties that wrote it")]
    Mismatch { path: PathBuf, what: String },
}

/// What identifies the run a state belongs to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Signature {
    /// Per template: sub-spheres, mass (kg), principal inertia (kg m²), bounding radius (m).
    templates: Vec<(u64, f64, [f64; 3], f64)>,
    wall_triangles: u64,
    tracked_faces: u64,
    cells: u64,
    /// Per material class: shear modulus (Pa), Poisson's ratio, density (kg/m³).
    materials: Vec<[f64; 3]>,
    /// Particle-particle and particle-wall: restitution, friction, rolling friction.
    interactions: Vec<[f64; 3]>,
    injection: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Bodies {
    ids: Vec<u64>,
    next_id: u64,
    template: Vec<u32>,
    position: Vec<[f64; 3]>,
    orientation: Vec<[f64; 4]>,
    velocity: Vec<[f64; 3]>,
    omega_body: Vec<[f64; 3]>,
    force: Vec<[f64; 3]>,
    torque: Vec<[f64; 3]>,
}

impl Erosion {
    /// The state file's record of the per-face wall totals `e`.
    fn of(e: &crate::erosion::WallErosion) -> Self {
        Erosion {
            archard_volume: e.archard_volume.clone(),
            impact_volume: e.impact_volume.clone(),
            normal_energy: e.normal_energy.clone(),
            tangential_energy: e.tangential_energy.clone(),
            impacts: e.impacts.clone(),
            untracked_samples: e.untracked_samples,
        }
    }
}

impl Bodies {
    /// The state file's record of `b`.
    fn of(b: &crate::particles::BodySet) -> Self {
        let vecs = |v: &[Vec3]| v.iter().map(a3).collect::<Vec<_>>();
        Bodies {
            ids: b.ids.clone(),
            next_id: b.next_id(),
            template: b.template.clone(),
            position: vecs(&b.position),
            orientation: b.orientation.iter().map(|q| [q.coords.x, q.coords.y, q.coords.z, q.coords.w]).collect(),
            velocity: vecs(&b.velocity),
            omega_body: vecs(&b.omega_body),
            force: vecs(&b.force),
            torque: vecs(&b.torque),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Contacts {
    /// (body_i, body_j, sphere_i, sphere_j), displacement.
    pair_history: Vec<([u32; 4], [f64; 3])>,
    /// (body, sphere, feature), displacement, normal.
    wall_history: Vec<([u32; 3], [f64; 3], [f64; 3])>,
    built_at: Vec<[f64; 3]>,
    pairs: Vec<(u32, u32)>,
    wall_list_start: Vec<u32>,
    wall_list_triangles: Vec<u32>,
    rebuilds: u64,
    /// Skin [m] the lists were built with (0 in files written before it was stored).
    #[serde(default)]
    skin: f64,
    /// Incremental list updates, bodies still without lists, and whether the lists were
    /// renumbered since the last step (`contact::ContactState`).
    list_updates: u64,
    unbuilt: Vec<u32>,
    renumbered: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Erosion {
    archard_volume: Vec<f64>,
    impact_volume: Vec<f64>,
    normal_energy: Vec<f64>,
    tangential_energy: Vec<f64>,
    impacts: Vec<u64>,
    untracked_samples: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Injector {
    seed: [u8; 32],
    stream: u64,
    word_pos: (u64, u64),
    carry: f64,
    injected: u64,
    deferred: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct StateFile {
    signature: Signature,
    time: f64,
    locate_due: bool,
    /// The pipeline's outflow schedule (`DemPipeline::outflow_schedule`).
    outflow_from: Vec<[f64; 3]>,
    bodies_added_or_removed: bool,
    bodies: Bodies,
    cell: Vec<u32>,
    wall_touch: Vec<bool>,
    bend_state: Vec<u8>,
    contacts: Contacts,
    erosion: Erosion,
    stats: DemStatistics,
    drag_sum: f64,
    drag_samples: u64,
    bend_drag_sum: f64,
    bend_drag_samples: u64,
    injector: Option<Injector>,
}

fn a3(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn v3(a: &[f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn signature(run: &DemRun) -> Signature {
    let w = &run.world;
    let m = |m: &crate::contact::Material| [m.shear_modulus, m.poissons_ratio, m.density];
    let i = |i: &crate::contact::InteractionParams| [i.restitution, i.friction, i.rolling_friction];
    Signature {
        templates: w
            .templates
            .iter()
            .zip(&w.bodies.inertia)
            .map(|(t, b)| (t.clump.radii.len() as u64, b.mass, a3(&b.principal), t.clump.bounding_radius))
            .collect(),
        wall_triangles: w.contacts.wall_mesh().len() as u64,
        tracked_faces: w.face_index.len() as u64,
        cells: run.mesh.n_cells() as u64,
        materials: vec![m(&run.config.particles.material), m(&run.config.wall.material)],
        interactions: vec![i(&run.config.particle_particle), i(&run.config.particle_wall)],
        injection: w.injection.is_some(),
    }
}

/// What differs between the saved signature `a` and the run's `b`, in words.
fn differences(a: &Signature, b: &Signature) -> Vec<String> {
    let mut out = Vec::new();
    if a.templates.len() != b.templates.len() {
        out.push(format!("{} particle templates saved, the run has {}", a.templates.len(), b.templates.len()));
    }
    for (k, (s, r)) in a.templates.iter().zip(&b.templates).enumerate() {
        if s.0 != r.0 {
            out.push(format!("template {k}: {} sub-spheres saved, the run's has {}", s.0, r.0));
        }
        if s.1 != r.1 || s.2 != r.2 {
            out.push(format!("template {k}: body mass {:e} kg saved, the run's is {:e} kg (or its inertia differs)", s.1, r.1));
        }
        if s.3 != r.3 {
            out.push(format!("template {k}: bounding radius {:e} m saved, the run's is {:e} m", s.3, r.3));
        }
    }
    let counts = [
        ("contact wall triangles", a.wall_triangles, b.wall_triangles),
        ("tracked (erosion) wall faces", a.tracked_faces, b.tracked_faces),
        ("mesh cells", a.cells, b.cells),
    ];
    for (what, s, r) in counts {
        if s != r {
            out.push(format!("{s} {what} saved, the run has {r}"));
        }
    }
    let names = ["particle", "wall"];
    for (k, (s, r)) in a.materials.iter().zip(&b.materials).enumerate() {
        if s != r {
            out.push(format!("{} material (G, nu, rho) {s:?} saved, the run's is {r:?}", names.get(k).unwrap_or(&"extra")));
        }
    }
    if a.materials.len() != b.materials.len() {
        out.push(format!("{} material classes saved, the run has {}", a.materials.len(), b.materials.len()));
    }
    let names = ["particle-particle", "particle-wall"];
    for (k, (s, r)) in a.interactions.iter().zip(&b.interactions).enumerate() {
        if s != r {
            out.push(format!("{} interaction (restitution, friction, rolling friction) {s:?} saved, the run's is {r:?}", names.get(k).unwrap_or(&"extra")));
        }
    }
    if a.injection != b.injection {
        out.push(format!("injection {} in the saved run, {} in this one", on(a.injection), on(b.injection)));
    }
    out
}

fn on(b: bool) -> &'static str {
    if b { "on" } else { "off" }
}

fn capture(run: &DemRun) -> StateFile {
    let w = &run.world;
    let b = &w.bodies;
    let vecs = |v: &[Vec3]| v.iter().map(a3).collect::<Vec<_>>();
    let c: ContactState = w.contacts.export_state();
    let e = &w.erosion;
    StateFile {
        signature: signature(run),
        time: w.time,
        locate_due: run.pipeline.locate_due(),
        outflow_from: vecs(run.pipeline.outflow_schedule().0),
        bodies_added_or_removed: run.pipeline.outflow_schedule().1,
        bodies: Bodies::of(b),
        cell: w.cell.clone(),
        wall_touch: w.wall_touch.clone(),
        // Sized to the bodies, as the next step makes it (a caller may have replaced `bodies`).
        bend_state: {
            let mut s = w.bend_state.clone();
            s.resize(b.len(), super::engine::BEND_UNSEEN);
            s
        },
        contacts: Contacts {
            pair_history: c.pair_history.iter().map(|(k, d)| ([k.body_i, k.body_j, k.sphere_i, k.sphere_j], a3(d))).collect(),
            wall_history: c.wall_history.iter().map(|(k, m)| ([k.body, k.sphere, k.feature], a3(&m.displacement), a3(&m.normal))).collect(),
            built_at: vecs(&c.built_at),
            pairs: c.pairs,
            wall_list_start: c.wall_list_start,
            wall_list_triangles: c.wall_list_triangles,
            rebuilds: c.rebuilds as u64,
            skin: w.contacts.skin(),
            list_updates: c.list_updates as u64,
            unbuilt: c.unbuilt,
            renumbered: c.renumbered,
        },
        erosion: Erosion::of(e),
        stats: w.stats.clone(),
        drag_sum: w.stats.drag_sum,
        drag_samples: w.stats.drag_samples,
        bend_drag_sum: w.stats.bend_drag_sum,
        bend_drag_samples: w.stats.bend_drag_samples,
        injector: w.injection.as_ref().map(|inj| {
            let s = inj.injector.export_state();
            Injector {
                seed: s.seed,
                stream: s.stream,
                word_pos: ((s.word_pos >> 64) as u64, s.word_pos as u64),
                carry: s.carry,
                injected: s.injected,
                deferred: s.deferred,
            }
        }),
    }
}

/// The state of a decomposed run gathered on one rank (`coupled::decomposed`), in the
/// serial file's terms: every body in id order with what the world keeps per body, the contact
/// histories by index into these bodies, the combined statistics and erosion, the injecting
/// rank's injector and the ranks' common outflow schedule.
pub struct GatheredState {
    pub bodies: crate::particles::BodySet,
    pub cell: Vec<u32>,
    pub wall_touch: Vec<bool>,
    pub bend_state: Vec<u8>,
    /// Keys ascending.
    pub pair_history: Vec<(PairKey, Vec3)>,
    pub wall_history: Vec<(WallKey, WallMemory)>,
    pub stats: DemStatistics,
    pub erosion: crate::erosion::WallErosion,
    pub injector: Option<InjectorState>,
    pub locate_due: bool,
    /// Per body, its centre at the last outflow check [m].
    pub outflow_from: Vec<Vec3>,
}

/// Writes `g` as the state file of `run`'s case and setup (`run` gives the signature and the
/// time) into `dir`, in the format [`read_state`] reads. The neighbour lists are not written
/// (each rank had its own): the run that reads it rebuilds them at its first step, which
/// changes no force (each body's contacts are summed in pair order whatever the lists).
pub fn write_gathered_state(run: &DemRun, g: &GatheredState, dir: &Path) -> Result<(), DemError> {
    let mut s = capture(run);
    let b = &g.bodies;
    let vecs = |v: &[Vec3]| v.iter().map(a3).collect::<Vec<_>>();
    s.locate_due = g.locate_due;
    s.outflow_from = vecs(&g.outflow_from);
    s.bodies_added_or_removed = false;
    s.bodies = Bodies::of(b);
    s.cell = g.cell.clone();
    s.wall_touch = g.wall_touch.clone();
    s.bend_state = g.bend_state.clone();
    s.contacts = Contacts {
        pair_history: g.pair_history.iter().map(|(k, d)| ([k.body_i, k.body_j, k.sphere_i, k.sphere_j], a3(d))).collect(),
        wall_history: g.wall_history.iter().map(|(k, m)| ([k.body, k.sphere, k.feature], a3(&m.displacement), a3(&m.normal))).collect(),
        built_at: Vec::new(),
        pairs: Vec::new(),
        wall_list_start: Vec::new(),
        wall_list_triangles: Vec::new(),
        rebuilds: g.stats.rebuilds,
        skin: run.world.contacts.skin(),
        list_updates: g.stats.list_updates,
        unbuilt: Vec::new(),
        renumbered: false,
    };
    s.erosion = Erosion::of(&g.erosion);
    s.stats = g.stats.clone();
    (s.drag_sum, s.drag_samples, s.bend_drag_sum, s.bend_drag_samples) = (g.stats.drag_sum, g.stats.drag_samples, g.stats.bend_drag_sum, g.stats.bend_drag_samples);
    s.signature.injection = g.injector.is_some();
    s.injector = g.injector.map(|i| Injector { seed: i.seed, stream: i.stream, word_pos: ((i.word_pos >> 64) as u64, i.word_pos as u64), carry: i.carry, injected: i.injected, deferred: i.deferred });
    write_file(&s, dir)
}

/// Writes the whole DEM state of `run` into directory `dir` (created), bit-exact: the file
/// `dir/dem.state` (module doc).
pub fn write_state(run: &DemRun, dir: &Path) -> Result<(), DemError> {
    write_file(&capture(run), dir)
}

fn write_file(state: &StateFile, dir: &Path) -> Result<(), DemError> {
    let path = dir.join(STATE_FILE);
    let io = |action, path: &Path| {
        let path = path.to_path_buf();
        move |source| RestartError::Io { action, path, source }
    };
    std::fs::create_dir_all(dir).map_err(io("create", dir))?;
    let payload = postcard::to_stdvec(state)
        .map_err(|e| RestartError::Corrupt { path: path.clone(), what: format!("cannot encode the state: {e}") })?;
    let mut bytes = Vec::with_capacity(HEADER + payload.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    let tmp = dir.join(format!("{STATE_FILE}.tmp"));
    std::fs::write(&tmp, &bytes).map_err(io("write", &tmp))?;
    std::fs::rename(&tmp, &path).map_err(io("rename to dem.state", &tmp))?;
    Ok(())
}

/// Reads and checks the file's header and checksum, and decodes the payload.
fn load(path: &Path) -> Result<StateFile, RestartError> {
    let bytes = std::fs::read(path).map_err(|source| RestartError::Io { action: "read", path: path.to_path_buf(), source })?;
    let p = || path.to_path_buf();
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(RestartError::NotAState { path: p() });
    }
    if bytes.len() < HEADER {
        return Err(RestartError::Truncated { path: p(), expected: HEADER as u64, got: bytes.len() as u64 });
    }
    let word = |a: usize| u32::from_le_bytes([bytes[a], bytes[a + 1], bytes[a + 2], bytes[a + 3]]);
    let version = word(8);
    if version != FORMAT_VERSION {
        return Err(RestartError::Version { path: p(), found: version, supported: FORMAT_VERSION });
    }
    let len = u64::from(word(12)) | (u64::from(word(16)) << 32);
    let expected = (HEADER as u64).saturating_add(len);
    if bytes.len() as u64 != expected {
        if (bytes.len() as u64) < expected {
            return Err(RestartError::Truncated { path: p(), expected, got: bytes.len() as u64 });
        }
        return Err(RestartError::Corrupt { path: p(), what: format!("{} bytes after the payload's end", bytes.len() as u64 - expected) });
    }
    let payload = &bytes[HEADER..];
    if crc32fast::hash(payload) != word(20) {
        return Err(RestartError::Corrupt { path: p(), what: "payload checksum does not match".into() });
    }
    let (state, rest): (StateFile, &[u8]) =
        postcard::take_from_bytes(payload).map_err(|e| RestartError::Corrupt { path: p(), what: format!("cannot decode the state: {e}") })?;
    if !rest.is_empty() {
        return Err(RestartError::Corrupt { path: p(), what: format!("{} bytes left after the state", rest.len()) });
    }
    Ok(state)
}

/// Checks that the arrays of a decoded state agree with each other and with the run.
fn check_shapes(s: &StateFile, run: &DemRun) -> Result<(), String> {
    let b = &s.bodies;
    let n = b.ids.len();
    let lens = [
        ("templates", b.template.len()),
        ("positions", b.position.len()),
        ("orientations", b.orientation.len()),
        ("velocities", b.velocity.len()),
        ("angular velocities", b.omega_body.len()),
        ("forces", b.force.len()),
        ("torques", b.torque.len()),
        ("cells", s.cell.len()),
        ("wall-touch flags", s.wall_touch.len()),
        ("bend states", s.bend_state.len()),
    ];
    if let Some((what, len)) = lens.iter().find(|(_, l)| *l != n) {
        return Err(format!("{n} body ids but {len} {what}"));
    }
    let n_templates = run.world.templates.len();
    if let Some(t) = b.template.iter().find(|&&t| t as usize >= n_templates) {
        return Err(format!("a body uses template {t}, the run has {n_templates}"));
    }
    let cells = run.mesh.n_cells();
    if let Some(c) = s.cell.iter().find(|&&c| c != u32::MAX && c as usize >= cells) {
        return Err(format!("a body is in cell {c}, the mesh has {cells}"));
    }
    if b.ids.iter().any(|&id| id >= b.next_id) {
        return Err(format!("a body id is not below the next id {}", b.next_id));
    }
    let e = &s.erosion;
    let faces = run.world.face_index.len();
    let erosion = [e.archard_volume.len(), e.impact_volume.len(), e.normal_energy.len(), e.tangential_energy.len(), e.impacts.len()];
    if erosion.iter().any(|&l| l != faces) {
        return Err(format!("erosion totals of {erosion:?} faces, the run tracks {faces}"));
    }
    Ok(())
}

/// Restores the state written by [`write_state`] from `dir` into `run` (built from the same
/// case and configuration). On any error `run` is left as it was.
pub fn read_state(run: &mut DemRun, dir: &Path) -> Result<(), DemError> {
    let path = dir.join(STATE_FILE);
    let s = load(&path)?;
    let differs = differences(&s.signature, &signature(run));
    if !differs.is_empty() {
        return Err(RestartError::Mismatch { path, what: differs.join("; ") }.into());
    }
    check_shapes(&s, run).map_err(|what| RestartError::Corrupt { path: path.clone(), what })?;
    let c = &s.contacts;
    let contacts = ContactState {
        pair_history: c
            .pair_history
            .iter()
            .map(|(k, d)| (PairKey { body_i: k[0], body_j: k[1], sphere_i: k[2], sphere_j: k[3] }, v3(d)))
            .collect(),
        wall_history: c
            .wall_history
            .iter()
            .map(|(k, d, nrm)| (WallKey { body: k[0], sphere: k[1], feature: k[2] }, WallMemory { displacement: v3(d), normal: v3(nrm) }))
            .collect(),
        built_at: c.built_at.iter().map(v3).collect(),
        pairs: c.pairs.clone(),
        wall_list_start: c.wall_list_start.clone(),
        wall_list_triangles: c.wall_list_triangles.clone(),
        rebuilds: c.rebuilds as usize,
        list_updates: c.list_updates as usize,
        unbuilt: c.unbuilt.clone(),
        renumbered: c.renumbered,
    };
    let n = s.bodies.ids.len();
    // The last fallible step: from here on nothing fails, so an error leaves `run` unchanged.
    run.world
        .contacts
        .import_state(contacts, n)
        .map_err(|e| RestartError::Corrupt { path: path.clone(), what: e.to_string() })?;
    // Lists built with another skin (`neighbourSkin` changed, or a file from before the skin
    // was stored) may miss pairs within the present one: the next step rebuilds them.
    if c.skin != run.world.contacts.skin() {
        run.world.contacts.invalidate_lists();
    }

    let w = &mut run.world;
    let b = s.bodies;
    let vecs = |v: Vec<[f64; 3]>| v.iter().map(v3).collect::<Vec<_>>();
    let bodies = &mut w.bodies;
    bodies.ids = b.ids;
    bodies.set_next_id(b.next_id);
    bodies.template = b.template;
    bodies.position = vecs(b.position);
    bodies.orientation = b.orientation.iter().map(|q| Quat::new_unchecked(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]))).collect();
    bodies.velocity = vecs(b.velocity);
    bodies.omega_body = vecs(b.omega_body);
    bodies.force = vecs(b.force);
    bodies.torque = vecs(b.torque);
    w.cell = s.cell;
    w.wall_touch = s.wall_touch;
    w.bend_state = s.bend_state;
    let e = &mut w.erosion;
    e.archard_volume = s.erosion.archard_volume;
    e.impact_volume = s.erosion.impact_volume;
    e.normal_energy = s.erosion.normal_energy;
    e.tangential_energy = s.erosion.tangential_energy;
    e.impacts = s.erosion.impacts;
    e.untracked_samples = s.erosion.untracked_samples;
    w.stats = s.stats;
    w.stats.drag_sum = s.drag_sum;
    w.stats.drag_samples = s.drag_samples;
    w.stats.bend_drag_sum = s.bend_drag_sum;
    w.stats.bend_drag_samples = s.bend_drag_samples;
    if let (Some(inj), Some(saved)) = (w.injection.as_mut(), s.injector) {
        inj.injector.import_state(&InjectorState {
            seed: saved.seed,
            stream: saved.stream,
            word_pos: (u128::from(saved.word_pos.0) << 64) | u128::from(saved.word_pos.1),
            carry: saved.carry,
            injected: saved.injected,
            deferred: saved.deferred,
        });
    }
    w.time = s.time;
    w.messages.clear();
    run.pipeline.reset_for_restored(s.locate_due, s.outflow_from.iter().map(v3).collect(), s.bodies_added_or_removed);
    Ok(())
}
