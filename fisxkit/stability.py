"""``fisxkit report stability``: a torture suite over integrators and step controllers.

Every case is a small scene run under each integrator and step controller. Outcomes:
``stable`` (finished, finite, energy within bounds), ``failed cleanly`` (stopped with the
simulation-failure message: step, dynamic, particle ids), or ``crashed`` (any other exception:
a defect). For sweeps the report gives the largest stable setting; for every run the steps
taken and the energy drift slope (relative energy change per second, a linear fit over frames).
"""
from __future__ import annotations

import sys
import time
import traceback

import numpy as np

from .errors import SimulationFailure
from .simulation import from_text

SETTINGS = [("semi-implicit-euler", "fixed"), ("velocity-verlet", "fixed"),
            ("semi-implicit-euler", "cfl"), ("velocity-verlet", "cfl"), ("semi-implicit-euler", "fisx"),
            ("forest-ruth", "fixed")]


def _integrator(method, step, dt):
    extra = {"fixed": "", "cfl": ", safety: 0.2", "fisx": ", scale: 1.0e-3, dt_min: 1.0e-6"}[step]
    return f"{{method: {method}, step: {step}, dt: {dt}{extra}}}"


def binder_pair(method, step, ratio):
    """Two 1 kg particles on a binder with k dt² / μ = ratio (μ = 0.5 kg): the symplectic limit is 4."""
    dt = 1e-3
    k = ratio * 0.5 / dt ** 2
    return f"""
scene: {{name: stiff-binder, description: k dt^2 / mu = {ratio}}}
time: {{frames: 20, frame_time: 0.01}}
integrator: {_integrator(method, step, dt)}
materials: {{m: {{radius: 0.05, mass: 1.0}}}}
nodes:
  - {{name: pair, kind: particles, material: m, points: [[0, 0, 0], [1, 0, 0]],
     binders: {{connect: pairs, pairs: [[0, 1]], rest: 0.95, stiffness: {k}, damping: 0.0}}}}
dynamics: {{binders: {{}}}}
"""


def impact(method, step, radii_per_frame):
    """A particle fired at a single fixed face at ``radii_per_frame`` radii per frame."""
    speed = radii_per_frame * 0.05 / 0.01
    return f"""
scene: {{name: impact, description: {radii_per_frame} radii per frame}}
time: {{frames: 4, frame_time: 0.01}}
integrator: {_integrator(method, step, 1.0e-4)}
materials: {{ball: {{radius: 0.05, mass: 1.0}}, plate: {{radius: 0.01, mass: 1.0}}}}
nodes:
  - {{name: plate, kind: particles, material: plate, fixed: true, points: [[-1, -1, 0], [1, -1, 0], [0, 1.5, 0]],
     faces: [[0, 1, 2]]}}
  - {{name: ball, kind: particles, material: ball, points: [[0.1, 0, 0.2]], velocities: [[0, 0, {-speed}]]}}
dynamics: {{repulsion: {{stiffness: 1.0e6, restitution: 1.0}}, face: {{}}}}
"""


def blanket_impact(method, step, radii_per_frame):
    """A winged model (binders on its edges) fired belly first at a fixed one-layer blanket of
    faces and cylinders; its vertices meet the blanket's faces, and the blanket's its faces,
    through shadow particles."""
    speed = radii_per_frame * 0.03 / 0.01
    return f"""
scene: {{name: blanket-impact, description: {radii_per_frame} radii per frame}}
time: {{frames: 4, frame_time: 0.01}}
integrator: {_integrator(method, step, 1.0e-4)}
materials: {{wing: {{radius: 0.03, mass: 0.01}}, cloth: {{radius: 0.03, mass: 0.01}}}}
nodes:
  - {{name: plane, kind: winged, material: wing, length: 0.6, spacing: 0.1, velocity: [0, 0, {-speed}],
     binders: {{connect: edges, stiffness: 1.0e3, damping: 0.0}}, transform: {{translate: [0, 0, 0.15]}}}}
  - {{name: blanket, kind: blanket, material: cloth, fixed: true, size: [1.2, 1.2, 0], spacing: 0.1}}
dynamics: {{repulsion: {{stiffness: 1.0e5, restitution: 1.0}}, binders: {{}}, face: {{}}, cylinder: {{}}}}
"""


