"""Projected wall time of coupled elbow runs: `scripts/study` prints it before it starts
(docs/postprocessing.md, "Projected time"). A model, not a measurement: its inputs are the
figures measured on the 2-core machine named below, and a study's finished runs rescale it.

Per run on one particle thread:
    T = setup(mesh) + (end_time / dt_f(mesh)) * t_f(mesh) + S * t_cs(Ar)
with S the clump-steps, the integral over the run of the clumps in the pipe divided by the DEM
step: clumps enter at n = mass_flow / m_clump per second and stay for the residence time
tau = k * L / U (L the pipe's centreline, k the measured slip factor), so
    S = n * T_e**2 / 2 / dt          if T_e <= tau (the pipe still filling)
    S = n * tau * (T_e - tau / 2) / dt   otherwise.
"""

import math

# Geometry (docs/elbow-case.md): two legs of 15 D and a 90-degree bend of radius 4 D.
D = 0.034
PIPE_LENGTH = 2 * 15 * D + math.pi / 2 * 4 * D  # 1.2336 m
# Residence over L / U, measured on the real-workload deck (docs/coupling.md, "The real
# workload"): 14,000 Ar 2 clumps in the pipe at 42,450 per second injected at 4 m/s is 0.33 s,
# against L / U = 0.308 s (the clumps slide along the bottom, slower than the water).
SLIP_FACTOR = 1.07
# Clumps: cylinders of d = 1 mm, L = Ar d (Ar 1 a 1 mm sphere), 3000 kg/m3 (Allrun's defaults);
# sub-spheres per clump from the paper's Table 1 (Allrun --help).
DIAMETER = 1e-3
DENSITY = 3000.0
SPHERES = {1: 1, 2: 143, 3: 207, 4: 296}
# Seconds per clump-step on one thread, real-workload deck (Ar 2, 0.2 kg/s at 4 m/s, coarse
# mesh): 4.08e5 effective clump-steps/s (docs/coupling.md, 1 thread, commit 5b77d4c). Other
# aspect ratios: scaled by their sub-sphere counts (the per-sphere stages, fluid forces, sphere
# positions and wall contacts, are most of the step); Ar 1: an assumption, a tenth of Ar 2 (its
# deck was never generated).
T_CLUMP_STEP_AR2 = 1.0 / 4.08e5
T_CLUMP_STEP_AR1 = 0.1 * T_CLUMP_STEP_AR2
# Fluid: the PIMPLE loop per fluid step, serial (docs/parallel.md, scripts/bench-parallel,
# commit d3ca936), the Allrun's fluid steps; setup: blockMesh, checkMesh and the steady solve
# (docs/elbow-case.md: 35 s for 237 simpleFoam iterations on the coarse mesh; the paper mesh
# scaled by its cells and iterations, an assumption).
FLUID_STEP = {"coarse": 0.171, "paper": 1.205}
FLUID_DT = {"coarse": 5e-4, "paper": 1e-4}
SETUP = {"coarse": 40.0, "paper": 40.0 * 5 * 2}
DEM_DT = 1e-6
# The first Ar 2 clumps crossed the bend's outlet 0.19 s after the injection began at 4 m/s
# (the deck's fill, docs/coupling.md), scaled here as 1 / U (an assumption).
BEND_ARRIVAL_AT_4 = 0.19
ALLRUN_MASS_FLOW = 0.05  # Allrun's default feed, kg/s


def clump_mass(ar):
    v = math.pi / 6 * DIAMETER ** 3 if ar <= 1 else math.pi / 4 * DIAMETER ** 2 * ar * DIAMETER
    return DENSITY * v


def clump_step_seconds(ar):
    ar = int(round(ar))
    if ar <= 1:
        return T_CLUMP_STEP_AR1
    return T_CLUMP_STEP_AR2 * SPHERES.get(ar, SPHERES[4] * ar / 4) / SPHERES[2]


def clump_steps(mass_flow, ar, velocity, end_time, dem_dt=DEM_DT):
    """Clump-steps of a run (the integral above), and the clumps in the pipe at its end."""
    rate = mass_flow / clump_mass(ar)
    tau = SLIP_FACTOR * PIPE_LENGTH / velocity
    if end_time <= tau:
        return rate * end_time ** 2 / 2 / dem_dt, rate * end_time
    return rate * tau * (end_time - tau / 2) / dem_dt, rate * tau


def run_seconds(mass_flow, ar, velocity, end_time, mesh):
    """Projected wall seconds of one run, and its parts (setup, fluid, particles; and the
    clumps in the pipe at its end, not a time)."""
    steps, at_end = clump_steps(mass_flow, ar, velocity, end_time)
    parts = {
        "setup": SETUP[mesh],
        "fluid": end_time / FLUID_DT[mesh] * FLUID_STEP[mesh],
        "particles": steps * clump_step_seconds(ar),
    }
    total = sum(parts.values())
    parts["clumps_at_end"] = at_end
    return total, parts


def steady_end_time(velocity):
    """The shortest run whose clumps through the bend are half of those injected in its first
    half (issue 14's steady passage): with injection at a constant rate and every clump taking
    t_b to cross the bend, through(T) = n (T - t_b) >= n T / 4, so T >= 4/3 t_b."""
    return 4.0 / 3.0 * BEND_ARRIVAL_AT_4 * 4.0 / velocity


def hours(s):
    return f"{s / 3600:.1f} h" if s >= 3600 else f"{s / 60:.0f} min"


def calibration(finished):
    """The ratio of measured to projected seconds over a study's finished runs
    [(measured, projected), ...], or None without any."""
    pairs = [(m, p) for m, p in finished if m and p]
    if not pairs:
        return None
    return sum(m for m, _ in pairs) / sum(p for _, p in pairs)
