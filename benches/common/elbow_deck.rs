//! The real-workload deck of `benches/elbow_workload.rs` (issue 14 §1): the clumps of a steady
//! passage through the coarse elbow at the paper's feed, in the steady water flow of the case,
//! generated once and cached under the target folder.
//!
//! Generation (the route, stated as it is):
//! 1. the steady field: a copy of `foam-case/elbow` run with `./Allrun --no-particles` (blockMesh,
//!    checkMesh, simpleFoam at `velocity`), cached in `erodem-bench/steady-coarse-U<v>-it<n>/`;
//! 2. the case of the deck: that mesh, the latest simpleFoam time as `0/`, the pimple switch
//!    files and the Allrun's own `constant/demProperties` (caseFunctions' `write_switch` and
//!    `write_dem_properties`: Ar, Haider-Levenspiel, `massFlowRate`, injection seed 1);
//! 3. the fill: `CoupledDem` (the real engine) injecting at `mass_flow` into the *frozen*
//!    steady field (U, p, grad p, curl U, DU/Dt = (U·∇)U of the simpleFoam solution; alpha_f the
//!    engine's own from the previous fluid step) for `fill_time` with the coarser DEM step
//!    `fill_dt` (a 1 mm clump's Hertz wall contact lasts about 2e-5 s, so 5e-6 s resolves it
//!    with about 4 steps instead of 20) and the longer fluid step `fill_fluid_dt` (the field
//!    is frozen, so the fluid step only sets how often alpha_f is fed back and the cell
//!    weights of the sources are recomputed, which do not move the clumps; 500 sub-steps per
//!    fluid step, as the real run, keep the engine's per-fluid-step work in the same
//!    proportion): these two are the fill's only approximations; its Verlet skin
//!    `fill_skin` (`neighbourSkin`, which changes only how often the lists are rebuilt, never
//!    the trajectories) grows with the step, so the lists are not rebuilt every few steps;
//! 4. the settle: the state written, the engine rebuilt with the real DEM step 1e-6 s (`timeStep
//!    1e-6`, 500 sub-steps of the 5e-4 s fluid step, as the elbow's Allrun) and restarted from
//!    it (`CoupledEngine::restart`: positions, velocities, orientations, angular velocities,
//!    contact histories, injector), then `settle_time` more at that step, so that every contact
//!    of the deck began and was resolved at the real step; the deck is the restart state
//!    written at its end (`<time>/uniform/erodem/dem.state`) with the last alpha_f
//!    (`alpha.f64`, little-endian f64 per cell) and `deck.json` (the specification, the
//!    history of every fluid step, the steady-passage check, the generation times).
//!
//! The folder's name holds every parameter of [`DeckSpec`], [`GENERATOR_VERSION`] and the
//! restart format (`dem::restart::FORMAT_VERSION`): a second run with the same parameters and
//! format reuses it, another set makes another folder.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use erodem::coupled::{CoupledDem, CoupledEngine, CouplingFields, FluidState};
use erodem::fluid::FluidCase;
use erodem::math::Vec3;

/// Bumped whenever the generation changes in a way its parameters do not show.
pub const GENERATOR_VERSION: u32 = 1;

/// Fluid step of the coarse elbow's Allrun (s), for the fill, the settle and the bench.
pub const FLUID_DT: f64 = 5e-4;

/// The real DEM step (s).
pub const DEM_DT: f64 = 1e-6;

/// Length of the window over which the steady passage is checked, ending at the fill's end (s).
pub const WINDOW: f64 = 0.1;

