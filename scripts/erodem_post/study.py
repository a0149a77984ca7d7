"""scripts/study: the paper's parameter study. Sweeps inlet velocity, aspect ratio and drag law,
one copy of the elbow case per run driven by its Allrun (or `--runner CMD`), resumable; then
one summary.csv, the across-run figures and report.md with the paper's findings checked on the
data (docs/postprocessing.md)."""
import argparse
import csv
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time

from .common import PostError, main_guard
from . import projection
from .records import COLUMNS, record

PROG = "study"
MARKER = ".study-done"
PAPER_ST_CRITICAL = 113.7       # paper §3.2, Fig. 12
PAPER_N = {1: 17.6, 2: 20.3, 3: 20.5, 4: 21.5}  # E_t,max = n E_n,max, paper §4 (3)


def floats(text):
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def names(text):
    return [x.strip() for x in text.split(",") if x.strip()]


def g(x):
    return format(x, "g")


def run_name(p):
    name = f"U{g(p['velocity'])}_Ar{g(p['aspect_ratio'])}_{p['drag']}_{p['mesh']}_T{g(p['end_time'])}"
    if p.get("mass_flow") is not None:
        name += f"_M{g(p['mass_flow'])}"
    if p.get("seed") is not None:
        name += f"_s{p['seed']}"
    return name


def plan(a):
    """The runs: one at a time around the base point (`oat`, the paper's design) or every
    combination (`full`)."""
    base = {"velocity": a.base_velocity, "aspect_ratio": a.base_aspect_ratio, "drag": a.base_drag}
    combos = []
    if a.design == "full":
        combos = [{"velocity": u, "aspect_ratio": ar, "drag": d}
                  for d in a.drags for ar in a.aspect_ratios for u in a.velocities]
    else:
        combos += [dict(base, velocity=u) for u in a.velocities]
        combos += [dict(base, aspect_ratio=ar) for ar in a.aspect_ratios]
        combos += [dict(base, drag=d) for d in a.drags]
    runs, seen = [], set()
    for c in combos:
        for seed in (a.seeds or [None]):
            c = dict(c, mesh=a.mesh, end_time=a.end_time)
            if a.mass_flow is not None:
                c["mass_flow"] = a.mass_flow
            if seed is not None:
                c["seed"] = seed
            name = run_name(c)
            if name not in seen:
                seen.add(name)
                runs.append((name, c))
    return runs


def runner_argv(a, p):
    base = shlex.split(a.runner)
    if base and os.path.exists(base[0]) and os.sep in base[0]:
        base[0] = os.path.abspath(base[0])
    argv = base + ["--velocity", g(p["velocity"]), "--aspect-ratio", g(p["aspect_ratio"]), "--drag", p["drag"],
                   "--end-time", g(p["end_time"]), "--mesh", p["mesh"]]
    if p.get("mass_flow") is not None:
        argv += ["--mass-flow", g(p["mass_flow"])]
    if p.get("seed") is not None:
        argv += ["--seed", str(p["seed"])]
    return argv


def seeds(text):
    try:
        v = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated non-negative integers, got {text!r}") from None
    if any(x < 0 for x in v):
        raise argparse.ArgumentTypeError(f"seeds are non-negative, got {text!r}")
    return v


def finished_seconds(run_dir):
    """Wall seconds of a finished run from its `.study-done`, or None."""
    try:
        with open(os.path.join(run_dir, MARKER)) as f:
            return float(json.load(f).get("seconds"))
    except (OSError, ValueError, TypeError, json.JSONDecodeError):
        return None


