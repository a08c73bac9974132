"""Heat: one-dimensional conduction in a bar of particles against the erfc solution.

The model (docs/physics.md, "Thermal coupling"): every pair within d < 2 (r_A + r_B) moves
heat q = g (T_B - T_A) (W), and T_A += dt q_A / c_A. On a lattice of particles this is a
finite-difference heat equation, and for temperatures that vary slowly over the spacing it is
the continuum one, rho c_p dT/dt = k d2T/dx2, with (for T = x^2: c dT_i/dt = g sum_j dx_ij^2 =
2 k V)

    k = g / (2 V) * sum_j dx_j^2 = C(4 r / s, packing) * g / s        (W/(m K) = (W/K) / m)

V the volume per particle (s^3 cubic, s^3 / sqrt(2) for the face-centred cubic ``hex`` packing
with nearest-neighbour distance s), the sum over the neighbours j within the reach 4 r (same
radii), dx_j their offset along the gradient. C is a pure number of the lattice: 9 for the 26
neighbours of a cubic lattice with 1.73 < 4 r / s <= 2 (the block's default spacing 2 r is the
upper end: the 6 neighbours at 2 s sit exactly on the reach and are out, d < reach being
strict and the thermal law's reach 1e-5 short of 4r, so that round-off cannot bring them in;
measured here, see the report), 13 with the 2 s shell (2 < 4 r / s <= 2.24). The
diffusivity is alpha = k / (rho c_p) = k V / c, c the particle's heat capacity (J/K).

The case runs the two half-spaces problem (the half x < 0 at T1, the rest at T0, free
particles on which no force acts) with

    T(x, t) = T0 + (T1 - T0) / 2 * erfc(x / (2 sqrt(alpha t)))

(Carslaw and Jaeger 1959, Conduction of Heat in Solids, 2nd ed., Oxford: Clarendon Press,
section 2.4, the composite infinite solid; an analytic reference, no tabulated data), and the
semi-infinite bar held at T1 by ``hold-temperature`` (T0 + (T1 - T0) erfc(x / (2 sqrt(alpha
t))), x from the last held plane). The bar is thin (4 x 4 particles): its lateral surfaces lack
neighbours, so its conductance is that of the bulk times the section factor f = (mean
sum_j dx_ij^2 over the bar's section) / (the bulk's), which the case measures from the
engine's own pair selection (a force pass with T = x^2) and which the fitted alpha is compared
with; the bulk k follows as alpha_fit / f * c / V. A wide section would need hundreds of
particles per plane for its centre to see the bulk.
"""
from __future__ import annotations

import copy
import math
import time
from pathlib import Path

import numpy as np
import yaml

from fisxkit_plugins.kernels.thermal import ON_REACH

from . import SCENES, Result, write_csv

TITLE = "Heat: conduction in a bar of particles against the erfc solution"
T0, T1 = 300.0, 400.0  # K
PACKINGS = ("cubic", "hex")

# Measured ranges of the fit (the full run, docs/validation.md): what the settings below span.
VALID = {
    "packing": PACKINGS,
    "reach_over_spacing": (1.8, 2.4),   # 4 r / s, the thermal reach over the lattice spacing
    "conductance": (0.5, 2.0),          # W/K per particle (the law is linear in g at any g)
    "heat_capacity": (1.0, 2.0),        # J/K per particle
    "spacing": (0.011, 0.11),           # m
}
# Relative error of alpha (hence of k) fitted with erfc to the profiles at diffusion lengths of
# 8, 12 and 16 spacings, against effective_conductivity (times the bar's section factor), over the
# full run's settings: measured at most 0.73 % (4r/s = 2.35; docs/validation.md), stated 1 %. The fit's bias
# is the lattice's: about -0.5 (s / l)^2 at a diffusion length l (-2 % at 5 spacings).
ERROR = 0.01
# The second moment of the two half-spaces' spreading gives alpha without fitting a shape; the
# law is exact for it (measured at most 1.6e-4, the bar's finite length). Bound:
MOMENT_ERROR = 1e-3
# Largest deviation of a measured profile from erfc with the fitted alpha, over the three
# times, as a fraction of T1 - T0 (measured at most 0.2 %).
PROFILE_ERROR = 0.005


