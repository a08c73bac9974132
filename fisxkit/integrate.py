"""Time integration kernels. Fixed particles (inverse mass 0) never move.

``semi-implicit-euler``: v += dt F/m, then x += dt v (symplectic, first order).
``velocity-verlet``: v += dt/2 F(x)/m, x += dt v, v += dt/2 F(x')/m (symplectic, second
order for position-dependent forces; velocity-dependent forces see the half-step velocity).
"""
import numpy as np
from numba import njit, prange, typeof


@njit(parallel=True, cache=True)
def check_step(pos, vel, force, inv_mass, radius, dt, kick):
    """Before a step that kicks v by ``kick`` F/m then moves x by dt v: (count of non-finite
    values, largest move in radii)."""
    bad = 0
    worst = 0.0
    for i in prange(pos.shape[0]):
        w = inv_mass[i] * kick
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
def move_ratio(pos, vel, force, inv_mass, radius, dt, kick):
    """Per particle: distance the step would move it, in its radii (NaN stays NaN)."""
    out = np.empty(pos.shape[0])
    for i in prange(pos.shape[0]):
        w = inv_mass[i] * kick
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


@njit(parallel=True, cache=True)
def kick(vel, force, inv_mass, h):
    """v += h F / m (a half kick of velocity Verlet)."""
    for i in prange(vel.shape[0]):
        w = inv_mass[i] * h
        for k in range(3):
            vel[i, k] += w * force[i, k]


@njit(parallel=True, cache=True)
def kick_rows(vel, force, inv_mass, h, rows):
    """``kick`` on the given rows only."""
    for r in prange(rows.shape[0]):
        i = rows[r]
        w = inv_mass[i] * h
        for k in range(3):
            vel[i, k] += w * force[i, k]


@njit(parallel=True, cache=True)
def drift(pos, vel, inv_mass, dt):
    """x += dt v for free particles."""
    for i in prange(pos.shape[0]):
        if inv_mass[i] == 0.0:
            continue
        for k in range(3):
            pos[i, k] += dt * vel[i, k]


def compile_for(state, verlet: bool) -> None:
    """Compile (or load from the cache) the step check and the integrator for ``state``'s
    arrays without running them (a run's setup, so that the first step times only a step)."""
    s = state
    dt = typeof(0.0)
    check_step.compile((*map(typeof, (s.position, s.velocity, s.force, s.inv_mass, s.radius)), dt, dt))
    if verlet:
        kick.compile((*map(typeof, (s.velocity, s.force, s.inv_mass)), dt))
        drift.compile((*map(typeof, (s.position, s.velocity, s.inv_mass)), dt))
    else:
        semi_implicit_euler.compile((*map(typeof, (s.position, s.velocity, s.force, s.inv_mass)), dt))