def project(a, states, rundir):
    """Say the projected wall time of the runs still to do (projection.py's model), rescaled
    by the study's finished runs when it has any. Only for the elbow's Allrun: another
    runner's cost is not the coupled run's."""
    if a.runner != "./Allrun":
        say(f"projected time: none (the runner is {a.runner!r}, not the elbow's coupled Allrun)")
        return
    todo, done = [], []
    for name, p, s in states:
        m = p.get("mass_flow", projection.ALLRUN_MASS_FLOW)
        t, parts = projection.run_seconds(m, p["aspect_ratio"], p["velocity"], p["end_time"], p["mesh"])
        (done if s == "done" else todo).append((name, t, parts, finished_seconds(os.path.join(rundir, name))))
    k = projection.calibration([(meas, t) for _n, t, _p, meas in done])
    scale = k if k else 1.0
    short = sorted({p["velocity"] for _n, p, _s in states if p["end_time"] < projection.steady_end_time(p["velocity"])})
    if short:
        say(f"note: --end-time {g(a.end_time)} s is shorter than a steady passage through the bend at U = "
            f"{', '.join(g(u) for u in short)} m/s (about {g(round(projection.steady_end_time(short[0]), 2))} s at "
            f"{g(short[0])} m/s; docs/postprocessing.md, \"Projected time\")")
    for name, t, parts, _m in todo:
        say(f"projected {name}: {projection.hours(t * scale)} (setup {parts['setup']:.0f} s, fluid "
            f"{parts['fluid']:.0f} s, particles {parts['particles']:.0f} s on one thread, "
            f"{parts['clumps_at_end']:.0f} clumps in the pipe at the end"
            + (f", times {k:.2f} from the finished runs" if k else "") + ")")
    total = sum(t for _n, t, _p, _m in todo) * scale
    basis = (f"rescaled by {k:.2f}, the measured over the projected time of {len(done)} finished run(s)" if k else
             "the measured inputs of erodem_post/projection.py, one particle thread, no finished run to rescale it")
    say(f"projected time of the {len(todo)} run(s) to do: {projection.hours(total)} ({basis}; docs/postprocessing.md, "
        f"\"Projected time\")")


def state(run_dir, params):
    m = os.path.join(run_dir, MARKER)
    if os.path.isfile(m):
        try:
            with open(m) as f:
                if json.load(f).get("params") == params:
                    return "done"
        except (OSError, json.JSONDecodeError):
            pass
        return "redo"
    return "redo" if os.path.exists(run_dir) else "new"


def say(msg):
    print(f"[study] {msg}", flush=True)


