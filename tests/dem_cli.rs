//! `erodem dem` on small blockMesh boxes: output files and headers, the measured restitution of
//! a sphere dropped on the floor, a mistyped key, overlapping starts, outflow and lost bodies.

mod common;

use std::path::Path;
use std::process::Command;

/// A 10 × 10 × 10 mm box, 4³ cells: `floor` (z = 0) and `walls` (x = -5, y = ±5 mm) are walls,
/// `outlet` (z = 10 mm) and `side` (x = 5 mm) are plain patches.
const BLOCK_MESH: &str = r#"FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }
convertToMeters 0.001;
vertices ( (-5 -5 0) (5 -5 0) (5 5 0) (-5 5 0) (-5 -5 10) (5 -5 10) (5 5 10) (-5 5 10) );
blocks ( hex (0 1 2 3 4 5 6 7) (4 4 4) simpleGrading (1 1 1) );
boundary
(
    floor { type wall; faces ((0 3 2 1)); }
    outlet { type patch; faces ((4 5 6 7)); }
    side { type patch; faces ((1 2 6 5)); }
    walls { type wall; faces ((0 4 7 3) (0 1 5 4) (3 7 6 2)); }
);
"#;

const CONTROL_DICT: &str = "FoamFile { version 2.0; format ascii; class dictionary; object controlDict; }
application blockMesh; startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT 1;
writeControl timeStep; writeInterval 1;
";

const HEADER: &str = "FoamFile { version 2.0; format ascii; class dictionary; object demProperties; }\n";

/// A meshed box case with `dem` as its demProperties (after the header line).
fn box_case(test: &str, dem: &str) -> Option<tempfile::TempDir> {
    let of = common::openfoam(test)?;
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("system")).unwrap();
    std::fs::create_dir_all(dir.path().join("constant")).unwrap();
    std::fs::write(dir.path().join("system/blockMeshDict"), BLOCK_MESH).unwrap();
    std::fs::write(dir.path().join("system/controlDict"), CONTROL_DICT).unwrap();
    of.run(dir.path(), "blockMesh", &[]);
    std::fs::write(dir.path().join("constant/demProperties"), format!("{HEADER}{dem}")).unwrap();
    Some(dir)
}

