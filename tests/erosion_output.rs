//! Erosion output read back by OpenFOAM itself (Debian's v1912) on the coarse elbow:
//! `foamDictionary` returns the written face values, `patchIntegrate` / `patchAverage` of the
//! fields equal the sums computed from the totals, and `foamToVTK` converts the time folder.
//! Then faces.csv, the profiles and summary.json are checked against the totals.

mod common;

use std::path::Path;
use std::process::Command;

use erodem::coupling::StokesDiameter;
use erodem::erosion::{
    write_summary, write_time, ArchardWear, BendSource, FinnieErosion, OutputOptions, RunStatistics, RunSummary, StokesReport,
    WallErosion, WallFaceIndex,
};
use erodem::mesh::Mesh;

const WALL_DENSITY: f64 = 7800.0;
const DURATION: f64 = 0.25;


/// Totals that vary from face to face in a known way: each value a different smooth function
/// of the face centre, so a face written in the wrong place shows.
fn synthetic_totals(mesh: &Mesh, index: &WallFaceIndex) -> WallErosion {
    let mut t = WallErosion::new(index.len(), ArchardWear::default(), FinnieErosion::default());
    for l in 0..index.len() {
        let (f, _) = index.global(l);
        let c = mesh.face_centres()[f];
        let a = mesh.face_areas()[f].norm();
        // Volumes proportional to the area: the depth is then 1e-9 (1 + x + 2 z) m, smooth.
        t.archard_volume[l] = a * 1e-9 * (1.0 + c.x + 2.0 * c.z);
        t.impact_volume[l] = a * 1e-10 * (1.0 + (40.0 * c.y).sin().abs());
        t.normal_energy[l] = 1e-6 * (1.0 + 10.0 * c.x * c.x);
        t.tangential_energy[l] = 2e-6 * (1.0 + c.z);
        t.impacts[l] = (l % 7) as u64;
    }
    t
}

