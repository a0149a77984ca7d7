"""Across runs: max erosion rate against inlet velocity (Fig. 9) and aspect ratio (Fig. 14),
lambda against the Stokes number (Fig. 12)."""
import os

from .common import fmt
from .plotting import figure, save
from .records import record


def _v(x):
    return format(x, "g") if isinstance(x, float) else str(x)


def _group(recs, keys):
    groups = {}
    for r in recs:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    return groups


def _caption(recs, varying):
    fixed = []
    for key, name, unit in (("velocity_m_s", "U", " m/s"), ("aspect_ratio", "Ar", ""), ("drag", "drag ", ""),
                            ("mesh", "mesh ", "")):
        if key == varying:
            continue
        vals = sorted({_v(r[key]) for r in recs})
        fixed.append(f"{name}{'=' if not name.endswith(' ') else ''}{'/'.join(vals)}{unit}")
    times = sorted({fmt(r["simulated_time_s"], ".4g") for r in recs})
    return [f"{len(recs)} run(s): " + ", ".join(fixed) + f", t = {'/'.join(times)} s",
            "runs: " + " ".join(r["run"] for r in recs)[:220]]


def _line_plot(recs, xkey, xlabel, title, path, size, group_keys, label_of):
    fig, ax = figure(size)
    for key, rs in sorted(_group(recs, group_keys).items(), key=lambda kv: str(kv[0])):
        rs = sorted((r for r in rs if r[xkey] is not None), key=lambda r: r[xkey])
        ax.plot([r[xkey] for r in rs], [r["bend_max_erosion_rate"] for r in rs], marker="o", label=label_of(key))
    ys = [r["bend_max_erosion_rate"] for r in recs if r["bend_max_erosion_rate"] is not None]
    if ys and min(ys) > 0 and max(ys) / min(ys) > 20:  # the paper's "nearly exponential rise"
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("max erosion rate on the bend (kg m$^{-2}$ s$^{-1}$)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.subplots_adjust(bottom=0.18)
    save(fig, path, _caption(recs, xkey))


def fig9(recs, path, size):
    _line_plot(recs, "velocity_m_s", "inlet velocity U (m/s)", "Maximum erosion rate against inlet velocity (Fig. 9)",
               path, size, ("aspect_ratio", "drag", "mesh"), lambda k: f"Ar={_v(k[0])} {k[1]} {k[2]}")


def fig14(recs, path, size):
    _line_plot(recs, "aspect_ratio", "aspect ratio Ar", "Maximum erosion rate against aspect ratio (Fig. 14)",
               path, size, ("velocity_m_s", "drag", "mesh"), lambda k: f"U={_v(k[0])} m/s {k[1]} {k[2]}")


def fig12(recs, path, size):
    fig, ax = figure(size)
    for key, rs in sorted(_group(recs, ("aspect_ratio", "drag")).items(), key=lambda kv: str(kv[0])):
        rs = sorted((r for r in rs if r["stokes"] is not None and r["lambda"] is not None), key=lambda r: r["stokes"])
        ax.plot([r["stokes"] for r in rs], [r["lambda"] for r in rs], marker="o", label=f"Ar={_v(key[0])} {key[1]}")
    ax.axhline(1.0, color="0.5", lw=0.8, ls="--")
    sts = [r["stokes"] for r in recs if r["stokes"] is not None]
    if sts and min(sts) <= 113.7 <= max(sts):  # the paper's critical St (Fig. 12)
        ax.axvline(113.7, color="0.5", lw=0.8, ls=":", label="paper St$_c$ = 113.7")
    ax.set_xlabel("Stokes number St = ρ$_p$ d² U / (18 μ D)")
    ax.set_ylabel("λ = max erosion on inner wall / max on elbow")
    ax.set_ylim(-0.05, 1.1)
    ax.set_title("λ against Stokes number (Fig. 12)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    srcs = sorted({r["stokes_source"] for r in recs})
    fig.subplots_adjust(bottom=0.18)
    save(fig, path, _caption(recs, "stokes") + [f"St from {', '.join(srcs)}"])


def run(args):
    recs = [record(r, quiet=False) for r in args.runs]
    os.makedirs(args.out, exist_ok=True)
    fig9(recs, os.path.join(args.out, "fig9_velocity.png"), args.size)
    fig14(recs, os.path.join(args.out, "fig14_aspect_ratio.png"), args.size)
    fig12(recs, os.path.join(args.out, "fig12_lambda_stokes.png"), args.size)
    return 0
