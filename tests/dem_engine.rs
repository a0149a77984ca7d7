//! The coupled DEM engine (`engine dem;`) in a real OpenFOAM flow: the coarse elbow after
//! simpleFoam iterations from rest, with grad(p) and vorticity from OpenFOAM's own
//! `postProcess`. Checks the balances of issue 6 §3 / issue 4 §3 on the fields the engine
//! returns: the force on the fluid equals minus the fluid forces on the particles (averaged
//! over the sub-steps), the solid volume from alpha_f equals the particles' volume, and with no
//! particles alpha_f = 1, K_sl = 0, S_exp = 0 exactly.

mod common;

use common::elbow_flow::{engine, solved_elbow, write_dem_properties, SHAPE};
use erodem::coupling::void_fraction::CellLocator;
use erodem::coupled::{CoupledEngine, CouplingFields};
use erodem::math::Vec3;
use erodem::mesh::Mesh;

/// `n` cylinders (d 1 mm, L/d 2, 143 spheres) on the inlet leg's first 0.15 m upstream of the
/// bend, 3 mm apart along the axis (more than their 2.24 mm bounding diameter), within 12 mm
/// of the axis (the pipe radius is 17 mm), random axes, moving at 3 m/s along +x.
fn particles(n: usize) -> String {
    let mut rng = common::XorShift(0x5eed_1234);
    let mut s = String::from("initialParticles\n(\n");
    for i in 0..n {
        let (r, a) = (0.012 * rng.unit().sqrt(), std::f64::consts::TAU * rng.unit());
        let x = -0.02 - 0.003 * i as f64;
        s.push_str(&format!(
            "    {{ position ({x} {} {}); velocity (3 0 0); axis ({} {} {}); }}\n",
            r * a.cos(),
            r * a.sin(),
            rng.signed(),
            rng.signed(),
            rng.signed() + 1e-3
        ));
    }
    s.push_str(");\n");
    s
}

/// Relative tolerance of the balances: both sides are sums of the same ~40 body forces, in a
/// different order and through per-cell weights summing to 1 (29 divided points per sphere),
/// so they agree to a few hundred ulps of the summed magnitudes.
const BALANCE: f64 = 1e-10;

/// Force on the fluid from the returned fields, sum_c V_c (S_exp - K_sl u_c) (N).
fn force_on_fluid(mesh: &Mesh, out: &CouplingFields, u: &[Vec3]) -> Vec3 {
    (0..out.ksl.len()).map(|c| (Vec3::new(out.sexp[3 * c], out.sexp[3 * c + 1], out.sexp[3 * c + 2]) - u[c] * out.ksl[c]) * mesh.cell_volume(c)).sum()
}

