"""One row of facts per run (the study's summary.csv and the across-run figures)."""
import os

from .common import (BEND_COLUMNS, PostError, check_run_dir, erosion_dir, read_csv, read_summary, run_info,
                     stokes_number, stokes_number_length)

COLUMNS = ["run", "velocity_m_s", "aspect_ratio", "drag", "mesh", "simulated_time_s", "stokes", "stokes_source",
           "stokes_length",
           "bend_max_erosion_rate", "lambda", "max_inner", "max_outer", "max_region", "theta_at_max_deg",
           "En_max", "Et_max", "Et_over_En",
           "particles_through_elbow", "particle_particle_collisions", "particle_wall_collisions",
           "mean_drag_force_N", "mean_drag_force_bend_N", "injected", "left_through_outlets", "lost"]


def record(run, quiet=True):
    """The facts of one run; raises PostError when its output is missing or broken."""
    check_run_dir(run)
    summary = read_summary(run)
    info = run_info(run, quiet=quiet)
    d, _ = erosion_dir(run)
    bend = read_csv(os.path.join(d, "bendAngle.csv"), BEND_COLUMNS)
    by = {}
    for r in bend:
        by.setdefault(r["region"], []).append(r)
    if "all" not in by:
        raise PostError(f"{os.path.join(d, 'bendAngle.csv')}: no rows of region `all`")
    mx = lambda rows, f: max((r[f"{f}_max"] for r in rows), default=0.0)  # noqa: E731
    best = max(by["all"], key=lambda r: r["erosionRate_max"])
    inner, outer = mx(by.get("inner", []), "erosionRate"), mx(by.get("outer", []), "erosionRate")
    en, et = mx(by["all"], "En"), mx(by["all"], "Et")
    st, st_src = stokes_number(run, info, summary)
    st_len = stokes_number_length(info)
    bend_max = summary.get("bend_max_erosion_rate")
    if bend_max is None:
        bend_max = mx(by["all"], "erosionRate")
    lam = summary.get("lambda")
    if lam is None and bend_max:
        lam = inner / bend_max
    return {"run": os.path.basename(os.path.normpath(run)), "velocity_m_s": info["velocity"],
            "aspect_ratio": info["aspect_ratio"], "drag": info["drag"], "mesh": info["mesh"],
            "simulated_time_s": info["simulated_time"], "stokes": st, "stokes_source": st_src,
            "stokes_length": st_len,
            "bend_max_erosion_rate": bend_max, "lambda": lam, "max_inner": inner, "max_outer": outer,
            "max_region": ("none" if bend_max == 0 else "inner" if inner >= outer else "outer"),
            "theta_at_max_deg": 0.5 * (best["theta_lo_deg"] + best["theta_hi_deg"]) if bend_max else None,
            "En_max": en, "Et_max": et, "Et_over_En": (et / en) if en > 0 else None,
            "particles_through_elbow": summary.get("particles_through_elbow"),
            "particle_particle_collisions": summary.get("particle_particle_collisions"),
            "particle_wall_collisions": summary.get("particle_wall_collisions"),
            "mean_drag_force_N": summary.get("mean_drag_force"),
            "mean_drag_force_bend_N": summary.get("mean_drag_force_bend"), "injected": summary.get("injected"),
            "left_through_outlets": summary.get("left_through_outlets"), "lost": summary.get("lost"),
            "_path": run, "_info": info}
