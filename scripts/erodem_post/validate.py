"""Validation cases of foam-case/validation (docs/validation.md): run each case's Allrun, compare
what it measured with its published or analytic reference, print one line per checked quantity,
draw one figure per case, and write foam-case/validation/summary.json, a list of
{"case", "quantity", "unit", "measured", "reference", "tolerance", "holds"}.

The references are computed here, independently of erodem's Rust code.
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VALIDATION = ROOT / "foam-case" / "validation"
CASES = ["settling"]

# ---- settling: one sphere from rest in a quiescent fluid (CFDEMcoupling's settlingTestMPI) ----
SETTLING = {"d": 1e-4, "rho_p": 3000.0, "rho_f": 10.0, "nu": 1e-5, "g": 9.81}
SETTLING_LAWS = ["SchillerNaumann", "HaiderLevenspiel"]


def drag_factor(law, re):
    """F_d / (3 pi mu d |w|) = C_D Re / 24 of a sphere (PHYSICS.md; alpha_f = 1)."""
    if re <= 0.0:
        return 1.0
    if law == "SchillerNaumann":
        # Schiller & Naumann (1933); C_D = 0.44 above Re 1000.
        return 1.0 + 0.15 * re ** 0.687 if re < 1000.0 else 0.44 * re / 24.0
    if law == "HaiderLevenspiel":
        # Haider & Levenspiel (1989) at sphericity 1.
        phi = 1.0
        b1 = math.exp(2.3288 - 6.4581 * phi + 2.4486 * phi ** 2)
        b2 = 0.0964 + 0.5565 * phi
        b3 = math.exp(4.905 - 13.8944 * phi + 18.4222 * phi ** 2 - 10.2599 * phi ** 3)
        b4 = math.exp(1.4681 + 12.2584 * phi - 20.7322 * phi ** 2 + 15.8855 * phi ** 3)
        cd = 24.0 / re * (1.0 + b1 * re ** b2) + b3 * re / (b4 + re)
        return cd * re / 24.0
    raise ValueError(f"no reference for drag law {law}")


def settling_ode(law, times):
    """The drag law's own balance, m dv/dt = (rho_p - rho_f) V g - 3 pi mu d v f(Re), by RK4 at
    1e-6 s from rest: the velocities [m/s] at `times` [s] and the terminal velocity."""
    p = SETTLING
    mu = p["nu"] * p["rho_f"]
    vol = math.pi * p["d"] ** 3 / 6.0
    m = p["rho_p"] * vol
    weight = (p["rho_p"] - p["rho_f"]) * vol * p["g"]

    def drag(v):
        return 3.0 * math.pi * mu * p["d"] * v * drag_factor(law, p["rho_f"] * v * p["d"] / mu)

    lo, hi = 0.0, 10.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if drag(mid) < weight else (lo, mid)
    acc = lambda v: (weight - drag(v)) / m
    h, v, t, out = 1e-6, 0.0, 0.0, []
    for target in sorted(times):
        while t < target - 0.5 * h:
            step = min(h, target - t)
            k1 = acc(v)
            k2 = acc(v + 0.5 * step * k1)
            k3 = acc(v + 0.5 * step * k2)
            k4 = acc(v + step * k3)
            v += step / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += step
        out.append(v)
    return out, lo, p["rho_p"] * p["d"] ** 2 / (18.0 * mu)


def read_history(case):
    rows = list(csv.DictReader(open(case / "postProcessing" / "dem" / "particles.csv")))
    return [float(r["time"]) for r in rows], [-float(r["vz"]) for r in rows]


def run_case(case, args):
    env = dict(os.environ)
    # A copy of the cases (--root) still builds demPimpleFoam in this checkout.
    env.setdefault("ERODEM_ROOT", str(ROOT))
    cmd = [str(case / "Allrun")] + args
    print(f"[validate] {' '.join(cmd)}", flush=True)
    subprocess.run(cmd, check=True, env=env)


def validate_settling(root, figures):
    """Entries of summary.json for settling, one Allrun per drag law."""
    case = root / "settling"
    entries = []
    histories = {}
    for law in SETTLING_LAWS:
        run_case(case, ["--drag", law])
        t, v = read_history(case)
        ref, v_t, _tau = settling_ode(law, t)
        print(f"[validate] settling, {law}: terminal velocity of the ODE {v_t:.6g} m/s", flush=True)
        histories[law] = (t, v, ref)
        # Terminal velocity: the last write (6 relaxation times tau = rho_p d^2/(18 mu) = 16.7 ms
        # after release, e^-6 = 0.25 % from terminal in Stokes flow, less with the Re correction).
        # Tolerance 1 %: the fluid the particle drags along (two-way coupling in 4 mm cells, about
        # 0.3 % measured) and the DEM step (dt/2tau = 3e-4).
        entries.append(dict(case="settling", quantity=f"terminalVelocity@{law}", unit="m/s",
                            measured=v[-1], reference=ref[-1], tolerance=0.01))
        # History: the largest difference over the 40 writes, relative to the terminal velocity.
        err = max(abs(a - b) for a, b in zip(v, ref)) / v_t
        entries.append(dict(case="settling", quantity=f"velocityHistoryMaxError@{law}", unit="-",
                            measured=err, reference=0.0, tolerance=0.01))
    for e in entries:
        e["holds"] = abs(e["measured"] - e["reference"]) <= e["tolerance"] * (abs(e["reference"]) if e["reference"] else 1.0)
    if figures:
        draw_settling(histories, figures)
    return entries


def draw_settling(histories, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for law, (t, v, ref) in histories.items():
        ax.plot([x * 1e3 for x in t], v, "o", ms=3, label=f"demPimpleFoam, {law}")
        ax.plot([x * 1e3 for x in t], ref, "-", lw=1, label=f"ODE of the drag balance, {law}")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("settling velocity [m/s]")
    ax.set_title("settling: d 100 um, rho_p 3000, rho_f 10 kg/m3, nu 1e-5 m2/s")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(out_dir) / "settling.png"
    fig.savefig(path, dpi=120)
    print(f"[validate] figure {path}")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="scripts/validate", description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="*", default=CASES, help=f"cases to run (default all: {', '.join(CASES)})")
    ap.add_argument("--root", default=str(VALIDATION), help="folder of the cases, where summary.json is written (default foam-case/validation)")
    ap.add_argument("--figures", default=None, help="folder of the figures (default: --root)")
    ap.add_argument("--no-figures", action="store_true", help="skip the figures")
    a = ap.parse_args(argv)
    unknown = [c for c in a.cases if c not in CASES]
    if unknown:
        ap.error(f"unknown case(s) {', '.join(unknown)}; valid: {', '.join(CASES)}")
    root = Path(a.root)
    figures = None if a.no_figures else Path(a.figures or root)
    entries = []
    for c in a.cases:
        entries += {"settling": validate_settling}[c](root, figures)
    for e in entries:
        print(f"{e['case']:10s} {e['quantity']:40s} measured {e['measured']:.6g} {e['unit']}, reference "
              f"{e['reference']:.6g}, tolerance {e['tolerance']:.3g} -> {'holds' if e['holds'] else 'FAILS'}")
    (root / "summary.json").write_text(json.dumps(entries, indent=2) + "\n")
    print(f"[validate] {root / 'summary.json'}")
    held = sum(e["holds"] for e in entries)
    print(f"validate: {held} passed, {len(entries) - held} failed")
    return 0 if held == len(entries) else 1


if __name__ == "__main__":
    sys.exit(main())
