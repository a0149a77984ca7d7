//! The post-processing scripts (`scripts/post`, `scripts/study`, docs/postprocessing.md) on
//! small real runs: `erodem dem` (this build) on the coarse elbow, meshed by blockMesh, driven
//! by `scripts/study --runner scripts/study-dem-runner` (a uniform fluid, 30 bodies started
//! upstream of the bend, 0.04 s). Nothing is fabricated: the broken run directories are copies
//! of a real run with a file removed, emptied or its header changed.
//!
//! Needs the post-processing venv (`scripts/install`: `$ERODEM_DEPS/venv`, default
//! ~/.local/share/erodem/venv) and OpenFOAM's blockMesh; without them the test is SKIPPED
//! loudly, and under CI (`CI` or `ERODEM_REQUIRE_OPENFOAM` set) it fails instead.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The summary.csv columns docs/postprocessing.md lists (scripts/erodem_post/records.py).
const SUMMARY_COLUMNS: &str = "run,velocity_m_s,aspect_ratio,drag,mesh,simulated_time_s,stokes,stokes_source,stokes_length,\
bend_max_erosion_rate,lambda,max_inner,max_outer,max_region,theta_at_max_deg,En_max,Et_max,Et_over_En,\
particles_through_elbow,particle_particle_collisions,particle_wall_collisions,mean_drag_force_N,mean_drag_force_bend_N,injected,\
left_through_outlets,lost";

fn venv_python(test: &str) -> Option<PathBuf> {
    let deps = std::env::var_os("ERODEM_DEPS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(std::env::var_os("HOME").unwrap_or_default()).join(".local/share/erodem"));
    let py = deps.join("venv/bin/python");
    if py.exists() {
        return Some(py);
    }
    common::missing(test, &format!("no post-processing venv at {}", py.display()), "run scripts/install");
    None
}

struct Env {
    python: PathBuf,
}

impl Env {
    fn script(&self, name: &str, args: &[&str]) -> Output {
        Command::new(common::repo_root().join("scripts").join(name))
            .args(args)
            .env("ERODEM_PYTHON", &self.python)
            .env("ERODEM_BIN", env!("CARGO_BIN_EXE_erodem"))
            .env("WM_PROJECT_DIR", common::WM_PROJECT_DIR)
            .env_remove("DISPLAY")
            .output()
            .unwrap_or_else(|e| panic!("scripts/{name} does not start: {e}"))
    }

    fn ok(&self, name: &str, args: &[&str]) -> String {
        let out = self.script(name, args);
        let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "scripts/{name} {args:?} failed:\n{text}");
        text
    }
}

/// Width, height from the PNG's IHDR chunk (bytes 16..24, big-endian).
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 1000 && bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{}: not a PNG or nearly empty", path.display());
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    (be(16), be(20))
}

/// Each PNG: exists, of `size` pixels, and not blank: the standard deviation of its grey
/// levels (decoded by Pillow in the venv) above 5 (of 255). A one-colour image gives 0; the
/// figures here measure 20-60.
fn check_pngs(env: &Env, pngs: &[(PathBuf, (u32, u32))]) {
    let mut code = String::from("from PIL import Image\nimport numpy as np\nimport sys\nfor p in sys.argv[1:]:\n    a = np.asarray(Image.open(p).convert('L'), dtype=float)\n    print(p, a.std())\n");
    code.push('\n');
    let mut cmd = Command::new(&env.python);
    cmd.arg("-c").arg(&code);
    for (p, size) in pngs {
        assert_eq!(png_size(p), *size, "{}", p.display());
        cmd.arg(p);
    }
    let out = cmd.output().expect("python runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let (path, std) = line.rsplit_once(' ').unwrap();
        let std: f64 = std.parse().unwrap();
        eprintln!("{path}: grey-level std {std:.1}");
        assert!(std > 5.0, "{path} looks blank (grey-level std {std})");
    }
}

fn csv_header(path: &Path) -> (String, usize) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    (lines.next().unwrap_or("").to_string(), lines.filter(|l| !l.is_empty()).count())
}

