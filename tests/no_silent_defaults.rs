//! No silent wrong answers (issue 15 §5): inputs that used to be dropped, guessed or counted
//! without a word are refused with the file and key, or said in the log and counted.
//! None of these needs OpenFOAM (box meshes built in code, the corpus cavity).

mod common;

use std::path::Path;
use std::process::Command;

use erodem::coupling::ParticleShape;
use erodem::dem::{build_world_from_mesh, BodyForces, DemConfig, DemError, DemRun, FluidStepSums, UniformFluid};
use erodem::foam::parse_dictionary;
use erodem::math::{vec3, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;
use erodem::particles::BodySet;

fn config(text: &str) -> Result<DemConfig, DemError> {
    let dict = parse_dictionary(text.as_bytes(), Path::new("constant/demProperties")).expect("dictionary");
    DemConfig::from_dictionary(&dict)
}

fn run_in_box(text: &str, min: Vec3, max: Vec3, n: [usize; 3]) -> DemRun {
    let mesh = Mesh::new(box_mesh(min, max, n, "wall")).expect("mesh");
    build_world_from_mesh(mesh, &config(text).expect("config")).unwrap_or_else(|e| panic!("{e}"))
}

fn erodem(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_erodem")).args(args).output().expect("erodem runs")
}

/// `ganserK1` is an option of `drag Ganser;`; with another law (given or the default) it was
/// dropped by `DragLaw::with_ganser_k1`. Now refused, naming the key, its line and the law.
#[test]
fn ganser_k1_with_another_drag_law_is_refused() {
    let deck = |forces: &str| format!("timeStep 1e-5; endTime 1;\nfluid {{ type uniform; U (1 0 0);\n forces {{ {forces} }} }}\n");
    let e = config(&deck("drag HaiderLevenspiel; ganserK1 projectedArea;")).unwrap_err().to_string();
    assert!(e.contains("ganserK1") && e.contains("HaiderLevenspiel") && e.contains("drag Ganser"), "{e}");
    assert!(e.contains("line 3"), "the error names the line: {e}");
    let e = config(&deck("ganserK1 isometric;")).unwrap_err().to_string();
    assert!(e.contains("ganserK1") && e.contains("(the default)"), "{e}");
    for k1 in ["isometric", "projectedArea"] {
        config(&deck(&format!("drag Ganser; ganserK1 {k1};"))).unwrap_or_else(|e| panic!("{k1}: {e}"));
    }
}

/// The Rust fluid used rho = 1 kg/m³ when transportProperties has none: with particles, drag,
/// buoyancy and the momentum source were then ~1000× too small for water, silently. Without
/// particles rho is not needed (p is kinematic) and the fluid still runs; with particles
/// `erodem run` refuses, and the solver refuses a non-zero particle source, both naming the
/// file and the key.
#[test]
fn rust_fluid_without_rho_refuses_particles() {
    // The corpus cavity: its transportProperties holds `nu` only, as icoFoam's.
    let dir = common::corpus_cavity();
    let mut case = erodem::fluid::FluidCase::read(dir.path()).expect("the fluid alone reads");
    assert_eq!(case.solver.settings.rho, None);
    let n = case.solver.mesh.n_cells();
    case.solver.set_particle_source(&vec![0.0; n], &vec![Vec3::zeros(); n]).expect("a zero source needs no rho");
    let mut ksl = vec![0.0; n];
    ksl[7] = 3.0;
    let e = case.solver.set_particle_source(&ksl, &vec![Vec3::zeros(); n]).unwrap_err().to_string();
    assert!(e.contains("constant/transportProperties") && e.contains("no `rho`"), "{e}");

    std::fs::write(
        dir.path().join("constant/demProperties"),
        "FoamFile { version 2.0; format ascii; class dictionary; object demProperties; }\nengine particleFree;\n",
    )
    .unwrap();
    let out = erodem(&["run", dir.path().to_str().unwrap(), "--fluid", "rust", "--end-time", "0.01"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "ran with particles and no rho: {err}");
    assert!(err.contains("transportProperties") && err.contains("no `rho`") && err.contains("demProperties"), "{err}");

    // With rho the same run goes (and a bad rho is refused, naming it).
    let tp = dir.path().join("constant/transportProperties");
    let text = std::fs::read_to_string(&tp).unwrap();
    std::fs::write(&tp, format!("{text}rho -5;\n")).unwrap();
    let e = erodem::fluid::FluidCase::read(dir.path()).err().expect("negative rho refused").to_string();
    assert!(e.contains("transportProperties") && e.contains("rho -5"), "{e}");
    std::fs::write(&tp, format!("{text}rho [1 -3 0 0 0 0 0] 998.2;\n")).unwrap();
    let out = erodem(&["run", dir.path().to_str().unwrap(), "--fluid", "rust", "--end-time", "0.01"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// A uniform stream whose velocity cannot be had at any point: what `velocity_at` answers for a
/// point in no cell (or before the fluid has fields).
struct Unlocatable(UniformFluid);

impl BodyForces for Unlocatable {
    fn add_forces(&mut self, bodies: &BodySet, shapes: &[ParticleShape], force: &mut [Vec3], torque: &mut [Vec3], added_mass: &mut [f64]) -> Result<FluidStepSums, DemError> {
        self.0.add_forces(bodies, shapes, force, torque, added_mass)
    }

    fn velocity_at(&self, _: &Vec3) -> Option<Vec3> {
        None
    }

    fn body_drag(&self, i: usize) -> f64 {
        self.0.body_drag(i)
    }
}

/// Injection with `velocity fluid` at a point without a fluid velocity gave the body zero
/// velocity silently. Now each is said (the first 20 in the messages the CLI and the coupled
/// engine print) and counted (`injected_at_rest` in statistics.json).
#[test]
fn injection_without_a_fluid_velocity_is_said_and_counted() {
    // 1 mm spheres, one due per step (m / dt = 1.571e-6 kg / 1e-5 s), at the xMin patch of a
    // 4 × 4 × 2 cm box.
    let text = "timeStep 1e-5; endTime 1; gravity (0 0 0);
        particles { shape sphere; diameter 1e-3; density 3000; }
        fluid { type uniform; U (0.5 0 0); }
        injection { patch xMin; massFlowRate 0.1571; velocity fluid; seed 5; }";
    let (min, max) = (vec3(0.0, -0.02, -0.01), vec3(0.04, 0.02, 0.01));
    let steps = 30;
    // As configured: the stream's velocity, nothing said.
    let mut run = run_in_box(text, min, max, [4, 4, 2]);
    for _ in 0..steps {
        run.step().unwrap();
    }
    let w = &run.world;
    assert!(w.stats.injected >= 25, "{} injected", w.stats.injected);
    assert_eq!(w.stats.injected_at_rest, 0);
    assert!(w.messages.iter().all(|m| !m.contains("velocity fluid")), "{:?}", w.messages);
    assert!(w.bodies.velocity.iter().all(|v| (v - vec3(0.5, 0.0, 0.0)).norm() < 0.1), "injected with the stream's velocity");

    // No fluid velocity at the points: injected at rest, said and counted.
    let mut run = run_in_box(text, min, max, [4, 4, 2]);
    let uniform = UniformFluid::new(vec3(0.5, 0.0, 0.0), 998.2, 1.003e-3, erodem::coupling::ForceModels::default()).unwrap();
    run.fluid = Box::new(Unlocatable(uniform));
    let mut messages = Vec::new();
    for _ in 0..steps {
        run.step().unwrap();
        messages.append(&mut run.world.messages);
    }
    let stats = &run.world.stats;
    assert!(stats.injected >= 25);
    assert_eq!(stats.injected_at_rest, stats.injected, "every injected body lacked the fluid velocity");
    let said: Vec<&String> = messages.iter().filter(|m| m.contains("velocity fluid") && m.contains("injected at rest")).collect();
    assert_eq!(said.len() as u64, stats.injected.min(erodem::dem::engine::INJECTED_AT_REST_MESSAGES), "{messages:?}");
    assert!(said.last().unwrap().contains("further ones are only counted"), "{said:?}");
    let json: serde_json::Value = serde_json::from_str(&stats.to_json()).unwrap();
    assert_eq!(json["injected_at_rest"], stats.injected);
}

/// An aspect ratio outside Table 1 got round(72 Ar) spheres silently. Now the count and why
/// are printed where the clump is built for a run (the run's messages) and by `erodem clump`
/// (stderr, and `spheres_from` in its JSON). round(72 × 2.5) = 180.
#[test]
fn aspect_ratio_outside_table_1_says_its_sphere_count() {
    let deck = |ar: &str| {
        format!(
            "timeStep 1e-6; endTime 1; gravity (0 0 0);
             particles {{ shape cylinder; diameter 1e-3; aspectRatio {ar}; }}"
        )
    };
    let (min, max) = (vec3(-5e-3, -5e-3, -5e-3), vec3(5e-3, 5e-3, 5e-3));
    let run = run_in_box(&deck("2.5"), min, max, [1, 1, 1]);
    assert_eq!(run.world.templates[0].clump.len(), 180);
    let note: Vec<&String> = run.world.messages.iter().filter(|m| m.contains("Table 1")).collect();
    assert_eq!(note.len(), 1, "{:?}", run.world.messages);
    assert!(note[0].contains("180 spheres") && note[0].contains("72 x 2.5") && note[0].contains("clumpSpheres"), "{}", note[0]);
    // Table 1's ratios, or a given count: nothing to say.
    let run = run_in_box(&deck("2"), min, max, [1, 1, 1]);
    assert!(run.world.messages.is_empty(), "{:?}", run.world.messages);
    let run = run_in_box(&format!("{}\nparticles {{ shape cylinder; aspectRatio 2.5; clumpSpheres 40; }}", "timeStep 1e-6; endTime 1;"), min, max, [1, 1, 1]);
    assert!(run.world.messages.is_empty(), "{:?}", run.world.messages);

    let json = |out: &std::process::Output| serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap();
    let out = erodem(&["clump", "--aspect-ratio", "2.5"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("not in the paper's Table 1") && err.contains("180 spheres") && err.contains("--spheres"), "{err}");
    let j = json(&out);
    assert_eq!(j["spheres"], 180);
    assert_eq!(j["spheres_from"], "72 x Ar");
    let out = erodem(&["clump", "--aspect-ratio", "2"]);
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(json(&out)["spheres_from"], "table1");
    assert_eq!(json(&erodem(&["clump", "--aspect-ratio", "2.5", "--spheres", "40"]))["spheres_from"], "given");
}

/// `untracked_samples` (contact samples on wall faces outside `erosion.patches`) was counted and
/// never reported. A sphere thrown by gravity against the xMin wall while only zMin tracks
/// erosion: every sample is untracked, and summary.json says how many (the count the erosion
/// totals hold), with nothing on the tracked faces.
#[test]
fn untracked_wall_samples_are_reported() {
    let text = "timeStep 1e-6; endTime 1; gravity (-9.81 0 0);
        particles { shape sphere; diameter 1e-3; density 3000; }
        erosion { patches (zMin); }
        initialParticles ( { position (0.55e-3 0 0); velocity (-0.05 0 0); } );";
    let mut run = run_in_box(text, vec3(0.0, -5e-3, -5e-3), vec3(1e-2, 5e-3, 5e-3), [2, 2, 2]);
    for _ in 0..2000 {
        run.step().unwrap();
    }
    let samples = run.world.erosion.untracked_samples;
    // One impact of ~50 steps (Hertz contact time at 0.05 m/s) before it bounces off.
    assert!(samples > 10, "the sphere hit xMin: {samples} untracked samples");
    assert!(run.world.erosion.normal_energy.iter().all(|&e| e == 0.0), "zMin was not touched");
    let case = tempfile::tempdir().unwrap();
    let t = run.world.time;
    erodem::dem::output::write_erosion(&mut run, case.path(), "0.002", t, "test").unwrap();
    let summary = case.path().join("postProcessing/erosion/0.002/summary.json");
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(json["untracked_wall_samples"], samples);
    assert_eq!(run.untracked_reported, samples, "the log line was printed for this count");
}