/// What the deck is.
#[derive(Debug, Clone)]
pub struct DeckSpec {
    /// Particle length / diameter: 1 (a 1 mm sphere) to 4 (the paper's cylinders as clumps).
    pub aspect_ratio: u32,
    /// Particle feed at the inlet (kg/s).
    pub mass_flow: f64,
    /// Inlet velocity of the steady field (m/s).
    pub velocity: f64,
    /// simpleFoam iterations of the steady field.
    pub steady_iterations: u32,
    /// DEM step of the fill (s), a divisor of `fill_fluid_dt`.
    pub fill_dt: f64,
    /// Fluid step of the fill (s), a divisor of 0.02 s (the progress interval).
    pub fill_fluid_dt: f64,
    /// `neighbourSkin` of the fill (m); 0: the default.
    pub fill_skin: f64,
    /// `coupling { multiRate on; }` in the fill.
    pub fill_multi_rate: bool,
    /// Simulated time of the fill (s), a multiple of `fill_fluid_dt`.
    pub fill_time: f64,
    /// Simulated time at the real step after the fill (s), a multiple of [`FLUID_DT`].
    pub settle_time: f64,
}

impl DeckSpec {
    /// The paper's feed, 0.2 kg/s at 4 m/s, with the default fill: a DEM step of 5e-6 s, 500
    /// of them per fluid step of 2.5e-3 s, for 0.5 s (the pipe,
    /// 1.23 m along its axis, holds a clump for about 0.31 s at 4 m/s, longer where it slides
    /// along the bottom of the inlet leg), then 5e-3 s at 1e-6 s.
    /// `ERODEM_BENCH_FILL_DT`, `ERODEM_BENCH_FILL_TIME` and `ERODEM_BENCH_SETTLE_TIME` replace
    /// the last three.
    pub fn paper_feed(aspect_ratio: u32) -> Self {
        let var = |name: &str, default: f64| std::env::var(name).ok().and_then(|s| s.parse().ok()).unwrap_or(default);
        Self {
            aspect_ratio,
            mass_flow: 0.2,
            velocity: 4.0,
            steady_iterations: 250,
            fill_dt: var("ERODEM_BENCH_FILL_DT", 5e-6),
            fill_fluid_dt: var("ERODEM_BENCH_FILL_FLUID_DT", 2.5e-3),
            // 5 times the default 0.1 d, as the step: a clump at 4 m/s crosses half the
            // default skin in 2.5 steps of 5e-6 s, half of this one in 12 (at 1e-6 s, 12 with
            // the default).
            fill_skin: var("ERODEM_BENCH_FILL_SKIN", 5e-4),
            fill_multi_rate: var("ERODEM_BENCH_FILL_MULTIRATE", 0.0) != 0.0,
            fill_time: var("ERODEM_BENCH_FILL_TIME", 0.5),
            settle_time: var("ERODEM_BENCH_SETTLE_TIME", 5e-3),
        }
    }

    /// The cache folder's name: every parameter.
    pub fn key(&self) -> String {
        format!(
            "elbow-coarse-U{}-it{}-ar{}-m{}-fill{:e}in{:e}x{}skin{:e}mr{}-settle{:e}in{:e}x{}-g{GENERATOR_VERSION}-f{}",
            self.velocity,
            self.steady_iterations,
            self.aspect_ratio,
            self.mass_flow,
            self.fill_dt,
            self.fill_fluid_dt,
            self.fill_time,
            self.fill_skin,
            u8::from(self.fill_multi_rate),
            DEM_DT,
            FLUID_DT,
            self.settle_time,
            erodem::dem::restart::FORMAT_VERSION
        )
    }

    fn steady_key(&self) -> String {
        format!("steady-coarse-U{}-it{}", self.velocity, self.steady_iterations)
    }
}

/// The frozen fluid of the deck, flat as over the C ABI (cell-major, interleaved vectors).
pub struct ElbowFlow {
    pub n_cells: usize,
    pub u: Vec<f64>,
    pub p: Vec<f64>,
    pub grad_p: Vec<f64>,
    pub curl_u: Vec<f64>,
    pub dudt: Vec<f64>,
    pub rho: f64,
    pub nu: f64,
}

