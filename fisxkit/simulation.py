"""The scheduler: one Simulation steps a scene's model and state.

Step order (every step)::

    1. controllers at "start-of-step"
    2. forces: zero accumulators; for each phase in order, one fused neighbour traversal of
       every pair dynamic of that phase; then bond loops (binders); then body forces (gravity)
    3. controllers at "after-forces"
    4. step size from the step controller (``fixed``, ``fisx`` or ``cfl``), cut so the frame ends
       exactly
    5. stability check on the step about to be taken: non-finite values, or a particle that
       would move more than ``integrator.max_move`` of its radii, stop the run with
       :class:`~fisxkit.errors.SimulationFailure` while the state is still the last good one;
       then controllers at "before-drift" (``ctx.dt`` is the step about to be taken: impulses
       give their opening share here)
    6. integrate (semi-implicit Euler: v += dt F/m, x += dt v; or velocity Verlet: half kick,
       drift, and the closing half kick after the next force pass; fixed particles never
       move), then advance other fields from their rates (temperature += dt heat / capacity)
    7. time += dt; controllers at "end-of-step" (emitters and sinks add and remove particles
       here; the backend follows the new count)
    8. at a frame's end, controllers at "end-of-frame", then outputs (runner)
"""
from __future__ import annotations

import math
import os
import sys
import time as _time
from collections.abc import Mapping

import numpy as np

from . import integrate
from .build import build
from .comm import world
from .errors import PluginError, SimulationFailure
from .registry import load, registry as default_registry
from .scene import schema
from .scene.bounds import MAX_STEPS_PER_FRAME
from .state import PARTICLE_COLUMNS, State
from .stepping import make_step_controller

POINTS = ("start-of-step", "after-forces", "before-drift", "end-of-step", "end-of-frame")
# Forest-Ruth (Yoshida) fourth-order composition: velocity Verlet steps of w1, w0, w1 times dt
_CBRT2 = 2.0 ** (1.0 / 3.0)
FOREST_RUTH = (1.0 / (2.0 - _CBRT2), -_CBRT2 / (2.0 - _CBRT2), 1.0 / (2.0 - _CBRT2))


class Context:
    """What a controller may touch: the state, the model's dynamics, time and step, random
    generators seeded from the scene (deterministic), and adding and removing particles."""

    def __init__(self, sim):
        self._sim = sim
        self.rng = np.random.default_rng(sim.config.scene["seed"] + 1)
        self.dt = 0.0
        self.point = ""  # the point of the step the controllers run at (a controller may run at several)
        self.ledger = {"emitted": 0, "emitted_mass": 0.0, "removed": 0, "removed_mass": 0.0}

    @property
    def state(self):
        return self._sim.state

    @property
    def time(self):
        """Simulated time: the step's start before the step, its end at ``end-of-step``."""
        return self._sim.state.time

    @property
    def config(self):
        """The validated scene (read only)."""
        return self._sim.config

    @property
    def material_names(self) -> list:
        return self._sim.model.material_names

    @property
    def node_paths(self) -> list:
        return self._sim.model.node_paths

    @property
    def fields(self) -> dict:
        """Default value of every plugin field for each material: {material: {field: value}}."""
        return self._sim.model.material_fields

    def reduce(self, value, op="sum"):
        """``value`` summed (``op`` "sum"), or its maximum ("max") or minimum ("min"), over the
        processes of the run: the identity on one process. Every process must call it at the
        same point (controllers run the same code on every rank, so they do)."""
        if self.state.replicated:  # every process holds every particle (before the first force pass)
            return value
        return getattr(self._sim.comm, op)(value)

    def gather_rows(self, rows, names) -> dict:
        """The fields ``names`` at ``rows`` of this process, joined over all processes and
        sorted by id (on every process)."""
        s = self.state
        mine = {k: s.arrays[k][rows] for k in set(names) | {"id"}}
        parts = [mine] if s.replicated else self._sim.comm.allgather(mine)
        joined = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        order = np.argsort(joined["id"], kind="stable")
        return {k: v[order] for k, v in joined.items()}

    def rng_for(self, *key) -> np.random.Generator:
        """A generator that depends only on the scene's seed and ``key`` (e.g. a controller's
        index and an event number): the same draws on a resumed run."""
        return np.random.default_rng([self._sim.config.scene["seed"], *key])

    def node_index(self, path: str) -> int:
        """Index of a node in ``node_paths`` (which lists the nodes controllers fill too)."""
        return self._sim.model.node_paths.index(path)

    def select(self, nodes=None, materials=None, ids=None) -> np.ndarray:
        """Indices of the particles in any of ``nodes`` (paths; children included), of any of
        ``materials`` and with any of ``ids``; a criterion left out selects all."""
        s = self.state
        mask = np.ones(s.n, bool)
        if nodes:
            paths = self.node_paths
            want = [i for i, p in enumerate(paths) if any(p == q or p.startswith(q.rstrip("/") + "/") for q in nodes)]
            mask &= np.isin(s.node, want)
        if materials:
            mask &= np.isin(s.material, [self.material_names.index(m) for m in materials])
        if ids is not None:
            mask &= np.isin(s.id, ids)
        return np.nonzero(mask)[0]

    def removable(self) -> np.ndarray:
        """Mask of particles a controller may remove: free ones no binder, face or cylinder uses."""
        return ~self.state.fixed & ~self._sim.bound_mask()

    def add_particles(self, values: dict) -> np.ndarray:
        """Append free particles (``values``: position, velocity, radius, mass, material, node and
        any field; fields left out take their material's default); returns their indices."""
        return self._sim.add_particles(values)

    def remove_particles(self, drop) -> int:
        """Remove the particles of mask ``drop`` (only :meth:`removable` ones); returns how many."""
        return self._sim.remove_particles(drop)

    def set_params(self, dynamic, **values):
        """Change parameters of a declared dynamic from the next force pass (the one documented
        way for a controller; see :meth:`Simulation.set_params`)."""
        self._sim.set_params(dynamic, **values)


