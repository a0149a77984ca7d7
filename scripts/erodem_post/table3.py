"""Paper Table 3 (particles through the elbow, collisions, mean drag, injected, left) from the
latest summary.json of each run: Markdown and PNG."""
import os

from .common import caption, check_run_dir, fmt, read_summary, run_info, short_label
from .plotting import figure, save

ROWS = [("Particles through the elbow", "particles_through_elbow", 1.0, "d"),
        ("Collisions (particle-particle)", "particle_particle_collisions", 1.0, "d"),
        ("Collisions (particle-wall)", "particle_wall_collisions", 1.0, "d"),
        ("Mean drag force (10^-3 N)", "mean_drag_force", 1e3, ".3g"),
        ("Mean drag force in the bend (10^-3 N)", "mean_drag_force_bend", 1e3, ".3g"),
        ("Particles injected", "injected", 1.0, "d"),
        ("Particles left through outlets", "left_through_outlets", 1.0, "d"),
        ("Particles lost", "lost", 1.0, "d")]


def collect(runs):
    out = []
    for r in runs:
        check_run_dir(r)
        summary = read_summary(r)
        out.append({"run": r, "info": run_info(r), "summary": summary})
    return out


def cells(entry):
    vals = []
    for _, key, scale, spec in ROWS:
        v = entry["summary"].get(key)
        if v is None:
            vals.append("-")
        elif spec == "d":
            vals.append(str(int(round(float(v) * scale))))
        else:
            vals.append(format(float(v) * scale, spec))
    return vals


def markdown(entries):
    head = ["quantity"] + [short_label(e["info"]) for e in entries]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    cols = [cells(e) for e in entries]
    for i, (name, *_rest) in enumerate(ROWS):
        lines.append("| " + " | ".join([name] + [c[i] for c in cols]) + " |")
    lines.append("")
    for e in entries:
        lines.append(f"- {short_label(e['info'])}: {caption(e['info'], e['run'])}, "
                     f"simulated {fmt(e['summary'].get('simulated_time'), '.4g')} s")
    return "\n".join(lines) + "\n"


def png(entries, path, size):
    fig, ax = figure(size)
    ax.axis("off")
    table = ax.table(cellText=[[name] + [cells(e)[i] for e in entries] for i, (name, *_r) in enumerate(ROWS)],
                     colLabels=["quantity"] + [short_label(e["info"]) for e in entries],
                     loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(9)
    table.scale(1, 1.6)
    for (row, col), cell in table.get_celld().items():
        if row == 0:
            cell.set_facecolor("#dde6f0")
        if col == 0:
            cell.set_text_props(ha="left")
    fig.suptitle("Particles passing through the elbow (Table 3)")
    save(fig, path, [caption(e["info"], e["run"]) for e in entries])


def run(args):
    entries = collect(args.runs)
    os.makedirs(args.out, exist_ok=True)
    md = os.path.join(args.out, "table3.md")
    with open(md, "w") as f:
        f.write(markdown(entries))
    print(f"wrote {md}")
    png(entries, os.path.join(args.out, "table3.png"), args.size)
    return 0
