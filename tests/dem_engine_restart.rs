//! Restart of the coupled DEM engine (issue 6 §5) in a real OpenFOAM flow (the coarse elbow
//! after simpleFoam iterations, `tests/common/elbow_flow.rs`).

mod common;

use common::elbow_flow::{engine, solved_elbow, write_dem_properties, SHAPE};
use erodem::coupled::{CoupledDem, CoupledEngine, CouplingFields};
use erodem::math::Vec3;

/// Restart (issue 6 §5): on one thread, an engine driven 2M fluid steps in a fixed real flow
/// equals one driven M steps, written, and a new engine restarted from that write and driven M
/// more: positions, velocities, angular velocities and erosion totals bit for bit. Half the
/// clumps fly at the wall (contact histories and erosion across the restart) and an injector
/// adds bodies (its random stream and carried mass continue).
#[test]
fn restart_continues_bit_exactly() {
    let Some(foam) = common::openfoam("restart_continues_bit_exactly") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    let mut rng = common::XorShift(77);
    let mut list = String::from("initialParticles\n(\n");
    for i in 0..24 {
        let x = -0.02 - 0.004 * i as f64;
        let a = std::f64::consts::TAU * rng.unit();
        // Every other clump 14.5 mm off the axis (1.4 mm from the wall) flying outwards at 3 m/s.
        let (r, vr) = if i % 2 == 0 { (0.0145, 3.0) } else { (0.008 * rng.unit(), 0.0) };
        list.push_str(&format!(
            "    {{ position ({x} {} {}); velocity (3 {} {}); axis ({} {} 1); angularVelocity (0 50 0); }}\n",
            r * a.cos(),
            r * a.sin(),
            vr * a.cos(),
            vr * a.sin(),
            rng.signed(),
            rng.signed()
        ));
    }
    // Four clumps lying on the bottom of the pipe (axis along the flow, 0.2 mm above the wall),
    // pushed down and along: they slide in lasting wall contact across the restart.
    for i in 0..4 {
        list.push_str(&format!("    {{ position ({} 0 -0.0163); velocity (1 0 -0.5); axis (1 0 0); }}\n", -0.03 - 0.01 * i as f64));
    }
    list.push_str(");\n");
    write_dem_properties(
        dir,
        &format!(
            "coupling {{ subSteps 20; forceUpdate subStep; voidFraction divided; }}\n{SHAPE}injection {{ patch inlet; massFlowRate 0.05; velocity fluid; seed 5; }}\n{list}"
        ),
    );
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (m, dt, t0) = (15usize, 1e-4, 20.0);
    let drive = |e: &mut CoupledDem, from: usize, to: usize| {
        let mut out = CouplingFields::new(flow.n);
        for k in from..to {
            e.step(&flow.state(t0 + k as f64 * dt, dt), &mut out).unwrap_or_else(|err| panic!("{err}"));
        }
        out
    };
    pool.install(|| {
        let mut whole = engine(dir, flow.n);
        let out_whole = drive(&mut whole, 0, 2 * m);

        let mut first = engine(dir, flow.n);
        drive(&mut first, 0, m);
        let name = "20.0015";
        first.write(name).unwrap();
        assert!(dir.join(name).join("uniform/erodem/dem.state").is_file());
        let contacts_at_restart = first.run().world.stats.wall_contacts_now;
        drop(first);

        let mut second = engine(dir, flow.n);
        second.restart(name).unwrap_or_else(|e| panic!("{e}"));
        let out_second = drive(&mut second, m, 2 * m);

        let (a, b) = (&whole.run().world, &second.run().world);
        assert_eq!(a.bodies.ids, b.bodies.ids);
        let bits = |v: &[Vec3]| v.iter().flat_map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()]).collect::<Vec<_>>();
        assert_eq!(bits(&a.bodies.position), bits(&b.bodies.position), "positions");
        assert_eq!(bits(&a.bodies.velocity), bits(&b.bodies.velocity), "velocities");
        assert_eq!(bits(&a.bodies.omega_body), bits(&b.bodies.omega_body), "angular velocities");
        assert_eq!(a.erosion, b.erosion, "erosion totals");
        assert_eq!(out_whole, out_second, "alpha, Ksl, Sexp of the last step");
        let q: f64 = a.erosion.archard_volume.iter().sum();
        let impacts: u64 = a.erosion.impacts.iter().sum();
        assert!(q > 0.0 && impacts > 0, "the clumps must reach the wall: Q {q:e}, impacts {impacts}");
        eprintln!(
            "restart at step {m} of {}: {} bodies ({} injected), wall contacts at the restart {contacts_at_restart}, impacts {impacts}, Archard volume {q:.4e} m3: bit-identical",
            2 * m,
            a.bodies.len(),
            a.stats.injected
        );
    });
}
