"""A changed path against a reference path, by statistics: `scripts/compare-runs` (and its
`scripts/compare-multi-rate` form: multi-rate against the exact path, issue 14 §3; a parallel
run against serial ones, issue 16 §2).

Particle runs are chaotic, so a changed path is compared with the seed-to-seed spread of the
reference path: each quantity of the candidate runs must lie within [min, max] of the reference
runs (runs of the reference path that differ only in the injection seed). Reads each run's
latest erosion output through `records.record` (the study's facts of a run).
"""
import argparse
import json
import os
import sys

from .common import main_guard
from .records import record

QUANTITIES = [
    ("particles_through_elbow", "particles through the elbow", "{:.0f}"),
    ("particle_particle_collisions", "particle-particle collisions", "{:.0f}"),
    ("particle_wall_collisions", "particle-wall collisions", "{:.0f}"),
    ("mean_drag_force_N", "mean drag (N)", "{:.4e}"),
    ("Et_over_En", "E_t,max / E_n,max", "{:.3f}"),
    ("bend_max_erosion_rate", "bend maximum erosion rate (kg m-2 s-1)", "{:.4e}"),
    ("theta_at_max_deg", "bend angle of the maximum (deg)", "{:.1f}"),
    ("lambda", "lambda", "{:.4f}"),
]


def seconds(run):
    """Wall seconds of the run (`wall_seconds` that scripts/compare-runs writes), or None."""
    p = os.path.join(run, "wall_seconds")
    try:
        with open(p) as f:
            return float(f.read().strip())
    except (OSError, ValueError):
        return None


def means(ref, cand):
    """`mean ± sd, mean (d)` of the two groups: the difference of the means in units of the
    reference runs' sample standard deviation (needs two reference values)."""
    if len(ref) < 2 or not cand:
        return "-"
    m = sum(ref) / len(ref)
    sd = (sum((v - m) ** 2 for v in ref) / (len(ref) - 1)) ** 0.5
    c = sum(cand) / len(cand)
    d = f"{(c - m) / sd:+.1f} sd" if sd > 0 else "-"
    return f"{m:.4g} ± {sd:.2g}, {c:.4g} ({d})"


def compare(reference, candidate):
    """Rows (label, reference values, candidate values, inside) for each quantity."""
    refs = [record(r) for r in reference]
    cands = [record(r) for r in candidate]
    rows = []
    for key, label, spec in QUANTITIES:
        rv = [r[key] for r in refs if r[key] is not None]
        cv = [c[key] for c in cands if c[key] is not None]
        inside = None
        if rv and cv:
            lo, hi = min(rv), max(rv)
            inside = all(lo <= v <= hi for v in cv)
        fmt = lambda vs: ", ".join(spec.format(v) for v in vs) if vs else "-"  # noqa: E731
        rows.append({"quantity": label, "key": key, "reference": rv, "candidate": cv, "inside": inside,
                     "reference_text": fmt(rv), "candidate_text": fmt(cv)})
    return rows, refs, cands


def report(reference, candidate, ref_label="reference", cand_label="candidate"):
    rows, refs, cands = compare(reference, candidate)
    lines = [f"| quantity | {ref_label} (seeds) | spread | {cand_label} | inside the spread | means: {ref_label} ± sd, {cand_label} (difference / {ref_label} sd) |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        spread = "-" if not r["reference"] else f"{min(r['reference']):.4g} .. {max(r['reference']):.4g}"
        ins = {True: "yes", False: "no", None: "-"}[r["inside"]]
        lines.append(f"| {r['quantity']} | {r['reference_text']} | {spread} | {r['candidate_text']} | {ins} | {means(r['reference'], r['candidate'])} |")
    t_ref = [seconds(r) for r in reference]
    t_cand = [seconds(r) for r in candidate]
    lines.append("")
    lines.append("runs: " + "; ".join(f"{os.path.basename(os.path.normpath(r))} {rec['simulated_time_s']:.3g} s simulated"
                                      + (f", {t:.0f} s wall" if t is not None else "")
                                      for r, rec, t in zip(reference + candidate, refs + cands, t_ref + t_cand)))
    return "\n".join(lines), rows


def main():
    p = argparse.ArgumentParser(prog="erodem_post.compare", description=__doc__.splitlines()[0])
    p.add_argument("--reference", nargs="+", required=True, help="runs of the reference path (different seeds)")
    p.add_argument("--candidate", nargs="+", required=True, help="runs of the changed path")
    p.add_argument("--reference-label", default="reference", help="the reference path's name in the table")
    p.add_argument("--candidate-label", default="candidate", help="the changed path's name in the table")
    p.add_argument("--json", help="also write the rows as JSON here")
    a = p.parse_args()

    def run():
        text, rows = report(a.reference, a.candidate, a.reference_label, a.candidate_label)
        print(text)
        if a.json:
            with open(a.json, "w") as f:
                json.dump(rows, f, indent=1)
        return 0 if all(r["inside"] is not False for r in rows) else 1

    return main_guard("erodem_post.compare", run)


if __name__ == "__main__":
    sys.exit(main())
