//! `erodem dem CASE [--end-time T] [--start-time latestTime|T] [--threads N]`: a DEM-only run
//! (no fluid, or the uniform fluid of demProperties) of the case's particles against its wall
//! patches. The DEM state is written at every output time after 0 into
//! `CASE/<time>/uniform/erodem/` (`dem::restart`), and `--start-time` resumes from it.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::CliError;
use crate::dem::build::{build_world, DemRun};
use crate::dem::output::DemOutput;
use crate::dem::DemConfig;

/// Arguments of `erodem dem`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// OpenFOAM case folder: constant/polyMesh and constant/demProperties.
    pub case: PathBuf,
    /// End time (s); overrides `endTime` of demProperties.
    #[arg(long, allow_hyphen_values = true)]
    pub end_time: Option<f64>,
    /// Resume from the DEM state saved at this output time (`latestTime`, or a time in s) in
    /// `CASE/<time>/uniform/erodem/`; default: start at 0 from demProperties.
    #[arg(long, allow_hyphen_values = true)]
    pub start_time: Option<String>,
    /// Worker threads (default: rayon's, one per core).
    #[arg(long, allow_hyphen_values = true)]
    pub threads: Option<usize>,
}

/// Reads the case, runs to the end time and writes `postProcessing/dem/`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let err = |e: crate::dem::DemError| CliError::new(e.to_string());
    let mut config = DemConfig::read(&args.case).map_err(err)?;
    if let Some(t) = args.end_time {
        if !(t.is_finite() && t > 0.0) {
            return Err(CliError::new(format!("--end-time must be a time > 0 s, got {t}")));
        }
        config.end_time = t;
    }
    if !config.end_time.is_finite() {
        return Err(CliError::new(format!("{}: no `endTime`; give one or pass --end-time", args.case.join("constant/demProperties").display())));
    }
    if config.time_step <= 0.0 {
        return Err(CliError::new(format!("{}: no `timeStep`; `erodem dem` needs one (coupling.subSteps is read only by the coupled solver)", args.case.join("constant/demProperties").display())));
    }
    if let crate::dem::FluidSpec::OpenFoam { .. } = config.fluid {
        return Err(CliError::new(format!("{}: `fluid {{ type openfoam; }}` (the default with `engine dem;`) needs the coupled solver demPimpleFoam; for `erodem dem` use `type none` or `type uniform`", args.case.join("constant/demProperties").display())));
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(CliError::new("--threads must be at least 1"));
        }
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|e| CliError::new(format!("cannot start the worker threads: {e}")))?;
    pool.install(|| {
        let mut run = build_world(&args.case, &config).map_err(err)?;
        let mut out = match &args.start_time {
            None => DemOutput::create(&args.case).map_err(err)?,
            Some(start) => {
                let dir = restart_dir(&args.case, start)?;
                crate::dem::read_state(&mut run, &dir).map_err(err)?;
                if run.world.time >= run.config.end_time * (1.0 - 1e-12) {
                    return Err(CliError::new(format!(
                        "the state in {} is at t = {} s, not before the end time {} s: give a later --end-time",
                        dir.display(),
                        run.world.time,
                        run.config.end_time
                    )));
                }
                eprintln!("erodem dem: resuming from {} (t = {} s, {} particles)", dir.display(), run.world.time, run.world.bodies.len());
                DemOutput::resume(&args.case, run.world.time).map_err(err)?
            }
        };
        run_loop(&mut run, &mut out, &args.case, args.start_time.is_some()).map_err(err)
    })
}

