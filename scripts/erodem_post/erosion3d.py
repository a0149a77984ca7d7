"""3D view of the erosion rate on the elbow wall with particle trajectories (paper Fig. 11):
the wall patches of `case.foam` at an output time (pyvista's OpenFOAM reader), the trajectories
from postProcessing/dem/particles.csv, rendered off-screen with an oblique camera."""
import os

from . import plotting  # noqa: F401  (sets the off-screen GL before VTK loads)
from .common import (FACE_COLUMNS, PostError, caption, check_run_dir, erosion_dir, read_csv, read_particles,
                     run_info, time_dirs)


def _tracked_patches(run, time):
    d, _ = erosion_dir(run, time)
    rows = read_csv(os.path.join(d, "faces.csv"), FACE_COLUMNS)
    seen = []
    for r in rows:
        if r["patch"] not in seen:
            seen.append(r["patch"])
    return seen


def _outer_half(wall, R):
    """The outer (extrados) half of the shipped elbow's wall (docs/elbow-case.md: inlet leg
    along +x at z = 0, bend centre (0, 0, R), outlet leg along +z at x = R): the inner half is
    cut away so the trajectories show in front of the outer wall, where the erosion is."""
    import numpy as np
    c = wall.cell_centers().points
    x, z = c[:, 0], c[:, 2]
    outer = np.where(x < 0, z < 0, np.where(z > R, x > R, np.hypot(x, R - z) > R))
    return wall.extract_cells(np.nonzero(outer)[0])


def _trajectories(rows, max_tracks):
    import numpy as np
    import pyvista as pv
    by_id = {}
    for r in rows:
        by_id.setdefault(int(r["id"]), []).append(r)
    ids = sorted(by_id)
    if len(ids) > max_tracks:  # an even subset, so every part of the run is represented
        ids = ids[:: max(1, len(ids) // max_tracks)][:max_tracks]
    pts, lines, speed = [], [], []
    for i in ids:
        tr = sorted(by_id[i], key=lambda q: q["time"])
        if len(tr) < 2:
            continue
        start = len(pts)
        for q in tr:
            pts.append((q["x"], q["y"], q["z"]))
            speed.append((q["vx"] ** 2 + q["vy"] ** 2 + q["vz"] ** 2) ** 0.5)
        lines.append([len(tr)] + list(range(start, start + len(tr))))
    if not lines:
        return None
    poly = pv.PolyData(np.array(pts, dtype=float), lines=np.hstack(lines))
    poly["speed (m/s)"] = np.array(speed)
    return poly


def run(args):
    check_run_dir(args.run)
    import numpy as np
    import pyvista as pv
    run_dir = args.run
    times = [t for t in time_dirs(run_dir) if float(t) > 0]
    if not times:
        raise PostError(f"{run_dir}: no time folders after 0 (no erosion fields written)")
    # the fluid may write time folders without erosion fields: take the latest that has them
    with_fields = [t for t in times if os.path.isfile(os.path.join(run_dir, t, "erosionRate"))]
    time = args.time or (with_fields[-1] if with_fields else times[-1])
    if time not in times:
        raise PostError(f"{run_dir}: no time folder {time} (have {', '.join(times[-5:])} ...)")
    if not os.path.isfile(os.path.join(run_dir, time, "erosionRate")):
        raise PostError(f"{os.path.join(run_dir, time, 'erosionRate')}: file is missing")
    patches = _tracked_patches(run_dir, time)
    info = run_info(run_dir)
    foam = os.path.join(run_dir, "case.foam")
    if not os.path.exists(foam):
        open(foam, "w").close()
    reader = pv.POpenFOAMReader(foam)
    reader.set_active_time_value(float(time))
    reader.enable_all_patch_arrays()
    reader.disable_patch_array("internalMesh")
    reader.cell_to_point_creation = False
    data = reader.read()
    if "boundary" not in data.keys():
        raise PostError(f"{foam}: the OpenFOAM reader found no boundary patches")
    boundary = data["boundary"]
    walls = []
    for name in patches:
        if name not in boundary.keys() or boundary[name] is None:
            raise PostError(f"{foam}: patch {name} of faces.csv not found by the reader")
        block = boundary[name]
        if "erosionRate" not in block.cell_data:
            raise PostError(f"{os.path.join(run_dir, time, 'erosionRate')}: no values on patch {name}")
        walls.append(block)
    wall = pv.merge(walls) if len(walls) > 1 else walls[0]
    bend = boundary["bend"] if "bend" in boundary.keys() else wall
    b = bend.bounds
    span = max(b[1] - b[0], b[3] - b[2], b[5] - b[4])
    box = (b[0] - 0.5 * span, b[1] + 0.5 * span, b[2] - span, b[3] + span, b[4] - 0.5 * span, b[5] + 0.5 * span)
    view = wall.clip_box(box, invert=False)
    if args.cut:
        view = _outer_half(view, args.bend_radius)
    rate = view.cell_data["erosionRate"]
    vmax = float(np.max(rate)) if rate.size else 0.0
    pl = pv.Plotter(off_screen=True, window_size=list(args.size))
    pl.set_background("white")
    pl.add_mesh(view, scalars="erosionRate", cmap="jet", clim=(0.0, vmax if vmax > 0 else 1.0),
                show_edges=False, scalar_bar_args={"title": "erosion rate kg/(m2 s)", "color": "black",
                                                   "fmt": "%.2e", "vertical": True, "position_x": 0.86,
                                                   "position_y": 0.15})
    tracks = _trajectories(read_particles(run_dir), args.max_trajectories) if args.trajectories else None
    if tracks is not None:
        tracks = tracks.clip_box(box, invert=False)
        if tracks.n_points:
            pl.add_mesh(tracks, scalars="speed (m/s)", cmap="gray_r", line_width=2,
                        scalar_bar_args={"title": "particle speed m/s", "color": "black", "vertical": True,
                                         "position_x": 0.04, "position_y": 0.15, "fmt": "%.2f"})
    c = np.array(bend.center)
    pl.camera.focal_point = tuple(c)
    # from the inner side of the bend, above and in front: looking onto the outer wall's inside
    pl.camera.position = tuple(c + np.array([-1.2, -1.9, 1.1]) * span * 1.3)
    pl.camera.up = (0, 0, 1)
    pl.camera.zoom(0.85)
    pl.reset_camera_clipping_range()
    pl.add_text("Erosion rate on the wall and particle trajectories (Fig. 11)", position="upper_edge",
                font_size=12, color="black")
    pl.add_text(caption(info, run_dir) + f"  fields of time {time}", position="lower_edge", font_size=8,
                color="black")
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    pl.screenshot(args.output)
    pl.close()
    print(f"wrote {args.output}")
    return 0