def field_impact(method, step, radii_per_frame):
    """A particle fired into a field of 6 x 6 x 3 touching particles at rest (no gravity)."""
    speed = radii_per_frame * 0.05 / 0.01
    return f"""
scene: {{name: field-impact, description: {radii_per_frame} radii per frame}}
time: {{frames: 4, frame_time: 0.01}}
integrator: {_integrator(method, step, 1.0e-4)}
materials: {{m: {{radius: 0.05, mass: 0.1}}}}
nodes:
  - {{name: ball, kind: particles, material: m, points: [[0.02, 0.01, 0.15]], velocities: [[0, 0, {-speed}]]}}
  - {{name: field, kind: block, material: m, size: [0.6, 0.6, 0.3], transform: {{translate: [0, 0, -0.15]}}}}
dynamics: {{repulsion: {{stiffness: 1.0e5, restitution: 1.0}}}}
"""


def lattice(method, step, _):
    """A dense, symmetric cubic lattice of touching particles resting on a fixed bed."""
    return f"""
scene: {{name: lattice, description: 6 x 6 x 6 touching particles at rest on a bed}}
time: {{frames: 10, frame_time: 0.02}}
integrator: {_integrator(method, step, 2.0e-4)}
materials: {{m: {{radius: 0.05, mass: 0.5}}}}
nodes:
  - {{name: bed, kind: bed, material: m, size: [0.8, 0.8, 0.0]}}
  - {{name: stack, kind: block, material: m, size: [0.6, 0.6, 0.6], transform: {{translate: [0, 0, 0.35]}}}}
dynamics: {{repulsion: {{stiffness: 2.0e4, restitution: 0.5}}, gravity: {{}}}}
"""


def mass_ratio(method, step, ratio):
    """A head-on collision between masses 1 and ``ratio``."""
    return f"""
scene: {{name: mass-ratio, description: masses 1 and {ratio}}}
time: {{frames: 5, frame_time: 0.02}}
integrator: {_integrator(method, step, 1.0e-5)}
materials: {{m: {{radius: 0.05, mass: 1.0}}}}
nodes:
  - {{name: two, kind: particles, material: m, points: [[0, 0, 0], [0.12, 0, 0]], masses: [1.0, {ratio}],
     velocities: [[1, 0, 0], [-1, 0, 0]]}}
dynamics: {{repulsion: {{stiffness: 1.0e4, restitution: 0.5}}}}
"""


def degenerate(method, step, _):
    """Coincident particles, a particle exactly on a face's plane and on its edge, a zero-area
    face and a zero-length cylinder, radii from 1e-4 to 10, temperatures from 1e-3 to 1e6 K."""
    return f"""
scene: {{name: degenerate, description: coincident particles and degenerate geometry}}
time: {{frames: 5, frame_time: 0.01}}
integrator: {_integrator(method, step, 1.0e-5)}
materials:
  m: {{radius: 0.05, mass: 1.0, heat_capacity: 1.0, conductance: 0.1}}
nodes:
  - {{name: geometry, kind: particles, material: m, fixed: true,
     points: [[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0], [5, 0, 0], [5, 0, 0]],
     faces: [[0, 1, 2], [3, 4, 5]], cylinders: [[6, 7]], temperature: 1.0e-3}}
  - {{name: loose, kind: particles, material: m,
     points: [[0.3, 0.3, 0.0], [0.5, 0.0, 0.0], [3.0, 0.0, 0.0], [5.0, 0.0, 0.02], [8, 8, 8], [8, 8, 8],
              [12, 0, 0], [30, 0, 0]],
     radii: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 1.0e-4, 10.0], temperature: 1.0e6}}
dynamics: {{repulsion: {{stiffness: 1.0e3, restitution: 0.5}}, thermal: {{}}, face: {{}}, cylinder: {{}}}}
"""


def _below(node, depth):
    """Tunnelled: the projectile (``node``) ends, on average, more than ``depth`` below z = 0."""
    return lambda final, nodes: bool(final[nodes == node, 2].mean() < -depth)


CASES = [  # name, builder, settings swept (None: one run), what "setting" means, tunnel test
    ("stiff binder", binder_pair, [0.5, 2.0, 3.5, 4.5, 8.0], "k dt^2 / mu", None),
    ("impact on a face", impact, [1, 10, 100], "radii per frame", _below(1, 0.0)),
    ("winged model at a blanket", blanket_impact, [1, 10, 100], "radii per frame", _below(0, 0.0)),
    ("impact into a particle field", field_impact, [1, 10, 100], "radii per frame", _below(0, 0.35)),
    ("dense lattice at rest", lattice, [None], "", None),
    ("extreme mass ratio", mass_ratio, [1e-6, 1e6], "mass ratio", None),
    ("degenerate input", degenerate, [None], "", None),
]


