"""Shared reading of an erodem run directory: time folders, CSV profiles, summary.json, and the
facts of the run (velocity, aspect ratio, drag law, mesh, simulated time) for figure captions.

Every problem with the input raises `PostError` with one line naming the file; `main_guard`
turns it into that line on stderr and exit code 2, never a traceback.
"""
import csv
import json
import math
import os
import re
import sys

PIPE_DIAMETER = 0.034  # m, the shipped elbow (docs/elbow-case.md)
BEND_RADIUS = 0.136    # m, centreline radius R = 4D
MESH_CELLS = {29920: "coarse", 150144: "paper"}


class PostError(Exception):
    """A problem with the input: one line saying what is wrong, naming the file."""


def main_guard(prog, fn):
    """Runs `fn()`; a PostError becomes one line on stderr and exit 2, any other error one line
    and exit 3 (the traceback only with ERODEM_POST_DEBUG=1)."""
    try:
        code = fn()
    except PostError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        sys.exit(130)
    except Exception as e:  # noqa: BLE001 - a bug must still give one line
        if os.environ.get("ERODEM_POST_DEBUG"):
            raise
        print(f"{prog}: internal error: {type(e).__name__}: {e} (ERODEM_POST_DEBUG=1 shows the traceback)",
              file=sys.stderr)
        sys.exit(3)
    sys.exit(code or 0)


def warn(msg):
    print(f"warning: {msg}", file=sys.stderr)


def check_run_dir(run):
    """The run directory must exist and hold constant/polyMesh."""
    if not os.path.isdir(run):
        raise PostError(f"{run}: run directory does not exist")
    if not os.path.isdir(os.path.join(run, "constant", "polyMesh")):
        raise PostError(f"{os.path.join(run, 'constant', 'polyMesh')}: missing (not an OpenFOAM case?)")


def _is_number(name):
    try:
        float(name)
        return True
    except ValueError:
        return False


def time_dirs(path):
    """Numeric sub-folder names of `path`, sorted by value."""
    if not os.path.isdir(path):
        return []
    names = [n for n in os.listdir(path) if _is_number(n) and os.path.isdir(os.path.join(path, n))]
    return sorted(names, key=float)


def erosion_dir(run, time=None):
    """postProcessing/erosion/<time> (the latest unless `time` is given)."""
    base = os.path.join(run, "postProcessing", "erosion")
    times = time_dirs(base)
    if not times:
        raise PostError(f"{base}: no erosion output (no time folders); did the run write any output time after 0?")
    if time is None:
        return os.path.join(base, times[-1]), times[-1]
    for t in times:
        if t == time or float(t) == float(time):
            return os.path.join(base, t), t
    raise PostError(f"{base}: no time folder {time} (have {', '.join(times)})")


def read_csv(path, required):
    """Rows of a CSV file as dicts of floats (strings where not numeric), after checking that
    the header has every column of `required` and that there is at least one row."""
    if not os.path.isfile(path):
        raise PostError(f"{path}: file is missing")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise PostError(f"{path}: empty file (no header line)") from None
        missing = [c for c in required if c not in header]
        if missing:
            raise PostError(f"{path}: missing column(s) {', '.join(missing)} (header: {','.join(header)})")
        rows = []
        for lineno, rec in enumerate(reader, start=2):
            if not rec:
                continue
            if len(rec) != len(header):
                raise PostError(f"{path} line {lineno}: {len(rec)} values, the header has {len(header)}")
            row = {}
            for k, v in zip(header, rec):
                try:
                    row[k] = float(v)
                except ValueError:
                    if k in required and k not in ("region", "patch"):
                        raise PostError(f"{path} line {lineno}: column {k}: not a number: {v!r}") from None
                    row[k] = v
            rows.append(row)
    if not rows:
        raise PostError(f"{path}: no data rows (only the header)")
    return rows


def read_json(path):
    if not os.path.isfile(path):
        raise PostError(f"{path}: file is missing")
    try:
        with open(path) as f:
            return json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise PostError(f"{path}: not valid JSON ({e})") from None


PARTICLE_COLUMNS = ["time", "id", "x", "y", "z", "vx", "vy", "vz"]
PROFILE_FIELDS = ["erosionRate", "En", "Et"]
BEND_COLUMNS = ["region", "theta_lo_deg", "theta_hi_deg", "faces", "area_m2"] + \
    [f"{f}_{s}" for f in PROFILE_FIELDS for s in ("max", "mean")]
SECTOR_COLUMNS = ["phi_lo_deg", "phi_hi_deg", "faces", "area_m2"] + \
    [f"{f}_{s}" for f in PROFILE_FIELDS for s in ("max", "mean")]