def _volume_fraction(packing: str) -> float:
    """Volume per particle over s^3."""
    if packing == "cubic":
        return 1.0
    if packing == "hex":
        return 1.0 / math.sqrt(2.0)
    raise ValueError(f"packing must be one of {', '.join(PACKINGS)}, got {packing!r}")


def lattice_moment(reach_over_spacing: float, packing: str = "cubic") -> float:
    """sum_j (dx_j / s)^2 over the lattice neighbours j with |p_j - p_i| < reach (1 - ON_REACH),
    the engine's thermal reach (a shell on the reach is out), for a lattice of spacing s (``hex``: face-centred cubic, nearest-neighbour
    distance s, cube-aligned as the block generator makes it). Pure Python."""
    rho = float(reach_over_spacing)
    if not rho > 0:
        raise ValueError(f"reach_over_spacing must be > 0, got {rho}")
    limit = (rho * (1.0 - ON_REACH)) ** 2
    total = 0.0
    if packing == "cubic":
        m = int(rho) + 1
        for i in range(-m, m + 1):
            for j in range(-m, m + 1):
                for k in range(-m, m + 1):
                    d2 = i * i + j * j + k * k
                    if 0 < d2 < limit:
                        total += i * i
        return total
    _volume_fraction(packing)
    # fcc: sites (i, j, k) a/2 with i + j + k even, a = s sqrt(2): (dx/s)^2 = i^2 / 2
    m = int(rho * math.sqrt(2.0)) + 1
    for i in range(-m, m + 1):
        for j in range(-m, m + 1):
            for k in range(-m, m + 1):
                if (i + j + k) % 2:
                    continue
                d2 = (i * i + j * j + k * k) / 2.0
                if 0 < d2 < limit:
                    total += i * i / 2.0
    return total


def shell_clearance(reach_over_spacing: float, packing: str = "cubic") -> float:
    """Relative distance of ``reach_over_spacing`` from the nearest lattice shell (|n| for the
    lattice's neighbour vectors n in units of s); 0 for a shell on the reach, which the thermal
    law's reach (``ON_REACH`` short of 4r) leaves out."""
    rho = float(reach_over_spacing)
    _volume_fraction(packing)
    scale = 2.0 if packing == "hex" else 1.0  # shells at sqrt(m / scale), m an integer
    m = rho * rho * scale
    return min(abs(rho - math.sqrt(k / scale)) for k in (math.floor(m), math.ceil(m)) if k > 0) / rho


def lattice_factor(reach_over_spacing: float, packing: str = "cubic") -> float:
    """C in k = C g / s: lattice_moment / (2 V / s^3)."""
    return lattice_moment(reach_over_spacing, packing) / (2.0 * _volume_fraction(packing))


def effective_conductivity(conductance: float, spacing: float, radius: float, packing: str = "cubic") -> float:
    """Bulk thermal conductivity k (W/(m K)) of particles of ``radius`` (m) on a lattice of
    ``spacing`` (m) with pair conductance ``conductance`` (W/K): k = C(4 r / s) g / s, the
    second moment of the pair network (module docstring). Fitted (checked) on the runs of
    :func:`run`: two half-spaces and a held end in 4 x 4 bars, cubic and hex, 4 r / s from 1.82 to
    2.35, g 0.5 to 2 W/K, c 1 to 2 J/K, s 0.011 to 0.11 m; measured error ``ERROR``
    (relative), range ``VALID`` (a lattice shell on the reach, such as the cubic block's default
    spacing s = 2r, is out: see :func:`shell_clearance`). Not for a disordered (fluid) packing: there C depends on the
    pair distribution (k = g n / 6 sum_j d_j^2 for an isotropic one, n the number density)."""
    if not (conductance >= 0 and spacing > 0 and radius > 0):
        raise ValueError("conductance must be >= 0, spacing and radius > 0")
    return lattice_factor(4.0 * radius / spacing, packing) * conductance / spacing


def conductance_parameter(conductivity: float, spacing: float, radius: float, packing: str = "cubic") -> float:
    """The pair conductance g (W/K) that gives the bulk conductivity ``conductivity``
    (W/(m K)): the inverse of :func:`effective_conductivity`, g = k s / C(4 r / s)."""
    if not (conductivity >= 0 and spacing > 0 and radius > 0):
        raise ValueError("conductivity must be >= 0, spacing and radius > 0")
    c = lattice_factor(4.0 * radius / spacing, packing)
    if c == 0:
        raise ValueError(f"no lattice neighbour within the thermal reach 4 r = {4 * radius:g} m at spacing {spacing:g} m")
    return conductivity * spacing / c