def execute(a, k, n, name, params, run_dir):
    if os.path.exists(run_dir):
        shutil.rmtree(run_dir)
    shutil.copytree(a.case, run_dir, ignore=shutil.ignore_patterns("postProcessing*", "log.*", "processor*",
                                                                   MARKER))
    # The copy starts from the case as committed: its Allclean removes what an earlier run in
    # the case left there (mesh, time folders, switch files; docs/elbow-case.md).
    if os.access(os.path.join(run_dir, "Allclean"), os.X_OK):
        r = subprocess.run(["./Allclean"], cwd=run_dir, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            raise PostError(f"{run_dir}/Allclean failed: {r.stderr.strip()}")
    with open(os.path.join(run_dir, "erodem-study.json"), "w") as f:
        json.dump(dict(params, runner=a.runner), f, indent=1)
    argv = runner_argv(a, params)
    log = os.path.join(run_dir, "log.study")
    say(f"{k}/{n} {name}: running {' '.join(shlex.quote(x) for x in argv)} (log {log})")
    t0 = time.time()
    with open(log, "w") as out:
        try:
            # A copied case's Allrun finds coupling-lib through ERODEM_ROOT (docs/elbow-case.md).
            env = dict(os.environ)
            env.setdefault("ERODEM_ROOT", os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
            proc = subprocess.Popen(argv, cwd=run_dir, stdout=out, stderr=subprocess.STDOUT, start_new_session=True, env=env)
        except OSError as e:
            raise PostError(f"cannot start the runner {argv[0]}: {e}") from None
        try:
            last = t0
            while proc.poll() is None:
                time.sleep(0.5)
                if time.time() - last >= a.progress_interval:
                    last = time.time()
                    say(f"{k}/{n} {name}: still running, {time.time() - t0:.0f} s; {_last_line(log)}")
        except KeyboardInterrupt:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait()
            say(f"{k}/{n} {name}: interrupted; it will be redone on the next start")
            raise
    dt = time.time() - t0
    if proc.returncode != 0:
        say(f"{k}/{n} {name}: FAILED (exit {proc.returncode}) after {dt:.0f} s; {_last_line(log)} (see {log})")
        return None
    try:
        rec = record(run_dir)
    except PostError as e:
        say(f"{k}/{n} {name}: FAILED: the runner exited 0 but {e}")
        return None
    with open(os.path.join(run_dir, MARKER), "w") as f:
        json.dump({"params": params, "seconds": round(dt, 1), "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                                          time.gmtime())}, f)
    say(f"{k}/{n} {name}: done in {dt:.0f} s, max erosion rate {rec['bend_max_erosion_rate']:.3e} kg m-2 s-1")
    return rec


def _last_line(log):
    try:
        with open(log, errors="replace") as f:
            lines = [x.strip() for x in f.read().replace("\r", "\n").splitlines() if x.strip()]
        return f"last log line: {lines[-1][:120]}" if lines else "no log output yet"
    except OSError:
        return "no log"


# ---- findings -----------------------------------------------------------------------------

def finding_stokes(recs):
    rs = [r for r in recs if r["stokes"] is not None and r["max_region"] in ("inner", "outer")]
    title = (f"The maximum erosion moves from the outer to the inner wall above a critical Stokes number "
             f"(paper: St_c = {PAPER_ST_CRITICAL})")
    if len(rs) < 2:
        return title, "not enough runs", f"{len(rs)} run(s) with erosion and a Stokes number; need 2 or more"
    outer = sorted(r["stokes"] for r in rs if r["max_region"] == "outer")
    inner = sorted(r["stokes"] for r in rs if r["max_region"] == "inner")
    if not outer or not inner:
        side = "outer" if outer else "inner"
        sts = outer or inner
        return title, "not enough runs", (f"all {len(rs)} runs have the maximum on the {side} wall "
                                          f"(St {sts[0]:.3g}-{sts[-1]:.3g}): the transition is outside the range")
    if outer[-1] < inner[0]:
        text = (f"outer wall for St <= {outer[-1]:.3g} ({len(outer)} runs), inner wall for "
                f"St >= {inner[0]:.3g} ({len(inner)} runs): St_c in ({outer[-1]:.3g}, {inner[0]:.3g})")
        lo = max((r["stokes_length"] for r in rs if r["max_region"] == "outer" and r.get("stokes_length")), default=None)
        hi = min((r["stokes_length"] for r in rs if r["max_region"] == "inner" and r.get("stokes_length")), default=None)
        if lo is not None and hi is not None:
            text += (f"; with d the particle's length (St_L, the reading that puts the paper's {PAPER_ST_CRITICAL} "
                     f"at its 6 m/s) St_L,c in ({lo:.3g}, {hi:.3g})")
        return title, "holds", text
    return title, "does not hold", (f"outer-wall maxima up to St {outer[-1]:.3g} and inner-wall maxima from "
                                    f"St {inner[0]:.3g} overlap")


def finding_aspect(recs):
    title = "The maximum erosion rate falls as the aspect ratio grows (same velocity and drag law; paper Fig. 14)"
    groups = {}
    for r in recs:
        if r["aspect_ratio"] is not None and r["bend_max_erosion_rate"] is not None:
            groups.setdefault((r["velocity_m_s"], r["drag"], r["mesh"]), {})[r["aspect_ratio"]] = r["bend_max_erosion_rate"]
    series = {k: sorted(v.items()) for k, v in groups.items() if len(v) >= 2}
    if not series:
        return title, "not enough runs", "no velocity/drag pair with two or more aspect ratios"
    bad, parts = [], []
    for (u, d, m), pts in series.items():
        parts.append(f"U={g(u)} {d}: " + ", ".join(f"Ar {g(ar)} {v:.3g}" for ar, v in pts))
        bad += [f"U={g(u)} {d} Ar {g(a0)}->{g(a1)}" for (a0, v0), (a1, v1) in zip(pts, pts[1:]) if not v1 < v0]
    if bad:
        return title, "does not hold", "rises or stays at " + "; ".join(bad) + " (" + "; ".join(parts) + ")"
    return title, "holds", "; ".join(parts)


def finding_energy(recs):
    title = ("E_t,max = n E_n,max with n > 1 for every Ar, n growing with Ar "
             "(paper: n = 17.6, 20.3, 20.5, 21.5 for Ar 1-4)")
    per = {}
    for r in recs:
        if r["Et_over_En"] is not None and r["aspect_ratio"] is not None:
            per.setdefault(r["aspect_ratio"], []).append(r["Et_over_En"])
    if not per:
        return title, "not enough runs", "no run with E_n > 0", {}
    n = {ar: sum(v) / len(v) for ar, v in sorted(per.items())}
    text = ", ".join(f"Ar {g(ar)}: n = {v:.3g} ({len(per[ar])} run(s); paper {PAPER_N.get(int(ar), '-') if ar == int(ar) else '-'})"
                     for ar, v in n.items())
    if any(v <= 1 for v in n.values()):
        return title, "does not hold", "E_t,max <= E_n,max at " + text, n
    if len(n) < 2:
        return title, "not enough runs", f"only one aspect ratio: {text}", n
    vals = list(n.values())
    if all(b >= a for a, b in zip(vals, vals[1:])):
        return title, "holds", text, n
    return title, "does not hold", "n does not grow with Ar: " + text, n


# ---- outputs ------------------------------------------------------------------------------

def write_csv(recs, path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in recs:
            w.writerow(["" if r[c] is None else r[c] for c in COLUMNS])
    say(f"wrote {path}")


def figures(a, recs, out):
    from . import cli
    parser = cli.build_parser()
    made = []
    fig = os.path.join(out, "figures")
    paths = [r["_path"] for r in recs]

    def call(argv, produced):
        try:
            cli.dispatch(parser.parse_args(argv))
            made.extend(produced)
        except PostError as e:
            say(f"figure skipped: {e}")

    call(["sweep", *paths, "--out", fig],
         ["fig9_velocity.png", "fig14_aspect_ratio.png", "fig12_lambda_stokes.png"])
    base = [r for r in recs if r["aspect_ratio"] == a.base_aspect_ratio and r["drag"] == a.base_drag]
    by_u = sorted(base, key=lambda r: r["velocity_m_s"] or 0)
    if by_u:
        call(["profiles", *[r["_path"] for r in by_u], "--out", os.path.join(fig, "velocity")],
             ["velocity/fig10_bend_regions.png", "velocity/fig15_bend_energies.png", "velocity/fig17_sectors.png"])
    by_ar = sorted((r for r in recs if r["velocity_m_s"] == a.base_velocity and r["drag"] == a.base_drag),
                   key=lambda r: r["aspect_ratio"] or 0)
    if by_ar:
        call(["profiles", *[r["_path"] for r in by_ar], "--out", os.path.join(fig, "aspect_ratio")],
             ["aspect_ratio/fig10_bend_regions.png", "aspect_ratio/fig15_bend_energies.png",
              "aspect_ratio/fig17_sectors.png"])
        call(["table3", *[r["_path"] for r in by_ar], "--out", fig], ["table3.png"])
    centre = [r for r in by_ar if r["aspect_ratio"] == a.base_aspect_ratio] or recs[:1]
    if centre and not a.no_3d:
        call(["erosion3d", centre[0]["_path"], "--out", fig], ["fig11_erosion3d.png"])
        call(["poincare", centre[0]["_path"], "--out", fig], ["fig7_poincare_theta45.png"])
    return made


def write_report(a, recs, failed, out, made):
    findings = [finding_stokes(recs), finding_aspect(recs), finding_energy(recs)[:3]]
    lines = ["# erodem study", "",
             f"Case `{a.case}`, runner `{a.runner}`, mesh {a.mesh}, end time {g(a.end_time)} s, design {a.design} "
             f"(base U = {g(a.base_velocity)} m/s, Ar = {g(a.base_aspect_ratio)}, drag {a.base_drag}). "
             f"{len(recs)} run(s) finished" + (f", {len(failed)} failed: {', '.join(failed)}" if failed else "") + ".",
             "", "## Findings of the paper, checked on these runs", ""]
    for title, verdict, detail in findings:
        lines.append(f"- **{verdict}**: {title}. {detail}.")
    lines += ["", "## Runs (all columns in summary.csv)", "",
              "| run | U (m/s) | Ar | drag | St | max erosion rate (kg m⁻² s⁻¹) | at θ (°) | wall | λ | E_t/E_n | through | p-p | p-w |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]

    def f(v, spec):
        return "-" if v is None else format(v, spec)
    for r in recs:
        lines.append(f"| {r['run']} | {f(r['velocity_m_s'], 'g')} | {f(r['aspect_ratio'], 'g')} | {r['drag']} | "
                     f"{f(r['stokes'], '.3g')} | {f(r['bend_max_erosion_rate'], '.3e')} | {f(r['theta_at_max_deg'], '.1f')} | "
                     f"{r['max_region']} | {f(r['lambda'], '.3f')} | {f(r['Et_over_En'], '.3g')} | "
                     f"{f(r['particles_through_elbow'], 'd')} | {f(r['particle_particle_collisions'], 'd')} | "
                     f"{f(r['particle_wall_collisions'], 'd')} |")
    if made:
        lines += ["", "## Figures", ""] + [f"![{m}](figures/{m})" for m in made]
    table3 = os.path.join(out, "figures", "table3.md")
    if os.path.isfile(table3):
        with open(table3) as t:
            lines += ["", "## Table 3 (aspect-ratio series)", "", t.read()]
    path = os.path.join(out, "report.md")
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    say(f"wrote {path}")
    for title, verdict, detail in findings:
        say(f"finding: {verdict.upper()}: {title}: {detail}")


def run(a):
    if not os.path.isfile(os.path.join(a.case, "Allrun")) and a.runner == "./Allrun":
        raise PostError(f"{a.case}: no Allrun (give --case the elbow case folder, or --runner CMD)")
    if not os.path.isdir(a.case):
        raise PostError(f"{a.case}: case folder does not exist")
    runs = plan(a)
    rundir = os.path.join(a.out, "runs")
    n = len(runs)
    states = [(name, p, state(os.path.join(rundir, name), p)) for name, p in runs]
    say(f"{n} run(s) in {rundir}: {sum(s == 'done' for *_x, s in states)} done, "
        f"{sum(s == 'redo' for *_x, s in states)} interrupted (redone), {sum(s == 'new' for *_x, s in states)} new")
    project(a, states, rundir)
    if a.dry_run:
        for k, (name, p, s) in enumerate(states, 1):
            verb = {"done": "done, skip", "redo": "interrupted, would redo", "new": "would run"}[s]
            say(f"{k}/{n} {name}: {verb}: {' '.join(shlex.quote(x) for x in runner_argv(a, p))}")
        return 0
    os.makedirs(rundir, exist_ok=True)
    recs, failed = [], []
    for k, (name, p, s) in enumerate(states, 1):
        d = os.path.join(rundir, name)
        if s == "done":
            try:
                recs.append(record(d))
                say(f"{k}/{n} {name}: done before, skipped")
                continue
            except PostError as e:
                say(f"{k}/{n} {name}: marked done but {e}: redoing")
        if s == "redo":
            say(f"{k}/{n} {name}: unfinished from an earlier start: redoing")
        rec = execute(a, k, n, name, p, d)
        (recs.append(rec) if rec else failed.append(name))
    os.makedirs(a.out, exist_ok=True)
    write_csv(recs, os.path.join(a.out, "summary.csv"))
    made = figures(a, recs, a.out) if recs and not a.no_figures else []
    write_report(a, recs, failed, a.out, made)
    if failed:
        say(f"{len(failed)} run(s) failed: {', '.join(failed)}")
        return 1
    return 0


def main():
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    p = argparse.ArgumentParser(prog="scripts/study", description=__doc__.split("\n\n")[0])
    p.add_argument("out", metavar="OUT", help="study folder (runs/, summary.csv, report.md, figures/)")
    p.add_argument("--case", default=os.path.join(here, "foam-case", "elbow"), help="case copied per run")
    p.add_argument("--runner", default="./Allrun", help="command run in each copy, the run's options appended")
    p.add_argument("--velocities", type=floats, default=floats("2,3,4,5,6,7"), help="m/s, comma-separated")
    p.add_argument("--aspect-ratios", type=floats, default=floats("1,2,3,4"))
    p.add_argument("--drags", type=names, default=names("HaiderLevenspiel,Ganser,DiFelice"))
    p.add_argument("--design", choices=["oat", "full"], default="oat",
                   help="oat: each parameter swept around the base point (default); full: every combination")
    p.add_argument("--base-velocity", type=float, default=4.0)
    p.add_argument("--base-aspect-ratio", type=float, default=2.0)
    p.add_argument("--base-drag", default="HaiderLevenspiel")
    p.add_argument("--end-time", type=float, default=1.0, help="simulated time per run, s")
    p.add_argument("--mesh", choices=["coarse", "paper"], default="coarse")
    p.add_argument("--mass-flow", type=float, help="particle feed, kg/s, passed as --mass-flow (default: the runner's "
                   "own, Allrun's 0.05; the paper's is 0.2)")
    p.add_argument("--seeds", type=seeds, help="injection seeds, comma-separated: each point run once per seed, "
                   "passed as --seed (default: the runner's own, 1)")
    p.add_argument("--dry-run", action="store_true", help="print the plan and the commands, run nothing")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--no-3d", action="store_true", help="skip the 3D view and the Poincaré map")
    p.add_argument("--progress-interval", type=float, default=30.0, help="s between 'still running' lines")
    a = p.parse_args()
    main_guard(PROG, lambda: run(a))


if __name__ == "__main__":
    main()
