"""The scheduler: one Simulation steps a scene's model and state.

Step order (every step)::

    1. controllers at "start-of-step"
    2. forces: zero accumulators; for each phase in order, one fused neighbour traversal of
       every pair dynamic of that phase; then bond loops (binders); then body forces (gravity)
    3. controllers at "after-forces"
    4. step size from the step controller (``fixed`` or ``fisx``), cut so the frame ends exactly
    5. stability check on the step about to be taken: non-finite values, or a particle that
       would move more than ``integrator.max_move`` of its radii, stop the run with
       :class:`~fisxkit.errors.SimulationFailure` while the state is still the last good one
    6. integrate (semi-implicit Euler: v += dt F/m, x += dt v; or velocity Verlet: half kick,
       drift, and the closing half kick after the next force pass; fixed particles never
       move), then advance other fields from their rates (temperature += dt heat / capacity)
    7. controllers at "end-of-step"
    8. time += dt; at a frame's end, controllers at "end-of-frame", then outputs (runner)
"""
from __future__ import annotations

import math
import time as _time

import numpy as np

from . import integrate
from .build import build
from .errors import SimulationFailure
from .registry import load, registry as default_registry
from .scene import schema
from .stepping import make_step_controller

POINTS = ("start-of-step", "after-forces", "end-of-step", "end-of-frame")


class Context:
    """What a controller may touch: the state, the model's dynamics, time and step, and a
    random generator seeded from the scene (deterministic)."""

    def __init__(self, sim):
        self._sim = sim
        self.rng = np.random.default_rng(sim.config.scene["seed"] + 1)
        self.dt = 0.0

    @property
    def state(self):
        return self._sim.state

    @property
    def time(self):
        return self._sim.state.time

    @property
    def material_names(self) -> list:
        return self._sim.model.material_names

    @property
    def node_paths(self) -> list:
        return self._sim.model.node_paths

    def set_constants(self, dynamic: str, **values):
        """Change kernel constants of a declared dynamic (takes effect next force pass)."""
        self._sim.model.dynamic(dynamic).constants.update(values)
        self._sim.backend.update_params()


