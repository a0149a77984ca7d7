"""Validation cases of foam-case/validation (docs/validation.md): run each case's Allrun, compare
what it measured with its published or analytic reference, print one line per checked quantity,
draw one figure per case, and write foam-case/validation/summary.json, a list of
{"case", "quantity", "unit", "measured", "reference", "tolerance", "holds"}.

The references are computed here, independently of erodem's Rust code.
"""

import argparse
import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VALIDATION = ROOT / "foam-case" / "validation"
CASES = ["settling", "clumpSettling", "elbowPressureDrop", "pipe", "packedBedReduced", "packedBed"]
# False: read the runs already in the cases' folders instead of running them (scripts/post
# validation, through evaluate).
RERUN = True

# ---- the particle's own balance, shared by the settling cases ----
def balance_ode(weight, m_eff, drag, times):
    """m_eff dv/dt = weight - drag(v) from rest, by RK4 at 1e-6 s: the velocities [m/s] at
    `times` [s] and the terminal velocity (drag(v_t) = weight, by bisection)."""
    lo, hi = 0.0, 10.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if drag(mid) < weight else (lo, mid)
    acc = lambda v: (weight - drag(v)) / m_eff
    h, v, t, out = 1e-6, 0.0, 0.0, []
    for target in sorted(times):
        while t < target - 0.5 * h:
            step = min(h, target - t)
            k1 = acc(v)
            k2 = acc(v + 0.5 * step * k1)
            k3 = acc(v + 0.5 * step * k2)
            k4 = acc(v + step * k3)
            v += step / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += step
        out.append(v)
    return out, lo


def haider_levenspiel(re, phi):
    """C_D of Haider & Levenspiel (1989) at sphericity phi (PHYSICS.md)."""
    b1 = math.exp(2.3288 - 6.4581 * phi + 2.4486 * phi ** 2)
    b2 = 0.0964 + 0.5565 * phi
    b3 = math.exp(4.905 - 13.8944 * phi + 18.4222 * phi ** 2 - 10.2599 * phi ** 3)
    b4 = math.exp(1.4681 + 12.2584 * phi - 20.7322 * phi ** 2 + 15.8855 * phi ** 3)
    return 24.0 / re * (1.0 + b1 * re ** b2) + b3 * re / (b4 + re)


def ganser(re, phi, dn_over_dv=None):
    """C_D of Ganser (1993), K1 isometric or from d_n/d_v (PHYSICS.md)."""
    k1 = 3.0 / (1.0 + 2.0 * phi ** -0.5) if dn_over_dv is None else 3.0 / (dn_over_dv + 2.0 * phi ** -0.5)
    k2 = 10.0 ** (1.8148 * (-math.log10(phi)) ** 0.5743)
    x = re * k1 * k2
    return k2 * (24.0 / x * (1.0 + 0.1118 * x ** 0.6567) + 0.4305 / (1.0 + 3305.0 / x))


def drag_force(cd_of_re, rho_f, mu, d):
    """|F_d|(v) = 1/2 C_D(Re) rho_f (pi d²/4) v², Re = rho_f d v / mu (alpha_f = 1)."""
    def f(v):
        if v <= 0.0:
            return 0.0
        return 0.5 * cd_of_re(rho_f * d * v / mu) * rho_f * math.pi * d * d / 4.0 * v * v
    return f


# ---- settling: one sphere from rest in a quiescent fluid (CFDEMcoupling's settlingTestMPI) ----
SETTLING = {"d": 1e-4, "rho_p": 3000.0, "rho_f": 10.0, "nu": 1e-5, "g": 9.81}
SETTLING_LAWS = {
    # Schiller & Naumann (1933); C_D = 0.44 above Re 1000.
    "SchillerNaumann": lambda re: 24.0 / re * (1.0 + 0.15 * re ** 0.687) if re < 1000.0 else 0.44,
    "HaiderLevenspiel": lambda re: haider_levenspiel(re, 1.0),
}


def settling_ode(law, times):
    """The drag law's own balance, m dv/dt = (rho_p - rho_f) V g - F_d(v) (no virtual mass, as
    the case): velocities at `times` and the terminal velocity."""
    p = SETTLING
    vol = math.pi * p["d"] ** 3 / 6.0
    drag = drag_force(SETTLING_LAWS[law], p["rho_f"], p["nu"] * p["rho_f"], p["d"])
    return balance_ode((p["rho_p"] - p["rho_f"]) * vol * p["g"], p["rho_p"] * vol, drag, times)