impl ElbowFlow {
    /// U and p of the start time of `case` (the steady simpleFoam solution), their gradients by
    /// the Rust fluid's own schemes (as `erodem run --fluid rust` hands them to the engine),
    /// curl U and DU/Dt = (U·∇)U (steady: no ∂U/∂t).
    pub fn read(case: &Path) -> Self {
        let fc = FluidCase::read(case).unwrap_or_else(|e| panic!("{}: {e}", case.display()));
        let s = &fc.solver;
        let grad_u = s.grad_u(&s.u, &s.u_bc);
        let flat = |v: &mut dyn Iterator<Item = Vec3>| -> Vec<f64> { v.flat_map(|x| [x.x, x.y, x.z]).collect() };
        let curl = grad_u.iter().map(|g| Vec3::new(g[(1, 2)] - g[(2, 1)], g[(2, 0)] - g[(0, 2)], g[(0, 1)] - g[(1, 0)]));
        let dudt = grad_u.iter().zip(&s.u).map(|(g, u)| g.transpose() * u);
        Self {
            n_cells: s.mesh.n_cells(),
            u: flat(&mut s.u.iter().copied()),
            p: s.p.clone(),
            grad_p: flat(&mut s.grad_p().into_iter()),
            curl_u: flat(&mut curl.into_iter()),
            dudt: flat(&mut dudt.into_iter()),
            rho: s.settings.rho.expect("constant/transportProperties of the elbow has rho"),
            nu: s.settings.nu,
        }
    }

    /// The state of the fluid step that starts at `time`, of length `dt`, with void fraction
    /// `alpha`.
    pub fn state<'a>(&'a self, time: f64, dt: f64, alpha: &'a [f64]) -> FluidState<'a> {
        FluidState {
            time,
            dt,
            n_cells: self.n_cells,
            u: &self.u,
            p: &self.p,
            grad_p: &self.grad_p,
            curl_u: &self.curl_u,
            dudt: &self.dudt,
            alpha,
            rho: self.rho,
            nu: self.nu,
        }
    }
}

/// A generated deck: its case (mesh, steady field, demProperties at the real step) and the
/// time folder of its restart state.
pub struct Deck {
    pub dir: PathBuf,
    pub case: PathBuf,
    pub time_name: String,
    /// The time of the restart state (s).
    pub time: f64,
    /// alpha_f of the deck's last fluid step.
    pub alpha: Vec<f64>,
    /// `deck.json`.
    pub summary: serde_json::Value,
    /// Whether this call generated it (false: read from the cache).
    pub generated: bool,
}

impl Deck {
    /// A case beside the deck's whose demProperties is the deck's with `line` added to its
    /// `coupling` block (mesh and restart state linked, not copied).
    pub fn variant(&self, name: &str, line: &str) -> PathBuf {
        let v = self.dir.join(name);
        let _ = std::fs::remove_dir_all(&v);
        std::fs::create_dir_all(v.join("constant")).unwrap();
        std::os::unix::fs::symlink(self.case.join("constant/polyMesh"), v.join("constant/polyMesh")).unwrap();
        std::os::unix::fs::symlink(self.case.join(&self.time_name), v.join(&self.time_name)).unwrap();
        let props = std::fs::read_to_string(self.case.join("constant/demProperties")).unwrap();
        std::fs::write(v.join("constant/demProperties"), with_coupling_line(&props, line)).unwrap();
        v
    }
}

/// demProperties text `props` with `line` added at the top of its `coupling` block, and any
/// line of the block that sets the same key removed (the Allrun's demProperties sets
/// `multiRate off;`, and the dictionary's last entry of a key is the one read).
fn with_coupling_line(props: &str, line: &str) -> String {
    let at = props.find("coupling\n{\n").expect("demProperties has a `coupling` block") + "coupling\n{\n".len();
    let end = at + props[at..].find("\n}").expect("the `coupling` block ends");
    let key = line.split_whitespace().next().expect("a key");
    let block: String = props[at..end].split_inclusive('\n').filter(|l| l.split_whitespace().next() != Some(key)).collect();
    format!("{}    {line}\n{block}{}", &props[..at], &props[end..])
}