#[test]
fn balances_in_a_real_elbow_flow() {
    let Some(foam) = common::openfoam("balances_in_a_real_elbow_flow") else { return };
    let (case, flow) = solved_elbow(&foam, 40);
    let dir = case.path();
    let mesh = Mesh::read(dir).unwrap();
    let u = flow.cell_velocities();
    let dt = 1e-4;

    // (c) No particles: exactly alpha 1, no sources.
    write_dem_properties(dir, &format!("coupling {{ subSteps 20; }}\n{SHAPE}"));
    let mut e = engine(dir, flow.n);
    let mut out = CouplingFields::new(flow.n);
    out.alpha.fill(0.5);
    out.ksl.fill(7.0);
    e.step(&flow.state(40.0, dt), &mut out).unwrap();
    assert!(out.alpha.iter().all(|&a| a == 1.0) && out.ksl.iter().all(|&k| k == 0.0) && out.sexp.iter().all(|&s| s == 0.0));

    let cases = [
        (20, "subStep", "divided", "subStep"),
        (20, "fluidStep", "divided", "subStep"),
        (20, "subStep", "centre", "subStep"),
        (1, "subStep", "divided", "subStep"),
        (20, "subStep", "divided", "fluidStep"),
        // alpha_f smoothed over 2 mm (coupling::smoothing): the volume balance must still hold.
        (20, "subStep", "divided smoothed", "fluidStep"),
    ];
    for (sub_steps, update, scheme, weights) in cases {
        let (scheme_key, smoothing) = match scheme.split_once(' ') {
            Some((s, _)) => (s, "voidFractionSmoothing 2e-3; "),
            None => (scheme, ""),
        };
        write_dem_properties(
            dir,
            &format!("coupling {{ subSteps {sub_steps}; forceUpdate {update}; weightUpdate {weights}; voidFraction {scheme_key}; {smoothing}}}\n{SHAPE}{}", particles(40)),
        );
        let mut e = engine(dir, flow.n);
        let mut out = CouplingFields::new(flow.n);
        let started = std::time::Instant::now();
        for k in 0..2 {
            e.step(&flow.state(40.0 + k as f64 * dt, dt), &mut out).unwrap();
        }
        let seconds = started.elapsed().as_secs_f64() / 2.0;
        let bodies = e.run().world.bodies.len();
        assert_eq!(bodies, 40, "no particle left in 2e-4 s");

        // (a) momentum: the fluid feels minus the mean fluid force on the particles.
        let on_fluid = force_on_fluid(&mesh, &out, &u);
        let on_particles = e.mean_coupled_force();
        let scale: f64 = e.fluid().records().iter().map(|r| r.coupled_force.norm()).sum();
        assert!(scale > 0.0);
        let err = (on_fluid + on_particles).norm() / scale;
        assert!(err < BALANCE, "{sub_steps} {update} {scheme}: force on fluid {on_fluid} vs on particles {on_particles}: {err:e}");
        // Virtual mass is on (the default, C_vm 0.5): the added mass is C_vm rho_f V_p
        // (closed form; round-off), and the fluid gets the reaction to the whole
        // m_a (Du_f/Dt - dv/dt), the implicit part -m_a dv/dt included (issue 4).
        let vp = e.run().world.templates[0].shape.volume;
        for r in e.fluid().records() {
            assert!((r.added_mass - 0.5 * 998.2 * vp).abs() <= 1e-14 * r.added_mass, "added mass {:e}", r.added_mass);
        }
        let implicit = e.mean_added_mass_force();
        if sub_steps == 1 {
            // One sub-step: the engine's mean is the plain sum of the hook's per-body records
            // plus the implicit virtual mass. That part checked against the particles'
            // equation of motion (m + m_a) dv/dt = F_fluid + m g (no contacts: the clumps are
            // 3 mm apart, 2.24 mm across, and 3.9 mm or more from the wall), so
            // -m_a dv/dt = -m_a (F_fluid + m g)/(m + m_a) per body; round-off (1e-12 of the sum
            // of magnitudes) as the pipeline computes the same products in another order.
            let direct: Vec3 = e.fluid().records().iter().map(|r| r.coupled_force).sum();
            assert!((direct + implicit + on_fluid).norm() / scale < BALANCE);
            let m = e.run().world.bodies.inertia[0].mass;
            let g = e.run().config.gravity;
            let expected: Vec3 = e.fluid().records().iter().map(|r| -r.added_mass * (r.force + m * g) / (m + r.added_mass)).sum();
            let size: f64 = e.fluid().records().iter().map(|r| r.added_mass * (r.force + m * g).norm() / (m + r.added_mass)).sum();
            assert!(implicit.norm() > 0.0 && (implicit - expected).norm() <= 1e-12 * size, "implicit virtual mass {implicit} vs {expected}");
        }
        // The explicit part of the last sub-step (the records) against the mean without the
        // implicit part.
        let last: Vec3 = e.fluid().records().iter().map(|r| r.coupled_force).sum();
        let held = (last - (on_particles - implicit)).norm() / scale;
        if update == "fluidStep" {
            // Forces held over the fluid step: every sub-step's sum is the first one's.
            assert!(held < 1e-13, "fluidStep: last sub-step {last} vs mean {on_particles}");
        } else if sub_steps > 1 {
            assert!(held > 1e-9, "subStep: forces must change between sub-steps ({held:e})");
        }

        // (b) volume: solid volume from alpha_f = the particles' volume.
        let solid: f64 = (0..flow.n).map(|c| (1.0 - out.alpha[c]) * mesh.cell_volume(c)).sum();
        let volume: f64 = bodies as f64 * e.run().world.templates[0].shape.volume;
        assert!(((solid - volume) / volume).abs() < BALANCE, "{scheme}: solid {solid:e} vs particles {volume:e}");
        let min_alpha = out.alpha.iter().copied().fold(1.0, f64::min);
        eprintln!(
            "{sub_steps} sub-steps, forceUpdate {update}, weightUpdate {weights}, voidFraction {scheme}: |F| on fluid {:.4e} N (implicit virtual mass {:.3e} N), momentum error {err:.1e}, volume error {:.1e}, min alpha {min_alpha:.4}, {seconds:.3} s per fluid step",
            on_fluid.norm(),
            implicit.norm(),
            ((solid - volume) / volume).abs()
        );
    }
}