class Simulation:
    """A loaded scene (:func:`fisxkit.load_scene`). ``run(frames, out=...)`` runs it as
    ``fisxkit run`` does; ``step()`` advances one step, ``advance_frame()`` one frame;
    ``params`` and ``set_params`` change a dynamic's parameters; ``add_callback`` calls a
    function every so many frames or steps. ``positions``/``velocities`` are the live numpy
    arrays (``state.id`` holds each row's particle id; when emitters or sinks change the count,
    re-read them after a step)."""

    def __init__(self, config, registry=None):
        t0 = _time.perf_counter()
        self.registry = registry or default_registry()
        self.config = config
        self.comm = world()
        if self.comm.size > 1 and config.backend["type"] == "single-scope":
            raise PluginError(f"{config.file}: backend single-scope runs in one process, and this run has "
                              f"{self.comm.size} (mpiexec -n {self.comm.size}); declare backend: {{type: multi-scope}}")
        self.model, self.state = build(config, self.registry)
        bspec = self.registry.get("backend", config.backend["type"])
        self.backend = load(bspec.kernel, bspec)(self.model, self.state, config.backend)
        self.stepper = make_step_controller(config.integrator, config.time["frame_time"], self.model, self.comm)
        if hasattr(self.stepper, "proximity"):  # the cfl controller's contact limit
            self.stepper.proximity, self.stepper.view = self.backend.near, self.backend.step_view
        self.timings = self.backend.timings  # one table for the whole step
        self.ctx = Context(self)
        self.controllers = {p: [] for p in POINTS}
        self.controller_list = []
        from .contracts import check_controller
        for name, params in config.controllers:
            spec = self.registry.get("controller", name)
            factory = load(spec.kernel, spec)
            check_controller(spec, factory)  # as fisxkit validate does: a clear error, not a TypeError
            ctl = factory(params, self.ctx)  # parameters were checked by validation
            self.controller_list.append(ctl)
            for point in spec.at:
                self.controllers[point].append(ctl)
        self._bound = None  # (generation, mask of the particles the topology tables use: never removed)
        self._unkicked = None  # velocity Verlet: the first id added since the last force pass
        self.max_move = config.integrator["max_move"]
        self.verlet = config.integrator["method"] in ("velocity-verlet", "forest-ruth")
        self.substeps = FOREST_RUTH if config.integrator["method"] == "forest-ruth" else (1.0,)
        self._open = 0.0  # velocity Verlet: the last step's dt while its closing half kick is pending
        self.last_dt = 0.0
        self.dt_range = [math.inf, 0.0]
        self.steps_in_frame = 0
        self.compute_seconds = 0.0
        self.force_evaluations = 0  # force passes so far (the accuracy report's cost axis)
        self.param_changes = {}  # dynamic -> {parameter: value} set during the run (saved in checkpoints)
        self.callbacks = []  # (function, every, "frame" | "step")
        self.command = list(sys.argv)  # the command line run.json records (the CLI puts its own)
        self.setup = {"build_s": _time.perf_counter() - t0}  # seconds before the first step (run.json)

    # -- stepping -------------------------------------------------------------------
    def _run_controllers(self, point):
        if self.controllers[point]:
            t0 = _time.perf_counter()
            self.ctx.point = point
            for ctl in self.controllers[point]:
                ctl(self.ctx)
            self.timings.tick("controllers", t0)

    def step(self, remaining=math.inf) -> float:
        """One step of at most ``remaining`` seconds; returns the step taken."""
        s = self.state
        self._run_controllers("start-of-step")
        self.forces()
        self._close()
        self._run_controllers("after-forces")
        t0 = _time.perf_counter()
        dt = self.stepper.choose(s, remaining)
        if dt < self.stepper.dt_min and dt < remaining:
            raise SimulationFailure(self._message(f"the fisx step collapsed to {dt:.3g} s (below dt_min "
                                                  f"{self.stepper.dt_min:.3g} s)", None))
        first = self.substeps[0] * dt
        kick = 0.5 * first if self.verlet else dt
        bad, worst = integrate.check_step(s.position, s.velocity, s.force, s.inv_mass, s.radius, first, kick)
        if self.comm.size > 1:
            bad, worst = self.comm.sum(bad), self.comm.max(worst)
        if bad or worst > self.max_move:
            self._fail(first, bad, kick)
        self.ctx.dt = dt
        if self.controllers["before-drift"]:
            self.timings.tick("step size, check, integrate", t0)
            self._run_controllers("before-drift")
            t0 = _time.perf_counter()
        if self.verlet:
            for k, w in enumerate(self.substeps):  # Forest-Ruth: three Verlet steps of w dt
                if k:  # the force pass times itself
                    self.timings.tick("step size, check, integrate", t0)
                    self.forces()
                    self._close()
                    t0 = _time.perf_counter()
                integrate.kick(s.velocity, s.force, s.inv_mass, 0.5 * w * dt)
                integrate.drift(s.position, s.velocity, s.inv_mass, w * dt)
                self._open = w * dt  # the closing half kick waits for the forces at the new positions
        else:
            integrate.semi_implicit_euler(s.position, s.velocity, s.force, s.inv_mass, dt)
        self.timings.tick("step size, check, integrate", t0)
        self.backend.advance(s, dt)
        s.time += dt
        s.step += 1
        self._run_controllers("end-of-step")
        self.last_dt = dt
        self.dt_range[0] = min(self.dt_range[0], dt)
        self.dt_range[1] = max(self.dt_range[1], dt)
        self.steps_in_frame += 1
        for fn, every, unit in self.callbacks:
            if unit == "step" and s.step % every == 0:
                fn(self)
        return dt

    def prepare_kernels(self, say=None) -> dict:
        """Compile every kernel of this scene, or load it from numba's cache: two force passes at
        the current state (side-effect free: they only fill the accumulators the next step
        fills again) and the integrator's kernels, so that the steps time only the steps. ``say(text)`` is told
        what is about to happen. Returns ``{"seconds", "compiled"}`` (``compiled``: how many
        functions numba compiled rather than loaded), also kept in ``setup``."""
        from .aside import Aside
        from .cache import compiled_since, machine_code_known
        module = self.backend.kernels
        known = machine_code_known(module)
        if say is not None:
            say("compiling kernels (first run of this composition; cached for the next) ..." if known is False
                else "loading kernels from the cache (compiling what is missing) ...")
        before = compiled_since(module, 0)
        t0 = _time.perf_counter()
        elsewhere = 0
        if known is False and hasattr(self.backend, "aside") and Aside.possible(self.comm):
            aside = self.backend.aside = Aside()  # a first run: a pass that has the generated kernels compiled in parallel
            try:
                aside.call(self._compile_fixed, module, nice=0)  # what the heavy child loads first
                self.backend.forces(self.state)
            finally:
                self.backend.aside = None
                elsewhere = aside.finish()
        for _ in range(2):  # the second pass reuses what the first built
            self.backend.forces(self.state)
        integrate.compile_for(self.state, self.verlet)
        self.timings.clear()  # those passes timed compilation, not a step
        done = {"seconds": _time.perf_counter() - t0, "compiled": compiled_since(module, before) + elsewhere}
        self.setup.update(kernels_s=done["seconds"], compiled=done["compiled"])
        return done

    def _compile_fixed(self):
        """The fixed kernels whose types are known before a pass: the backend's (where it has
        ``compile_fixed``) and the integrator's."""
        getattr(self.backend, "compile_fixed", lambda: None)()
        integrate.compile_for(self.state, self.verlet)

    def forces(self):
        """One force pass at the current state (every accumulator refilled)."""
        self.backend.forces(self.state)
        self.force_evaluations += 1

    def advance_frame(self, during=None):
        """Steps until the current frame's end time, which is hit exactly; ``during(sim)`` is
        called after every step (progress within a long frame). A frame of more than
        ``MAX_STEPS_PER_FRAME`` steps stops the run."""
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
            if during is not None:
                during(self)
            if self.steps_in_frame >= MAX_STEPS_PER_FRAME:
                raise SimulationFailure(self._message(
                    f"{self.steps_in_frame:,} steps did not finish the frame (the last of {dt:.3g} s, "
                    f"{remaining - dt:.3g} s still to go)", None,
                    "The step controller is stuck on tiny steps: raise integrator.dt_min or look for a stiff contact."))
        s.time = end
        s.frame += 1
        self.synchronize()
        self._run_controllers("end-of-frame")
        self.compute_seconds += _time.perf_counter() - t0

    def _close(self):
        """Velocity Verlet: the second half kick of the last step, with the forces just computed
        (not for particles added since: their velocity is already at the current time)."""
        if self._open:
            s = self.state
            if self._unkicked is None:
                integrate.kick(s.velocity, s.force, s.inv_mass, 0.5 * self._open)
            else:  # particles added since the last force pass have their velocity at the current time
                integrate.kick_rows(s.velocity, s.force, s.inv_mass, 0.5 * self._open, np.nonzero(s.id < self._unkicked)[0])
            self._open = 0.0
        self._unkicked = None

    # -- a changing particle count --------------------------------------------------
    def bound_mask(self) -> np.ndarray:
        """Mask of the particles a binder, face or cylinder uses (cached per generation)."""
        s = self.state
        if self._bound is None or self._bound[0] != s.generation:
            bound = np.zeros(s.n, bool)
            for table in s.local_tables().values():
                for col in PARTICLE_COLUMNS:
                    if col in table:
                        rows = table[col]
                        bound[rows[rows >= 0]] = True
            self._bound = (s.generation, bound)
        return self._bound[1]

    def particles_changed(self):
        """The state's rows changed (particles added, removed, restored): the backend follows."""
        self.backend.particles_changed(self.state)

    def add_particles(self, values: dict) -> np.ndarray:
        s = self.state
        k = len(values["position"])
        if k == 0:
            return np.zeros(0, np.int64)
        material = np.broadcast_to(values["material"], (k,))
        full = {name: np.broadcast_to(v, (k,) + s.arrays[name].shape[1:]) for name, v in values.items()}
        per = self.model.material_fields  # every material has the same settable fields
        for name in next(iter(per.values()), {}):
            if name not in full:
                full[name] = np.array([per[self.model.material_names[m]][name] for m in material])
        full["fixed"] = np.zeros(k, bool)
        full["inv_mass"] = 1.0 / full["mass"]
        if self._open and self._unkicked is None:
            self._unkicked = s.next_id
        self.ctx.ledger["emitted"] += k
        self.ctx.ledger["emitted_mass"] += float(np.sum(full["mass"]))
        if self.comm.rank:  # every rank makes the same particles; the first adds them, the decomposition moves them
            s.next_id += k
            return np.zeros(0, np.int64)
        idx = s.append(full)
        self.particles_changed()
        return idx

    def remove_particles(self, drop) -> int:
        s = self.state
        drop = np.asarray(drop, bool)
        if (drop & ~self.ctx.removable()).any():
            raise ValueError("only free particles that no binder, face or cylinder uses can be removed")
        count, mass = int(drop.sum()), float(np.sum(s.mass[drop]))
        if drop.any():
            s.remove(drop)
            self.particles_changed()
        if self.comm.size > 1 and not s.replicated:
            count, mass = int(self.comm.sum(count)), float(self.comm.sum(mass))
        self.ctx.ledger["removed"] += count
        self.ctx.ledger["removed_mass"] += mass
        return count

    def synchronize(self):
        """Bring velocities to the current time (velocity Verlet leaves them half a step behind
        between steps; frames always end synchronized)."""
        if self._open:
            self.forces()
            self._close()

    # -- the Python API ---------------------------------------------------------------
    @property
    def params(self):
        """Each declared dynamic's current parameters by name: ``sim.params["viscosity"]["alpha"]``;
        ``sim.params["viscosity"].update(alpha=0.2)`` is :meth:`set_params`."""
        from .dynamic_params import SceneParams
        return SceneParams(self)

    def set_params(self, dynamic, **values):
        """Change parameters of the declared ``dynamic``, effective from the next force pass.
        Values are checked as in the scene file, with the same messages
        (:class:`~fisxkit.errors.SceneError`); a per-particle field, a per-binder column or a
        parameter read only at build time is refused. Saved in checkpoints."""
        from .dynamic_params import set_params
        set_params(self, dynamic, values)

    def add_callback(self, fn, every=1, on="frame"):
        """Call ``fn(sim)`` every ``every`` frames (after the frame's outputs) or steps
        (``on="step"``, after the step). Returns ``fn``; ``remove_callback(fn)`` drops it."""
        if on not in ("frame", "step"):
            raise ValueError(f"add_callback: on must be 'frame' or 'step', got {on!r}")
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ValueError(f"add_callback: every must be an integer >= 1, got {every!r}")
        self.callbacks.append((fn, every, on))
        return fn

    def remove_callback(self, fn):
        self.callbacks = [c for c in self.callbacks if c[0] is not fn]

    def frame_callbacks(self):
        """Run the frame callbacks due at the frame just ended."""
        for fn, every, unit in self.callbacks:
            if unit == "frame" and self.state.frame % every == 0:
                fn(self)

    def run(self, frames=None, out=None, *, until=None, resume=False, overwrite=False, progress=False) -> str:
        """Advance ``frames`` more frames (default: on to the scene's ``time.frames``), or to frame
        ``until`` (what ``fisxkit run --frames`` means). With ``out`` (a folder), write what
        ``fisxkit run`` writes (frames, series.pvd, diagnostics.csv, checkpoints, run.json, the
        render section's pictures) and return its closing summary; ``resume`` first restores the
        folder's checkpoint, ``overwrite`` lets a fresh run replace another scene's run there,
        ``progress`` prints progress to stderr. Without ``out`` nothing is written and the
        summary is empty. Frame callbacks run after every frame either way."""
        if frames is not None and until is not None:
            raise ValueError("run: give frames (how many more) or until (the last frame), not both")
        runner = None
        if out is not None:
            from .runner import Runner
            runner = Runner(self, out, verbose=progress)
            runner.prepare(resume=resume, overwrite=overwrite)
        elif resume or overwrite:
            raise ValueError("run: resume and overwrite need an output folder (out=...)")
        target = until if until is not None else (
            self.config.time["frames"] if frames is None else self.state.frame + frames)
        if runner is None:
            while self.state.frame < target:
                self.advance_frame()
                self.frame_callbacks()
            return ""
        if self.state.frame >= target:
            runner.release()
            return f"{self.config.file}: already at frame {self.state.frame} of {target}; nothing to do"
        if progress and self.comm.rank == 0:
            from .progress import Progress
            runner.progress = Progress(target, self.state.frame)
        return runner.run(target)

    # -- inspection -----------------------------------------------------------------
    @property
    def positions(self):
        return self.state.position

    @property
    def velocities(self):
        return self.state.velocity

    def gathered(self):
        """The whole state, rows in increasing id, on the first process (None on the others);
        on one process, the state itself. Every process must call it (under MPI it gathers)."""
        s = self.state
        if self.comm.size == 1 or s.replicated:
            return s if self.comm.rank == 0 else None
        parts = {k: self.comm.gatherv(v) for k, v in s.arrays.items()}
        if self.comm.rank:
            return None
        from .state import CORE_FIELDS
        core = {f.name for f in CORE_FIELDS}
        whole = State(0, tuple(f for f in s.specs.values() if f.name not in core), s.tables)
        order = np.argsort(parts["id"], kind="stable")
        whole.put({k: v[order] for k, v in parts.items()})
        whole.time, whole.step, whole.frame, whole.next_id = s.time, s.step, s.frame, s.next_id
        return whole

    def kinetic_energy(self, state=None) -> float:
        """Of the free particles (of ``state``, default all of the run's, over every process)."""
        s = state if state is not None else self.state
        value = float(0.5 * np.sum(s.mass[~s.fixed] * np.sum(s.velocity[~s.fixed] ** 2, axis=1)))
        return value if state is not None or self.comm.size == 1 else self.comm.sum(value)

    def momentum(self, state=None) -> np.ndarray:
        s = state if state is not None else self.state
        free = ~s.fixed
        value = (s.mass[free, None] * s.velocity[free]).sum(axis=0)
        return value if state is not None or self.comm.size == 1 else self.comm.sum(value)

    def potential_energies(self, state=None) -> dict:
        """Potential energy of every dynamic that defines one (e.g. binders, gravity), of
        ``state`` (default the run's; under MPI gathered on the first process, None elsewhere)."""
        s = state if state is not None else self.gathered()
        if s is None:
            return None
        out = {}
        for d in self.model.dynamics:
            fn = getattr(d.module, "potential_energy", None)
            if fn is not None:
                out[d.spec.name] = fn(s, d.constants, s.local_tables())
        return out

    def save(self, path):
        """Write the full state to ``path`` (a checkpoint: ``load_state`` reads it back)."""
        from .output.checkpoint import write_checkpoint
        write_checkpoint(path, self)

    def kernel_source(self) -> str:
        return self.backend.kernel_source()

    # -- failure --------------------------------------------------------------------
    def _fail(self, dt, bad, kick):
        """Stop the run: every process raises the same message, made from the whole state."""
        s = self.gathered()
        text = self._failure_text(s, dt, bad, kick) if s is not None else None
        raise SimulationFailure(self.comm.bcast(text))

    def _failure_text(self, s, dt, bad, kick):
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
        return self._message(what, idx, state=s)

    def _message(self, what, idx, advice="Reduce integrator.dt or use a smaller step controller scale.", state=None):
        s = state if state is not None else self.state
        text = f"step {s.step} (t = {s.time:.6g} s, frame {s.frame}): {what}"
        if idx is not None and len(idx):
            ids = s.id[idx[:5]]
            text += f"; particle ids {', '.join(map(str, ids))}"
            if len(idx) > 5:
                text += f" and {len(idx) - 5} more"
            dyn = self.blame(idx[:5], s)
            text += f"; dynamic {dyn}" if dyn else "; no force acts on them: their velocity alone is too large"
        return f"{text}. {advice}"

    def blame(self, idx, state=None) -> str:
        """The dynamic whose force on particles ``idx`` (rows of ``state``, default the run's)
        is non-finite or largest."""
        from .diagnose import forces_by_dynamic
        worst, name = -1.0, ""
        for dyn, force in forces_by_dynamic(self, state).items():
            f = force[idx]
            mag = math.inf if not np.isfinite(f).all() else float(np.abs(f).max(initial=0.0))
            if mag > worst:
                worst, name = mag, dyn
        if not name or worst == 0.0:
            return ""  # no force involved: the velocity alone is too large
        return f"'{name}' (|F| = {worst:.3g} N)" if math.isfinite(worst) else f"'{name}' (non-finite force)"


