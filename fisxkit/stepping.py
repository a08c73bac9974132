"""Step controllers: how long the next step is. Every frame ends exactly on its frame time."""
from __future__ import annotations

import math

import numpy as np


class Fixed:
    """A constant step: ``dt`` rounded down so a whole number of steps fills each frame."""

    name = "fixed"
    dt_min = 0.0

    def __init__(self, dt, frame_time):
        self.steps = max(1, math.ceil(frame_time / dt * (1 - 1e-12)))
        self.dt = frame_time / self.steps

    def choose(self, state, remaining):
        return remaining if remaining < 1.5 * self.dt else self.dt


class Fisx:
    """The paper's rule: dt = scale * min(1 / |spread of velocities|, 1 / |spread of forces|).

    The spread of a vector field is |max - min| of its components over free particles. The
    rule is dimensionally loose (kept for comparison): ``scale`` carries the units. The step is
    capped at ``dt`` and cut so the frame ends exactly.
    """

    name = "fisx"

    def __init__(self, scale, dt_max, dt_min):
        self.scale, self.dt_max, self.dt_min = scale, dt_max, dt_min

    def choose(self, state, remaining):
        free = ~state.fixed
        if not free.any():
            return min(self.dt_max, remaining)
        v = state.velocity[free]
        f = state.force[free]
        spread_v = float(np.linalg.norm(v.max(axis=0) - v.min(axis=0)))
        spread_f = float(np.linalg.norm(f.max(axis=0) - f.min(axis=0)))
        dt = self.dt_max
        for spread in (spread_v, spread_f):
            if spread > 0.0:
                dt = min(dt, self.scale / spread)
        return remaining if dt >= remaining else dt


def make_step_controller(integrator: dict, frame_time: float):
    if integrator["step"] == "fisx":
        return Fisx(integrator["scale"], integrator["dt"], integrator["dt_min"])
    return Fixed(integrator["dt"], frame_time)
