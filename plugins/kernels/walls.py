"""Clamp centres into [min, max] and reflect the velocity component that points out."""
import numpy as np
from numba import njit, prange

from fisxkit.errors import ParamError


@njit(parallel=True, cache=True)
def _walls(pos, vel, inv_mass, lo, hi):
    for i in prange(pos.shape[0]):
        if inv_mass[i] == 0.0:
            continue
        for k in range(3):
            if pos[i, k] < lo[k]:
                pos[i, k] = lo[k]
                if vel[i, k] < 0.0:
                    vel[i, k] = -vel[i, k]
            elif pos[i, k] > hi[k]:
                pos[i, k] = hi[k]
                if vel[i, k] > 0.0:
                    vel[i, k] = -vel[i, k]


def check_box(params):
    """``min`` and ``max`` of an axis-aligned box, max above min on every axis."""
    if any(hi <= lo for lo, hi in zip(params["min"], params["max"])):
        raise ParamError("max", f"max must exceed min on every axis, got min {list(params['min'])} "
                                f"and max {list(params['max'])}")


class Walls:
    @staticmethod
    def check(params, scene):
        check_box(params)

    def __init__(self, params, ctx):
        self.lo = np.asarray(params["min"], dtype=np.float64)
        self.hi = np.asarray(params["max"], dtype=np.float64)

    def __call__(self, ctx):
        s = ctx.state
        _walls(s.position, s.velocity, s.inv_mass, self.lo, self.hi)
