"""Evaluate dynamics one at a time, to say which one broke a run."""
from __future__ import annotations

from dataclasses import replace

import numpy as np


def forces_by_dynamic(sim, state=None) -> dict:
    """Force on every particle from each declared dynamic alone (with the scene's faces and
    cylinders for those that act through shadows), for the current state, each evaluated by
    a backend of the run's kind in this process (``backend.alone``)."""
    out = {}
    shadows = [d for d in sim.model.dynamics if d.spec.form == "shadow"]
    for dyn in sim.model.dynamics:
        if dyn.spec.form == "shadow" or not any(o.name == "force" for o in dyn.spec.all_outputs()):
            continue
        # a dynamic that acts through shadows is evaluated with the geometry it acts through
        model = replace(sim.model, dynamics=(dyn, *(shadows if dyn.spec.shadows else ())))
        alone = (state if state is not None else sim.state).copy()
        sim.backend.alone(model, alone).forces(alone)
        out[dyn.spec.name] = np.array(alone.force)
    return out