# ---- clumpSettling: Table 1's Ar 2 clump from rest in still water, axis horizontal ----
# The ideal cylinder d 1 mm, L 2 mm (the clump's volume is the cylinder's to 8e-6): d_v =
# (1.5 d² L)^(1/3), phi = 0.832 (PHYSICS.md), d_n of the broadside view sqrt(4 d L / pi).
CLUMP = {"d": 1e-3, "L": 2e-3, "rho_p": 3000.0, "rho_f": 998.2, "mu": 1.003e-3, "g": 9.81, "c_vm": 0.5}
CLUMP_RUNS = {
    "HaiderLevenspiel": ["--drag", "HaiderLevenspiel"],
    "Ganser": ["--drag", "Ganser"],
    "GanserProjectedArea": ["--drag", "Ganser", "--ganser-k1", "projectedArea"],
}


def clump_ode(law, times):
    """(m + C_vm rho_f V) dv/dt = (rho_p - rho_f) V g - F_d(v): the case has virtual mass on."""
    p = CLUMP
    d, length = p["d"], p["L"]
    vol = math.pi * d * d * length / 4.0
    dv = (1.5 * d * d * length) ** (1.0 / 3.0)
    area = 2.0 * math.pi * (d / 2.0) ** 2 + math.pi * d * length
    phi = math.pi * dv * dv / area
    dn = math.sqrt(4.0 * d * length / math.pi)
    cd = {
        "HaiderLevenspiel": lambda re: haider_levenspiel(re, phi),
        "Ganser": lambda re: ganser(re, phi),
        "GanserProjectedArea": lambda re: ganser(re, phi, dn / dv),
    }[law]
    drag = drag_force(cd, p["rho_f"], p["mu"], dv)
    return balance_ode((p["rho_p"] - p["rho_f"]) * vol * p["g"], (p["rho_p"] + p["c_vm"] * p["rho_f"]) * vol, drag, times)


# ---- elbowPressureDrop: the elbow's steady water flow at 4 m/s (foam-case/elbow, no particles) ----
ELBOW = {"D": 0.034, "R_over_D": 4.0, "straight_D": 30.0, "U": 4.0, "rho": 998.2, "mu": 1.003e-3}


def haaland_smooth(re):
    """Darcy friction factor of a smooth pipe by Haaland (1983), 1/sqrt(f) = -1.8 log10(6.9/Re)."""
    return (-1.8 * math.log10(6.9 / re)) ** -2


def elbow_reference():
    """Darcy-Weisbach over the 30 D of straight pipe with the smooth-pipe friction factor of
    Haaland (1983), plus the loss coefficient of the 90-degree bend of R/D = 4 by Rennels &
    Hudson (2012, Pipe Flow; the bend's own friction included): the pressure drop [Pa], with f
    and K."""
    e = ELBOW
    re = e["rho"] * e["U"] * e["D"] / e["mu"]
    f = haaland_smooth(re)
    theta, rd = math.pi / 2.0, e["R_over_D"]
    s = math.sin(theta / 2.0)
    k = f * theta * rd + (0.10 + 2.4 * f) * s + 6.6 * f * (math.sqrt(s) + s) / rd ** (4.0 * theta / math.pi)
    return (f * e["straight_D"] + k) * 0.5 * e["rho"] * e["U"] ** 2, f, k, re


def shipped_copy(src, dst):
    """The files git ships under `src` (never what an earlier run left there) copied to `dst`."""
    import shutil
    listed = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z", "--cached", "--others", "--exclude-standard", "--", str(src.relative_to(ROOT))],
                            capture_output=True, check=True).stdout.split(b"\0")
    if dst.exists():
        shutil.rmtree(dst)
    for name in filter(None, listed):
        rel = Path(name.decode()).relative_to(src.relative_to(ROOT))
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name.decode(), dst / rel)


