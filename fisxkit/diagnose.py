"""Evaluate dynamics one at a time, to say which one broke a run."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .backends.single_scope import SingleScope


def forces_by_dynamic(sim) -> dict:
    """Force on every particle from each declared dynamic alone, for the current state."""
    out = {}
    for dyn in sim.model.dynamics:
        if not any(o.name == "force" for o in dyn.spec.all_outputs()):
            continue
        model = replace(sim.model, dynamics=[dyn])
        state = sim.state.copy()
        SingleScope(model, state, {"threads": sim.backend.threads}).forces(state)
        out[dyn.spec.name] = np.array(state.force)
    return out