def diffusivity(conductance: float, heat_capacity: float, spacing: float, radius: float, packing: str = "cubic") -> float:
    """alpha = k / (rho c_p) = k V / c (m^2/s), c the particle's heat capacity (J/K)."""
    return effective_conductivity(conductance, spacing, radius, packing) * _volume_fraction(packing) * spacing ** 3 \
        / heat_capacity


# -- the runs -----------------------------------------------------------------------------------

BASE = {"packing": "cubic", "radius": 0.05, "spacing": 0.11, "conductance": 1.0, "heat_capacity": 1.0,
        "boundary": "halves", "width": 4, "half_length": 48}
FULL = [
    {"name": "base"},
    {"name": "g=0.5", "conductance": 0.5},
    {"name": "g=2", "conductance": 2.0},
    {"name": "c=2", "heat_capacity": 2.0},
    {"name": "s=0.09", "spacing": 0.09},        # 4r/s = 2.22: the 2 s shell in (C = 13)
    {"name": "s=0.085", "spacing": 0.085},      # 4r/s = 2.35: the sqrt(5) s shell in too
    {"name": "s=2r", "spacing": 0.10},          # the default spacing: the 2 s shell on the reach
    {"name": "hex", "packing": "hex"},
    {"name": "small", "radius": 0.005, "spacing": 0.011},
    {"name": "wide", "width": 8},
    {"name": "held", "boundary": "held"},
]
QUICK = [{"name": "base"}, {"name": "g=2", "conductance": 2.0}]
FRACTIONS = (4, 9, 16)  # the snapshot frames (of 16): diffusion lengths in the ratios 2 : 3 : 4
LENGTHS = (8, 12, 16)   # 2 sqrt(alpha t) at the snapshots, in spacings


def _template() -> dict:
    return yaml.safe_load((SCENES / "heat-bar.yaml").read_text())


def _scene(setting: dict, frame_time: float, dt: float) -> dict:
    sc = copy.deepcopy(_template())
    s, w = setting["spacing"], setting["width"]
    sc["materials"]["bar"].update(radius=setting["radius"], heat_capacity=setting["heat_capacity"],
                                  conductance=setting["conductance"])
    node = sc["nodes"][0]
    # cubic: the counts floor(size / s) exactly; hex: the fcc cells that fit the same box
    node.update(packing=setting["packing"], spacing=s, temperature=T0,
                size=[2 * setting["half_length"] * s + 1e-6 * s, w * s + 1e-6 * s, w * s + 1e-6 * s])
    sc["time"].update(frames=FRACTIONS[-1], frame_time=frame_time)
    sc["integrator"]["dt"] = dt
    return sc


def _plane_spacing(setting) -> float:
    return setting["spacing"] if setting["packing"] == "cubic" else setting["spacing"] / math.sqrt(2.0)


def _network(sim, g) -> np.ndarray:
    """sum_j dx_ij^2 for every particle, from the engine's own pairs: a force pass with T = x
    gives q1_i = g sum_j dx_ij, one with T = x^2 gives q2_i = g sum_j (dx_ij^2 + 2 x_i dx_ij), so
    sum_j dx_ij^2 = (q2_i - 2 x_i q1_i) / g. The temperatures are restored."""
    s = sim.state
    saved = s.temperature.copy()
    x = s.position[:, 0].copy()
    s.temperature[:] = x
    sim.forces()
    first = s.heat.copy()
    s.temperature[:] = x * x
    sim.forces()
    moment = (s.heat - 2.0 * x * first) / g
    s.temperature[:] = saved
    return moment


def _fit_alpha(snaps, model, guess) -> float:
    """Least-squares alpha over every snapshot (golden section on log alpha)."""
    def sse(a):
        return sum(float(np.sum((tp - model(xp, t, a)) ** 2)) for t, xp, tp in snaps)
    lo, hi = math.log(guess / 3), math.log(guess * 3)
    r = (math.sqrt(5) - 1) / 2
    for _ in range(80):
        m1, m2 = hi - r * (hi - lo), lo + r * (hi - lo)
        if sse(math.exp(m1)) < sse(math.exp(m2)):
            hi = m2
        else:
            lo = m1
    return math.exp(0.5 * (lo + hi))