def validate_elbow_pressure_drop(root, figures):
    """The coarse elbow's steady pressure drop (simpleFoam, realizable k-epsilon, standard wall
    functions) against the smooth-pipe and bend-loss correlations."""
    run = root / "elbowPressureDrop"
    if RERUN:
        shipped_copy(ROOT / "foam-case" / "elbow", run)
        env = dict(os.environ, ERODEM_ROOT=str(ROOT))
        cmd = [str(run / "Allrun"), "--no-particles", "--velocity", str(ELBOW["U"])]
        print(f"[validate] {' '.join(cmd)} (a copy of foam-case/elbow)", flush=True)
        done = subprocess.run(cmd, env=env, capture_output=True, text=True)
        print(done.stdout + done.stderr, end="", flush=True)
        if done.returncode != 0:
            raise SystemExit(f"validate: the elbow's Allrun failed (exit {done.returncode}); its logs are in {run}")

    def last(name):
        rows = [l.split() for l in open(run / "postProcessing" / name / "0" / "surfaceFieldValue.dat") if not l.startswith("#") and l.strip()]
        return float(rows[-1][1])

    dp = (last("pressureInlet") - last("pressureOutlet")) * ELBOW["rho"]
    ref, f, k, re = elbow_reference()
    print(f"[validate] elbowPressureDrop: Re {re:.0f}, Haaland f {f:.5f}, Rennels-Hudson K {k:.3f}: {ref:.1f} Pa; CFD {dp:.1f} Pa", flush=True)
    # Tolerance 5 %: the smooth-pipe correlations differ by 1-2 % (Blasius 1.6 % below Haaland),
    # the bend-loss coefficients by 4 % (Ito 1960: 0.207 against 0.215), the uniform inlet
    # profile adds a few % of developing-flow loss, and wall functions at y+ ~ 50 carry a few %
    # in the wall shear (docs/elbow-case.md).
    if figures:
        draw_bars([("simpleFoam (coarse elbow)", dp), ("Haaland + Rennels-Hudson", ref)], "pressure drop inlet -> outlet [Pa]",
                  "elbowPressureDrop: water at 4 m/s, D 34 mm, R = 4D", Path(figures) / "elbowPressureDrop.png")
    return judged([dict(case="elbowPressureDrop", quantity=f"pressureDrop@{ELBOW['U']:g}", unit="Pa",
                        measured=dp, reference=ref, tolerance=0.05)])


# ---- packedBed: CFDEMcoupling's ErgunTestMPI set-up, the bed's pressure drop against Ergun ----
PACKED = {"d": 1e-3, "rho_p": 2000.0, "rho_f": 10.0, "nu": 1.5e-4, "g": 9.81}
PACKED_HOLDS = [0.002, 0.005, 0.01, 0.02]


def ergun(u, eps, height):
    """Ergun (1952): the pressure drop [Pa] of a fixed bed of height `height` [m], voidage eps,
    spheres of d, at superficial velocity u [m/s]."""
    p = PACKED
    mu, rho, d = p["nu"] * p["rho_f"], p["rho_f"], p["d"]
    return height * (150.0 * mu * (1 - eps) ** 2 * u / (eps ** 3 * d * d) + 1.75 * rho * (1 - eps) * u * u / (eps ** 3 * d))


def ergun_minimum_fluidisation(eps, height, weight):
    """The u at which ergun(u) = A u + B u² equals the bed's buoyant weight per area."""
    quad = 2.0 * (ergun(1.0, eps, height) - 2.0 * ergun(0.5, eps, height))
    lin = ergun(1.0, eps, height) - quad
    return (-lin + math.sqrt(lin * lin + 4.0 * quad * weight)) / (2.0 * quad)


def di_felice_bed(u, eps, height):
    """The pressure drop [Pa] that the case's own drag law gives for a uniform bed: Di Felice's
    F_d = 1/2 C_D rho (pi d²/4) eps^(2-chi) w², w = u/eps, Re = rho d u/mu, with the pressure
    gradient force on the particles (-V grad p; its reaction in the fluid): -eps grad p = n F_d,
    n = (1 - eps)/V_p (docs/void-fraction.md). A diagnostic beside Ergun, not a reference."""
    p = PACKED
    mu, rho, d = p["nu"] * p["rho_f"], p["rho_f"], p["d"]
    re = rho * d * u / mu
    cd = (0.63 + 4.8 / math.sqrt(re)) ** 2
    chi = 3.7 - 0.65 * math.exp(-((1.5 - math.log10(re)) ** 2) / 2.0)
    w = u / eps
    force = 0.5 * cd * rho * math.pi * d * d / 4.0 * eps ** (2.0 - chi) * w * w
    return height * (1 - eps) / (math.pi * d ** 3 / 6.0) * force / eps


def slab_volume(zc, a, z1, z2):
    """Volume [m³] of the spheres of radius a at heights zc (array) between z1 and z2."""
    import numpy as np
    lo = np.clip(z1 - zc, -a, a)
    hi = np.clip(z2 - zc, -a, a)
    return math.pi * (a * a * (hi - lo) - (hi ** 3 - lo ** 3) / 3.0)