def load_scene(source, registry=None) -> Simulation:
    """Validate and build a scene: ``source`` is a scene file's path, a mapping of the file's
    sections (``{"scene": {...}, "nodes": [...], ...}``; numpy values allowed) or the YAML
    text itself. Problems raise :class:`~fisxkit.errors.SceneError` with the messages
    ``fisxkit validate`` prints (no line numbers for a mapping)."""
    t0 = _time.perf_counter()
    if isinstance(source, Mapping):
        config = schema.validate_mapping(source, registry)
    elif isinstance(source, str) and _is_yaml_text(source):
        config = schema.validate(source, "<scene>", registry)
    elif isinstance(source, (str, os.PathLike)):
        config = schema.load(source, registry)
    else:
        raise TypeError(f"load_scene: expected a path, a mapping or YAML text, got {type(source).__name__}")
    return _built(config, registry, t0)


def _built(config, registry, t0) -> Simulation:
    checked = _time.perf_counter() - t0
    sim = Simulation(config, registry)
    sim.setup = {"check_s": checked, **sim.setup}
    return sim


def _is_yaml_text(text: str) -> bool:
    """A string is YAML text rather than a path when it spans lines or holds a mapping's
    ``key: value`` and names no file."""
    return "\n" in text or (": " in text and not os.path.exists(text))


def from_text(text, file="<scene>", registry=None) -> Simulation:
    """A scene from its YAML text (``file`` names it in messages)."""
    t0 = _time.perf_counter()
    return _built(schema.validate(text, file, registry), registry, t0)