_erfc = np.vectorize(math.erfc)


def measure(setting: dict) -> dict:
    """Run one setting (BASE updated by ``setting``); returns its row: the predicted and the
    fitted diffusivity, the section factor, the bulk conductivity both ways, the errors."""
    import fisxkit

    st = {**BASE, **setting}
    r, s, g, c, packing = st["radius"], st["spacing"], st["conductance"], st["heat_capacity"], st["packing"]
    k_map = effective_conductivity(g, s, r, packing)
    alpha_map = diffusivity(g, c, s, r, packing)
    neighbours = sum(1 for _ in _shell_sites(4 * r / s, packing))
    dt_target = 0.05 * c / (g * neighbours)  # 1/20 of the explicit limit c / sum g
    sp = _plane_spacing(st)
    # the bar's network: its section factor sets the times (diffusion lengths LENGTHS spacings)
    probe = fisxkit.load_scene(_scene(st, 1.0, 1.0))
    x = probe.state.position[:, 0].copy()
    if np.min(np.abs(x)) < 0.2 * sp:
        raise RuntimeError("heat: a lattice plane lies on x = 0; the bar must have an even number of planes")
    moment = _network(probe, g)
    central = np.abs(x) < 3 * sp
    section = float(np.mean(moment[central])) / (lattice_moment(4 * r / s, packing) * s * s)
    alpha_bar = alpha_map * section
    t_end = (LENGTHS[-1] * s / 2) ** 2 / alpha_bar
    frame_time = t_end / FRACTIONS[-1]
    dt = frame_time / math.ceil(frame_time / dt_target)
    cfg = _scene(st, frame_time, dt)
    hot_ids = [int(i) for i in probe.state.id[x < 0]]
    if st["boundary"] == "held":
        cfg["controllers"] = [{"type": "hold-temperature", "ids": hot_ids, "temperature": T1}]
        x0 = -0.5 * sp  # the last held plane: the continuum boundary

        def model(xp, t, a):
            return T0 + (T1 - T0) * _erfc((xp - x0) / (2 * np.sqrt(a * t)))
    else:
        def model(xp, t, a):
            return T0 + 0.5 * (T1 - T0) * _erfc(xp / (2 * np.sqrt(a * t)))
    sim = fisxkit.load_scene(cfg)
    state = sim.state
    x = state.position[:, 0].copy()
    state.temperature[x < 0] = T1
    planes = np.round(x / sp - 0.5).astype(int)
    ends = np.abs(x) > (st["half_length"] * s - 3 * sp)  # next to the insulated ends: not in the fit
    use = ~ends & ((x > 0) if st["boundary"] == "held" else True)
    labels = np.unique(planes[use])
    xp = np.array([x[use & (planes == p)].mean() for p in labels])
    snaps = []
    t0 = time.perf_counter()
    for frame in range(1, FRACTIONS[-1] + 1):
        sim.run(1)
        if frame in FRACTIONS:
            T = state.temperature
            snaps.append((state.time, xp, np.array([T[use & (planes == p)].mean() for p in labels])))
    seconds = time.perf_counter() - t0
    alpha_fit = _fit_alpha(snaps, model, alpha_bar)
    by_length = [_fit_alpha([snap], model, alpha_bar) / alpha_bar - 1.0 for snap in snaps]
    plane_moments = np.array([moment[~ends & (planes == p)].mean() for p in np.unique(planes[~ends])])
    uniformity = float((plane_moments.max() - plane_moments.min()) / plane_moments.mean())
    profile = max(float(np.max(np.abs(tp - model(x_, t, alpha_fit)))) for t, x_, tp in snaps) / (T1 - T0)
    if st["boundary"] == "halves":
        # the second moment of the step's spreading: int x (T - T_initial) dx = (T1 - T0) alpha t
        # exactly for the continuum and for the lattice network (a random walk's variance)
        t, x_, tp = snaps[-1]
        w = tp - T0 - (T1 - T0) * (x_ < 0)
        alpha_moment = float(np.sum(x_ * w) * sp / ((T1 - T0) * t))
    else:
        alpha_moment = float("nan")
    k_measured = alpha_fit / section * c / (_volume_fraction(packing) * s ** 3)
    return {"setting": st["name"], "packing": packing, "boundary": st["boundary"], "radius": r, "spacing": s,
            "reach_over_spacing": 4 * r / s, "conductance": g, "heat_capacity": c, "width": st["width"],
            "particles": state.n, "neighbours": neighbours, "lattice_factor": lattice_factor(4 * r / s, packing),
            "section_factor": section, "k_map": k_map, "k_measured": k_measured, "alpha_map": alpha_map,
            "alpha_bar": alpha_bar, "alpha_fit": alpha_fit, "alpha_error": alpha_fit / alpha_bar - 1.0,
            "alpha_moment": alpha_moment, "moment_error": alpha_moment / alpha_bar - 1.0,
            "error_at_lengths": by_length, "network_uniformity": uniformity,
            "shell_clearance": shell_clearance(4 * r / s, packing),
            "in_valid": VALID["reach_over_spacing"][0] <= 4 * r / s <= VALID["reach_over_spacing"][1],
            "profile_error": profile, "steps": state.step, "dt": dt, "t_end": state.time, "seconds": seconds,
            "snapshots": snaps, "model": model}