def bed_structure(z, area):
    """The settled bed from its sphere centres z [m]: the bulk solid fraction (the spheres' volume
    between 1.5 d above the floor and 1.5 d below the 95th percentile of the centres, over the
    cross-section `area`), the voidage 1 - that, and the height H = V_s/(A (1 - eps)) that holds
    the spheres' whole volume V_s at the bulk fraction (so H (1 - eps) is exact; what the floor's
    and the surface's looser layers add goes into H at the bulk voidage)."""
    import numpy as np
    d = PACKED["d"]
    a = d / 2.0
    top = float(np.percentile(z, 95))
    z1, z2 = 1.5 * d, top - 1.5 * d
    solid = float(slab_volume(z, a, z1, z2).sum()) / (area * (z2 - z1))
    v_s = len(z) * math.pi * d ** 3 / 6.0
    return 1.0 - solid, v_s / (area * solid), (z1, z2)


def surface_dat(run, name):
    """Rows (time, value) of postProcessing/<name>/0/surfaceFieldValue.dat and its area [m²]."""
    area, rows = None, []
    for line in open(run / "postProcessing" / name / "0" / "surfaceFieldValue.dat"):
        if line.startswith("# Area"):
            area = float(line.split(":")[1])
        elif line.strip() and not line.startswith("#"):
            cols = line.split()
            rows.append((float(cols[0]), float(cols[-1])))
    return rows, area


def validate_packed_bed(root, figures, reduced=False):
    """Entries of summary.json for packedBed (or packedBedReduced): one Allrun.

    The bed: measured from particles.csv at the end of settling (no flow yet). The pressure drop
    rho (p_inlet - p_outlet) from the area averages of the kinematic p, averaged over the second
    half of each hold of the inlet velocity; reference the ideal curve min(Ergun(U), W), W =
    N m g (1 - rho_f/rho_p)/A the bed's buoyant weight per area. The minimum fluidisation
    velocity: measured where the fit dP = a U + b U² of the fixed bed (the ramp's rows below
    0.7 W) meets the plateau (the 0.02 m/s hold), against Ergun(U) = W with the bed's own eps
    and H.

    Tolerances (also in the case's README): 15 % on the fixed-bed pressure drop (0.002 and
    0.005 m/s): Ergun's own scatter against the packed-bed data it was fitted to is about
    +-15-20 % (its constant 150 against Carman-Kozeny's 180), and the case's drag law is Di
    Felice's, which with the pressure-gradient force gives 0.9-1.0 times Ergun at eps 0.38-0.44
    (printed: di_felice_bed); 10 % on the fluidised bed (0.02 m/s): the weight is exact, what
    remains is the bed's friction on the wall (Janssen) and the bed not yet expanded; the
    points near U_mf (0.01 m/s) are held to 15 %, the rounding of the curve at the transition;
    20 % on U_mf, which inherits the fixed-bed slope's 15 % and the plateau's."""
    import numpy as np
    name = "packedBedReduced" if reduced else "packedBed"
    run = root / "packedBed"
    run_case(run, ["--reduced"] if reduced else [])
    info = json.loads((run / "erodem-validation.json").read_text())
    p = PACKED
    rows = list(csv.DictReader(open(run / "postProcessing" / "dem" / "particles.csv")))
    times = sorted({float(r["time"]) for r in rows})
    t_bed = max(t for t in times if t <= info["settle"] + 1e-9)
    bed = [r for r in rows if abs(float(r["time"]) - t_bed) < 1e-9]
    z = np.array([float(r["z"]) for r in bed])
    speed = np.array([math.sqrt(sum(float(r[k]) ** 2 for k in ("vx", "vy", "vz"))) for r in bed])
    p_in, area = surface_dat(run, "pressureInlet")
    p_out, _ = surface_dat(run, "pressureOutlet")
    flow, _ = surface_dat(run, "flowOutlet")
    t = np.array([r[0] for r in p_in])
    dp = p["rho_f"] * (np.array([r[1] for r in p_in]) - np.array([r[1] for r in p_out]))
    u_out = np.array([r[1] for r in flow]) / area
    table = np.array(info["inletVelocity"])
    u_in = np.interp(t, table[:, 0], table[:, 1])

    eps, height, bulk = bed_structure(z, area)
    m_p = p["rho_p"] * math.pi * p["d"] ** 3 / 6.0
    weight = len(z) * m_p * p["g"] * (1.0 - p["rho_f"] / p["rho_p"]) / area
    u_mf_ref = ergun_minimum_fluidisation(eps, height, weight)
    print(f"[validate] {name}: {len(z)} spheres at t = {t_bed:g} s (speed rms {math.sqrt((speed ** 2).mean()):.2e}, max {speed.max():.2e} m/s); "
          f"A {area:.6e} m2; bulk voidage {eps:.4f} (z {bulk[0] * 1e3:.2f}-{bulk[1] * 1e3:.2f} mm), bed height {height * 1e3:.3f} mm; "
          f"W {weight:.2f} Pa; Ergun U_mf {u_mf_ref:.5f} m/s", flush=True)

    entries, holds = [], []
    for u in PACKED_HOLDS:
        spans = [(a[0], b[0]) for a, b in zip(table[:-1], table[1:]) if a[1] == b[1] == u]
        if not spans:
            raise SystemExit(f"validate: {run}/erodem-validation.json has no hold at {u} m/s")
        t0, t1 = spans[0]
        sel = (t >= 0.5 * (t0 + t1)) & (t <= t1 + 1e-9)
        measured = float(dp[sel].mean())
        fixed = ergun(u, eps, height)
        ref = min(fixed, weight)
        holds.append((u, measured, float(dp[sel].std())))
        print(f"[validate] {name} at {u:g} m/s: dP {measured:.3f} Pa (sd {dp[sel].std():.3f}), outflow U_s {u_out[sel].mean():.5f} m/s; "
              f"Ergun {fixed:.3f} Pa, W {weight:.3f} Pa, Di Felice's own uniform bed {di_felice_bed(u, eps, height):.3f} Pa", flush=True)
        tol = 0.10 if fixed > 1.5 * weight else 0.15    # fluidised (against W) or fixed / near U_mf
        entries.append(dict(case=name, quantity=f"pressureDrop@{u:g}", unit="Pa", measured=measured, reference=ref, tolerance=tol))

    # The fixed bed's measured curve: dP = a U + b U² through the ramp's rows below 0.7 W.
    ramp = (t > info["settle"]) & (u_in > 0.0015) & (dp < 0.7 * weight)
    coef, *_ = np.linalg.lstsq(np.column_stack([u_in[ramp], u_in[ramp] ** 2]), dp[ramp], rcond=None)
    plateau = holds[-1][1]
    a, b = coef
    u_mf = (-a + math.sqrt(a * a + 4.0 * b * plateau)) / (2.0 * b) if b > 0 else plateau / a
    print(f"[validate] {name}: fixed-bed fit dP = {a:.4g} U + {b:.4g} U^2 ({ramp.sum()} rows), plateau {plateau:.3f} Pa: U_mf {u_mf:.5f} m/s", flush=True)
    entries.append(dict(case=name, quantity="minimumFluidisationVelocity", unit="m/s", measured=u_mf, reference=u_mf_ref, tolerance=0.20))
    if figures:
        draw_packed_bed(name, (t, u_in, dp, info["settle"]), holds, (eps, height, weight, u_mf, u_mf_ref, coef), Path(figures) / f"{name}.png")
    return judged(entries)


