"""Clamp centres into [min, max] and reflect the velocity component that points out."""
import numpy as np
from numba import njit, prange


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


class Walls:
    def __init__(self, params):
        self.lo = np.asarray(params["min"], dtype=np.float64)
        self.hi = np.asarray(params["max"], dtype=np.float64)
        if np.any(self.hi <= self.lo):
            raise ValueError(f"max must exceed min on every axis, got min {self.lo.tolist()} and max {self.hi.tolist()}")

    def __call__(self, ctx):
        s = ctx.state
        _walls(s.position, s.velocity, s.inv_mass, self.lo, self.hi)