def _energy(sim):
    return sim.kinetic_energy() + sum(sim.potential_energies().values())


def run_case(text):
    """(outcome, detail dict) of one scene text."""
    try:
        sim = from_text(text, "<stability case>")
        e0 = _energy(sim)
        energies, times = [e0], [0.0]
        t0 = time.perf_counter()
        for _ in range(sim.config.time["frames"]):
            sim.advance_frame()
            energies.append(_energy(sim))
            times.append(sim.state.time)
        wall = time.perf_counter() - t0
    except SimulationFailure as exc:
        return "failed cleanly", {"message": str(exc)}
    except Exception as exc:  # a crash is a defect: keep its trace for the report
        return "crashed", {"message": f"{type(exc).__name__}: {exc}", "trace": traceback.format_exc()}
    finite = all(np.isfinite(a).all() for a in (sim.positions, sim.velocities))
    energies = np.asarray(energies)
    half = len(energies) // 2
    early = float(np.max(np.abs(energies[:half + 1])))
    scale = max(abs(e0), early, 1e-12)  # runs that start at rest are judged on their first half
    slope = float(np.polyfit(times, energies / scale, 1)[0]) if len(times) > 2 else 0.0
    bounded = float(np.max(energies[half:])) <= 1.5 * early + 1e-9 * scale  # no growth in the second half
    detail = {"steps": sim.state.step, "energy_drift_per_s": slope, "wall_s": wall,
              "final": sim.positions.copy(), "nodes": sim.state.node.copy(), "energy_ratio": float(energies[-1]) / scale}
    return ("stable" if finite and bounded else "unbounded"), detail


def suite(quick=False, quiet=False):
    """Every case under every setting: a list of result rows (unless ``quiet``, a line on stderr
    as each ends)."""
    rows = []
    settings = SETTINGS[:3] if quick else SETTINGS
    plan = [(case, method, step, value) for case in CASES for method, step in settings
            for value in (case[2][::2] if quick and len(case[2]) > 2 else case[2])]
    t0 = time.perf_counter()
    for k, ((name, build, sweep, what, tunnelled), method, step, value) in enumerate(plan, 1):
        outcome, detail = run_case(build(method, step, value))
        if tunnelled and outcome == "stable" and tunnelled(detail["final"], detail["nodes"]):
            outcome = "tunnelled"
        rows.append({"case": name, "integrator": method, "step": step, "setting": value, "what": what,
                     "outcome": outcome, **detail})
        if not quiet:
            setting = "" if value is None else f" {what} = {value:g}"
            print(f"stability [{k}/{len(plan)}] {name}, {method}, {step}{setting}: {outcome} "
                  f"({time.perf_counter() - t0:.0f} s so far)", file=sys.stderr, flush=True)
    return rows


def markdown(rows) -> str:
    lines = ["# Stability report", "",
             "`fisxkit report stability` (regenerate this file with `--out docs/stability.md`). Outcomes: "
             "stable (finite, energy bounded), failed cleanly (stopped with the failure message), unbounded, "
             "tunnelled (the projectile ended on the far side of the face, blanket or field), crashed (a defect).", "",
             "| case | integrator | step | setting | outcome | steps | energy drift (1/s) | note |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        setting = "" if r["setting"] is None else f"{r['what']} = {r['setting']:g}"
        note = r.get("message", "")
        note = (note[:110] + "...") if len(note) > 110 else note
        steps = r.get("steps", "")
        drift = f"{r['energy_drift_per_s']:.2g}" if "energy_drift_per_s" in r else ""
        lines.append(f"| {r['case']} | {r['integrator']} | {r['step']} | {setting} | {r['outcome']} | {steps} | "
                     f"{drift} | {note.replace('|', '/')} |")
    lines += ["", "## Largest stable setting", "", "| case | integrator | step | largest stable |", "|---|---|---|---|"]
    for name, _, sweep, what, _ in CASES:
        if len(sweep) < 2:
            continue
        for method, step in [s for s in SETTINGS if any(r["case"] == name and (r["integrator"], r["step"]) == s for r in rows)]:
            ok = [r["setting"] for r in rows if r["case"] == name and r["integrator"] == method
                  and r["step"] == step and r["outcome"] == "stable"]
            lines.append(f"| {name} | {method} | {step} | {max(ok):g} {what} |" if ok else
                         f"| {name} | {method} | {step} | none |")
    return "\n".join(lines) + "\n"