def draw_packed_bed(name, series, holds, bed, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    t, u_in, dp, settle = series
    eps, height, weight, u_mf, u_mf_ref, coef = bed
    fig, ax = plt.subplots(figsize=(6, 4))
    sel = t > settle
    ax.plot(u_in[sel] * 1e3, dp[sel], "-", lw=0.6, color="C0", alpha=0.6, label="demPimpleFoam, every fluid step")
    ax.errorbar([h[0] * 1e3 for h in holds], [h[1] for h in holds], yerr=[h[2] for h in holds], fmt="o", color="C0", label="hold means (summary.json)")
    u = np.linspace(0.0, 0.021, 200)
    ax.plot(u * 1e3, [ergun(x, eps, height) for x in u], "--", color="C1", label=f"Ergun, eps {eps:.3f}, H {height * 1e3:.2f} mm")
    ax.plot(u[1:] * 1e3, [di_felice_bed(x, eps, height) for x in u[1:]], ":", color="C2", label="Di Felice's own uniform bed")
    ax.axhline(weight, color="C3", lw=1, label="buoyant weight per area")
    ax.axvline(u_mf_ref * 1e3, color="C1", lw=0.8, ls="-.", label=f"U_mf Ergun {u_mf_ref * 1e3:.2f} mm/s")
    ax.axvline(u_mf * 1e3, color="C0", lw=0.8, ls="-.", label=f"U_mf measured {u_mf * 1e3:.2f} mm/s")
    ax.set_xlim(0, 21)
    ax.set_ylim(0, 1.5 * weight)
    ax.set_xlabel("superficial velocity [mm/s]")
    ax.set_ylabel("pressure drop [Pa]")
    ax.set_title(f"{name}: spheres 1 mm, rho_p 2000; fluid rho 10, nu 1.5e-4", fontsize=9)
    ax.legend(fontsize=6, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"[validate] figure {path}")


def validate_pipe(root, figures):
    """The fully developed pressure gradient of the elbow's straight pipe (the coarse mesh's
    cross-section, periodic over one diameter, simpleFoam with the elbow's realizable k-epsilon
    and standard wall functions, bulk velocity 4 m/s held by a mean-velocity force) against
    Haaland's smooth-pipe friction, dp/dx = f rho U²/(2 D). Printed beside it, as the range of
    the smooth-pipe correlations: Blasius (1913), f = 0.316 Re^-0.25 (Re < 1e5 nominally, 1.6 %
    below Haaland here), and Colebrook's smooth limit (0.9 % above).

    Tolerance 5 %, as for the elbow: the correlations' spread (about 3 % from Blasius to
    Colebrook) and the wall functions' few % in wall shear at y+ ~ 50."""
    run = root / "pipe"
    run_case(run, [])
    e = ELBOW
    grads = [float(l.rsplit("=", 1)[1]) for l in open(run / "log.simpleFoam") if "pressure gradient =" in l]
    if not grads:
        raise SystemExit(f"validate: no 'pressure gradient =' line in {run / 'log.simpleFoam'}")
    measured = grads[-1] * e["rho"]
    re = e["rho"] * e["U"] * e["D"] / e["mu"]
    dynamic = 0.5 * e["rho"] * e["U"] ** 2 / e["D"]
    f = haaland_smooth(re)
    blasius = 0.316 * re ** -0.25
    colebrook = 0.02
    for _ in range(50):
        colebrook = (-2.0 * math.log10(2.51 / (re * math.sqrt(colebrook)))) ** -2
    yplus = [l for l in open(run / "log.simpleFoam") if " y+ : " in l]
    print(f"[validate] pipe: Re {re:.0f}; dp/dx {measured:.1f} Pa/m (f {measured / dynamic:.5f}); Haaland f {f:.5f}: {f * dynamic:.1f} Pa/m; "
          f"Blasius {blasius:.5f}: {blasius * dynamic:.1f}; Colebrook {colebrook:.5f}: {colebrook * dynamic:.1f}; {yplus[-1].strip() if yplus else 'no y+'}", flush=True)
    if figures:
        draw_bars([("simpleFoam, periodic pipe", measured), ("Haaland", f * dynamic), ("Blasius", blasius * dynamic), ("Colebrook", colebrook * dynamic)],
                  "pressure gradient [Pa/m]", "pipe: water at 4 m/s, D 34 mm, fully developed", Path(figures) / "pipe.png")
    return judged([dict(case="pipe", quantity=f"pressureGradient@{e['U']:g}", unit="Pa/m", measured=measured, reference=f * dynamic, tolerance=0.05)])


def draw_bars(bars, ylabel, title, path):
    """A bar per (label, value); the first is the run, the second the reference (its ± 5 % band)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.bar([b[0] for b in bars], [b[1] for b in bars], color=[f"C{i}" for i in range(len(bars))])
    ref = bars[1][1]
    ax.axhspan(0.95 * ref, 1.05 * ref, color="C1", alpha=0.15, label="reference ± 5 %")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.tick_params(axis="x", labelsize=7)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"[validate] figure {path}")


def read_history(case):
    """Times [s], settling speeds -v_z [m/s] and angular speeds [rad/s] of the one particle."""
    rows = list(csv.DictReader(open(case / "postProcessing" / "dem" / "particles.csv")))
    spin = [math.sqrt(sum(float(r[k]) ** 2 for k in ("wx", "wy", "wz"))) for r in rows]
    return [float(r["time"]) for r in rows], [-float(r["vz"]) for r in rows], spin


def run_case(case, args):
    if not (case / "Allrun").is_file():
        raise SystemExit(f"validate: no {case / 'Allrun'}: --root must hold the cases of foam-case/validation (a copy of them)")
    if not RERUN:
        if not (case / "erodem-validation.json").is_file():
            raise SystemExit(f"validate: {case} holds no finished run (no erodem-validation.json): run scripts/validate {case.name} first")
        return
    env = dict(os.environ)
    # A copy of the cases (--root) still builds demPimpleFoam in this checkout.
    env.setdefault("ERODEM_ROOT", str(ROOT))
    cmd = [str(case / "Allrun")] + args
    print(f"[validate] {' '.join(cmd)}", flush=True)
    subprocess.run(cmd, check=True, env=env)


def settling_runs(root, name, runs, ode, tolerance):
    """One Allrun of case `name` per entry of `runs` (label -> Allrun arguments), each against
    `ode(label, times) -> (velocities, terminal velocity)`: the entries terminalVelocity@label
    (the last write against the ODE there) and velocityHistoryMaxError@label (the largest
    difference over the writes, relative to the terminal velocity), both within `tolerance`;
    also the histories (for the figure) and each run's largest angular speed [rad/s]."""
    case = root / name
    entries, histories, spins = [], {}, {}
    if not RERUN:
        # Only the last Allrun's output is in the folder: its law, from its settings.
        run_case(case, [])
        # settings: the Allrun's sed, "s/DRAG/LAW/" or "s/DRAG;K1/LAW; ganserK1 FORM;/"
        written = json.loads((case / "erodem-validation.json").read_text())["settings"].split("/")[2]
        law, _, rest = written.partition(";")
        form = rest.split("ganserK1")[1].strip(" ;") if "ganserK1" in rest else None
        runs = {label: args for label, args in runs.items() if args[1] == law.strip() and (args[3] if len(args) > 3 else None) == form}
    for label, args in runs.items():
        run_case(case, args)
        t, v, spin = read_history(case)
        ref, v_t = ode(label, t)
        print(f"[validate] {name}, {label}: terminal velocity of the ODE {v_t:.6g} m/s", flush=True)
        histories[label], spins[label] = (t, v, ref), max(spin)
        entries.append(dict(case=name, quantity=f"terminalVelocity@{label}", unit="m/s",
                            measured=v[-1], reference=ref[-1], tolerance=tolerance))
        err = max(abs(a - b) for a, b in zip(v, ref)) / v_t
        entries.append(dict(case=name, quantity=f"velocityHistoryMaxError@{label}", unit="-",
                            measured=err, reference=0.0, tolerance=tolerance))
    return entries, histories, spins


def validate_settling(root, figures):
    """Entries of summary.json for settling, one Allrun per drag law.

    Terminal velocity: the last write, 6 relaxation times tau = rho_p d^2/(18 mu) = 16.7 ms after
    release (e^-6 = 0.25 % from terminal in Stokes flow, less with the Re correction). Tolerance
    1 %: the fluid the particle drags along (two-way coupling in 4 mm cells, about 0.3 %
    measured) and the DEM step (dt/2tau = 3e-4)."""
    runs = {law: ["--drag", law] for law in SETTLING_LAWS}
    entries, histories, _ = settling_runs(root, "settling", runs, settling_ode, 0.01)
    if figures:
        draw_history(histories, "settling: d 100 um, rho_p 3000, rho_f 10 kg/m3, nu 1e-5 m2/s", Path(figures) / "settling.png")
    return judged(entries)


def judged(entries):
    for e in entries:
        e["measured"], e["reference"] = float(e["measured"]), float(e["reference"])
        e["holds"] = bool(abs(e["measured"] - e["reference"]) <= e["tolerance"] * (abs(e["reference"]) if e["reference"] else 1.0))
    return entries


def validate_clump_settling(root, figures):
    """Entries of summary.json for clumpSettling, one Allrun per drag law.

    At 0.2 s, about six times v_t/g' (g' = g (1 - rho_f/rho_p)/(1 + C_vm rho_f/rho_p)), at
    terminal. Tolerance 2 %: the water the clump drags along in two-way coupling (8 mm cells, 326
    clump volumes; estimated 1 %, measured 0.5 %). The orientation: the model puts no
    hydrodynamic torque on a body that does not spin (no orientation-dependent lift or pitching
    moment), so the clump keeps the broadside orientation it is released in (the one a real
    cylinder settles in at Re ~ 300): its angular speed stays 0."""
    entries, histories, spins = settling_runs(root, "clumpSettling", CLUMP_RUNS, clump_ode, 0.02)
    for label, spin in spins.items():
        entries.append(dict(case="clumpSettling", quantity=f"maxAngularSpeed@{label}", unit="rad/s",
                            measured=spin, reference=0.0, tolerance=1e-9))
    if figures:
        draw_history(histories, "clumpSettling: Ar 2 clump (d 1 mm, L 2 mm, rho_p 3000) in water, axis horizontal", Path(figures) / "clumpSettling.png")
    return judged(entries)


def draw_history(histories, title, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for law, (t, v, ref) in histories.items():
        ax.plot([x * 1e3 for x in t], v, "o", ms=3, label=f"demPimpleFoam, {law}")
        ax.plot([x * 1e3 for x in t], ref, "-", lw=1, label=f"ODE of the drag balance, {law}")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("settling velocity [m/s]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"[validate] figure {path}")


VALIDATORS = {
    "settling": validate_settling,
    "clumpSettling": validate_clump_settling,
    "elbowPressureDrop": validate_elbow_pressure_drop,
    "pipe": validate_pipe,
    "packedBed": validate_packed_bed,
    "packedBedReduced": lambda root, figures: validate_packed_bed(root, figures, reduced=True),
}


def evaluate(cases, root, figures, rerun=True):
    """The entries of `cases` (names of CASES) under `root`, figures into `figures` (None: none).
    rerun False reads the runs already there (each case's last Allrun) instead of running them."""
    global RERUN
    RERUN = rerun
    if figures:
        Path(figures).mkdir(parents=True, exist_ok=True)
    try:
        return [e for c in cases for e in VALIDATORS[c](root, figures)]
    finally:
        RERUN = True


def finished(root, case):
    """Whether `root` holds a finished run of `case` (its folder's erodem-validation.json; the
    elbow's copy its pressure history; packedBed and packedBedReduced share one folder, whose
    erodem-validation.json says which ran last)."""
    if case == "elbowPressureDrop":
        return (root / case / "postProcessing" / "pressureInlet").is_dir()
    folder = "packedBed" if case.startswith("packedBed") else case
    info = root / folder / "erodem-validation.json"
    if not info.is_file():
        return False
    if folder == "packedBed":
        return (json.loads(info.read_text()).get("variant") == "reduced") == (case == "packedBedReduced")
    return True


def post(root=None, cases=None, out=None):
    """scripts/post validation: the figure of each finished case under `root` (default
    foam-case/validation) into `out` (default root), from the runs there, with the quantities
    printed as scripts/validate prints them; summary.json is left alone. A settling case's
    folder holds its last Allrun only, so its figure has that run's law."""
    root = Path(root) if root else VALIDATION
    unknown = [c for c in cases or [] if c not in CASES]
    if unknown:
        raise SystemExit(f"post validation: unknown case(s) {', '.join(unknown)}; valid: {', '.join(CASES)}")
    todo = [c for c in (cases or CASES) if finished(root, c)]
    missing = [c for c in cases or [] if c not in todo]
    if missing:
        raise SystemExit(f"post validation: no finished run of {', '.join(missing)} under {root}: run scripts/validate {' '.join(missing)} first")
    if not todo:
        raise SystemExit(f"post validation: no finished validation run under {root}: run scripts/validate first")
    out = Path(out) if out else root
    print_entries(evaluate(todo, root, out, rerun=False))
    return 0


def print_entries(entries):
    for e in entries:
        print(f"{e['case']:17s} {e['quantity']:46s} measured {e['measured']:.6g} {e['unit']}, reference "
              f"{e['reference']:.6g}, tolerance {e['tolerance']:.3g} -> {'holds' if e['holds'] else 'FAILS'}")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="scripts/validate", description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="*", default=CASES, help=f"cases to run (default all: {', '.join(CASES)})")
    ap.add_argument("--root", default=str(VALIDATION), help="folder of the cases, where summary.json is written (default foam-case/validation)")
    ap.add_argument("--figures", default=None, help="folder of the figures (default: --root)")
    ap.add_argument("--no-figures", action="store_true", help="skip the figures")
    a = ap.parse_args(argv)
    unknown = [c for c in a.cases if c not in CASES]
    if unknown:
        ap.error(f"unknown case(s) {', '.join(unknown)}; valid: {', '.join(CASES)}")
    root = Path(a.root)
    figures = None if a.no_figures else Path(a.figures or root)
    entries = evaluate(a.cases, root, figures)
    print_entries(entries)
    # The entries of cases not run this time stay as they were.
    summary = root / "summary.json"
    kept = []
    if summary.is_file():
        try:
            kept = [e for e in json.loads(summary.read_text()) if e.get("case") not in a.cases]
        except (ValueError, AttributeError):
            print(f"[validate] {summary} was not a list of entries: rewritten", flush=True)
    summary.write_text(json.dumps(kept + entries, indent=2) + "\n")
    print(f"[validate] {root / 'summary.json'}")
    held = sum(e["holds"] for e in entries)
    print(f"validate: {held} passed, {len(entries) - held} failed")
    return 0 if held == len(entries) else 1


if __name__ == "__main__":
    sys.exit(main())