fn erodem_dem(case: &Path, extra: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_erodem")).arg("dem").arg(case).args(extra).output().expect("erodem runs");
    (out.status.success(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn statistics(case: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(case.join("postProcessing/dem/statistics.json")).unwrap()).unwrap()
}

/// A 1 mm sphere hits the floor normally at 1 m/s (no gravity) with input restitution 0.5.
/// Reference: the damped Hertz contact's own ODE with the contact-end rule (contact while the
/// overlap is positive, force clamped at zero), integrated by RK4 in `common::hertz` with the
/// case's porcelain-on-steel E* computed here by hand: e = 0.5503 for input 0.5; tolerance
/// 0.5 % (velocity Verlet at 270 steps per contact against RK4 at 20,000).
/// Also checks the output files: csv header and rows per output time, one `.vtp` per output
/// time listed in the `.pvd`, the statistics.
#[test]
fn sphere_rebounds_with_the_contact_laws_restitution() {
    let dem = "timeStep 1e-7; endTime 3e-4; gravity (0 0 0);
particles { shape sphere; diameter 1e-3; density 3000; }
interactions { particleWall { restitution 0.5; friction 0.4; rollingFriction 0; } }
initialParticles ( { position (0 0 6e-4); velocity (0 0 -1); } );
output { interval 1e-4; }
outlets (outlet);
";
    let Some(case) = box_case("dem rebound", dem) else { return };
    let (ok, stderr) = erodem_dem(case.path(), &["--threads", "1"]);
    assert!(ok, "{stderr}");
    let dir = case.path().join("postProcessing/dem");
    let csv = std::fs::read_to_string(dir.join("particles.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("time,id,x,y,z,vx,vy,vz,wx,wy,wz"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    // Outputs at 0, 1e-4, 2e-4, 3e-4 s, one particle each.
    assert_eq!(rows.len(), 4, "{csv}");
    let last = rows.last().unwrap();
    assert!((last[0] - 3e-4).abs() < 1e-12);
    let e = last[7] / 1.0;
    // E* of porcelain (G 1e8 Pa, nu 0.25) on steel (G 2.5e10 Pa, nu 0.32), E = 2 G (1 + nu).
    let (e_p, e_w) = (2.0 * 1e8 * 1.25, 2.0 * 2.5e10 * 1.32);
    let e_star = 1.0 / ((1.0 - 0.25f64.powi(2)) / e_p + (1.0 - 0.32f64.powi(2)) / e_w);
    let m = 3000.0 * std::f64::consts::PI / 6.0 * 1e-9;
    let (e_ref, _, _) = common::hertz::damped_hertz_ode(0.5, e_star, 5e-4, m, 1.0, 20_000);
    eprintln!("measured e = {e:.5} (damped Hertz ODE {e_ref:.5})");
    assert!((e - e_ref).abs() < 0.005 * e_ref, "e = {e}, ODE {e_ref}");
    let pvd = std::fs::read_to_string(dir.join("particles.pvd")).unwrap();
    for k in 0..4 {
        assert!(pvd.contains(&format!("particles_{k}.vtp")), "{pvd}");
        let vtp = std::fs::read_to_string(dir.join(format!("particles_{k}.vtp"))).unwrap();
        for name in ["\"id\"", "\"velocity\"", "\"angularVelocity\"", "\"radius\""] {
            assert!(vtp.contains(name), "{name} missing");
        }
    }
    let s = statistics(case.path());
    assert_eq!(s["particle_wall_collisions"], 1);
    assert_eq!(s["particles"], 1);
    assert_eq!(s["steps"], 3000);
    // Erosion output of the erosion module at each output time after 0: fields and summary.
    for t in ["0.0001", "0.0002", "0.0003"] {
        assert!(case.path().join(t).join("erosionRate").exists(), "{t}/erosionRate");
        assert!(case.path().join("postProcessing/erosion").join(t).join("faces.csv").exists());
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(case.path().join("postProcessing/erosion/0.0003/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["particle_wall_collisions"], 1, "{summary}");
}

/// A mistyped key is reported with the file, the line and the key, and nothing runs.
#[test]
fn mistyped_key_names_file_line_and_key() {
    let dem = "timeStep 1e-6;\nendTime 1e-3;\nparticles\n{\n    shape sphere;\n    diamter 1e-3;\n}\n";
    let Some(case) = box_case("dem mistyped key", dem) else { return };
    let (ok, stderr) = erodem_dem(case.path(), &[]);
    assert!(!ok);
    // The header is line 1, so `diamter` sits on line 7.
    assert!(stderr.contains("demProperties line 7") && stderr.contains("particles.diamter") && stderr.contains("unknown key"), "{stderr}");
    assert!(stderr.contains("diameter"), "the message lists the known keys: {stderr}");
}

/// Particles that start overlapping each other or a wall are named.
#[test]
fn overlapping_start_is_reported() {
    let dem = "timeStep 1e-6; endTime 1e-3;
particles { shape sphere; diameter 1e-3; }
initialParticles ( { position (0 0 3e-3); } { position (5e-4 0 3e-3); } { position (2e-3 0 3e-4); } );
";
    let Some(case) = box_case("dem overlapping start", dem) else { return };
    let (ok, stderr) = erodem_dem(case.path(), &[]);
    assert!(!ok);
    assert!(stderr.contains("particles 0 and 1 overlap"), "{stderr}");
    assert!(stderr.contains("particle 2 touches wall"), "{stderr}");
}

/// A sphere shot up through the `outlet` patch is removed and counted as out; one shot through
/// `side` (neither a wall nor an outlet) is removed, reported by name and counted as lost.
#[test]
fn particles_leaving_are_counted_and_removed() {
    let dem = "timeStep 1e-6; endTime 3e-3; gravity (0 0 0);
particles { shape sphere; diameter 1e-3; }
initialParticles ( { position (0 0 5e-3); velocity (0 0 4); } { position (0 3e-3 5e-3); velocity (4 0 0); } );
outlets (outlet);
output { interval 1e-3; }
";
    let Some(case) = box_case("dem outflow", dem) else { return };
    let (ok, stderr) = erodem_dem(case.path(), &[]);
    assert!(ok, "{stderr}");
    let s = statistics(case.path());
    assert_eq!(s["left_through_outlets"], 1, "{s}");
    assert_eq!(s["left_by_patch"]["outlet"], 1, "{s}");
    assert_eq!(s["lost"], 1, "{s}");
    assert_eq!(s["particles"], 0, "{s}");
    assert!(stderr.contains("particle 1") && stderr.contains("patch `side`") && stderr.contains("lost"), "{stderr}");
}