FACE_COLUMNS = ["face", "patch", "x", "y", "z", "area", "erosionRate", "En", "Et", "impacts"]
SUMMARY_KEYS = ["particles_through_elbow", "particle_particle_collisions", "particle_wall_collisions",
                "mean_drag_force", "injected", "left_through_outlets", "simulated_time"]


def read_particles(run):
    path = os.path.join(run, "postProcessing", "dem", "particles.csv")
    return read_csv(path, PARTICLE_COLUMNS)


def read_summary(run, time=None):
    d, t = erosion_dir(run, time)
    path = os.path.join(d, "summary.json")
    s = read_json(path)
    if not isinstance(s, dict):
        raise PostError(f"{path}: expected a JSON object")
    missing = [k for k in SUMMARY_KEYS if k not in s]
    if missing:
        raise PostError(f"{path}: missing key(s) {', '.join(missing)}")
    return s


# ---- OpenFOAM dictionaries (just enough to read a few keys) -------------------------------

_TOKEN = re.compile(r'"[^"]*"|[{}();]|[^\s{}();"]+')


def _strip_comments(text):
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return re.sub(r"//[^\n]*", " ", text)


def parse_foam_dict(text):
    """A nested dict of an OpenFOAM dictionary: values are lists of tokens, with parenthesised
    lists kept as nested lists; `#include` lines and `$var` are kept as plain tokens."""
    tokens = _TOKEN.findall(_strip_comments(text))
    pos = 0

    def parse_list():
        nonlocal pos
        out = []
        while pos < len(tokens):
            t = tokens[pos]
            pos += 1
            if t == ")":
                return out
            if t == "(":
                out.append(parse_list())
            elif t == "{":
                out.append(parse_block())
            else:
                out.append(t)
        return out

    def parse_block():
        nonlocal pos
        d = {}
        while pos < len(tokens):
            key = tokens[pos]
            pos += 1
            if key == "}":
                return d
            if key.startswith("#"):
                d.setdefault("#directives", []).append((key, tokens[pos] if pos < len(tokens) else ""))
                pos += 1
                continue
            if pos < len(tokens) and tokens[pos] == "{":
                pos += 1
                d[key.strip('"')] = parse_block()
                continue
            vals = []
            while pos < len(tokens) and tokens[pos] != ";":
                t = tokens[pos]
                pos += 1
                if t == "(":
                    vals.append(parse_list())
                elif t == "}":
                    pos -= 1
                    break
                else:
                    vals.append(t)
            if pos < len(tokens) and tokens[pos] == ";":
                pos += 1
            d[key.strip('"')] = vals
        return d

    return parse_block()


def read_foam_dict(path):
    with open(path, errors="replace") as f:
        return parse_foam_dict(f.read())


def dict_get(d, dotted):
    cur = d
    for part in dotted.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return None
        cur = cur[part]
    return cur


def _scalar(v):
    try:
        if isinstance(v, list) and len(v) == 1:
            return float(v[0])
    except (TypeError, ValueError):
        pass
    return None


def _vector(v):
    try:
        if isinstance(v, list):
            if len(v) == 1 and isinstance(v[0], list) and len(v[0]) == 3:
                return [float(x) for x in v[0]]
            if len(v) == 2 and v[0] == "uniform" and isinstance(v[1], list):
                return [float(x) for x in v[1]]
    except (TypeError, ValueError):
        pass
    return None


# ---- the facts of a run, for captions -----------------------------------------------------

def _mesh_name(run):
    owner = os.path.join(run, "constant", "polyMesh", "owner")
    try:
        with open(owner, errors="replace") as f:
            head = f.read(2000)
    except OSError:
        return None
    m = re.search(r"nCells:\s*(\d+)", head)
    if not m:
        return None
    n = int(m.group(1))
    return MESH_CELLS.get(n, f"{n} cells")