/// A broken run: non-zero exit, one `post: error:` line naming `file`, no traceback.
fn assert_clear_error(env: &Env, args: &[&str], file: &str) {
    let out = env.script("post", args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail:\n{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| !l.starts_with("warning:")).collect();
    assert_eq!(errors.len(), 1, "{args:?}: expected one error line:\n{stderr}");
    assert!(errors[0].starts_with("post: error: ") && errors[0].contains(file), "{args:?}: {stderr}");
    assert!(!stderr.contains("Traceback"), "{stderr}");
}

#[test]
fn figures_study_and_errors_on_real_dem_runs() {
    let Some(python) = venv_python("postprocess") else { return };
    let Some(_of) = common::openfoam("postprocess") else { return };
    let env = Env { python };
    let tmp = tempfile::tempdir().unwrap();
    let study = tmp.path().join("study");
    let study_s = study.to_str().unwrap();
    let runner = format!("{} --lift none --clump-spheres 20", common::repo_root().join("scripts/study-dem-runner").display());
    let case = common::repo_root().join("foam-case/elbow");
    let study_args = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = [study_s, "--case", case.to_str().unwrap(), "--runner", &runner, "--velocities", "3,5",
            "--aspect-ratios", "1,2", "--drags", "HaiderLevenspiel", "--base-velocity", "4", "--base-aspect-ratio", "1",
            "--end-time", "0.04"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let run = |extra: &[&str]| {
        let a = study_args(extra);
        env.ok("study", &a.iter().map(String::as_str).collect::<Vec<_>>())
    };

    // Dry run: the plan (one at a time around U 4, Ar 1: U 3, 5, 4 and Ar 2), nothing run.
    let dry = run(&["--dry-run"]);
    assert_eq!(dry.matches("would run").count(), 4, "{dry}");
    assert!(dry.contains("--velocity 3 --aspect-ratio 1 --drag HaiderLevenspiel --end-time 0.04 --mesh coarse"), "{dry}");
    assert!(!study.join("runs").exists());
    assert!(dry.contains("[study] projected time: none (the runner is"), "another runner's cost is not projected: {dry}");

    // The projected time of the coupled Allrun (erodem_post/projection.py), dry runs: the
    // clumps in the pipe it projects against real runs' counts. Paper feed, 0.5 s at 4 m/s,
    // Ar 2: the real-workload deck held 14,011 at 0.505 s (docs/coupling.md, "The real
    // workload"); the default feed (0.05 kg/s), 0.2 s: the default run had injected 2,122,
    // none yet out (issue 14). 5 %: the model's residence time is one slip factor fitted to
    // the deck, and a run's count varies by the injector's rounding.
    let projected = |extra: &[&str]| -> String {
        let mut a: Vec<&str> = vec![study_s, "--case", case.to_str().unwrap(), "--velocities", "4", "--aspect-ratios", "2",
            "--drags", "HaiderLevenspiel", "--dry-run"];
        a.extend_from_slice(extra);
        env.ok("study", &a)
    };
    let clumps = |text: &str, run: &str| -> f64 {
        let line = text.lines().find(|l| l.starts_with(&format!("[study] projected {run}: "))).unwrap_or_else(|| panic!("{run}: {text}"));
        let before = line.split(" clumps in the pipe at the end").next().unwrap();
        before.rsplit(' ').next().unwrap().parse().unwrap_or_else(|_| panic!("{line}"))
    };
    let paper = projected(&["--mass-flow", "0.2", "--end-time", "0.5"]);
    let n = clumps(&paper, "U4_Ar2_HaiderLevenspiel_coarse_T0.5_M0.2");
    assert!((n / 14011.0 - 1.0).abs() < 0.05, "{n} clumps projected, 14,011 in the deck: {paper}");
    assert!(paper.contains("[study] projected time of the 1 run(s) to do: "), "{paper}");
    assert!(!paper.contains("shorter than a steady passage"), "0.5 s at 4 m/s is a steady passage: {paper}");
    let default = projected(&["--end-time", "0.2", "--seeds", "1,2"]);
    for seed in [1, 2] {
        let n = clumps(&default, &format!("U4_Ar2_HaiderLevenspiel_coarse_T0.2_s{seed}"));
        assert!((n / 2122.0 - 1.0).abs() < 0.05, "{n} clumps projected, 2,122 injected in the default run: {default}");
    }
    assert!(default.contains("--end-time 0.2 --mesh coarse --seed 2"), "{default}");
    assert!(default.contains("is shorter than a steady passage through the bend at U = 4 m/s"), "{default}");

    // The study: four real runs, summary, figures, report.
    let t0 = std::time::Instant::now();
    let first = run(&[]);
    eprintln!("study of 4 runs: {:.1} s", t0.elapsed().as_secs_f64());
    assert_eq!(first.matches(": done in ").count(), 4, "{first}");
    let (header, rows) = csv_header(&study.join("summary.csv"));
    assert_eq!(header, SUMMARY_COLUMNS);
    assert_eq!(rows, 4);
    let summary = std::fs::read_to_string(study.join("summary.csv")).unwrap();
    let column = |name: &str| SUMMARY_COLUMNS.split(',').position(|c| c == name).unwrap();
    for line in summary.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let max: f64 = cells[column("bend_max_erosion_rate")].parse().unwrap_or_else(|_| panic!("bend_max_erosion_rate: {line}"));
        assert!(max > 0.0, "every run erodes the bend: {line}");
        assert!(["inner", "outer"].contains(&cells[column("max_region")]), "{line}");
        // St with the particle's length: Ar² times St with the diameter (the same formula).
        let (st, st_len, ar): (f64, f64, f64) =
            (cells[column("stokes")].parse().unwrap(), cells[column("stokes_length")].parse().unwrap(), cells[column("aspect_ratio")].parse().unwrap());
        assert!((st_len / (st * ar.max(1.0).powi(2)) - 1.0).abs() < 1e-6, "{line}");
    }
    let report = std::fs::read_to_string(study.join("report.md")).unwrap();
    let verdicts = report.lines().filter(|l| l.starts_with("- **")).collect::<Vec<_>>();
    assert_eq!(verdicts.len(), 3, "{report}");
    for v in &verdicts {
        assert!(["- **holds**", "- **does not hold**", "- **not enough runs**"].iter().any(|p| v.starts_with(p)), "{v}");
    }
    let fig = study.join("figures");
    let mut pngs = vec![
        (fig.join("fig9_velocity.png"), (1200, 800)),
        (fig.join("fig14_aspect_ratio.png"), (1200, 800)),
        (fig.join("fig12_lambda_stokes.png"), (1200, 800)),
        (fig.join("table3.png"), (1400, 500)),
        (fig.join("fig11_erosion3d.png"), (1600, 1000)),
        (fig.join("fig7_poincare_theta45.png"), (900, 900)),
    ];
    for series in ["velocity", "aspect_ratio"] {
        for f in ["fig10_bend_regions.png", "fig15_bend_energies.png", "fig17_sectors.png"] {
            pngs.push((fig.join(series).join(f), (1800, 700)));
        }
    }
    for (p, _) in &pngs {
        assert!(report.contains(p.strip_prefix(&study).unwrap().to_str().unwrap()), "report links {}", p.display());
    }
    check_pngs(&env, &pngs);

    // Resumable: a second start skips all four; a run without its marker (interrupted) is redone.
    let again = run(&["--no-figures"]);
    assert_eq!(again.matches("done before, skipped").count(), 4, "{again}");
    let u5 = study.join("runs/U5_Ar1_HaiderLevenspiel_coarse_T0.04");
    std::fs::remove_file(u5.join(".study-done")).unwrap();
    let redo = run(&["--no-figures"]);
    assert_eq!(redo.matches("done before, skipped").count(), 3, "{redo}");
    assert!(redo.contains("U5_Ar1_HaiderLevenspiel_coarse_T0.04: unfinished from an earlier start: redoing"), "{redo}");
    assert_eq!(redo.matches(": done in ").count(), 1, "{redo}");

    // Every single-run script on one run, with its own sizes.
    let one = study.join("runs/U4_Ar1_HaiderLevenspiel_coarse_T0.04");
    let one_s = one.to_str().unwrap();
    let out = tmp.path().join("one");
    let out_s = out.to_str().unwrap();
    env.ok("post", &["erosion3d", one_s, "--out", out_s, "--size", "800x600", "--no-cut"]);
    env.ok("post", &["profiles", one_s, "--out", out_s, "--size", "1500x600"]);
    env.ok("post", &["table3", one_s, "--out", out_s, "--size", "1000x400"]);
    env.ok("post", &["poincare", one_s, "--out", out_s, "--theta", "20", "--size", "700x700"]);
    env.ok("post", &["sweep", one_s, u5.to_str().unwrap(), "--out", out_s, "--size", "900x600"]);
    check_pngs(
        &env,
        &[
            (out.join("fig11_erosion3d.png"), (800, 600)),
            (out.join("fig10_bend_regions.png"), (1500, 600)),
            (out.join("fig15_bend_energies.png"), (1500, 600)),
            (out.join("fig17_sectors.png"), (1500, 600)),
            (out.join("table3.png"), (1000, 400)),
            (out.join("fig7_poincare_theta20.png"), (700, 700)),
            (out.join("fig9_velocity.png"), (900, 600)),
            (out.join("fig14_aspect_ratio.png"), (900, 600)),
            (out.join("fig12_lambda_stokes.png"), (900, 600)),
        ],
    );
    let table3 = std::fs::read_to_string(out.join("table3.md")).unwrap();
    assert!(table3.starts_with("| quantity | U=4 Ar=1 HaiderLevenspiel |"), "{table3}");
    for row in ["Particles through the elbow", "Collisions (particle-particle)", "Collisions (particle-wall)",
        "Mean drag force (10^-3 N)", "Mean drag force in the bend (10^-3 N)", "Particles injected",
        "Particles left through outlets"] {
        assert!(table3.contains(&format!("| {row} | ")), "{row}: {table3}");
    }
    // Every figure names its run: the caption of the velocity, Ar, drag, mesh and time is in
    // the text the scripts print into the figure; here checked where it is text (Table 3).
    assert!(table3.contains("U = 4 m/s, Ar = 1, drag HaiderLevenspiel, mesh coarse, t = 0.04 s"), "{table3}");

    // scripts/compare-runs --report-only on finished runs laid out as it lays them out. The
    // reference "seeds" are two copies of one run, so their spread is that run's values
    // exactly: the same run as candidate lies inside it for every statistic (exit 0), the
    // U 5 run (another velocity: other collisions, drag and erosion) outside it (exit 1).
    let cmp = tmp.path().join("compare");
    for (name, run) in [("serial-seed1", &one), ("serial-seed2", &one), ("same-seed1", &one), ("faster-seed1", &u5)] {
        common::copy_tree(run, &cmp.join(name));
    }
    let cmp_s = cmp.to_str().unwrap();
    let same = env.ok("compare-runs", &[cmp_s, "--report-only", "--reference-name", "serial", "--candidate-name", "same", "--seeds", "1 2"]);
    assert!(same.starts_with("| quantity | serial (seeds) | spread | same | inside the spread |"), "{same}");
    let rows: Vec<&str> = same.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| quantity")).collect();
    assert_eq!(rows.len(), 8, "{same}");
    assert!(rows.iter().all(|r| r.contains("| yes |") || r.contains("| - |")), "{same}");
    assert!(rows.iter().filter(|r| r.contains("| yes |")).count() >= 6, "most statistics exist in a 0.04 s run: {same}");
    let report_json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(cmp.join("report.json")).unwrap()).unwrap();
    assert_eq!(report_json.as_array().map(Vec::len), Some(8));
    let out = env.script("compare-runs", &[cmp_s, "--report-only", "--reference-name", "serial", "--candidate-name", "faster"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "U 5 against the U 4 spread:\n{text}");
    assert!(text.lines().any(|l| l.starts_with("| mean drag (N) |") && l.contains("| no |")), "{text}");

    // Broken run directories: a clear one-line error naming the file, non-zero exit.
    let broken = |name: &str, edit: &dyn Fn(&Path)| -> PathBuf {
        let d = tmp.path().join(name);
        common::copy_tree(&one, &d);
        edit(&d);
        d
    };
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let missing = tmp.path().join("no-such-run");
    assert_clear_error(&env, &["profiles", &s(&missing)], "no-such-run: run directory does not exist");
    std::fs::create_dir_all(tmp.path().join("empty")).unwrap();
    assert_clear_error(&env, &["erosion3d", &s(&tmp.path().join("empty"))], "constant/polyMesh");
    let no_times = broken("no-times", &|d| {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.file_name().unwrap().to_str().unwrap().parse::<f64>().is_ok() {
                std::fs::remove_dir_all(p).unwrap();
            }
        }
    });
    assert_clear_error(&env, &["erosion3d", &s(&no_times)], "no time folders");
    let no_erosion = broken("no-erosion", &|d| std::fs::remove_dir_all(d.join("postProcessing/erosion")).unwrap());
    for cmd in ["profiles", "table3", "sweep"] {
        assert_clear_error(&env, &[cmd, &s(&no_erosion)], "postProcessing/erosion: no erosion output");
    }
    let last = |d: &Path| {
        let mut t: Vec<PathBuf> = std::fs::read_dir(d.join("postProcessing/erosion")).unwrap().map(|e| e.unwrap().path()).collect();
        t.sort_by(|a, b| {
            let f = |p: &PathBuf| p.file_name().unwrap().to_str().unwrap().parse::<f64>().unwrap();
            f(a).total_cmp(&f(b))
        });
        t.pop().unwrap()
    };
    let empty_csv = broken("empty-csv", &|d| std::fs::write(last(d).join("bendAngle.csv"), "").unwrap());
    assert_clear_error(&env, &["profiles", &s(&empty_csv)], "bendAngle.csv: empty file");
    let wrong = broken("wrong-columns", &|d| {
        let p = last(d).join("sectors.csv");
        let text = std::fs::read_to_string(&p).unwrap().replacen("Et_max", "Et_maximum", 1);
        std::fs::write(p, text).unwrap();
    });
    assert_clear_error(&env, &["profiles", &s(&wrong)], "sectors.csv: missing column(s) Et_max");
    let header_only = broken("header-only", &|d| {
        std::fs::write(d.join("postProcessing/dem/particles.csv"), "time,id,x,y,z,vx,vy,vz,wx,wy,wz\n").unwrap()
    });
    assert_clear_error(&env, &["poincare", &s(&header_only)], "particles.csv: no data rows");
    let bad_json = broken("bad-summary", &|d| std::fs::write(last(d).join("summary.json"), "{\"time\": ").unwrap());
    assert_clear_error(&env, &["table3", &s(&bad_json)], "summary.json: not valid JSON");
}

