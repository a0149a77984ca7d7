"""Cross-section Poincaré map (paper Fig. 7): where the particles cross a bend cross-section at
bend angle theta, from postProcessing/dem/particles.csv (crossings between consecutive output
times of a particle, linearly interpolated)."""
import math
import os

from .common import BEND_RADIUS, PIPE_DIAMETER, PostError, caption, check_run_dir, read_particles, run_info
from .plotting import figure, save


def bend_coords(x, y, z, R):
    """(theta deg, s, y): bend angle atan2(x, R - z) of the shipped elbow (centre (0, 0, R),
    docs/elbow-case.md), s = distance from the bend axis minus R (m, > 0 towards the outer wall)."""
    rho = math.hypot(x, R - z)
    return math.degrees(math.atan2(x, R - z)), rho - R, y


def crossings(rows, theta0, R, r):
    by_id = {}
    for row in rows:
        by_id.setdefault(int(row["id"]), []).append(row)
    pts = []
    for track in by_id.values():
        track.sort(key=lambda q: q["time"])
        prev = None
        for q in track:
            cur = bend_coords(q["x"], q["y"], q["z"], R) + (q["vx"], q["vy"], q["vz"])
            # inside the bend's torus region only (not the legs, where theta is meaningless)
            inside = abs(cur[1]) < 1.5 * r and -30 < cur[0] < 120
            if prev is not None and inside and prev[0] < theta0 <= cur[0]:
                f = (theta0 - prev[0]) / (cur[0] - prev[0])
                pts.append((prev[1] + f * (cur[1] - prev[1]), prev[2] + f * (cur[2] - prev[2]),
                            math.hypot(*(prev[3 + i] + f * (cur[3 + i] - prev[3 + i]) for i in range(3)))))
            prev = cur if inside else None
    return pts


def run(args):
    check_run_dir(args.run)
    rows = read_particles(args.run)
    info = run_info(args.run)
    R, r = args.bend_radius, args.pipe_diameter / 2
    os.makedirs(args.out, exist_ok=True)
    written = []
    for theta in args.theta:
        pts = crossings(rows, theta, R, r)
        fig, ax = figure(args.size)
        circ = [(r * math.cos(a), r * math.sin(a)) for a in [i * 2 * math.pi / 200 for i in range(201)]]
        ax.plot([c[0] * 1e3 for c in circ], [c[1] * 1e3 for c in circ], color="0.3", lw=1)
        if pts:
            sc = ax.scatter([p[0] * 1e3 for p in pts], [p[1] * 1e3 for p in pts], c=[p[2] for p in pts],
                            s=12, cmap="viridis")
            fig.colorbar(sc, ax=ax, label="particle speed (m/s)")
        ax.set_aspect("equal")
        ax.set_xlim(-1.15 * r * 1e3, 1.15 * r * 1e3)
        ax.set_ylim(-1.15 * r * 1e3, 1.15 * r * 1e3)
        ax.set_xlabel("s (mm): inner wall ← → outer wall")
        ax.set_ylabel("y (mm)")
        ax.text(-r * 1e3, 0, "inner ", ha="right", va="center", fontsize=8)
        ax.text(r * 1e3, 0, " outer", ha="left", va="center", fontsize=8)
        ax.set_title(f"Poincaré map at bend angle θ = {theta:g}° (Fig. 7): {len(pts)} crossings")
        fig.subplots_adjust(bottom=0.16, top=0.9)
        path = os.path.join(args.out, f"fig7_poincare_theta{theta:g}.png")
        save(fig, path, [caption(info, args.run),
                         f"crossings interpolated between output times of postProcessing/dem/particles.csv; "
                         f"bend radius {R:g} m, pipe diameter {args.pipe_diameter:g} m"])
        written.append(path)
        if not pts:
            print(f"note: no particle crossed θ = {theta:g}° between two output times")
    return 0


def add_arguments(p):
    p.add_argument("--theta", type=float, action="append", help="bend angle of the section, degrees (repeatable; default 45)")
    p.add_argument("--bend-radius", type=float, default=BEND_RADIUS, help="bend centreline radius R, m (default 0.136)")
    p.add_argument("--pipe-diameter", type=float, default=PIPE_DIAMETER, help="pipe inner diameter D, m (default 0.034)")
