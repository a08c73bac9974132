"""F = m g."""
import numpy as np


def constants(params):
    return {"g": tuple(params["g"])}


def body(mass, g):
    return mass * g[0], mass * g[1], mass * g[2]


def potential_energy(state, constants, tables):
    """-sum m g·x over free particles (zero at the origin)."""
    free = ~state.fixed
    return float(-(state.mass[free] * (state.position[free] @ np.asarray(constants["g"]))).sum())
