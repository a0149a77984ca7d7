"""scripts/post: the figures of one or more erodem runs, and of the validation cases
(docs/postprocessing.md)."""
import argparse
import os

from .common import main_guard, parse_size

PROG = "post"


def _out_default(args):
    if getattr(args, "out", None):
        return args.out
    first = args.runs[0] if hasattr(args, "runs") else args.run
    return os.path.join(first, "postProcessing", "figures")


def build_parser():
    p = argparse.ArgumentParser(prog="scripts/post", description="Figures of erodem runs (paper Jin et al. 2023).")
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp, size, many=True):
        if many:
            sp.add_argument("runs", nargs="+", metavar="RUN", help="run (case) directories")
        else:
            sp.add_argument("run", metavar="RUN", help="run (case) directory")
        sp.add_argument("--out", help="output folder (default RUN/postProcessing/figures)")
        sp.add_argument("--size", default=size, help=f"PNG size WIDTHxHEIGHT in pixels (default {size})")

    sp = sub.add_parser("erosion3d", help="3D erosion rate on the wall + particle trajectories (Fig. 11)")
    common(sp, "1600x1000", many=False)
    sp.add_argument("--time", help="output time folder (default the latest)")
    sp.add_argument("--output", help="PNG path (default OUT/fig11_erosion3d.png)")
    sp.add_argument("--no-cut", dest="cut", action="store_false",
                    help="show the whole wall (default: the inner half of the elbow cut away)")
    sp.add_argument("--bend-radius", type=float, default=0.136, help="bend centreline radius R, m, for the cut")
    sp.add_argument("--no-trajectories", dest="trajectories", action="store_false")
    sp.add_argument("--max-trajectories", type=int, default=300)

    sp = sub.add_parser("profiles", help="bend-angle and sector profiles (Fig. 10, 15, 17)")
    common(sp, "1800x700")
    sp.add_argument("--time", help="postProcessing/erosion time folder (default the latest)")

    sp = sub.add_parser("table3", help="Table 3 as Markdown and PNG")
    common(sp, "1400x500")

    sp = sub.add_parser("poincare", help="cross-section Poincaré map of particle positions (Fig. 7)")
    common(sp, "900x900", many=False)
    from .poincare import add_arguments
    add_arguments(sp)

    sp = sub.add_parser("sweep", help="across runs: Fig. 9 (velocity), Fig. 14 (Ar), Fig. 12 (lambda vs St)")
    common(sp, "1200x800")

    sp = sub.add_parser("validation", help="one figure per finished validation case (foam-case/validation, docs/validation.md)")
    sp.add_argument("root", nargs="?", default=None, metavar="ROOT",
                    help="folder of the cases (default foam-case/validation; scripts/validate --root)")
    sp.add_argument("--case", action="append", dest="cases", metavar="CASE",
                    help="a case to draw (repeatable; default every case with a finished run)")
    sp.add_argument("--out", help="output folder (default ROOT)")

    sp = sub.add_parser("all", help="every single-run figure of one run (erosion3d, profiles, table3, poincare)")
    common(sp, "", many=False)
    return p


def dispatch(args):
    if args.command == "validation":
        from . import validate
        return validate.post(args.root, args.cases, args.out)
    args.out = _out_default(args)
    if args.command == "all":
        return _all(args)
    args.size = parse_size(args.size)
    if args.command == "erosion3d":
        from . import erosion3d
        args.output = args.output or os.path.join(args.out, "fig11_erosion3d.png")
        return erosion3d.run(args)
    if args.command == "profiles":
        from . import profiles
        return profiles.run(args)
    if args.command == "table3":
        from . import table3
        return table3.run(args)
    if args.command == "poincare":
        from . import poincare
        args.theta = args.theta or [45.0]
        return poincare.run(args)
    if args.command == "sweep":
        from . import sweep
        return sweep.run(args)
    raise AssertionError(args.command)


def _all(args):
    parser = build_parser()
    run, out = args.run, args.out
    for argv in (["erosion3d", run, "--out", out], ["profiles", run, "--out", out], ["table3", run, "--out", out],
                 ["poincare", run, "--out", out]):
        dispatch(parser.parse_args(argv))
    return 0


def main():
    args = build_parser().parse_args()
    main_guard(PROG, lambda: dispatch(args))


if __name__ == "__main__":
    main()
