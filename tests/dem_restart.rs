//! Restart files (`erodem::dem::restart`): a run to 2T equals a run to T, written, read into a
//! freshly built run and continued to 2T, bit for bit (single thread): bodies, contact
//! histories and lists, erosion totals, statistics. Errors: a state read into a different case,
//! a truncated or corrupted file. And the particles through the elbow (crossings of the bend's
//! outlet section) on a box with a given bend plane.

use erodem::dem::{build_world_from_mesh, read_state, write_state, DemConfig, DemRun};
use erodem::foam::parse_dictionary;
use erodem::math::{vec3, Vec3};
use erodem::mesh::block::box_mesh;
use erodem::mesh::Mesh;

fn build(text: &str, min: Vec3, max: Vec3, n: [usize; 3]) -> DemRun {
    let dict = parse_dictionary(text.as_bytes(), std::path::Path::new("demProperties")).expect("dictionary");
    let config = DemConfig::from_dictionary(&dict).expect("config");
    let mesh = Mesh::new(box_mesh(min, max, n, "wall")).expect("mesh");
    build_world_from_mesh(mesh, &config).expect("world")
}

/// Ar 2 cylinders of 20 spheres in a 6 mm wall box with a downward stream: four start moving
/// into each other and the walls, more are injected at the top at 0.05 kg/s (one every
/// ~30 µs), so at T there are particle-particle and wall contacts with histories, and erosion.
const CASE: &str = "timeStep 1e-6; endTime 1; gravity (0 0 -9.81);
particles { shape cylinder; diameter 1e-3; aspectRatio 2; clumpSpheres 20; density 3000; }
initialParticles (
  { position (-1.5e-3 0 2e-3); velocity (1 0 -0.5); axis (0 0 1); }
  { position (0.3e-3 0 2e-3); velocity (-1 0 -0.5); axis (0 0 1); }
  { position (0 -1.8e-3 1e-3); velocity (0 -1 -1); axis (1 0 0); }
  { position (1.8e-3 1.8e-3 4e-3); velocity (0.8 0.8 -1); axis (1 1 0); }
);
injection { patch zMax; massFlowRate 0.05; velocity (0 0 -1.5); seed 3; }
fluid { type uniform; U (0 0 -0.3); }
";

fn box_run() -> DemRun {
    build(CASE, vec3(-3e-3, -3e-3, 0.0), vec3(3e-3, 3e-3, 6e-3), [3, 3, 3])
}

fn one_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(f)
}

/// Everything a step reads, printed with `{:?}` (shortest round-trip form: equal strings mean
/// equal bits for finite values), the wall-clock split left out.
fn fingerprint(run: &DemRun) -> Vec<String> {
    let w = &run.world;
    let b = &w.bodies;
    let mut stats = w.stats.clone();
    stats.seconds = Default::default();
    vec![
        format!("{:?} {:?} {:?}", b.ids, b.next_id(), b.template),
        format!("{:?}", b.position),
        format!("{:?}", b.orientation),
        format!("{:?}", b.velocity),
        format!("{:?}", b.omega_body),
        format!("{:?}", b.force),
        format!("{:?}", b.torque),
        format!("{:?} {:?} {:?}", w.cell, w.wall_touch, w.bend_state),
        format!("{:?}", w.contacts.export_state()),
        format!("{:?}", w.erosion),
        format!("{:?} {:?} {:?}", stats, stats.drag_sum, stats.drag_samples),
        format!("{:?}", w.injection.as_ref().map(|i| i.injector.export_state())),
        format!("{:?} {}", w.time, run.pipeline.locate_due()),
    ]
}

fn steps(run: &mut DemRun, n: usize) {
    for _ in 0..n {
        run.step().unwrap();
    }
}

/// 2T in one go against T + write + read into a fresh run + T. Two restart times from
/// T = 4000 steps on: the first step inside both particle-particle and wall contacts, and the
/// first step right after a neighbour-list rebuild (`locate_due` set: the next step starts by
/// locating every body).
#[test]
fn restart_continues_bit_for_bit() {
    one_thread(|| {
        let end_step = 8000;
        let mut straight = box_run();
        steps(&mut straight, end_step);
        let end = fingerprint(&straight);
        let w = &straight.world;
        eprintln!(
            "2T: {} bodies, {} injected, pp {} pw {} collisions, {} rebuilds, Archard sum {:e} m³",
            w.bodies.len(),
            w.stats.injected,
            w.stats.particle_particle_collisions,
            w.stats.particle_wall_collisions,
            w.stats.rebuilds,
            w.erosion.archard_volume.iter().sum::<f64>()
        );
        type Pick = fn(&DemRun) -> bool;
        let in_contacts: Pick = |r| {
            let c = r.world.contacts.export_state();
            !c.pair_history.is_empty() && !c.wall_history.is_empty() && !r.pipeline.locate_due()
        };
        let after_rebuild: Pick = |r| r.pipeline.locate_due();
        for pick in [in_contacts, after_rebuild] {
            let dir = tempfile::tempdir().unwrap();
            let mut a = box_run();
            steps(&mut a, 4000);
            let mut first = 4000;
            while !pick(&a) {
                a.step().unwrap();
                first += 1;
                assert!(first < end_step, "no restart step found");
            }
            let c = a.world.contacts.export_state();
            eprintln!(
                "restart after step {first}: {} bodies, {} pair and {} wall histories, locate_due {}",
                a.world.bodies.len(),
                c.pair_history.len(),
                c.wall_history.len(),
                a.pipeline.locate_due()
            );
            assert!(a.world.erosion.archard_volume.iter().sum::<f64>() > 0.0);
            write_state(&a, dir.path()).unwrap();
            let mut b = box_run();
            read_state(&mut b, dir.path()).unwrap();
            assert_eq!(fingerprint(&a), fingerprint(&b), "state read back differs");
            steps(&mut b, end_step - first);
            let got = fingerprint(&b);
            for (k, (x, y)) in end.iter().zip(&got).enumerate() {
                assert!(x == y, "restart after step {first}: item {k} differs:\n{}\n{}", &x[..x.len().min(400)], &y[..y.len().min(400)]);
            }
        }
    });
}