/// `CASE/<time>/uniform/erodem/` of `--start-time` (`latestTime` or a time in s): the latest,
/// or the one at that time, among the time folders that hold a DEM state.
fn restart_dir(case: &std::path::Path, start: &str) -> Result<PathBuf, CliError> {
    let dirs = crate::foam::time_dirs(case).map_err(|e| CliError::new(e.to_string()))?;
    let saved: Vec<_> = dirs.into_iter().filter(|d| state_dir(&d.path).join(crate::dem::restart::STATE_FILE).is_file()).collect();
    let names = || saved.iter().map(|d| d.name.as_str()).collect::<Vec<_>>().join(", ");
    let found = if start == "latestTime" {
        saved.last()
    } else {
        let t: f64 = start.parse().map_err(|_| CliError::new(format!("--start-time must be `latestTime` or a time in s, got `{start}`")))?;
        saved.iter().find(|d| (d.time - t).abs() <= 1e-9 * t.abs().max(d.time.abs()))
    };
    match found {
        Some(d) => Ok(state_dir(&d.path)),
        None if saved.is_empty() => Err(CliError::new(format!(
            "--start-time {start}: no DEM state in {} (none of its time folders has uniform/erodem/{}); run `erodem dem` first",
            case.display(),
            crate::dem::restart::STATE_FILE
        ))),
        None => Err(CliError::new(format!("--start-time {start}: no DEM state at that time in {}; saved times: {}", case.display(), names()))),
    }
}

/// The restart folder inside a time folder.
fn state_dir(time_dir: &std::path::Path) -> PathBuf {
    time_dir.join("uniform").join("erodem")
}

/// The folder name of the output time `time` (s): the summed steps carry round-off
/// (0.00030000000000000003), so it is named at 10 digits.
fn time_name(time: f64) -> String {
    let t: f64 = format!("{time:.9e}").parse().unwrap_or(time);
    crate::foam::format_scalar(t)
}

fn write_all(run: &mut DemRun, out: &mut DemOutput, case: &std::path::Path) -> Result<(), crate::dem::DemError> {
    out.write(&run.world)?;
    write_erosion(run, case)?;
    if run.world.time > 0.0 {
        crate::dem::write_state(run, &state_dir(&case.join(time_name(run.world.time))))?;
    }
    Ok(())
}

/// The erosion output of one output time after the start (`dem::output::write_erosion`).
fn write_erosion(run: &mut DemRun, case: &std::path::Path) -> Result<(), crate::dem::DemError> {
    let time = run.world.time;
    if time <= 0.0 {
        return Ok(());
    }
    crate::dem::output::write_erosion(run, case, &time_name(time), time, "erodem dem")
}

/// Steps to the end time, writing at every output time; `resumed`: the run continues a saved
/// state (whose output time is written already).
fn run_loop(run: &mut DemRun, out: &mut DemOutput, case: &std::path::Path, resumed: bool) -> Result<(), crate::dem::DemError> {
    let dt = run.params.dt;
    let end = run.config.end_time;
    let interval = run.config.output_interval;
    let steps = (end / dt).round() as u64;
    let per_output = ((interval / dt).round() as u64).max(1);
    // Steps already taken (a resumed run): the step count of its time.
    let first = if resumed { (run.world.time / dt).round() as u64 } else { 0 };
    if !resumed {
        write_all(run, out, case)?;
    }
    let terminal = std::io::stderr().is_terminal();
    let bar = if terminal {
        let b = indicatif::ProgressBar::new(steps);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} t = {msg} [{elapsed_precise} < {eta_precise}]")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let started = Instant::now();
    let mut last_line = Instant::now();
    let line = |run: &DemRun, k: u64| {
        let wall = started.elapsed().as_secs_f64().max(1e-9);
        format!(
            "{:.6e} s of {:.6e} s, {} particles, {:.3e} body-steps/s",
            run.world.time,
            end,
            run.world.bodies.len(),
            ((k - first) as f64) * run.world.bodies.len().max(1) as f64 / wall
        )
    };
    for k in first + 1..=steps {
        run.step()?;
        for m in run.world.messages.drain(..) {
            match &bar {
                Some(b) => b.println(format!("erodem: {m}")),
                None => eprintln!("erodem: {m}"),
            }
        }
        if k % per_output == 0 || k == steps {
            write_all(run, out, case)?;
        }
        if let Some(b) = &bar {
            if k % 100 == 0 || k == steps {
                b.set_position(k);
                b.set_message(line(run, k));
            }
        } else if last_line.elapsed() > Duration::from_secs(5) || k == steps {
            eprintln!("erodem dem: {}", line(run, k));
            last_line = Instant::now();
        }
    }
    if let Some(b) = bar {
        b.finish();
    }
    Ok(())
}