/// Injection with `velocity fluid;` starts each body at the sampled fluid velocity (1 mm
/// spheres relax on tau = rho_p d²/(18 mu) = 0.17 s, so within one fluid step of 1e-4 s a body
/// keeps its start velocity to 0.1 %; one started at rest would still be at ~2 mm/s).
#[test]
fn injection_takes_the_fluid_velocity() {
    let Some(foam) = common::openfoam("injection_takes_the_fluid_velocity") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    write_dem_properties(
        dir,
        "coupling { subSteps 10; }\nparticles { shape sphere; diameter 1e-3; density 3000; }\noutlets (outlet);\ninjection { patch inlet; massFlowRate 0.2; velocity fluid; seed 3; }\n",
    );
    let mut e = engine(dir, flow.n);
    let mut out = CouplingFields::new(flow.n);
    e.step(&flow.state(20.0, 1e-4), &mut out).unwrap();
    let b = &e.run().world.bodies;
    assert!(b.len() >= 10, "0.2 kg/s over 1e-4 s is 12 spheres of 1.57e-6 kg, got {}", b.len());
    let mesh = Mesh::read(dir).unwrap();
    for i in 0..b.len() {
        let x = b.position[i];
        let c = mesh.locate(&x).unwrap();
        let uf = e.fluid().fields.u.vector_at(e.fluid().fields.stencil(), c, &x);
        assert!(uf.norm() > 1.0, "fluid at the inlet {uf}");
        assert!((b.velocity[i] - uf).norm() < 0.01 * uf.norm(), "body {i}: v {} vs fluid {uf}", b.velocity[i]);
    }
}


/// demProperties of the coupled engine: the new keys, their defaults and the refusals, each
/// message naming the key and what to write instead.
#[test]
fn coupled_keys_defaults_and_refusals() {
    use erodem::coupling::SampledVelocity;
    use erodem::dem::{DemConfig, FluidSpec, ForceUpdate};
    let dir = tempfile::tempdir().unwrap();
    let read = |body: &str| {
        std::fs::create_dir_all(dir.path().join("constant")).unwrap();
        let text = format!("FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}\n{body}\n");
        std::fs::write(dir.path().join("constant/demProperties"), text).unwrap();
        DemConfig::read(dir.path()).map_err(|e| e.to_string())
    };
    let c = read("engine dem;\ncoupling { subSteps 20; }").unwrap();
    assert_eq!((c.time_step, c.end_time.is_infinite(), c.coupling.sub_steps), (0.0, true, Some(20)));
    assert_eq!(c.coupling.force_update, ForceUpdate::SubStep);
    assert_eq!(c.coupling.void_fraction, erodem::coupling::void_fraction::VolumeScheme::Divided);
    assert!(matches!(c.fluid, FluidSpec::OpenFoam { .. }), "openfoam is the default fluid of engine dem");
    assert_eq!(c.coupling.weight_update, ForceUpdate::SubStep);
    assert_eq!(c.coupling.void_fraction_smoothing, 0.0, "smoothing is off by default");
    let c = read("engine dem;\ncoupling { subSteps 20; voidFractionSmoothing 2e-3; }").unwrap();
    assert_eq!(c.coupling.void_fraction_smoothing, 2e-3);
    let e = read("engine dem;\ncoupling { subSteps 20; voidFractionSmoothing -1e-3; }").unwrap_err();
    assert!(e.contains("voidFractionSmoothing") && e.contains("length in m"), "{e}");
    let c = read("engine dem;\ntimeStep 5e-6;\ncoupling { forceUpdate fluidStep; weightUpdate fluidStep; voidFraction centre; }\nfluid { type openfoam; forces { drag SchillerNaumann; } }").unwrap();
    assert_eq!((c.coupling.sub_steps, c.coupling.force_update, c.time_step), (None, ForceUpdate::FluidStep, 5e-6));
    assert_eq!(c.coupling.weight_update, ForceUpdate::FluidStep);

    // Multi-rate sub-stepping: off by default, c = 0.05 by default, c only with it on.
    assert!(!c.coupling.multi_rate);
    let c = read("engine dem;\ncoupling { subSteps 20; multiRate on; }").unwrap();
    assert!(c.coupling.multi_rate);
    assert_eq!(c.coupling.relaxation_fraction, 0.05);
    let c = read("engine dem;\ncoupling { subSteps 20; multiRate yes; relaxationFraction 0.1; }").unwrap();
    assert_eq!((c.coupling.multi_rate, c.coupling.relaxation_fraction), (true, 0.1));
    let e = read("engine dem;\ncoupling { subSteps 20; relaxationFraction 0.1; }").unwrap_err();
    assert!(e.contains("relaxationFraction") && e.contains("multiRate on"), "{e}");
    let e = read("engine dem;\ncoupling { subSteps 20; multiRate on; relaxationFraction 2; }").unwrap_err();
    assert!(e.contains("relaxationFraction") && e.contains("(0, 1]"), "{e}");
    let e = read("engine dem;\ncoupling { subSteps 20; multiRate sometimes; }").unwrap_err();
    assert!(e.contains("multiRate"), "{e}");

    let e = read("timeStep 1e-5; endTime 1;\ncoupling { subSteps 20; }").unwrap_err();
    assert!(e.contains("`coupling` is read only with `engine dem;`"), "{e}");
    let e = read("engine dem;\ncoupling { forceUpdate sometimes; }").unwrap_err();
    assert!(e.contains("fluidStep, subStep") && e.contains("line"), "{e}");
    let e = read("engine dem;\ncoupling { subSteps 20; voidFraction engulfed; }").unwrap_err();
    assert!(e.contains("centre, divided"), "{e}");
    let e = read("engine dem;\ncoupling { subSteps 0; }").unwrap_err();
    assert!(e.contains("subSteps") && e.contains("1..1000000"), "{e}");
    let e = read("engine dem;\ncoupling { forceUpdate subStep; }").unwrap_err();
    assert!(e.contains("timeStep"), "without subSteps timeStep is required: {e}");
    let e = read("engine dem;\ncoupling { subSteps 2; }\nfluid { type openfoam; U (1 0 0); }").unwrap_err();
    assert!(e.contains("not read with `type openfoam`"), "{e}");

    // The sampled velocity: the cell U by default, the face reconstruction on request.
    let velocity = |c: &DemConfig| match c.fluid {
        FluidSpec::OpenFoam { velocity, .. } => velocity,
        _ => panic!("not an openfoam fluid"),
    };
    assert_eq!(velocity(&read("engine dem;\ncoupling { subSteps 2; }").unwrap()), SampledVelocity::Cell);
    let c = read("engine dem;\ncoupling { subSteps 2; }\nfluid { velocity faceReconstructed; }").unwrap();
    assert_eq!(velocity(&c), SampledVelocity::FaceReconstructed);
    let e = read("engine dem;\ncoupling { subSteps 2; }\nfluid { velocity faces; }").unwrap_err();
    assert!(e.contains("fluid.velocity") && e.contains("cell, faceReconstructed") && e.contains("line"), "{e}");
    let e = read("timeStep 1e-5; endTime 1;\nfluid { type uniform; U (1 0 0); velocity cell; }").unwrap_err();
    assert!(e.contains("only read with `type openfoam`"), "{e}");

    // The engine refuses a uniform fluid (needs a mesh: the cavity, 400 cells).
    let Some(foam) = common::openfoam("coupled_keys_defaults_and_refusals") else { return };
    let case = foam.tutorial("incompressible/icoFoam/cavity/cavity");
    foam.run(case.path(), "blockMesh", &[]);
    write_dem_properties(case.path(), "coupling { subSteps 2; }\nfluid { type uniform; U (1 0 0); }\n");
    let e = erodem::coupled::CoupledDem::new(case.path(), 400).err().expect("uniform refused").to_string();
    assert!(e.contains("takes its fluid from OpenFOAM"), "{e}");
    let e = erodem::coupled::select_engine(case.path()).err().expect("uniform refused");
    assert_eq!(erodem::ffi::FfiError::from(e).code(), erodem::ffi::sys::erodem_result::ERODEM_ERR_CASE);
}

