"""Test helpers for plugin authors, also registered as a pytest plugin (fisxkit's ``pytest11``
entry point), so every pytest session where fisxkit is installed has the fixtures
``fisxkit_scene`` (:func:`run_scene`) and ``fisxkit_pair_forces`` (:func:`assert_pair_forces`).

* :func:`run_scene` builds a scene from its YAML text (dedented) and runs a few frames.
* :func:`pair_forces` and :func:`assert_pair_forces` compare the force a pair dynamic's fused
  kernel computes with a naive O(N²) evaluation of its pair function in Python.

Importing this module imports neither numpy nor numba (pytest imports it at start-up).
"""
from __future__ import annotations

import inspect
import textwrap

import pytest


def run_scene(text, frames=1, registry=None, file="<test scene>"):
    """The :class:`~fisxkit.simulation.Simulation` of the YAML scene ``text`` after ``frames``
    frames (0: built, not stepped). ``registry``: plugins to use instead of the installed ones."""
    from .simulation import from_text
    sim = from_text(textwrap.dedent(text), file, registry)
    for _ in range(frames):
        sim.advance_frame()
    return sim


def pair_forces(sim, dynamic, law=None):
    """``(fused, naive)``: two (n, 3) arrays of the force on each particle from the pair
    dynamic ``dynamic`` alone, at the simulation's current state.

    ``fused``: a force pass of the scene's backend with ``dynamic`` as the only dynamic (no other
    dynamic's forces, no shadow contacts with faces or cylinders). ``naive``: for each particle
    i, the sum over every other particle j with d < reach(...) of the dynamic's force function
    (``law``, if given: a Python function taking arguments by the same names, an independent
    statement of the force law) called in Python with the arguments the kernel would get:
    geometry from i and j (``d``, ``ux``, ..., ``dvz``), ``<field>_i`` and ``<field>_j`` from
    the state after that force pass (so a force stage reads the fused earlier stages' sums),
    constants. Every stage whose outputs include ``force`` counts; other outputs are ignored.
    Nothing is symmetrised: the naive sum evaluates the law for (i, j) and for (j, i), so a law
    that breaks its reaction rule shows as a difference. O(N²) Python calls: keep N in the hundreds."""
    from dataclasses import replace

    import numpy as np

    bound = sim.model.dynamic(dynamic)
    if bound.spec.form != "pair":
        raise ValueError(f"pair_forces compares pair dynamics; {dynamic!r} is a {bound.spec.form} dynamic")
    state = sim.state.copy()
    sim.backend.alone(replace(sim.model, dynamics=(bound,)), state).forces(state)
    fused = np.array(state.force)
    naive = np.zeros_like(fused)
    stages = [(s, [o.name for o in s.outputs].index("force")) for s in bound.spec.all_stages()
              if any(o.name == "force" for o in s.outputs)]
    sides = [tuple({name + suffix: _value(values[row]) for name, values in state.arrays.items()}
                   for suffix in ("_i", "_j")) for row in range(state.n)]
    for stage, at in stages:
        fn = law if law is not None else getattr(bound.module, stage.function)
        reach = getattr(bound.module, stage.reach)
        fn_args, reach_args = list(inspect.signature(fn).parameters), list(inspect.signature(reach).parameters)
        for i in range(state.n):
            for j in range(state.n):
                if i == j:
                    continue
                args = dict(bound.constants, **sides[i][0], **sides[j][1], **_geometry(state, i, j))
                if not args["d"] < reach(**{a: args[a] for a in reach_args}):
                    continue
                value = fn(**{a: args[a] for a in fn_args})
                naive[i] += value if len(stage.outputs) == 1 else value[at]
    return fused, naive


def assert_pair_forces(sim, dynamic, law=None, rtol=1e-12) -> float:
    """Assert that :func:`pair_forces` agree: the largest difference of any component is at most
    ``rtol`` times the largest naive component, and some pair is within reach (else the
    comparison would prove nothing). Returns that relative difference."""
    import numpy as np

    fused, naive = pair_forces(sim, dynamic, law)
    scale = float(np.abs(naive).max(initial=0.0))
    assert scale > 0.0, f"{dynamic}: no pair of the {len(naive)} particles is within reach, or every force is 0"
    gap = np.abs(fused - naive)
    worst = int(np.argmax(gap.max(axis=1)))
    error = float(gap.max()) / scale
    assert error <= rtol, (f"{dynamic}: the fused force differs from the naive sum by {error:.3g} of the largest "
                           f"force (allowed {rtol:g}); worst particle id {int(sim.state.id[worst])}: fused "
                           f"{fused[worst].tolist()}, naive {naive[worst].tolist()}")
    return error


def _geometry(state, i, j) -> dict:
    """The geometry names of the pair (i, j), as the fused kernel computes them."""
    import math

    a = state.arrays
    dx, dy, dz = (a["position"][i] - a["position"][j]).tolist()
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d > 0.0:
        ux, uy, uz = dx / d, dy / d, dz / d
    else:  # coincident: a direction fixed by the ids, opposite for the two
        ux, uy, uz = (1.0 if a["id"][i] < a["id"][j] else -1.0), 0.0, 0.0
    dvx, dvy, dvz = (a["velocity"][i] - a["velocity"][j]).tolist()
    return dict(d=d, ux=ux, uy=uy, uz=uz, dx=dx, dy=dy, dz=dz, dvx=dvx, dvy=dvy, dvz=dvz,
                vn=dvx * ux + dvy * uy + dvz * uz)


def _value(value):
    """A field's value for one particle as a kernel gets it: a number, a tuple for a vector."""
    return tuple(value.tolist()) if value.ndim else value.item()


@pytest.fixture
def fisxkit_scene():
    """:func:`fisxkit.testing.run_scene`: ``fisxkit_scene(yaml_text, frames=1)`` -> Simulation."""
    return run_scene


@pytest.fixture
def fisxkit_pair_forces():
    """:func:`fisxkit.testing.assert_pair_forces`: ``fisxkit_pair_forces(sim, "dynamic", law=None)``."""
    return assert_pair_forces
