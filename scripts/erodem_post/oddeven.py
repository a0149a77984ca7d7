"""The odd-even (cell-to-cell alternating) component of the axial cell velocity, layer by layer,
of a case whose mesh is layers of cells stacked along z (the packedBed validation case;
docs/validation.md "packedBed", the odd-even finding).

    PYTHONPATH=scripts python -m erodem_post.oddeven CASE TIME [TIME...]

Needs CASE/TIME/U, p and (optionally) alpha, and the cell centres CASE/TIME/C (write them
with `postProcess -func writeCellCentres -time TIME`; the mesh is static, so one C may be
copied to the other times). Cells are grouped into layers by the z of their centre and into
columns by x, y. Per layer k, from the bottom: the layer means of alpha, U_z and alpha U_z,
and of a_k = (-1)^k (2 U_k - U_{k-1} - U_{k+1}) / 4 over the columns (mean and rms): a for a
profile c + a (-1)^k, 0 for any linear one; the same of p (kinematic). The first and the last
layer have no a. a_rec: the same a of the face-reconstructed U_z (what the particles sample with
`fluid { velocity faceReconstructed; }`, docs/sampling.md): on layers whose side faces are
vertical and whose centres are midway between their faces, its z component is per column the
mean of the two z faces' linear interpolations, (U_{k-1} + 2 U_k + U_{k+1}) / 4, with the cell's
own U_z on the bottom and top faces (inlet, outlet).
"""
import os
import re
import sys

import numpy as np

PROG = "erodem_post.oddeven"


class FieldError(Exception):
    pass


def read_internal(path):
    """The internalField of an ascii OpenFOAM vol field: an (n,) or (n, 3) array, or the
    string of a uniform value."""
    if not os.path.isfile(path):
        raise FieldError(f"{path}: no such file")
    text = open(path).read()
    m = re.search(r"internalField\s+(uniform|nonuniform)", text)
    if m is None:
        raise FieldError(f"{path}: no internalField (an ascii volField is needed)")
    if m.group(1) == "uniform":
        return re.search(r"internalField\s+uniform\s+([^;]+);", text).group(1)
    i = text.index("(", m.end())
    n = int(text[m.end():i].split()[-1])
    body = text[i + 1:]
    if body.lstrip().startswith("("):
        rows = re.findall(r"\(([^()]*)\)", body[:body.index("\n)")])[:n]
        arr = np.array([[float(x) for x in r.split()] for r in rows])
    else:
        arr = np.array(body[:body.index(")")].split()[:n], dtype=float)
    if len(arr) != n:
        raise FieldError(f"{path}: internalField has {len(arr)} values, its header says {n}")
    return arr


def field(case, time, name, n, default=None):
    path = os.path.join(case, time, name)
    if default is not None and not os.path.isfile(path):
        return np.full(n, default)
    a = read_internal(path)
    if isinstance(a, str):
        v = [float(x) for x in a.strip("() ").split()]
        return np.tile(np.array(v), (n, 1)) if len(v) == 3 else np.full(n, v[0])
    if len(a) != n:
        raise FieldError(f"{path}: {len(a)} values for {n} cells (C)")
    return a


def layers(case, time):
    """Rows (k, z [m], alpha, U_z, alpha U_z, a mean, a rms, a of p) per layer."""
    centres = os.path.join(case, time, "C")
    if not os.path.isfile(centres):
        raise FieldError(f"{centres}: no cell centres; run `postProcess -func writeCellCentres -time {time}` in {case}")
    C = read_internal(centres)
    n = len(C)
    U = field(case, time, "U", n)
    p = field(case, time, "p", n)
    alpha = field(case, time, "alpha", n, default=1.0)
    z = np.round(C[:, 2], 9)
    zs = np.unique(z)
    k_of = np.searchsorted(zs, z)
    cols = {}
    for i, key in enumerate(zip(np.round(C[:, 0], 9), np.round(C[:, 1], 9))):
        cols.setdefault(key, [None] * len(zs))[k_of[i]] = i
    if any(None in c for c in cols.values()):
        raise FieldError(f"{centres}: the cells are not columns of equal x, y through every layer")
    grid = np.array(list(cols.values()))
    uz, al, pp = U[grid, 2], alpha[grid], p[grid]
    sign = (-1.0) ** np.arange(len(zs))

    def alternating(f):
        a = np.full(f.shape, np.nan)
        a[:, 1:-1] = sign[1:-1] * (2 * f[:, 1:-1] - f[:, :-2] - f[:, 2:]) / 4
        return a

    a, ap = alternating(uz), alternating(pp)
    a_rec = alternating(reconstructed_z(uz))
    rows = []
    for k in range(len(zs)):
        inner = 0 < k < len(zs) - 1
        rows.append((k, zs[k], al[:, k].mean(), uz[:, k].mean(), (al * uz)[:, k].mean(),
                     a[:, k].mean() if inner else float("nan"),
                     np.sqrt((a[:, k] ** 2).mean()) if inner else float("nan"),
                     ap[:, k].mean() if inner else float("nan"),
                     a_rec[:, k].mean() if inner else float("nan")))
    return grid.shape[0], rows


def reconstructed_z(f):
    """Per column (rows of f, layers along axis 1) the mean of the two z faces' values, the
    faces between layers the mean of their two cells, the bottom and top faces the cell's own."""
    faces = np.concatenate([f[:, :1], (f[:, 1:] + f[:, :-1]) / 2, f[:, -1:]], axis=1)
    return (faces[:, 1:] + faces[:, :-1]) / 2


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    case = argv[0]
    for time in argv[1:]:
        try:
            ncols, rows = layers(case, time)
        except FieldError as e:
            print(f"{PROG}: error: {e}", file=sys.stderr)
            return 1
        print(f"# {case} time {time}: {ncols} columns x {len(rows)} layers")
        print("# k z[mm] alpha U_z[m/s] alphaU_z[m/s] a_mean[m/s] a_rms[m/s] a_p[m2/s2] a_rec[m/s]")
        for k, z, al, uz, auz, am, ar, ap, arec in rows:
            print(f"{k:2d} {z * 1e3:7.2f} {al:6.3f} {uz:9.5f} {auz:9.5f} {am:9.5f} {ar:9.5f} {ap:10.3e} {arec:10.3e}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
