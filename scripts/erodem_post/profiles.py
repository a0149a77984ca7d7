"""Bend-angle and circumferential profiles (paper Fig. 10, 15, 17) from
postProcessing/erosion/<time>/bendAngle.csv and sectors.csv of one or more runs."""
import os

from .common import (BEND_COLUMNS, SECTOR_COLUMNS, PostError, caption, check_run_dir, erosion_dir,
                     read_csv, run_info, short_label)
from .plotting import figure, save

FIELD_LABEL = {"erosionRate": "max erosion rate (kg m$^{-2}$ s$^{-1}$)",
               "En": "max $E_n$ (J)", "Et": "max $E_t$ (J)"}


def load(run, time=None):
    check_run_dir(run)
    d, t = erosion_dir(run, time)
    bend = read_csv(os.path.join(d, "bendAngle.csv"), BEND_COLUMNS)
    sectors = read_csv(os.path.join(d, "sectors.csv"), SECTOR_COLUMNS)
    regions = {}
    for r in bend:
        regions.setdefault(r["region"], []).append(r)
    for need in ("all", "inner", "outer"):
        if need not in regions:
            raise PostError(f"{os.path.join(d, 'bendAngle.csv')}: no rows of region `{need}`")
    return {"run": run, "time": t, "bend": regions, "sectors": sectors, "info": run_info(run)}


def _centre(rows, lo, hi):
    return [0.5 * (r[lo] + r[hi]) for r in rows]


def _captions(runs):
    return [caption(r["info"], r["run"]) + f" (profiles at {r['time']})" for r in runs]


def fig10(runs, path, size):
    """Max erosion rate along the bend angle: whole circumference, inner and outer wall."""
    fig, axes = figure(size, 1, 3, sharey=True)
    for ax, region, title in zip(axes, ("all", "inner", "outer"),
                                 ("(a) whole elbow", "(b) inner wall", "(c) outer wall")):
        for r in runs:
            rows = r["bend"][region]
            ax.plot(_centre(rows, "theta_lo_deg", "theta_hi_deg"), [x["erosionRate_max"] for x in rows],
                    label=short_label(r["info"]))
        ax.set_title(title)
        ax.set_xlabel("bend angle θ (°)")
        ax.set_xlim(0, 90)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(FIELD_LABEL["erosionRate"])
    axes[0].legend(fontsize=7)
    fig.suptitle("Maximum erosion rate along the bend angle (Fig. 10)")
    fig.subplots_adjust(bottom=0.12 + 0.025 * len(runs), top=0.88, wspace=0.08)
    save(fig, path, _captions(runs))


def _three_fields(runs, path, size, rows_of, x_of, xlabel, title, xlim):
    fig, axes = figure(size, 1, 3)
    for ax, field, panel in zip(axes, ("erosionRate", "En", "Et"), "abc"):
        for r in runs:
            rows = rows_of(r)
            ax.plot(x_of(rows), [x[f"{field}_max"] for x in rows], label=short_label(r["info"]),
                    marker="." if len(rows) <= 40 else None)
        ax.set_title(f"({panel}) {FIELD_LABEL[field]}", fontsize=10)
        ax.set_xlabel(xlabel)
        ax.set_xlim(*xlim)
        ax.grid(alpha=0.3)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.subplots_adjust(bottom=0.12 + 0.025 * len(runs), top=0.86, wspace=0.3, left=0.06, right=0.98)
    save(fig, path, _captions(runs))


def fig15(runs, path, size):
    """Max erosion rate, E_n and E_t along the bend angle (whole circumference)."""
    _three_fields(runs, path, size, lambda r: r["bend"]["all"],
                  lambda rows: _centre(rows, "theta_lo_deg", "theta_hi_deg"), "bend angle θ (°)",
                  "Maximum erosion rate and contact energies along the bend angle (Fig. 15)", (0, 90))


def fig17(runs, path, size):
    """Max erosion rate, E_n and E_t by circumferential sector (0° inner wall, 180° outer)."""
    _three_fields(runs, path, size, lambda r: r["sectors"],
                  lambda rows: _centre(rows, "phi_lo_deg", "phi_hi_deg"),
                  "circumferential angle φ (°; 0 inner, 180 outer)",
                  "Maximum erosion rate and contact energies by circumferential sector (Fig. 17)", (0, 360))


def run(args):
    runs = [load(r, args.time) for r in args.runs]
    os.makedirs(args.out, exist_ok=True)
    fig10(runs, os.path.join(args.out, "fig10_bend_regions.png"), args.size)
    fig15(runs, os.path.join(args.out, "fig15_bend_energies.png"), args.size)
    fig17(runs, os.path.join(args.out, "fig17_sectors.png"), args.size)
    return 0
