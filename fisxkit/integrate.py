"""Time integration kernels. Fixed particles (inverse mass 0) never move."""
import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True)
def check_step(pos, vel, force, inv_mass, radius, dt):
    """Before a semi-implicit Euler step: (count of non-finite values, largest move in radii)."""
    bad = 0
    worst = 0.0
    for i in prange(pos.shape[0]):
        w = inv_mass[i] * dt
        m2 = 0.0
        for k in range(3):
            v = vel[i, k] + w * force[i, k]
            if not np.isfinite(v) or not np.isfinite(pos[i, k]):
                bad += 1
            m2 += v * v
        if inv_mass[i] > 0.0:
            worst = max(worst, np.sqrt(m2) * dt / radius[i])
    return bad, worst


@njit(parallel=True, cache=True)
def move_ratio(pos, vel, force, inv_mass, radius, dt):
    """Per particle: distance a step of dt would move it, in its radii (NaN stays NaN)."""
    out = np.empty(pos.shape[0])
    for i in prange(pos.shape[0]):
        w = inv_mass[i] * dt
        m2 = 0.0
        for k in range(3):
            v = vel[i, k] + w * force[i, k]
            m2 += v * v
        out[i] = np.sqrt(m2) * dt / radius[i] if inv_mass[i] > 0.0 else 0.0
    return out


@njit(parallel=True, cache=True)
def semi_implicit_euler(pos, vel, force, inv_mass, dt):
    """v += dt F / m, then x += dt v (symplectic Euler)."""
    for i in prange(pos.shape[0]):
        w = inv_mass[i] * dt
        if w == 0.0:
            continue
        for k in range(3):
            vel[i, k] += w * force[i, k]
            pos[i, k] += dt * vel[i, k]