class Simulation:
    """A loaded scene. ``step()`` advances one step; ``advance_frame()`` one frame;
    ``positions``/``velocities`` are the live numpy arrays (index = stable particle id)."""

    def __init__(self, config, registry=None):
        self.registry = registry or default_registry()
        self.config = config
        self.model, self.state = build(config, self.registry)
        bspec = self.registry.get("backend", config.backend["type"])
        self.backend = load(bspec.kernel, bspec)(self.model, self.state, config.backend)
        self.stepper = make_step_controller(config.integrator, config.time["frame_time"], self.model)
        self.timings = self.backend.timings  # one table for the whole step
        self.ctx = Context(self)
        self.controllers = {p: [] for p in POINTS}
        for name, params in config.controllers:
            spec = self.registry.get("controller", name)
            ctl = load(spec.kernel, spec)(params, self.ctx)  # parameters were checked by validation
            for point in spec.at:
                self.controllers[point].append(ctl)
        self.max_move = config.integrator["max_move"]
        self.verlet = config.integrator["method"] == "velocity-verlet"
        self._open = 0.0  # velocity Verlet: the last step's dt while its closing half kick is pending
        self.last_dt = 0.0
        self.dt_range = [math.inf, 0.0]
        self.steps_in_frame = 0
        self.compute_seconds = 0.0

    # -- stepping -------------------------------------------------------------------
    def _run_controllers(self, point):
        if self.controllers[point]:
            t0 = _time.perf_counter()
            for ctl in self.controllers[point]:
                ctl(self.ctx)
            self.timings.tick("controllers", t0)

    def step(self, remaining=math.inf) -> float:
        """One step of at most ``remaining`` seconds; returns the step taken."""
        s = self.state
        self._run_controllers("start-of-step")
        self.backend.forces(s)
        self._close()
        self._run_controllers("after-forces")
        t0 = _time.perf_counter()
        dt = self.stepper.choose(s, remaining)
        if dt < self.stepper.dt_min and dt < remaining:
            raise SimulationFailure(self._message(f"the fisx step collapsed to {dt:.3g} s (below dt_min "
                                                  f"{self.stepper.dt_min:.3g} s)", None))
        kick = 0.5 * dt if self.verlet else dt
        bad, worst = integrate.check_step(s.position, s.velocity, s.force, s.inv_mass, s.radius, dt, kick)
        if bad or worst > self.max_move:
            self._fail(dt, bad, kick)
        if self.verlet:
            integrate.kick(s.velocity, s.force, s.inv_mass, kick)
            integrate.drift(s.position, s.velocity, s.inv_mass, dt)
            self._open = dt  # the closing half kick waits for the forces at the new positions
        else:
            integrate.semi_implicit_euler(s.position, s.velocity, s.force, s.inv_mass, dt)
        self.timings.tick("step size, check, integrate", t0)
        self.backend.advance(s, dt)
        self.ctx.dt = dt
        self._run_controllers("end-of-step")
        s.time += dt
        s.step += 1
        self.last_dt = dt
        self.dt_range[0] = min(self.dt_range[0], dt)
        self.dt_range[1] = max(self.dt_range[1], dt)
        self.steps_in_frame += 1
        return dt

    def advance_frame(self):
        """Steps until the current frame's end time, which is hit exactly."""
        t0 = _time.perf_counter()
        s = self.state
        end = (s.frame + 1) * self.config.time["frame_time"]
        self.dt_range = [math.inf, 0.0]
        self.steps_in_frame = 0
        while True:
            remaining = end - s.time
            dt = self.step(remaining)
            if dt >= remaining or end - s.time <= 1e-12 * end:
                break
        s.time = end
        s.frame += 1
        self.synchronize()
        self._run_controllers("end-of-frame")
        self.compute_seconds += _time.perf_counter() - t0

    def _close(self):
        """Velocity Verlet: the second half kick of the last step, with the forces just computed."""
        if self._open:
            integrate.kick(self.state.velocity, self.state.force, self.state.inv_mass, 0.5 * self._open)
            self._open = 0.0

    def synchronize(self):
        """Bring velocities to the current time (velocity Verlet leaves them half a step behind
        between steps; frames always end synchronized)."""
        if self._open:
            self.backend.forces(self.state)
            self._close()

    def run(self, frames=None):
        """Advance ``frames`` frames (default: the scene's) with no output."""
        for _ in range(frames if frames is not None else self.config.time["frames"]):
            self.advance_frame()

    # -- inspection -----------------------------------------------------------------
    @property
    def positions(self):
        return self.state.position

    @property
    def velocities(self):
        return self.state.velocity

    def kinetic_energy(self) -> float:
        s = self.state
        return float(0.5 * np.sum(s.mass[~s.fixed] * np.sum(s.velocity[~s.fixed] ** 2, axis=1)))

    def momentum(self) -> np.ndarray:
        s = self.state
        free = ~s.fixed
        return (s.mass[free, None] * s.velocity[free]).sum(axis=0)

    def potential_energies(self) -> dict:
        """Potential energy of every dynamic that defines one (e.g. binders, gravity)."""
        out = {}
        for d in self.model.dynamics:
            fn = getattr(d.module, "potential_energy", None)
            if fn is not None:
                out[d.spec.name] = fn(self.state, d.constants, self.model.tables)
        return out

    def save(self, path):
        """Write the full state to ``path`` (a checkpoint: ``load_state`` reads it back)."""
        from .output.checkpoint import write_checkpoint
        write_checkpoint(path, self)

    def kernel_source(self) -> str:
        return self.backend.kernel_source()

    # -- failure --------------------------------------------------------------------
    def _fail(self, dt, bad, kick):
        s = self.state
        ratio = integrate.move_ratio(s.position, s.velocity, s.force, s.inv_mass, s.radius, dt, kick)
        finite = np.isfinite(s.position).all(axis=1) & np.isfinite(s.velocity).all(axis=1) & \
            np.isfinite(s.force).all(axis=1)
        if bad:
            idx = np.nonzero(~finite | ~np.isfinite(ratio))[0]
            what = "non-finite position, velocity or force"
        else:
            idx = np.nonzero(ratio > self.max_move)[0]
            idx = idx[np.argsort(-ratio[idx], kind="stable")]
            what = (f"a step of {dt:.3g} s would move a particle {ratio[idx[0]]:.3g} of its radii "
                    f"(limit integrator.max_move = {self.max_move:g})")
        raise SimulationFailure(self._message(what, idx))

    def _message(self, what, idx):
        s = self.state
        text = f"step {s.step} (t = {s.time:.6g} s, frame {s.frame}): {what}"
        if idx is not None and len(idx):
            ids = s.id[idx[:5]]
            text += f"; particle ids {', '.join(map(str, ids))}"
            if len(idx) > 5:
                text += f" and {len(idx) - 5} more"
            dyn = self.blame(idx[:5])
            text += f"; dynamic {dyn}" if dyn else "; no force acts on them: their velocity alone is too large"
        return text + ". Reduce integrator.dt or use a smaller step controller scale."

    def blame(self, idx) -> str:
        """The dynamic whose force on particles ``idx`` is non-finite or largest."""
        from .diagnose import forces_by_dynamic
        worst, name = -1.0, ""
        for dyn, force in forces_by_dynamic(self).items():
            f = force[idx]
            mag = math.inf if not np.isfinite(f).all() else float(np.abs(f).max(initial=0.0))
            if mag > worst:
                worst, name = mag, dyn
        if not name or worst == 0.0:
            return ""  # no force involved: the velocity alone is too large
        return f"'{name}' (|F| = {worst:.3g} N)" if math.isfinite(worst) else f"'{name}' (non-finite force)"


def load_scene(path, registry=None) -> Simulation:
    """Validate and build the scene at ``path``; returns a :class:`Simulation`."""
    return Simulation(schema.load(path, registry), registry)


def from_text(text, file="<scene>", registry=None) -> Simulation:
    return Simulation(schema.validate(text, file, registry), registry)