def _shell_sites(rho, packing):
    limit = (rho * (1.0 - ON_REACH)) ** 2
    m = int(rho * (math.sqrt(2.0) if packing == "hex" else 1.0)) + 1
    for i in range(-m, m + 1):
        for j in range(-m, m + 1):
            for k in range(-m, m + 1):
                if packing == "hex":
                    if (i + j + k) % 2:
                        continue
                    d2 = (i * i + j * j + k * k) / 2.0
                else:
                    d2 = i * i + j * j + k * k
                if 0 < d2 < limit:
                    yield i, j, k


def bulk_moment_check(spacing, radius, packing) -> tuple:
    """(engine, map): sum_j (dx_j / s)^2 of the particle nearest the centre of a 9-spacing cube,
    from a force pass with T = x^2 (the engine's own pairs), and from :func:`lattice_moment`."""
    import fisxkit

    st = {**BASE, "spacing": spacing, "radius": radius, "packing": packing, "half_length": 4.5, "width": 9}
    sim = fisxkit.load_scene(_scene(st, 1.0, 1.0))
    moment = _network(sim, 1.0)
    i = int(np.argmin(np.sum(sim.state.position ** 2, axis=1)))
    return float(moment[i]) / spacing ** 2, lattice_moment(4 * radius / spacing, packing)


COLUMNS = ["setting", "packing", "boundary", "radius", "spacing", "reach_over_spacing", "shell_clearance", "in_valid",
           "conductance", "heat_capacity", "width", "particles", "neighbours", "lattice_factor", "section_factor",
           "network_uniformity", "k_map", "k_measured", "alpha_map", "alpha_bar", "alpha_fit", "alpha_error",
           "error_l8", "error_l12", "error_l16", "alpha_moment", "moment_error", "profile_error", "steps", "dt",
           "t_end", "seconds", "moment_engine", "moment_map"]


def run(out: Path, quick: bool) -> Result:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    checks = {}
    for setting in (QUICK if quick else FULL):
        row = measure(setting)
        key = (row["spacing"], row["radius"], row["packing"])
        if key not in checks:
            checks[key] = bulk_moment_check(*key)
        row["moment_engine"], row["moment_map"] = checks[key]
        row["error_l8"], row["error_l12"], row["error_l16"] = row["error_at_lengths"]
        rows.append(row)
    plain = [{k: row[k] for k in COLUMNS} for row in rows]
    write_csv(out / "heat.csv", plain, COLUMNS)
    _plot(out / "heat.png", rows)
    valid = [r for r in rows if r["in_valid"]]
    summary = {
        "alpha": max(abs(r["alpha_error"]) for r in valid),
        "profile": max(r["profile_error"] for r in valid),
        "moment": max((abs(r["moment_error"]) for r in valid if r["boundary"] == "halves"), default=0.0),
        "lattice_sum": all(abs(r["moment_engine"] - r["moment_map"]) < 1e-6 * r["moment_map"] for r in valid),
    }
    passed = (summary["alpha"] <= ERROR and summary["profile"] <= PROFILE_ERROR and summary["moment"] <= MOMENT_ERROR
              and summary["lattice_sum"])
    return Result("heat", _markdown(rows, quick, summary), plain, passed)


