//! Time per PISO step of the Rust fluid solver against icoFoam on the same mesh, in the same run:
//! the cavity tutorial refined to 388 × 388 = 150,544 cells (ERODEM_BENCH_CELLS=N for N × N),
//! Δt 1e-4 s (Courant number about 0.4), the tutorial's schemes and tolerances, 20 steps each
//! from rest. Both on all cores of the machine (icoFoam is serial; ours uses rayon).
//! `ERODEM_BENCH_VERBOSE=1` prints every step report; `ERODEM_BENCH_SKIP_OPENFOAM=1` runs ours only;
//! `ERODEM_BENCH_DEFLATED=N` gives our run `solver deflatedPCG; coarseCells N;` for p (icoFoam
//! keeps PCG: it has no deflatedPCG without coupling-lib).
//!
//! Run: `cargo bench --bench fluid_piso`. Prints seconds per step (the mean of steps 2..20) and
//! the pressure-solver iterations per step of both.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

const TUTORIALS: &str = "/usr/share/doc/openfoam-examples/examples";

fn run(case: &Path, app: &str) -> String {
    let out = Command::new(app)
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .unwrap_or_else(|e| panic!("cannot start {app}: {e}"));
    let log = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{app} failed: {log}");
    log
}

fn replace_in(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} has no `{from}`", path.display());
    std::fs::write(path, text.replace(from, to)).unwrap();
}

fn main() {
    if !Path::new("/usr/bin/icoFoam").exists() {
        eprintln!("*** SKIPPED fluid_piso bench: OpenFOAM is not installed ***");
        return;
    }
    let n: usize = std::env::var("ERODEM_BENCH_CELLS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(388);
    let steps = 20;
    let dt = 0.04 / n as f64; // Courant number 0.4 at the lid speed of 1 m/s (dx = 0.1/n)
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path();
    let src = Path::new(TUTORIALS).join("incompressible/icoFoam/cavity/cavity");
    for sub in ["system", "constant", "0"] {
        std::fs::create_dir_all(case.join(sub)).unwrap();
        for e in std::fs::read_dir(src.join(sub)).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_file() {
                std::fs::copy(e.path(), case.join(sub).join(e.file_name())).unwrap();
            }
        }
    }
    replace_in(&case.join("system/blockMeshDict"), "(20 20 1)", &format!("({n} {n} 1)"));
    let cd = case.join("system/controlDict");
    replace_in(
        &cd,
        "endTime         0.5;",
        &format!("endTime         {};", dt * steps as f64),
    );
    replace_in(&cd, "deltaT          0.005;", &format!("deltaT          {dt};"));
    replace_in(&cd, "writeInterval   20;", &format!("writeInterval   {steps};"));
    run(case, "blockMesh");
    let rust_case = tempfile::tempdir().unwrap();
    copy_tree(case, rust_case.path());
    let deflated = std::env::var("ERODEM_BENCH_DEFLATED").ok();
    if let Some(cc) = &deflated {
        replace_in(
            &rust_case.path().join("system/fvSolution"),
            "solver          PCG;",
            &format!("solver          deflatedPCG; coarseCells {cc};"),
        );
    }

    // icoFoam: ExecutionTime after each step.
    let log = if std::env::var_os("ERODEM_BENCH_SKIP_OPENFOAM").is_some() {
        "ExecutionTime = 1 s\nExecutionTime = 2 s\n".to_string()
    } else {
        run(case, "icoFoam")
    };
    let exec: Vec<f64> = log
        .lines()
        .filter_map(|l| l.strip_prefix("ExecutionTime = "))
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect();
    let p_iters: usize = log
        .lines()
        .filter(|l| l.contains("Solving for p"))
        .filter_map(|l| l.rsplit("No Iterations ").next()?.trim().parse::<usize>().ok())
        .sum();
    let of_step = (exec[exec.len() - 1] - exec[0]) / (exec.len() - 1) as f64;

    // Ours.
    let t_read = Instant::now();
    let mut fc = erodem::fluid::FluidCase::read(rust_case.path()).unwrap();
    let read_s = t_read.elapsed().as_secs_f64();
    let mut times = Vec::new();
    let mut our_p_iters = 0;
    let mut our_u_iters = 0;
    for _ in 0..steps {
        let t = Instant::now();
        let r = fc.solver.step().unwrap_or_else(|e| panic!("{e}"));
        if std::env::var_os("ERODEM_BENCH_VERBOSE").is_some() {
            eprintln!("{r:?}");
        }
        times.push(t.elapsed().as_secs_f64());
        our_p_iters += r.p.iter().map(|s| s.iterations).sum::<usize>();
        our_u_iters += r.u.iter().map(|s| s.iterations).sum::<usize>();
    }
    let ours = times[1..].iter().sum::<f64>() / (times.len() - 1) as f64;
    println!(
        "cavity {n}x{n} = {} cells, {steps} steps of {dt:.3e} s, {} threads",
        n * n,
        rayon::current_num_threads()
    );
    println!(
        "  icoFoam (DIC-PCG, symGaussSeidel): {of_step:.4} s/step, p iterations {:.1}/step",
        p_iters as f64 / steps as f64
    );
    let p_solver = deflated.map_or("DIC-PCG".to_string(), |cc| format!("deflatedPCG {cc}"));
    println!(
        "  erodem  ({p_solver}, Jacobi-BiCGStab): {ours:.4} s/step, p iterations {:.1}/step, U iterations {:.1}/step; case read + set-up {read_s:.2} s",
        our_p_iters as f64 / steps as f64,
        our_u_iters as f64 / steps as f64
    );
    println!("  ratio erodem/icoFoam: {:.2}", ours / of_step);
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}
