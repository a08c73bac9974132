"""The backend contract: what the scheduler (fisxkit/simulation.py) calls, and nothing else.

A backend decides where and in what order the fused kernels run; it never changes the physics.
It is constructed as ``Backend(model, state, params)`` (``params``: the scene's ``backend``
section, validated) and must provide:

* ``forces(state)``: fill every accumulator (``force`` and the dynamics' outputs) afresh, nothing
  left of the last step, for the current positions, velocities and fields: the pair phases in order (shadow
  contacts inside them), the bond loops, the body forces;
* ``advance(state, dt)``: after the integrator, the fields that advance from their rates
  (temperature from heat);
* ``particles_changed(state)``: the state's rows changed (particles added, removed, restored,
  migrated; ``state.generation`` was bumped): rebuild what is indexed by row;
* ``near(state, skin)``: mask of free particles within ``(1 + skin)`` contact distance of
  another particle, face or cylinder, as the last force pass left them (the ``cfl`` contact
  limit);
* ``step_view(state)``: (a state-like view, tables by its rows) for the step controller's
  limits (the state itself; under MPI its rows and ghosts);
* ``alone(model, state)``: a backend of the same kind, in this process, for a model with fewer
  dynamics (failure diagnosis evaluates each dynamic alone);
* ``update_params()``: re-read the dynamics' constants (``Simulation.set_params`` changed
  them; the next force pass uses them);
* ``run_state()`` and ``restore_run_state(saved)``: what the backend learned from the run (a
  JSON-able dict, saved in checkpoints; ``single-scope``: its tuned skin), and taking it up
  when a run resumes (ValueError if ``saved`` is not such a dict), so that a resumed run
  chooses as the uninterrupted one does;
* ``kernels``: the generated kernel module (its numba functions are what
  ``Simulation.prepare_kernels`` counts as compiled or cached);
* ``kernel_source()`` and ``kernel_path``: the generated kernel module and the cached file
  numba keys its machine code on (``fisxkit kernel``);
* ``threads`` (numba threads it runs on), ``timings`` (a :class:`~fisxkit.timing.Timings`:
  seconds per part of the step) and ``describe()`` (a dict for run.json).

Kernels read the state's fields and the topology's local rows (``state.local_tables()``) and
write only accumulators; the integrator, controllers and outputs work on ``state`` directly.
"""
from __future__ import annotations


class Backend:
    """Base class of the built-in backends: the attributes every backend has."""

    threads: int = 1

    def __init__(self, model, state, params):
        self.model, self.params = model, dict(params)

    def forces(self, state):
        raise NotImplementedError

    def advance(self, state, dt):
        raise NotImplementedError

    def particles_changed(self, state):
        raise NotImplementedError

    def near(self, state, skin):
        raise NotImplementedError

    def alone(self, model, state):
        return type(self)(model, state, self.params)

    def step_view(self, state):
        return state, state.local_tables()

    def update_params(self):
        raise NotImplementedError

    def run_state(self) -> dict:
        return {}

    def restore_run_state(self, saved: dict):
        pass

    def kernel_source(self) -> str:
        raise NotImplementedError

    @property
    def kernel_path(self) -> str:
        raise NotImplementedError

    def describe(self) -> dict:
        return {"threads": self.threads}
