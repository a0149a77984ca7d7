//! Restart files (`erodem::dem::restart`): a run to 2T equals a run to T, written, read into a
//! freshly built run and continued to 2T, bit for bit (single thread): bodies, contact
//! histories and lists, erosion totals, statistics. Errors: a state read into a different case,
//! a truncated or corrupted file. And the particles through the elbow (crossings of the bend's
//! outlet section) on a box with a given bend plane.

mod common;

use std::path::Path;
use std::process::Command;

use erodem::dem::{build_world, build_world_from_mesh, read_state, write_state, DemConfig, DemRun};
use erodem::erosion::BendGeometry;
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

/// The box of [`box_run`] as a blockMesh case (patches named as `mesh::block::BOX_PATCHES`, all
/// walls) with [`CASE`] and an output interval of 1 ms.
fn box_case(of: &common::OpenFoam) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path();
    std::fs::create_dir_all(p.join("system")).unwrap();
    std::fs::create_dir_all(p.join("constant")).unwrap();
    let header = |object: &str| format!("FoamFile {{ version 2.0; format ascii; class dictionary; object {object}; }}\n");
    std::fs::write(
        p.join("system/blockMeshDict"),
        header("blockMeshDict")
            + "convertToMeters 0.001;
vertices ( (-3 -3 0) (3 -3 0) (3 3 0) (-3 3 0) (-3 -3 6) (3 -3 6) (3 3 6) (-3 3 6) );
blocks ( hex (0 1 2 3 4 5 6 7) (3 3 3) simpleGrading (1 1 1) );
boundary (
    xMin { type wall; faces ((0 4 7 3)); }  xMax { type wall; faces ((1 2 6 5)); }
    yMin { type wall; faces ((0 1 5 4)); }  yMax { type wall; faces ((3 7 6 2)); }
    zMin { type wall; faces ((0 3 2 1)); }  zMax { type wall; faces ((4 5 6 7)); }
);
",
    )
    .unwrap();
    std::fs::write(
        p.join("system/controlDict"),
        header("controlDict") + "application blockMesh; startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT 1; writeControl timeStep; writeInterval 1;\n",
    )
    .unwrap();
    of.run(p, "blockMesh", &[]);
    std::fs::write(p.join("constant/demProperties"), header("demProperties") + CASE + "output { interval 1e-3; }\n").unwrap();
    dir
}

fn erodem_dem(case: &Path, extra: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_erodem")).arg("dem").arg(case).args(["--threads", "1"]).args(extra).output().expect("erodem runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "erodem dem {extra:?}: {stderr}");
    stderr
}

/// The state saved at `time` (folder name) of a case, read into a run of that case.
fn saved(case: &Path, time: &str) -> Vec<String> {
    let config = DemConfig::read(case).unwrap();
    let mut run = build_world(case, &config).unwrap();
    read_state(&mut run, &case.join(time).join("uniform/erodem")).unwrap();
    fingerprint(&run)
}

/// `statistics.json` without the wall-clock split.
fn statistics(case: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(case.join("postProcessing/dem/statistics.json")).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("seconds");
    v
}

