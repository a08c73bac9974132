"""Step controllers: how long the next step is. Every frame ends exactly on its frame time."""
from __future__ import annotations

import inspect
import math

import numpy as np


class Fixed:
    """A constant step: ``dt`` rounded down so a whole number of steps fills each frame."""

    name = "fixed"
    dt_min = 0.0
    limit = "fixed"

    def __init__(self, dt, frame_time):
        self.counts = {}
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
    limit = "fisx"

    def __init__(self, scale, dt_max, dt_min, comm=None):
        self.scale, self.dt_max, self.dt_min = scale, dt_max, dt_min
        self.comm = comm
        self.counts = {}

    def choose(self, state, remaining):
        free = ~state.fixed
        v, f = state.velocity[free], state.force[free]
        hi = np.concatenate([v.max(axis=0), f.max(axis=0)]) if free.any() else np.full(6, -np.inf)
        lo = np.concatenate([v.min(axis=0), f.min(axis=0)]) if free.any() else np.full(6, np.inf)
        if self.comm is not None and self.comm.size > 1:  # the spread over every process's particles
            hi, lo = self.comm.max(hi), self.comm.min(lo)
        if not np.all(np.isfinite(hi)):
            return min(self.dt_max, remaining)
        spread_v = float(np.linalg.norm(hi[:3] - lo[:3]))
        spread_f = float(np.linalg.norm(hi[3:] - lo[3:]))
        dt = self.dt_max
        for spread in (spread_v, spread_f):
            if spread > 0.0:
                dt = min(dt, self.scale / spread)
        return remaining if dt >= remaining else dt


class CFL:
    """dt = safety * min over criteria, capped at ``dt``, cut so the frame ends exactly.

    Criteria: ``speed`` (r / |v|: no particle moves more than a radius), ``force``
    (sqrt(2 r m / |F|): from rest, no particle is pushed a radius), plus those of the declared
    dynamics' kernels (``time_step(state, constants, tables)``: contact sqrt(μ/k), binder
    sqrt(μ/k), viscous and damping m/c, thermal c/g). A kernel whose ``time_step`` also takes
    ``near`` gets the mask of particles close to a contact (``proximity``, the backend's
    ``near``) and limits only those: the contact limit then binds at the bounce, not in flight.
    ``counts`` tells, per criterion, how many steps it limited; ``limit`` the one that set the
    last step.
    """

    name = "cfl"

    def __init__(self, safety, dt_max, dt_min, model, criteria=None, comm=None):
        self.safety, self.dt_max, self.dt_min = safety, dt_max, dt_min
        self.model, self.comm = model, comm
        self.only = set(criteria) if criteria else None
        self.counts: dict[str, int] = {}
        self.limit = ""
        self.proximity = None  # the backend's near(state, skin), for criteria that act only near contact
        self.view = lambda state: (state, state.local_tables())  # the backend's step_view: what the limits read
        # each dynamic's time_step, and whether it limits only the particles near a contact
        self.time_steps = [(d, d.module.time_step, "near" in inspect.signature(d.module.time_step).parameters)
                           for d in model.dynamics if hasattr(d.module, "time_step")]

    def limits(self, state) -> dict:
        free = ~state.fixed
        out = {}
        if free.any():
            r, m = state.radius[free], state.mass[free]
            speed = np.linalg.norm(state.velocity[free], axis=1)
            force = np.linalg.norm(state.force[free], axis=1)
            with np.errstate(divide="ignore"):
                out["speed"] = float(np.min(r / speed)) if speed.max() > 0 else math.inf
                out["force"] = float(np.min(np.sqrt(2 * r * m / force))) if force.max() > 0 else math.inf
        near = None
        view, tables = self.view(state)  # under MPI: this rank's rows and its ghosts
        for d, fn, local in self.time_steps:
            kwargs = {}
            if local and self.proximity is not None:
                if near is None:  # particles close enough to touch within a few steps
                    near = np.zeros(view.n, bool)  # a ghost counts where it is owned
                    near[:state.n] = self.proximity(state, min(SKIN * self.safety, 1.0))  # the search covers one skin
                kwargs["near"] = near
            for name, value in fn(view, d.constants, tables, **kwargs).items():
                out[name] = min(out.get(name, math.inf), value)
        if self.only is not None:
            out = {k: v for k, v in out.items() if k in self.only}
        if self.comm is not None and self.comm.size > 1:  # each limit's minimum over every process
            merged = {}
            for part in self.comm.allgather(out):
                for k, v in part.items():
                    merged[k] = min(merged.get(k, math.inf), v)
            out = dict(sorted(merged.items()))
        return out

    def choose(self, state, remaining):
        dt, self.limit = self.dt_max, "dt"
        for name, value in self.limits(state).items():
            if self.safety * value < dt:
                dt, self.limit = self.safety * value, name
        if dt >= remaining:
            dt, self.limit = remaining, self.limit
        elif dt > 0.5 * remaining:
            dt = 0.5 * remaining  # two even steps rather than a long one and a sliver
        self.counts[self.limit] = self.counts.get(self.limit, 0) + 1
        return dt


# A local criterion (a kernel's time_step taking ``near``) binds the particles within (1 + skin)
# times contact distance, skin = SKIN * safety (at most 1). The speed criterion lets a pair close
# at most safety (r_i + r_j) a step, so a particle is flagged for SKIN steps before it touches.
SKIN = 1.5


def make_step_controller(integrator: dict, frame_time: float, model=None, comm=None):
    """The scene's step controller; ``comm``: the run's processes, over which the adaptive ones
    take their spreads and minima (every process takes the same step)."""
    if integrator["step"] == "fisx":
        return Fisx(integrator["scale"], integrator["dt"], integrator["dt_min"], comm)
    if integrator["step"] == "cfl":
        return CFL(integrator["safety"], integrator["dt"], integrator["dt_min"], model, integrator["criteria"], comm)
    return Fixed(integrator["dt"], frame_time)