/// `weightUpdate fluidStep` holds each body's cell weights from the start of the fluid step
/// (the previous step's last sub-step); a restarted engine recomputes them from the restored
/// positions with freshly located cells. On one thread, M + 1 steps straight equal M steps,
/// write, restart, 1 step: the returned alpha_f, K_sl and S_exp bit for bit. Only the first
/// step after the restart holds the recomputed weights (the fields do not act back on the
/// particles here), so that is the step compared; weights taken at its first sub-step
/// instead (30 µm further on) change K_sl and S_exp.
#[test]
fn held_weights_survive_a_restart() {
    let Some(foam) = common::openfoam("held_weights_survive_a_restart") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    write_dem_properties(dir, &format!("coupling {{ subSteps 10; weightUpdate fluidStep; voidFraction divided; }}\n{SHAPE}{}", particles(12)));
    let (m, dt, t0) = (3usize, 1e-4, 20.0);
    let drive = |e: &mut erodem::coupled::CoupledDem, from: usize, to: usize| {
        let mut out = CouplingFields::new(flow.n);
        for k in from..to {
            e.step(&flow.state(t0 + k as f64 * dt, dt), &mut out).unwrap_or_else(|err| panic!("{err}"));
        }
        out
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        let mut whole = engine(dir, flow.n);
        let out_whole = drive(&mut whole, 0, m + 1);
        let mut first = engine(dir, flow.n);
        drive(&mut first, 0, m);
        first.write("20.0003").unwrap();
        drop(first);
        let mut second = engine(dir, flow.n);
        second.restart("20.0003").unwrap_or_else(|e| panic!("{e}"));
        let out_second = drive(&mut second, m, m + 1);
        assert!(out_whole.ksl.iter().any(|&k| k > 0.0));
        assert_eq!(out_whole, out_second, "alpha, Ksl, Sexp of the last step");
        assert_eq!(whole.mean_coupled_force(), second.mean_coupled_force());
    });
}
