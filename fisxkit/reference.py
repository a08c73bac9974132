"""Analytic reference solutions a scene may declare (``reference: {solution: NAME}``) for
``fisxkit report accuracy``; without one the report compares with a much finer run.

Each solution checks that the scene is the case it solves, then gives the exact positions at
any time from the scene's own initial state, so the report measures the integrators alone.
"""
from __future__ import annotations

import numpy as np

from .errors import Problem, SceneError


def _fail(config, message):
    line, col = config.mark(("reference", "solution"))
    raise SceneError([Problem(config.file, line, col, "reference", "solution", message)])


def harmonic_pair(sim):
    """Two free particles joined by one undamped binder, optionally in uniform gravity, moving
    along their separation: the relative coordinate is a harmonic oscillator of angular frequency
    sqrt(k / mu) about the rest length, the centre of mass moves ballistically."""
    config, s = sim.config, sim.state
    binders = s.local_tables().get("binders")
    others = sorted(set(config.dynamics) - {"binders", "gravity"})
    if s.n != 2 or binders is None or len(binders["a"]) != 1:
        _fail(config, f"harmonic-pair needs exactly two particles and one binder; the scene has {s.n} particles "
                      f"and {0 if binders is None else len(binders['a'])} binders")
    if others:
        _fail(config, f"harmonic-pair allows only the binders and gravity dynamics; remove {', '.join(others)}")
    if binders["damping"][0] != 0 or np.any(s.fixed):
        _fail(config, "harmonic-pair needs an undamped binder (damping: 0) between two free particles")
    x, v, m = s.position.copy(), sim.velocities.copy(), s.mass.copy()
    a, b = int(binders["a"][0]), int(binders["b"][0])
    r = x[b] - x[a]
    s0 = float(np.linalg.norm(r))
    unit = r / s0
    dv = v[b] - v[a]
    if np.linalg.norm(dv - unit * (dv @ unit)) > 1e-12 * (1 + np.linalg.norm(dv)):
        _fail(config, "harmonic-pair needs the initial relative velocity along the binder (the motion stays on a line)")
    total = m[a] + m[b]
    mu = m[a] * m[b] / total
    rest, k = float(binders["rest"][0]), float(binders["stiffness"][0])
    omega = np.sqrt(k / mu)
    g = np.asarray(config.dynamics["gravity"]["g"], float) if "gravity" in config.dynamics else np.zeros(3)
    com, vcom = (m[a] * x[a] + m[b] * x[b]) / total, (m[a] * v[a] + m[b] * v[b]) / total
    ds0 = float(dv @ unit)

    def positions(t):
        sep = rest + (s0 - rest) * np.cos(omega * t) + ds0 / omega * np.sin(omega * t)
        centre = com + vcom * t + 0.5 * g * t * t
        out = x.copy()
        out[a] = centre - m[b] / total * sep * unit
        out[b] = centre + m[a] / total * sep * unit
        return out
    return positions


SOLUTIONS = {"harmonic-pair": harmonic_pair}