fn foam(case: &Path, app: &str, args: &[&str]) -> String {
    let out = Command::new(app).args(args).env("WM_PROJECT_DIR", common::WM_PROJECT_DIR).output().expect(app);
    assert!(out.status.success(), "{app} {args:?} in {}: {}", case.display(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Numbers of a `foamDictionary -value` list answer: `nonuniform List<scalar> N ( ... )`.
fn numbers_after_paren(text: &str) -> Vec<f64> {
    let start = text.find('(').expect("a list") + 1;
    let end = text.rfind(')').expect("a list");
    text[start..end].split_whitespace().map(|s| s.parse().expect("a number")).collect()
}

/// The value column of the last line of a surfaceFieldValue.dat.
fn last_value(dat: &Path) -> f64 {
    let text = std::fs::read_to_string(dat).unwrap_or_else(|e| panic!("{}: {e}", dat.display()));
    let line = text.lines().rfind(|l| !l.starts_with('#') && !l.trim().is_empty()).expect("a data line");
    line.split_whitespace().nth(1).expect("time value").parse().expect("a number")
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn openfoam_reads_the_erosion_fields_of_the_elbow() {
    let Some(of) = common::openfoam("openfoam_reads_the_erosion_fields_of_the_elbow") else { return };
    let case = of.elbow("coarse");
    let case = case.path();
    let mesh = Mesh::read(case).expect("coarse elbow mesh");
    let tracked: Vec<usize> = ["inletPipe", "bend", "outletPipe"].iter().map(|n| mesh.patch_index(n).unwrap()).collect();
    let index = WallFaceIndex::new(mesh.patches(), &tracked);
    let totals = synthetic_totals(&mesh, &index);
    let written = write_time(case, "0.25", &mesh, &index, &totals, DURATION, WALL_DENSITY, &OutputOptions::default()).unwrap();
    assert!(written.warnings.is_empty(), "{:?}", written.warnings);
    let bend = mesh.patch_index("bend").unwrap();
    let bend_range = index.patch_ranges().find(|(p, _)| *p as usize == bend).unwrap().1;

    // foamDictionary reads the bend's list back: every value as written (shortest round-trip
    // digits, printed with 17 digits, so equality), in patch face order.
    let file = case.join("0.25/erosionRate");
    let text = foam(
        case,
        "foamDictionary",
        &["-precision", "17", "-entry", "boundaryField.bend.value", "-value", file.to_str().unwrap()],
    );
    let values = numbers_after_paren(&text);
    let areas: Vec<f64> = (0..index.len()).map(|l| mesh.face_areas()[index.global(l).0].norm()).collect();
    let expected = totals.erosion_rate(&areas, WALL_DENSITY, DURATION);
    assert_eq!(values, expected[bend_range.clone()].to_vec());
    let kind = foam(case, "foamDictionary", &["-entry", "boundaryField.inlet.type", "-value", file.to_str().unwrap()]);
    assert_eq!(kind.trim(), "calculated");

    // patchIntegrate of erosionDepth over the bend = sum of the Archard volumes there (depth
    // times area); patchAverage of En = area-weighted mean. OpenFOAM writes these with 6
    // significant digits by default (writePrecision of the case's controlDict), hence 1e-5.
    of.run(case, "postProcess", &["-time", "0.25", "-func", "patchIntegrate(name=bend,erosionDepth)"]);
    of.run(case, "postProcess", &["-time", "0.25", "-func", "patchAverage(name=bend,En)"]);
    of.run(case, "postProcess", &["-time", "0.25", "-func", "patchIntegrate(name=outletPipe,impacts)"]);
    let find = |prefix: &str| -> std::path::PathBuf {
        let dir = std::fs::read_dir(case.join("postProcessing"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.file_name().unwrap().to_str().unwrap().starts_with(prefix))
            .unwrap_or_else(|| panic!("no postProcessing/{prefix}*"));
        let files = walk(&dir);
        files
            .into_iter()
            .find(|p| p.file_name().is_some_and(|n| n == "surfaceFieldValue.dat"))
            .unwrap_or_else(|| panic!("no surfaceFieldValue.dat in {}", dir.display()))
    };
    let q_bend: f64 = totals.archard_volume[bend_range.clone()].iter().sum();
    let integral = last_value(&find("patchIntegrate(name=bend"));
    assert!(rel(integral, q_bend) < 1e-5, "patchIntegrate erosionDepth {integral} vs sum Q {q_bend}");
    let a_bend: f64 = areas[bend_range.clone()].iter().sum();
    let en_mean: f64 = bend_range.clone().map(|l| totals.normal_energy[l] * areas[l]).sum::<f64>() / a_bend;
    let average = last_value(&find("patchAverage"));
    assert!(rel(average, en_mean) < 1e-5, "patchAverage En {average} vs {en_mean}");
    let out = index.patch_ranges().find(|(p, _)| *p as usize == mesh.patch_index("outletPipe").unwrap()).unwrap().1;
    let impacts_area: f64 = out.map(|l| totals.impacts[l] as f64 * areas[l]).sum();
    let got = last_value(&find("patchIntegrate(name=outletPipe"));
    assert!(rel(got, impacts_area) < 1e-5, "patchIntegrate impacts {got} vs {impacts_area}");

    // foamToVTK converts every field of the time folder, patches included.
    let log =
        of.run(case, "foamToVTK", &["-time", "0.25", "-fields", "(erosionRate erosionDepth impactErosionRate En Et impacts)"]);
    assert!(log.contains("erosionRate") || case.join("VTK").exists(), "foamToVTK log:\n{log}");
    let vtk: Vec<_> = walk(&case.join("VTK"));
    let bend_file =
        vtk.iter().find(|p| p.to_string_lossy().contains("bend")).unwrap_or_else(|| panic!("no bend patch file in {vtk:?}"));
    let bytes = std::fs::read(bend_file).unwrap();
    let has = |name: &str| bytes.windows(name.len()).any(|w| w == name.as_bytes());
    for name in ["erosionRate", "erosionDepth", "impactErosionRate", "En", "Et", "impacts"] {
        assert!(has(name), "{} holds no array {name}", bend_file.display());
    }

    // faces.csv: one row per tracked face, documented header, values as the totals give them.
    let csv = std::fs::read_to_string(written.post_dir.join("faces.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "face,patch,x,y,z,area,erosionRate,erosionDepth,impactErosionRate,En,Et,impacts");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), index.len());
    for (l, row) in rows.iter().enumerate() {
        let (f, p) = index.global(l);
        assert_eq!(row[0].parse::<usize>().unwrap(), f);
        assert_eq!(row[1], mesh.patches()[p as usize].name);
        // 10 significant digits in the CSV: 1e-9 relative.
        let num = |k: usize| row[k].parse::<f64>().unwrap();
        assert!(rel(num(5), areas[l]) < 1e-9);
        assert!(rel(num(6), expected[l]) < 1e-9);
        assert!(rel(num(9), totals.normal_energy[l]) < 1e-9);
        assert_eq!(num(11), totals.impacts[l] as f64);
    }

    // Profiles: detected bend (centre (0, 0, R), 90°), the bins' areas add up to the bend's area.
    let g = written.bend.expect("bend detected");
    assert!((g.centre - erodem::math::vec3(0.0, 0.0, 0.136)).norm() < 1e-6, "{:?}", g.centre);
    assert!((g.angle.to_degrees() - 90.0).abs() < 1e-6);
    let profiles = written.profiles.expect("profiles");
    let area_bins: f64 = profiles.bend.bins.iter().map(|b| b.area).sum();
    assert!(rel(area_bins, a_bend) < 1e-12);
    // erosionRate ∝ 1 + x + 2 z grows with theta on this bend: the last bin has the maximum.
    let maxima: Vec<f64> = profiles.bend.bins.iter().map(|b| b.max[0]).collect();
    assert_eq!(maxima.iter().copied().fold(0.0, f64::max), *maxima.last().unwrap());
    assert!(written.post_dir.join("bendAngle.csv").exists() && written.post_dir.join("sectors.csv").exists());

    // The same geometry given explicitly gives the same profiles; wrong sizes are an error.
    let given = OutputOptions { bend: BendSource::Given { geometry: g, bend_patch: "bend".into() }, ..Default::default() };
    let again = write_time(case, "0.25", &mesh, &index, &totals, DURATION, WALL_DENSITY, &given).unwrap();
    assert_eq!(again.profiles.as_ref(), Some(&profiles));
    let short = WallErosion::new(index.len() - 1, ArchardWear::default(), FinnieErosion::default());
    let err = write_time(case, "0.25", &mesh, &index, &short, DURATION, WALL_DENSITY, &given).unwrap_err();
    assert!(err.to_string().contains("same tracked patches"), "{err}");

    // summary.json beside them, lambda from the profiles.
    let stats = RunStatistics { injected: 10, particle_wall_collisions: 3, simulated_time: DURATION, ..Default::default() };
    let path = write_summary(case, "0.25", &stats, Some(&profiles)).unwrap();
    let back: RunSummary = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(back.lambda, profiles.lambda);
    assert_eq!(back.statistics, stats);
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                out.extend(walk(&p));
            } else {
                out.push(p);
            }
        }
    }
    out
}

/// The cavity has no `bend` patch and an `empty` one: the fields and faces.csv are written, the
/// profiles skipped with a warning, and OpenFOAM reads the `empty` patch entry (foamToVTK
/// fails on a wrong constraint type).
#[test]
fn no_bend_patch_skips_the_profiles_with_a_warning() {
    let Some(of) = common::openfoam("no_bend_patch_skips_the_profiles_with_a_warning") else { return };
    let case = of.tutorial("incompressible/icoFoam/cavity/cavity");
    let case = case.path();
    of.run(case, "blockMesh", &[]);
    let mesh = Mesh::read(case).unwrap();
    let tracked = vec![mesh.patch_index("fixedWalls").unwrap()];
    let index = WallFaceIndex::new(mesh.patches(), &tracked);
    let totals = synthetic_totals(&mesh, &index);
    let written = write_time(case, "0.1", &mesh, &index, &totals, 0.1, WALL_DENSITY, &OutputOptions::default()).unwrap();
    assert_eq!(written.warnings.len(), 1);
    assert!(written.warnings[0].contains("`bend`"), "{:?}", written.warnings);
    assert!(written.profiles.is_none());
    assert!(written.post_dir.join("faces.csv").exists() && !written.post_dir.join("bendAngle.csv").exists());
    let file = case.join("0.1/En");
    let kind = foam(case, "foamDictionary", &["-entry", "boundaryField.frontAndBack.type", "-value", file.to_str().unwrap()]);
    assert_eq!(kind.trim(), "empty");
    of.run(case, "foamToVTK", &["-time", "0.1", "-fields", "(En impacts)"]);
    // With profiles switched off there is no warning.
    let options = OutputOptions { bend: BendSource::None, ..Default::default() };
    let quiet = write_time(case, "0.2", &mesh, &index, &totals, 0.1, WALL_DENSITY, &options).unwrap();
    assert!(quiet.warnings.is_empty());
}

/// Every key of summary.json, with its value, read back; the Stokes number against its formula.
#[test]
fn summary_json_keys_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    // Paper case: 1 mm cylinders (d = 1 mm), rho_p 2500, U 4 m/s, water mu 1.003e-3, D 34 mm.
    let stokes = StokesReport::new(2500.0, StokesDiameter::CylinderDiameter(1e-3), 4.0, 1.003e-3, 0.034);
    let expected_st = 2500.0 * 1e-6 * 4.0 / (18.0 * 1.003e-3 * 0.034);
    assert!(rel(stokes.stokes_number, expected_st) < 1e-15);
    let stats = RunStatistics {
        particles_through_elbow: 1234,
        particle_particle_collisions: 56789,
        particle_wall_collisions: 4321,
        mean_drag_force: 1.25e-5,
        mean_drag_force_bend: 4.5e-5,
        injected: 2000,
        left_through_outlets: 900,
        lost: 1,
        simulated_time: 0.75,
        stokes: Some(stokes),
        untracked_wall_samples: 17,
    };
    let path = write_summary(dir.path(), "0.75", &stats, None).unwrap();
    assert_eq!(path, dir.path().join("postProcessing/erosion/0.75/summary.json"));
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let obj = json.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "bend_max_erosion_rate",
            "injected",
            "lambda",
            "left_through_outlets",
            "lost",
            "mean_drag_force",
            "mean_drag_force_bend",
            "particle_particle_collisions",
            "particle_wall_collisions",
            "particles_through_elbow",
            "simulated_time",
            "stokes",
            "time",
            "untracked_wall_samples"
        ]
    );
    assert_eq!(json["time"], "0.75");
    assert_eq!(json["particles_through_elbow"], 1234);
    assert_eq!(json["particle_particle_collisions"], 56789);
    assert_eq!(json["mean_drag_force"], 1.25e-5);
    assert_eq!(json["mean_drag_force_bend"], 4.5e-5);
    assert_eq!(json["lambda"], serde_json::Value::Null);
    assert_eq!(json["untracked_wall_samples"], 17);
    assert_eq!(json["stokes"]["diameter_kind"], "cylinder_diameter");
    assert_eq!(json["stokes"]["diameter"], 1e-3);
    assert_eq!(json["stokes"]["stokes_number"], expected_st);
    let back: RunSummary = serde_json::from_value(json).unwrap();
    assert_eq!(back.statistics, stats);
    assert!(write_summary(dir.path(), "../x", &stats, None).is_err());
}