/// A state read into another case, or from a truncated, corrupted or foreign file, is an error
/// naming the file and the problem; the run it was read into is left as it was.
#[test]
fn bad_restarts_are_errors_that_name_the_file() {
    one_thread(|| {
        let dir = tempfile::tempdir().unwrap();
        let mut a = box_run();
        steps(&mut a, 300);
        write_state(&a, dir.path()).unwrap();
        let file = dir.path().join("dem.state");
        let bytes = std::fs::read(&file).unwrap();

        // Another case: 30 spheres per clump instead of 20, and a different wall friction.
        let other = CASE.replace("clumpSpheres 20;", "clumpSpheres 30;")
            + "interactions { particleWall { friction 0.3; } }\n";
        let mut b = build(&other, vec3(-3e-3, -3e-3, 0.0), vec3(3e-3, 3e-3, 6e-3), [3, 3, 3]);
        let before = fingerprint(&b);
        let e = read_state(&mut b, dir.path()).unwrap_err().to_string();
        eprintln!("{e}");
        assert!(e.contains("dem.state") && e.contains("20 sub-spheres saved, the run's has 30") && e.contains("particle-wall interaction"), "{e}");
        assert_eq!(fingerprint(&b), before, "a failed read must leave the run unchanged");
        // A finer mesh: different cell and wall-face counts.
        let mut c = build(CASE, vec3(-3e-3, -3e-3, 0.0), vec3(3e-3, 3e-3, 6e-3), [3, 3, 4]);
        let e = read_state(&mut c, dir.path()).unwrap_err().to_string();
        assert!(e.contains("tracked (erosion) wall faces") && e.contains("mesh cells"), "{e}");

        let mut fresh = box_run();
        let before = fingerprint(&fresh);
        let mut check = |data: &[u8], want: &str| {
            std::fs::write(&file, data).unwrap();
            let e = read_state(&mut fresh, dir.path()).unwrap_err().to_string();
            eprintln!("{e}");
            assert!(e.contains(&file.display().to_string()) && e.contains(want), "{want}: {e}");
        };
        for cut in [0, 5, 20, 24, bytes.len() / 2, bytes.len() - 1] {
            check(&bytes[..cut], if cut < 8 { "not an erodem DEM state file" } else { "truncated" });
        }
        let mut flipped = bytes.clone();
        let k = bytes.len() - 40;
        flipped[k] ^= 0x10;
        check(&flipped, "checksum");
        let mut version = bytes.clone();
        version[8] = 9;
        check(&version, "format version 9");
        check(b"FoamFile { version 2.0; }", "not an erodem DEM state file");
        let mut longer = bytes.clone();
        longer.push(0);
        check(&longer, "after the payload");
        assert_eq!(fingerprint(&fresh), before);
        std::fs::remove_file(&file).unwrap();
        let e = read_state(&mut fresh, dir.path()).unwrap_err().to_string();
        assert!(e.contains("cannot read") && e.contains("dem.state"), "{e}");
    });
}

/// Payload bytes changed behind a valid checksum (what a checksum cannot catch): every such
/// file is read or refused with an error, never a panic.
#[test]
fn altered_payloads_never_panic() {
    one_thread(|| {
        let dir = tempfile::tempdir().unwrap();
        let mut a = box_run();
        steps(&mut a, 2500);
        write_state(&a, dir.path()).unwrap();
        let file = dir.path().join("dem.state");
        let bytes = std::fs::read(&file).unwrap();
        let (mut refused, mut read) = (0, 0);
        let mut run = box_run();
        for k in (24..bytes.len()).step_by((bytes.len() / 300).max(1)) {
            let mut b = bytes.clone();
            b[k] = b[k].wrapping_add(0x41);
            let crc = crc32fast::hash(&b[24..]);
            b[20..24].copy_from_slice(&crc.to_le_bytes());
            std::fs::write(&file, &b).unwrap();
            match read_state(&mut run, dir.path()) {
                // The next read replaces the whole state again.
                Ok(()) => read += 1,
                Err(e) => {
                    assert!(e.to_string().contains("dem.state"), "{e}");
                    refused += 1;
                }
            }
        }
        eprintln!("{refused} refused, {read} read");
        assert!(refused > 0);
    });
}