def _plot(path, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    ax = axes[0]
    base = rows[0]
    for (t, xp, tp), colour in zip(base["snapshots"], ("C0", "C1", "C2")):
        xs = np.linspace(xp.min(), xp.max(), 400)
        ax.plot(xs, base["model"](xs, t, base["alpha_fit"]), "-", color=colour, lw=1)
        ax.plot(xp, tp, "o", color=colour, ms=3, label=f"t = {t:.2f} s")
    ax.set_xlim(-15 * base["spacing"], 15 * base["spacing"])
    ax.set_xlabel("x (m)")
    ax.set_ylabel("section-mean temperature (K)")
    ax.set_title(f"{base['setting']}: particles (dots), erfc with the fitted alpha (lines)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = axes[1]
    names = [r["setting"] + ("" if r["in_valid"] else "\n(outside VALID)") for r in rows]
    pos = np.arange(len(rows))
    ax.bar(pos - 0.2, [100 * r["alpha_error"] for r in rows], 0.4, color="C0", label="erfc fit")
    ax.bar(pos + 0.2, [100 * (r["moment_error"] if r["boundary"] == "halves" else 0.0) for r in rows], 0.4,
           color="C1", label="second moment")
    ax.axhline(100 * ERROR, color="k", ls="--", lw=1)
    ax.axhline(-100 * ERROR, color="k", ls="--", lw=1, label=f"stated error {100 * ERROR:g} %")
    ax.set_ylim(-2.5 * 100 * ERROR, 2.5 * 100 * ERROR)
    ax.set_xticks(pos, names, rotation=45, ha="right", fontsize=7)
    ax.set_ylabel("alpha measured / predicted - 1 (%)")
    ax.set_title("diffusivity against k = C g / s times the bar's section factor (clipped)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _markdown(rows, quick, summary) -> str:
    seconds = sum(r["seconds"] for r in rows)
    base = rows[0]
    lines = [f"## {TITLE}", "",
             ("A bar of particles on which no force acts (the thermal dynamic alone); the half x < 0 starts at "
             f"T1 = {T1:g} K, the rest at T0 = {T0:g} K, and the section-mean temperature of every lattice plane "
             "is compared with the two half-spaces solution T0 + (T1 - T0)/2 erfc(x / (2 sqrt(alpha t))) "
             "(Carslaw and Jaeger 1959, *Conduction of Heat in Solids*, 2nd ed., Oxford, section 2.4: an "
             "analytic reference, no tabulated data); `held` holds the half x < 0 at T1 with `hold-temperature` "
             "and is compared with the semi-infinite bar, T0 + (T1 - T0) erfc((x - x_b) / (2 sqrt(alpha t))), "
             "x_b the last held plane. Particles never move; the step is 1/20 of the explicit limit "
             "c / (g x neighbours)."), "",
             ("**The law**: k = C(4r/s) g / s (W/(m K) from W/K and m), C = sum_j (dx_j/s)^2 / (2 V/s^3) over "
             "the lattice neighbours within the thermal reach 4r (strictly), V the volume per particle; "
             "alpha = k V / c (c the particle's heat capacity, J/K). It is the long-wavelength limit of the "
             "pair network (for T = x^2, c dT/dt = g sum_j dx_j^2 = 2 k V). The bars are 4 x 4 particles in "
             "section (8 x 8 for `wide`): their lateral surfaces lack neighbours, so a bar conducts as the bulk "
             "times its section factor f (the mean of sum_j dx_ij^2 over a plane's particles, from the "
             "engine's own pairs, over the bulk's), and the bulk k is alpha_fit / f * c / V. For a W x W cubic "
             "section at 4r/s < 2, f = (1 - 2/(3W))^2: thin objects conduct less than the bulk law says."), "",
             ("**Two measurements of alpha**: (1) erfc fitted by least squares to the profiles at diffusion "
             "lengths l = 2 sqrt(alpha t) of 8, 12 and 16 spacings; (2) for the two half-spaces, the second "
             "moment of the spreading, int x (T - T_initial) dx = (T1 - T0) alpha t, which holds exactly for the "
             "continuum and for the lattice network alike (the variance of a random walk), so it tests the law "
             "without the lattice's shape error. The erfc fit's bias is the lattice's dispersion: on the first "
             f"setting the fit at each length alone is off by {100 * base['error_l8']:+.2f} %, "
             f"{100 * base['error_l12']:+.2f} % and {100 * base['error_l16']:+.2f} % at l = 8, 12 and 16 "
             "spacings (about -0.5 (s/l)^2 in the bar's units): features narrower than about 8 spacings "
             "diffuse visibly slower than the law says."), "",
             ("| setting | packing | 4r/s | g (W/K) | c (J/K) | s (m) | C | f | k map (W/(m K)) | k measured | "
             "alpha error, erfc fit | alpha error, moment | profile error (of T1 - T0) |"),
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        moment = "" if r["boundary"] != "halves" else f"{100 * r['moment_error']:+.3f} %"
        flag = "" if r["in_valid"] else " (outside VALID)"
        lines.append(f"| {r['setting']} ({r['boundary']}){flag} | {r['packing']} | {r['reach_over_spacing']:.3f} | "
                     f"{r['conductance']:g} | {r['heat_capacity']:g} | {r['spacing']:g} | {r['lattice_factor']:.4g} | "
                     f"{r['section_factor']:.4f} | {r['k_map']:.4g} | {r['k_measured']:.4g} | "
                     f"{100 * r['alpha_error']:+.2f} % | {moment} | {100 * r['profile_error']:.2f} % |")
    ok = summary["alpha"] <= ERROR
    lines += ["",
              (f"Within VALID: largest erfc-fit error of alpha {100 * summary['alpha']:.2f} % (stated bound "
              f"{100 * ERROR:g} %: {'within' if ok else 'OUTSIDE'}); largest moment error "
              f"{100 * summary['moment']:.3f} % (bound {100 * MOMENT_ERROR:g} %); largest profile deviation from "
              f"erfc with the fitted alpha {100 * summary['profile']:.2f} % of T1 - T0 (bound "
              f"{100 * PROFILE_ERROR:g} %). The map's lattice sum "
              f"{'equals' if summary['lattice_sum'] else 'does NOT equal'} the engine's network moment of an "
              "interior particle of a 9-spacing cube (to 1e-6) in every setting. alpha is linear in g and in "
              "1/c, and k scales as 1/s at a fixed 4r/s (`small`), as the law says."), ""]
    for r in (r for r in rows if r["shell_clearance"] < ON_REACH):
        lines += [(f"`{r['setting']}` puts a lattice shell on the reach (4r/s = {r['reach_over_spacing']:.3f}, "
                  f"clearance {r['shell_clearance']:.1e}): the cubic block's default spacing (2 r). The thermal law's "
                  f"reach is {ON_REACH:g} (relative) short of 2 (r_A + r_B), so the pairs at exactly 2s are out whatever the "
                  "round-off of their positions (before, round-off decided pair by pair and the bar conducted 12 % "
                  "off, unevenly): the network is uniform along the bar (the plane means of sum_j dx_ij^2 differ by "
                  f"{100 * r['network_uniformity']:.2g} %) and the bar conducts {100 * r['moment_error']:+.2f} % off "
                  "the map (by the moment)."), ""]
    lines += [("Forward map `effective_conductivity(conductance, spacing, radius, packing)`, inverse "
              "`conductance_parameter(k, spacing, radius, packing)`, and `diffusivity(...)`; valid for lattice "
              f"packings over {VALID['reach_over_spacing'][0]} <= 4r/s <= {VALID['reach_over_spacing'][1]} away "
              "from shells; not measured for moving (fluid) particles, where C depends on the pair distribution. "
              "The explicit update needs dt sum_j g / c < 1 (unchecked by the engine)."), "",
              (f"Run time {seconds:.0f} s of stepping for {len(rows)} settings"
              f"{' (quick: the first and the g = 2 settings)' if quick else ''}; one row per setting in "
              "`heat.csv`; `heat.png`: the first setting's profiles against erfc and every setting's error."), ""]
    return "\n".join(lines)