/// `$CARGO_TARGET_DIR/erodem-bench`, or `erodem-bench` in the target folder that holds this
/// executable (`target/release/deps/…`).
pub fn cache_root() -> PathBuf {
    let target = match std::env::var_os("CARGO_TARGET_DIR") {
        Some(t) => PathBuf::from(t),
        None => {
            let exe = std::env::current_exe().expect("the bench's own path");
            exe.ancestors().nth(3).expect("the bench runs from target/<profile>/deps").to_path_buf()
        }
    };
    target.join("erodem-bench")
}

fn sh(dir: &Path, script: &str) {
    let out = Command::new("bash").arg("-c").arg(script).current_dir(dir).env("WM_PROJECT_DIR", "/usr/share/openfoam").output().expect("bash");
    assert!(out.status.success(), "in {}: `{script}` failed:\n{}{}", dir.display(), String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
}

/// The steady simpleFoam case of `spec` (Allrun --no-particles in a copy of the shipped case),
/// generated when missing; the second value is the seconds it took (0 when cached).
fn steady_case(root: &Path, spec: &DeckSpec) -> (PathBuf, f64) {
    let dir = root.join(spec.steady_key());
    let done = dir.join("erodem-bench.done");
    if done.is_file() {
        return (dir, 0.0);
    }
    let t0 = Instant::now();
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(root).unwrap();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    sh(root, &format!("cp -r '{}' '{}'", repo.join("foam-case/elbow").display(), dir.display()));
    eprintln!("elbow deck: ./Allrun --no-particles --velocity {} --steady-iterations {} in {}", spec.velocity, spec.steady_iterations, dir.display());
    sh(&dir, &format!("./Allrun --no-particles --velocity {} --steady-iterations {}", spec.velocity, spec.steady_iterations));
    std::fs::write(&done, "").unwrap();
    (dir, t0.elapsed().as_secs_f64())
}

/// The largest numeric time folder of `dir` other than 0, by name.
fn latest_time(dir: &Path) -> String {
    let mut best: Option<(f64, String)> = None;
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if let Ok(t) = name.parse::<f64>() {
            if t > 0.0 && best.as_ref().is_none_or(|(b, _)| t > *b) {
                best = Some((t, name));
            }
        }
    }
    best.unwrap_or_else(|| panic!("no time folder in {}", dir.display())).1
}

fn steps_of(time: f64, dt: f64, what: &str) -> usize {
    let n = (time / dt).round();
    assert!(n >= 1.0 && (n * dt - time).abs() <= 1e-9 * time, "{what} {time} s is not a whole number of steps of {dt} s");
    n as usize
}

/// One fluid step's counters, for the history in `deck.json`.
fn record(e: &CoupledDem, stage: &str, wall: f64) -> serde_json::Value {
    let s = &e.run().world.stats;
    serde_json::json!({
        "stage": stage, "t": e.time(), "clumps": e.n_particles(), "injected": s.injected,
        "through_bend": s.particles_through_elbow, "left": s.left_through_outlets, "lost": s.lost,
        "deferred": s.injection_deferred, "pp_contacts": s.particle_contacts_now, "pw_contacts": s.wall_contacts_now,
        "wall_s": wall,
    })
}

/// Runs `steps` fluid steps of `dt` of `e` from `t0` in `flow`, feeding back alpha_f; appends to
/// `history`, with a progress line every 0.02 s simulated.
#[allow(clippy::too_many_arguments)]
fn advance(e: &mut CoupledDem, flow: &ElbowFlow, (t0, dt): (f64, f64), steps: usize, alpha: &mut [f64], stage: &str, history: &mut Vec<serde_json::Value>, clock: Instant) {
    let mut out = CouplingFields::new(flow.n_cells);
    let every = steps_of(0.02, dt, "progress interval");
    for k in 0..steps {
        e.step(&flow.state(t0 + k as f64 * dt, dt, alpha), &mut out).unwrap_or_else(|err| panic!("elbow deck, {stage}: {err}"));
        alpha.copy_from_slice(&out.alpha);
        let r = record(e, stage, clock.elapsed().as_secs_f64());
        if (k + 1) % every == 0 || k + 1 == steps {
            eprintln!(
                "elbow deck, {stage}: t = {:.4} s: {} clumps, injected {}, through the bend {}, left {}, lost {}, contacts pp {} pw {}; {:.0} s (load {}); pipeline so far: neighbour {:.0} s of {:.0} s, {} rebuilds",
                r["t"].as_f64().unwrap(), r["clumps"], r["injected"], r["through_bend"], r["left"], r["lost"], r["pp_contacts"], r["pw_contacts"], r["wall_s"].as_f64().unwrap(), super::load_average(),
                e.run().world.stats.seconds.neighbour, e.run().world.stats.seconds.total(), e.run().world.stats.rebuilds
            );
        }
        history.push(r);
    }
}

