"""scripts/study-dem-runner: a quick, real DEM-only run of the elbow for the study runner
(`scripts/study --runner scripts/study-dem-runner`): no CFD, the fluid is uniform at the inlet
velocity along +x (erodem dem's `fluid { type uniform; }`). Run inside a copy of foam-case/elbow:
meshes it (makeBlockMeshDict.py + blockMesh), writes constant/demProperties, runs `erodem dem`.

Particles: a lattice of `--particles` bodies just upstream of the bend moving with the fluid,
plus injection at the inlet. Takes the study's options (--velocity --aspect-ratio --drag
--end-time --mesh) and its own (--particles, --clump-spheres, --lift, --time-step, --output-interval).
"""
import argparse
import math
import os
import shutil
import subprocess
import sys

from .common import PostError, main_guard

HEADER = "FoamFile { version 2.0; format ascii; class dictionary; object demProperties; }\n"


def lattice(n, diameter, velocity, length):
    """Up to n positions in the inlet leg, x in [-0.04, -0.005] m, inside radius 13 mm, spaced
    so that bodies of bounding length `length` do not overlap."""
    step = max(5e-3, 1.5 * length)
    pts = []
    xs = [-0.005 - i * step for i in range(int(0.035 / step) + 1)]
    grid = [i * step for i in range(-int(0.013 / step), int(0.013 / step) + 1)]
    for x in xs:
        for y in grid:
            for z in grid:
                if math.hypot(y, z) < 0.013 - length and len(pts) < n:
                    pts.append((x, y, z))
    return [f"{{ position ({x:.6g} {y:.6g} {z:.6g}); velocity ({velocity:g} 0 0); axis (1 0 0); }}" for x, y, z in pts]


def dem_properties(a):
    d = 1e-3
    if a.aspect_ratio == 1:
        shape = f"particles {{ shape sphere; diameter {d:g}; density 3000; }}"
        length = d
    else:
        clump = f" clumpSpheres {a.clump_spheres};" if a.clump_spheres else ""
        shape = (f"particles {{ shape cylinder; diameter {d:g}; aspectRatio {a.aspect_ratio:g};{clump} "
                 f"density 3000; }}")
        length = d * a.aspect_ratio
    lift = f" lift {a.lift};" if a.lift else ""
    pts = lattice(a.particles, d, a.velocity, length)
    interval = a.output_interval or a.end_time / 20
    return (HEADER + f"timeStep {a.time_step:g};\nendTime {a.end_time:g};\n{shape}\n"
            f"fluid {{ type uniform; U ({a.velocity:g} 0 0); forces {{ drag {a.drag};{lift} }} }}\n"
            f"injection {{ patch inlet; massFlowRate {a.mass_flow_rate:g}; velocity fluid; seed {a.seed}; }}\n"
            f"initialParticles ( {' '.join(pts)} );\noutlets (outlet);\noutput {{ interval {interval:g}; }}\n")


def erodem_binary():
    if os.environ.get("ERODEM_BIN"):
        return os.environ["ERODEM_BIN"]
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    for p in ("target/release/erodem", "target/debug/erodem"):
        if os.path.isfile(os.path.join(here, p)):
            return os.path.join(here, p)
    found = shutil.which("erodem")
    if not found:
        raise PostError("erodem binary not found: set ERODEM_BIN or run `cargo build --release`")
    return found


def check(cmd, log):
    print("+ " + " ".join(cmd), flush=True)
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       env=dict(os.environ, WM_PROJECT_DIR=os.environ.get("WM_PROJECT_DIR", "/usr/share/openfoam")))
    with open(log, "w") as f:
        f.write(r.stdout)
    if r.returncode != 0:
        tail = r.stdout.strip().splitlines()[-5:]
        raise PostError(f"{cmd[0]} failed (exit {r.returncode}), {log}: " + " | ".join(tail))


def run(a):
    if not os.path.isfile("makeBlockMeshDict.py"):
        raise PostError(f"{os.getcwd()}: no makeBlockMeshDict.py here (run inside a copy of foam-case/elbow)")
    # blockMesh reads the steady switch files, which the case does not track (caseFunctions)
    check(["bash", "-c", ". ./caseFunctions && write_switch simple"], "log.writeSwitch")
    check([sys.executable, "makeBlockMeshDict.py", a.mesh], "log.makeBlockMeshDict")
    check(["blockMesh"], "log.blockMesh")
    with open(os.path.join("constant", "demProperties"), "w") as f:
        f.write(dem_properties(a))
    print("+ erodem dem .", flush=True)
    r = subprocess.run([erodem_binary(), "dem", ".", "--threads", str(a.threads)])
    if r.returncode != 0:
        raise PostError(f"erodem dem failed (exit {r.returncode})")
    return 0


def main():
    p = argparse.ArgumentParser(prog="scripts/study-dem-runner", description=__doc__.split("\n\n")[0])
    p.add_argument("--velocity", type=float, required=True, help="fluid velocity along +x, m/s")
    p.add_argument("--aspect-ratio", type=float, default=1.0, help="L/d; 1 = sphere")
    p.add_argument("--drag", default="HaiderLevenspiel")
    p.add_argument("--end-time", type=float, default=0.05, help="s")
    p.add_argument("--mesh", default="coarse", choices=["coarse", "paper"])
    p.add_argument("--particles", type=int, default=30, help="initial bodies upstream of the bend")
    p.add_argument("--clump-spheres", type=int, help="spheres per cylinder clump (default Table 1)")
    p.add_argument("--lift", help="lift model (e.g. none; default the engine's)")
    p.add_argument("--time-step", type=float, default=1e-6, help="s")
    p.add_argument("--output-interval", type=float, help="s (default end time / 20)")
    p.add_argument("--mass-flow-rate", "--mass-flow", dest="mass_flow_rate", type=float, default=1.5e-4,
                   help="injection at the inlet, kg/s (--mass-flow: the name scripts/study passes)")
    p.add_argument("--seed", type=int, default=1, help="the injector's random seed")
    p.add_argument("--threads", type=int, default=1)
    a = p.parse_args()
    main_guard("study-dem-runner", lambda: run(a))


if __name__ == "__main__":
    main()