def run_info(run, quiet=False):
    """Velocity (m/s), aspect ratio, drag law, mesh, simulated time (s) and the particle
    properties of a run, from (first found wins) `erodem-run.json`, `erodem-study.json`,
    constant/demProperties, 0/include/inletConditions or 0/U, the mesh's cell count and the
    latest summary.json. Missing facts are None, with one warning each unless `quiet`."""
    info = {"velocity": None, "aspect_ratio": None, "drag": None, "mesh": None, "simulated_time": None,
            "diameter": None, "density": None, "viscosity": None, "shape": None}
    for name in ("erodem-run.json", "erodem-study.json"):
        p = os.path.join(run, name)
        if os.path.isfile(p):
            try:
                with open(p) as f:
                    j = json.load(f)
                aliases = {"velocity": ("velocity", "inlet_velocity", "U"),
                           "aspect_ratio": ("aspect_ratio", "aspectRatio", "Ar"),
                           "drag": ("drag", "drag_law", "dragLaw"), "mesh": ("mesh",)}
                for k, names in aliases.items():
                    for k_json in names:
                        if info[k] is None and isinstance(j, dict) and j.get(k_json) is not None:
                            info[k] = j[k_json]
            except (OSError, json.JSONDecodeError):
                warn(f"{p}: not valid JSON, ignored")
    dem_path = os.path.join(run, "constant", "demProperties")
    if os.path.isfile(dem_path):
        dem = read_foam_dict(dem_path)
        shape = dict_get(dem, "particles.shape")
        shape = shape[0] if shape else "sphere"
        info["shape"] = shape
        if info["aspect_ratio"] is None:
            ar = _scalar(dict_get(dem, "particles.aspectRatio"))
            info["aspect_ratio"] = 1.0 if shape == "sphere" else (ar if ar is not None else 2.0)
        if info["drag"] is None:
            drag = dict_get(dem, "fluid.forces.drag")
            info["drag"] = drag[0] if drag else "HaiderLevenspiel"
        info["diameter"] = _scalar(dict_get(dem, "particles.diameter")) or 1e-3
        info["density"] = _scalar(dict_get(dem, "particles.density")) or 3000.0
        info["viscosity"] = _scalar(dict_get(dem, "fluid.mu")) or 1.003e-3
        ftype = dict_get(dem, "fluid.type")
        if info["velocity"] is None and ftype and ftype[0] == "uniform":
            u = _vector(dict_get(dem, "fluid.U"))
            if u:
                info["velocity"] = math.sqrt(sum(c * c for c in u))
    if info["velocity"] is None:
        for p in (os.path.join(run, "0", "include", "inletConditions"), os.path.join(run, "0", "U")):
            if not os.path.isfile(p):
                continue
            d = read_foam_dict(p)
            u = _vector(d.get("Uinlet")) or _vector(dict_get(d, "boundaryField.inlet.value"))
            if u:
                info["velocity"] = math.sqrt(sum(c * c for c in u))
                break
    if info["mesh"] is None:
        info["mesh"] = _mesh_name(run)
    try:
        info["simulated_time"] = float(read_summary(run)["simulated_time"])
    except PostError:
        times = [t for t in time_dirs(run) if float(t) > 0]
        info["simulated_time"] = float(times[-1]) if times else None
    if not quiet:
        for k in ("velocity", "aspect_ratio", "drag", "mesh", "simulated_time"):
            if info[k] is None:
                warn(f"{run}: {k} not found (erodem-run.json, constant/demProperties, 0/U): shown as unknown")
    return info


def fmt(v, spec):
    return "unknown" if v is None else format(v, spec)


def caption(info, run=None):
    """One line naming the run: velocity, Ar, drag law, mesh, simulated time."""
    s = (f"U = {fmt(info['velocity'], 'g')} m/s, Ar = {fmt(info['aspect_ratio'], 'g')}, "
         f"drag {info['drag'] or 'unknown'}, mesh {info['mesh'] or 'unknown'}, "
         f"t = {fmt(info['simulated_time'], '.4g')} s")
    if run:
        s += f"  [{os.path.basename(os.path.normpath(run))}]"
    return s


def short_label(info):
    return (f"U={fmt(info['velocity'], 'g')} Ar={fmt(info['aspect_ratio'], 'g')} "
            f"{info['drag'] or '?'}")


def stokes_number(run, info, summary):
    """St from summary.json's `stokes` when the engine wrote it, else rho_p d^2 U / (18 mu D)
    from demProperties (cylinder diameter d, docs/erosion.md) and the run's velocity."""
    st = summary.get("stokes") if summary else None
    if isinstance(st, dict) and st.get("stokes_number") is not None:
        return float(st["stokes_number"]), "summary.json"
    if None in (info.get("density"), info.get("diameter"), info.get("viscosity"), info.get("velocity")):
        return None, "unknown"
    st = info["density"] * info["diameter"] ** 2 * info["velocity"] / (18 * info["viscosity"] * PIPE_DIAMETER)
    return st, "demProperties"


def stokes_number_length(info):
    """The paper's St = rho_p d^2 U / (18 mu D) with d the particle's length L = Ar d (the
    cylinder's height; the diameter for a sphere): the reading of d that puts the paper's
    critical St = 113.7 at its 6 m/s (docs/postprocessing.md, "Stokes number"); None when a
    property is unknown."""
    if None in (info.get("density"), info.get("diameter"), info.get("viscosity"), info.get("velocity"),
                info.get("aspect_ratio")):
        return None
    length = info["diameter"] * max(float(info["aspect_ratio"]), 1.0)
    return info["density"] * length ** 2 * info["velocity"] / (18 * info["viscosity"] * PIPE_DIAMETER)


def parse_size(text):
    m = re.fullmatch(r"(\d+)x(\d+)", text or "")
    if not m:
        raise PostError(f"--size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 1600x1000")
    return int(m.group(1)), int(m.group(2))