/// The steady-passage check over the last [`WINDOW`] s of `history` (ending at its last
/// record): clumps injected and through the bend in it, and the count in the pipe at its
/// start, middle and end and its extremes.
pub fn passage(history: &[serde_json::Value]) -> serde_json::Value {
    let last = history.last().expect("a history");
    let t_end = last["t"].as_f64().unwrap();
    let at = |t: f64| history.iter().rev().find(|r| r["t"].as_f64().unwrap() <= t + 1e-9).unwrap_or(&history[0]);
    let start = at(t_end - WINDOW);
    let mid = at(t_end - WINDOW / 2.0);
    let n = |r: &serde_json::Value, k: &str| r[k].as_u64().unwrap();
    let inside: Vec<u64> = history.iter().filter(|r| r["t"].as_f64().unwrap() >= start["t"].as_f64().unwrap()).map(|r| n(r, "clumps")).collect();
    let injected = n(last, "injected") - n(start, "injected");
    let through = n(last, "through_bend") - n(start, "through_bend");
    serde_json::json!({
        "from": start["t"], "to": t_end,
        "injected": injected, "through_bend": through,
        "through_over_injected": through as f64 / injected.max(1) as f64,
        "clumps_start": n(start, "clumps"), "clumps_middle": n(mid, "clumps"), "clumps_end": n(last, "clumps"),
        "clumps_min": inside.iter().min(), "clumps_max": inside.iter().max(),
    })
}

/// The deck of `spec`: read from the cache, or generated (module doc) and cached.
pub fn deck(spec: &DeckSpec) -> Deck {
    let root = cache_root();
    let dir = root.join(spec.key());
    let generated = !dir.join("deck.json").is_file();
    if generated {
        generate(spec, &root, &dir);
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("deck.json")).unwrap()).unwrap();
    let bytes = std::fs::read(dir.join("alpha.f64")).unwrap();
    let alpha = bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect();
    Deck {
        case: dir.join("case"),
        time_name: summary["time_name"].as_str().unwrap().to_string(),
        time: summary["time"].as_f64().unwrap(),
        dir,
        alpha,
        summary,
        generated,
    }
}