/// Through the CLI: `erodem dem --end-time 4e-3` in one go against `--end-time 2e-3` then
/// `--start-time latestTime --end-time 4e-3` (single thread): the saved states at 3 and 4 ms,
/// particles.csv, the .pvd series, statistics, the erosion faces.csv and summary.json are the
/// same; a bad --start-time is refused naming the saved times.
#[test]
fn cli_resume_equals_one_run() {
    let Some(of) = common::openfoam("dem restart through the CLI") else { return };
    let (whole, split) = (box_case(&of), box_case(&of));
    let (a, b) = (whole.path(), split.path());
    erodem_dem(a, &["--end-time", "4e-3"]);
    erodem_dem(b, &["--end-time", "2e-3"]);
    assert!(b.join("0.002/uniform/erodem/dem.state").is_file() && !b.join("0.003").exists());
    let msg = erodem_dem(b, &["--start-time", "latestTime", "--end-time", "4e-3"]);
    assert!(msg.contains("resuming from") && msg.contains("0.002"), "{msg}");
    for t in ["0.001", "0.002", "0.003", "0.004"] {
        assert_eq!(saved(a, t), saved(b, t), "state at {t}");
    }
    let read = |case: &Path, f: &str| std::fs::read_to_string(case.join(f)).unwrap();
    for f in ["postProcessing/dem/particles.csv", "postProcessing/dem/particles.pvd", "postProcessing/erosion/0.004/faces.csv"] {
        assert!(read(a, f) == read(b, f), "{f} differs");
    }
    let rows = read(a, "postProcessing/dem/particles.csv").lines().count();
    assert!(rows > 20, "{rows} csv lines");
    assert_eq!(statistics(a), statistics(b));
    let summary = |case: &Path| read(case, "postProcessing/erosion/0.004/summary.json");
    assert_eq!(summary(a), summary(b));
    let s = statistics(a);
    eprintln!("{s}");
    assert!(s["particle_wall_collisions"].as_u64().unwrap() > 0 && s["particle_particle_collisions"].as_u64().unwrap() > 0);

    // Resuming again from 2 ms (a run that went on to 4 ms): the later rows are replaced.
    erodem_dem(b, &["--start-time", "0.002", "--end-time", "3e-3"]);
    let csv = read(b, "postProcessing/dem/particles.csv");
    assert!(csv.lines().skip(1).all(|l| l.split(',').next().unwrap().parse::<f64>().unwrap() <= 3.0000001e-3));
    assert_eq!(read(b, "postProcessing/dem/particles.pvd").matches("<DataSet").count(), 4);

    let out = Command::new(env!("CARGO_BIN_EXE_erodem")).arg("dem").arg(b).args(["--start-time", "0.0025"]).output().unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("saved times: 0.001, 0.002, 0.003"), "{e}");
    let out = Command::new(env!("CARGO_BIN_EXE_erodem")).arg("dem").arg(b).args(["--start-time", "latestTime", "--end-time", "1e-3"]).output().unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("not before the end time"), "{e}");
}