/// `erodem_post.oddeven` (docs/validation.md, packedBed's odd-even finding) on fields written
/// here with a known answer: 3 columns × 8 layers, U_z = c + b z + a (-1)^k and p = linear in z,
/// so every inner layer's alternating part is a for U_z (the linear part cancels exactly) and 0
/// for p, and 0 for the face-reconstructed U_z. Printed to 5 decimals (1e-5 m/s), so a = 2e-3
/// must read 0.00200. Without the cell
/// centres it fails naming the file and the command that writes them.
#[test]
fn oddeven_finds_a_known_alternating_component() {
    let Some(python) = venv_python("oddeven_finds_a_known_alternating_component") else { return };
    let case = tempfile::tempdir().unwrap();
    let t = case.path().join("0.19");
    std::fs::create_dir_all(&t).unwrap();
    let (a, c, b) = (2e-3, 5e-3, 0.1);
    let mut centres = Vec::new();
    let (mut u, mut p) = (Vec::new(), Vec::new());
    for k in 0..8 {
        for (x, y) in [(0.001, 0.0), (0.0, 0.001), (-0.001, -0.001)] {
            let z = 0.5e-3 + 1e-3 * k as f64;
            centres.push(format!("({x} {y} {z})"));
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            u.push(format!("(0 0 {})", c + b * z + a * sign));
            p.push(format!("{}", 3.0 - 20.0 * z));
        }
    }
    let field = |class: &str, name: &str, values: &[String]| {
        format!(
            "FoamFile {{ version 2.0; format ascii; class {class}; object {name}; }}\ndimensions [0 0 0 0 0 0 0];\ninternalField nonuniform List<{}>\n{}\n(\n{}\n)\n;\nboundaryField {{ }}\n",
            if class == "volVectorField" { "vector" } else { "scalar" },
            values.len(),
            values.join("\n")
        )
    };
    std::fs::write(t.join("U"), field("volVectorField", "U", &u)).unwrap();
    std::fs::write(t.join("p"), field("volScalarField", "p", &p)).unwrap();
    let run = || {
        Command::new(&python)
            .args(["-m", "erodem_post.oddeven"])
            .arg(case.path())
            .arg("0.19")
            .env("PYTHONPATH", common::repo_root().join("scripts"))
            .output()
            .unwrap()
    };
    let out = run();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("0.19/C: no cell centres") && err.contains("writeCellCentres"), "{err}");
    std::fs::write(t.join("C"), field("volVectorField", "C", &centres)).unwrap();
    let out = run();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}{}", String::from_utf8_lossy(&out.stderr));
    let rows: Vec<Vec<&str>> = text.lines().filter(|l| !l.starts_with('#')).map(|l| l.split_whitespace().collect()).collect();
    assert_eq!(rows.len(), 8, "{text}");
    for row in &rows[1..7] {
        // columns: k z alpha U_z alphaU_z a_mean a_rms a_p
        assert_eq!((row[5], row[6]), ("0.00200", "0.00200"), "layer {}: {text}", row[0]);
        assert!(row[7].parse::<f64>().unwrap().abs() < 1e-12, "p has no alternating part: {text}");
    }
    // a_rec, the face-reconstructed U_z's: (U_{k-1} + 2 U_k + U_{k+1}) / 4 = c + b z in layers
    // 1-6 (the mode cancels, the linear part is kept), so layers 2-5 read 0 to round-off
    // (1e-15 m/s of values of 1e-2); layers 1 and 6 see the end layers' one-sided value.
    for row in &rows[2..6] {
        assert!(row[8].parse::<f64>().unwrap().abs() < 1e-15, "layer {}: a_rec {}: {text}", row[0], row[8]);
    }
}
