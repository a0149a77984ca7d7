//! The fluid hook skips a body's cell search while the body stays within the clearance of
//! where it was last searched (`Mesh::inside_clearance`, src/dem/foam_fluid.rs): the cell is a
//! function of the point (the tie rule of src/mesh/locate.rs), so the skip must change nothing.
//! Checked bit for bit against the reference path that searches at every call
//! (`FoamFluid::set_search_every_call`), in a real OpenFOAM flow (the coarse elbow after
//! simpleFoam iterations) with clumps near the walls, in the core, and injected at the inlet.

mod common;

use common::elbow_flow::{engine, solved_elbow, write_dem_properties, SHAPE};
use erodem::coupled::{CoupledDem, CoupledEngine, CouplingFields};
use erodem::math::Vec3;

const DT_FLUID: f64 = 5e-4;

fn bits(e: &CoupledDem) -> (Vec<u64>, Vec<u64>, Vec<u32>) {
    let b = &e.run().world.bodies;
    let x = b.position.iter().chain(&b.velocity).chain(&b.omega_body).flat_map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]).collect();
    let cells = e.fluid().records().iter().map(|r| r.cell).collect();
    (b.ids.clone(), x, cells)
}

#[test]
fn skipping_searches_inside_the_clearance_changes_no_bit() {
    let Some(foam) = common::openfoam("skipping_searches_inside_the_clearance_changes_no_bit") else { return };
    let (case, flow) = solved_elbow(&foam, 20);
    let dir = case.path();
    // Clumps through the inlet leg: on the pipe's bottom (in the thin near-wall cells), off the
    // axis and on it, moving with and across the flow; the inlet injects more.
    let mut rng = common::XorShift(31);
    let mut list = String::from("initialParticles\n(\n");
    for i in 0..30 {
        let x = -0.45 + 0.012 * i as f64;
        let a = std::f64::consts::TAU * rng.unit();
        let r = [0.0155, 0.009 * rng.unit(), 0.013][i % 3];
        let (y, z) = (r * a.cos(), r * a.sin());
        let v = Vec3::new(3.0 + rng.unit(), 0.5 * rng.signed(), 0.5 * rng.signed());
        list.push_str(&format!(
            "    {{ position ({x} {y} {z}); velocity ({} {} {}); axis ({} {} 1); angularVelocity (0 40 0); }}\n",
            v.x, v.y, v.z, rng.signed(), rng.signed()
        ));
    }
    list.push_str(");\n");
    write_dem_properties(
        dir,
        &format!("coupling {{ subSteps 100; forceUpdate subStep; weightUpdate fluidStep; voidFraction divided; }}\n{SHAPE}injection {{ patch inlet; massFlowRate 0.05; velocity fluid; seed 3; }}\n{list}"),
    );
    let run = |reference: bool| {
        let mut e = engine(dir, flow.n);
        e.fluid_mut().set_search_every_call(reference);
        let mut out = CouplingFields::new(flow.n);
        for k in 0..12 {
            e.step(&flow.state(20.0 + k as f64 * DT_FLUID, DT_FLUID), &mut out).unwrap_or_else(|err| panic!("{err}"));
        }
        (bits(&e), out, e.fluid().search_counts(), e.run().world.stats.clone())
    };
    let (reference, out_reference, (searched_ref, skipped_ref), stats_ref) = run(true);
    let (skipping, out_skipping, (searched, skipped), stats) = run(false);
    assert_eq!(skipped_ref, 0, "the reference path searches at every call");
    assert_eq!(reference.0, skipping.0, "the same bodies");
    assert!(reference.1 == skipping.1, "positions, velocities, angular velocities: the same bits");
    assert_eq!(reference.2, skipping.2, "the cells of the last sub-step");
    assert_eq!(out_reference, out_skipping, "alpha_f, K_sl, S_exp: the same bits");
    assert_eq!(
        (stats_ref.particle_wall_collisions, stats_ref.particle_particle_collisions, stats_ref.injected),
        (stats.particle_wall_collisions, stats.particle_particle_collisions, stats.injected)
    );
    let share = skipped as f64 / (searched + skipped) as f64;
    eprintln!(
        "{} bodies at the end ({} injected, {} wall collisions): {searched} searches, {skipped} skipped ({:.1} %); reference {searched_ref}",
        skipping.0.len(),
        stats.injected,
        stats.particle_wall_collisions,
        100.0 * share
    );
    assert_eq!(searched + skipped, searched_ref, "the same body-calls on both paths");
    // 100 sub-steps of 5 µs move a body 2 mm at 4 m/s, against cells of 1-3 mm: most calls of
    // a body still in its cell skip (not asserted tighter: near-wall cells are 0.5 mm thin).
    assert!(share > 0.5, "only {:.1} % of the searches skipped", 100.0 * share);
    assert!(stats.particle_wall_collisions > 0, "a near-wall case: some clumps touch the wall");
}