/// Particles through the elbow (paper Table 3) on a 20 × 10 × 10 mm box with a given bend whose
/// outlet section is the plane x = 10 mm, pipe axis at (y, z) = (5, 5) mm, pipe radius 2 mm
/// (counted within 1.5 radii of the axis), gravity 100 m/s² along -x. Reference: constant
/// acceleration, which velocity Verlet integrates exactly: A (x0 = 5 mm, 1.5 m/s) and E (the
/// same, 2.5 mm off the pipe axis) reach x = 10 mm at t* = (1.5 - sqrt(1.5² - 200 × 0.005))/100
/// = 3.8197 ms, i.e. in step 3820 (dt 1 µs), and fall back through it later (not counted
/// again); D (the same, 4.1 mm off the axis) passes outside the section; B starts downstream
/// and falls upstream through the plane (not a pass). Expected: 0 after step 3819, 2 after
/// step 3820 and at the end; the count survives a restart in between.
#[test]
fn particles_through_the_elbow_cross_the_bend_outlet_once() {
    one_thread(|| {
        let text = "timeStep 1e-6; endTime 1; gravity (-100 0 0);
particles { shape sphere; diameter 1e-3; density 3000; }
initialParticles (
  { position (5e-3 5e-3 5e-3); velocity (1.5 0 0); }
  { position (15e-3 7e-3 5e-3); }
  { position (5e-3 5e-3 0.9e-3); velocity (1.5 0 0); }
  { position (5e-3 5e-3 7.5e-3); velocity (1.5 0 0); }
);";
        let r = 4e-3;
        let bend = BendGeometry::new(vec3(0.01, 0.005, 0.005 - r), Vec3::y(), -Vec3::x(), r, std::f64::consts::FRAC_PI_2, 2e-3).unwrap();
        let make = || {
            let mut run = build(text, vec3(0.0, 0.0, 0.0), vec3(0.02, 0.01, 0.01), [4, 2, 2]);
            assert!(run.world.bend.is_none(), "a box has no `bend` patch");
            run.world.bend = Some(bend);
            run
        };
        let mut run = make();
        steps(&mut run, 3000);
        let dir = tempfile::tempdir().unwrap();
        write_state(&run, dir.path()).unwrap();
        steps(&mut run, 819);
        assert_eq!(run.world.stats.particles_through_elbow, 0, "t = {}", run.world.time);
        run.step().unwrap();
        assert_eq!(run.world.stats.particles_through_elbow, 2, "t = {}", run.world.time);
        steps(&mut run, 41_000);
        let w = &run.world;
        eprintln!("x = {:?}, through elbow {}, wall collisions {}", w.bodies.position.iter().map(|p| p.x).collect::<Vec<_>>(), w.stats.particles_through_elbow, w.stats.particle_wall_collisions);
        // A and E came back upstream (fell through the plane again), B bounced below it.
        assert!(w.bodies.position.iter().all(|p| p.x < 0.01));
        assert!(w.stats.particle_wall_collisions >= 4);
        assert_eq!(w.stats.particles_through_elbow, 2);
        let summary = w.stats.run_statistics();
        assert_eq!((summary.particles_through_elbow, summary.left_through_outlets), (2, 0));

        let mut resumed = make();
        read_state(&mut resumed, dir.path()).unwrap();
        steps(&mut resumed, 41_820);
        assert_eq!(fingerprint(&resumed), fingerprint(&run));
    });
}

/// On the coarse elbow (blockMesh), the bend is detected from its `bend` patch and the outlet
/// section is z = R = 136 mm in the outlet leg (x = R, y = 0, pipe radius 17 mm). Two spheres
/// 2 and 3 mm below it moving up at 4 m/s (no gravity) pass after 0.5 and 0.75 ms (steps
/// 500 and 750; the one 11 mm off the pipe axis too); a third starts 1 mm above it moving down,
/// away from the outlet, and never counts.
#[test]
fn particles_through_the_elbow_on_the_coarse_elbow() {
    let Some(of) = common::openfoam("particles through the elbow on the coarse elbow") else { return };
    let case = of.elbow("coarse");
    let r = 0.136;
    let text = format!(
        "FoamFile {{ version 2.0; format ascii; class dictionary; object demProperties; }}
timeStep 1e-6; endTime 1; gravity (0 0 0);
particles {{ shape sphere; diameter 1e-3; density 3000; }}
initialParticles (
  {{ position ({r} 0 {}); velocity (0 0 4); }}
  {{ position ({} 5e-3 {}); velocity (0 0 4); }}
  {{ position ({r} -5e-3 {}); velocity (0 0 -4); }}
);",
        r - 2e-3,
        r - 10e-3,
        r - 3e-3,
        r + 1e-3
    );
    std::fs::write(case.path().join("constant/demProperties"), text).unwrap();
    let config = DemConfig::read(case.path()).unwrap();
    let mut run = one_thread(|| build_world(case.path(), &config)).unwrap();
    let g = run.world.bend.expect("bend detected from the `bend` patch");
    assert!((g.centre - vec3(0.0, 0.0, r)).norm() < 1e-6 && (g.radius - r).abs() < 1e-6, "{g:?}");
    one_thread(|| {
        let mut count = |n| {
            steps(&mut run, n);
            run.world.stats.particles_through_elbow
        };
        assert_eq!(count(499), 0);
        assert_eq!(count(2), 1);
        assert_eq!(count(248), 1);
        assert_eq!(count(2), 2);
        assert_eq!(count(3000), 2);
    });
}