fn generate(spec: &DeckSpec, root: &Path, dir: &Path) {
    let clock = Instant::now();
    let load_start = super::load_average();
    let (steady, steady_seconds) = steady_case(root, spec);
    let _ = std::fs::remove_dir_all(dir);
    let case = dir.join("case");
    std::fs::create_dir_all(&case).unwrap();
    let latest = latest_time(&steady);
    sh(
        dir,
        &format!(
            "cp -r '{s}/constant' '{s}/system' '{s}/caseFunctions' case/ && cp -r '{s}/{latest}' case/0 && rm -rf case/0/uniform",
            s = steady.display()
        ),
    );
    let fill_sub = steps_of(spec.fill_fluid_dt, spec.fill_dt, "the fill's fluid step");
    let end = spec.fill_time + spec.settle_time;
    let props = |dt: f64, sub: usize| {
        sh(
            &case,
            &format!(
                ". ./caseFunctions && write_switch pimple {end} {FLUID_DT} {end} && write_dem_properties {} HaiderLevenspiel {} {dt:e} {sub} {end} group > constant/demProperties",
                spec.aspect_ratio, spec.mass_flow
            ),
        )
    };
    props(spec.fill_dt, fill_sub);
    let path = case.join("constant/demProperties");
    let mut text = std::fs::read_to_string(&path).unwrap();
    if spec.fill_skin > 0.0 {
        text.push_str(&format!("neighbourSkin {:e};\n", spec.fill_skin));
    }
    if spec.fill_multi_rate {
        text = with_coupling_line(&text, "multiRate       on;");
    }
    std::fs::write(&path, text).unwrap();
    let flow = ElbowFlow::read(&case);
    let mut alpha = vec![1.0; flow.n_cells];
    let mut history = Vec::new();
    eprintln!("elbow deck {}: fill, {} s at a DEM step of {:e} s ({fill_sub} sub-steps of the fluid step {:e} s)", spec.key(), spec.fill_time, spec.fill_dt, spec.fill_fluid_dt);
    let fill_start = clock.elapsed().as_secs_f64();
    let mut e = CoupledDem::new(&case, flow.n_cells).unwrap_or_else(|err| panic!("{err}"));
    let fill_steps = steps_of(spec.fill_time, spec.fill_fluid_dt, "fill_time");
    advance(&mut e, &flow, (0.0, spec.fill_fluid_dt), fill_steps, &mut alpha, "fill", &mut history, clock);
    let fill_name = erodem::fluid::time_name(spec.fill_time, 8);
    e.write(&fill_name).unwrap_or_else(|err| panic!("{err}"));
    drop(e);
    let fill_seconds = clock.elapsed().as_secs_f64() - fill_start;

    props(DEM_DT, steps_of(FLUID_DT, DEM_DT, "the fluid step"));
    let mut e = CoupledDem::new(&case, flow.n_cells).unwrap_or_else(|err| panic!("{err}"));
    e.restart(&fill_name).unwrap_or_else(|err| panic!("{err}"));
    eprintln!("elbow deck: settle, {} s at the real DEM step {DEM_DT:e} s", spec.settle_time);
    let settle_start = clock.elapsed().as_secs_f64();
    advance(&mut e, &flow, (spec.fill_time, FLUID_DT), steps_of(spec.settle_time, FLUID_DT, "settle_time"), &mut alpha, "settle", &mut history, clock);
    let time_name = erodem::fluid::time_name(end, 8);
    e.write(&time_name).unwrap_or_else(|err| panic!("{err}"));
    let settle_seconds = clock.elapsed().as_secs_f64() - settle_start;
    let check = passage(&history);
    let bytes: Vec<u8> = alpha.iter().flat_map(|a| a.to_le_bytes()).collect();
    std::fs::write(dir.join("alpha.f64"), bytes).unwrap();
    let settle: Vec<&serde_json::Value> = history.iter().filter(|r| r["stage"] == "settle").collect();
    let mean = |k: &str| settle.iter().map(|r| r[k].as_f64().unwrap()).sum::<f64>() / settle.len() as f64;
    let summary = serde_json::json!({
        "key": spec.key(),
        "aspect_ratio": spec.aspect_ratio, "mass_flow": spec.mass_flow, "velocity": spec.velocity,
        "steady_iterations": spec.steady_iterations, "fill_dt": spec.fill_dt, "fill_fluid_dt": spec.fill_fluid_dt, "fill_skin": spec.fill_skin, "fill_multi_rate": spec.fill_multi_rate, "fill_time": spec.fill_time,
        "settle_dt": DEM_DT, "settle_time": spec.settle_time, "fluid_dt": FLUID_DT,
        "time": end, "time_name": time_name,
        "passage": check,
        "settle_mean_pp_contacts": mean("pp_contacts"), "settle_mean_pw_contacts": mean("pw_contacts"),
        "end": history.last(),
        "seconds": { "steady": steady_seconds, "fill": fill_seconds, "settle": settle_seconds, "total": clock.elapsed().as_secs_f64() },
        "load_average": { "start": load_start, "end": super::load_average() },
        "threads": rayon::current_num_threads(),
        "history": history,
    });
    std::fs::write(dir.join("deck.json"), serde_json::to_string_pretty(&summary).unwrap()).unwrap();
}
