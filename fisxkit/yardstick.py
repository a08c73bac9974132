"""The fluid-box workload written by hand: the reference loop every throughput ratio divides by.

A careful numba cell list of the kind a user would write without fisxkit: each step a
counting sort of the particles into cells of edge h, data reordered into cell order, a full
neighbour traversal in parallel over particles (no write conflicts), semi-implicit Euler and
walls in the same pass. Physics, state and seed as ``fisxkit bench``'s fluid-box
(docs/performance.md): repulsion k (2r - d) u for d < 2r, pair damping
c ((v_j - v_i) . u) u (1 - d/h) for d < h, gravity, walls clamping the centre and reflecting
the velocity component. Measured in the same run as fisxkit, alternated, so the ratio means
something on a shared machine.
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit, prange

RADIUS, K, C, H, DT = 0.5, 100.0, 0.5, 2.0, 1e-3
G = (0.0, 0.0, -9.81)


def lattice(n: int, spacing: float = 0.9, seed: int = 12345):
    """The fluid-box start: n³ particles, jitter then velocities from one generator, id
    i + n (j + n k)."""
    rng = np.random.default_rng(seed)
    g = (np.arange(n) + 0.5) * spacing
    z, y, x = np.meshgrid(g, g, g, indexing="ij")
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    pos += rng.uniform(-0.05, 0.05, pos.shape)
    vel = rng.normal(0.0, 0.1, pos.shape)
    return pos, vel


@njit(parallel=True, cache=True, fastmath=True)
def _cells(pos, inv, nc, cell):
    for i in prange(pos.shape[0]):
        cx = min(max(int(pos[i, 0] * inv), 0), nc - 1)
        cy = min(max(int(pos[i, 1] * inv), 0), nc - 1)
        cz = min(max(int(pos[i, 2] * inv), 0), nc - 1)
        cell[i] = cx + nc * (cy + nc * cz)


@njit(cache=True)
def _sort(cell, ncells, start, order):
    start[:] = 0
    for i in range(cell.shape[0]):
        start[cell[i] + 1] += 1
    for c in range(ncells):
        start[c + 1] += start[c]
    cursor = start[:-1].copy()
    for i in range(cell.shape[0]):
        order[cursor[cell[i]]] = i
        cursor[cell[i]] += 1


@njit(parallel=True, cache=True, fastmath=True)
def _reorder(order, pos, vel, spos, svel):
    for s in prange(order.shape[0]):
        o = order[s]
        for k in range(3):
            spos[s, k] = pos[o, k]
            svel[s, k] = vel[o, k]


@njit(parallel=True, cache=True, fastmath=True)
def _step(pos, vel, out_pos, out_vel, start, nc, side):
    inv = 1.0 / H
    h2 = H * H
    for i in prange(pos.shape[0]):
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        cx = min(max(int(xi * inv), 0), nc - 1)
        cy = min(max(int(yi * inv), 0), nc - 1)
        cz = min(max(int(zi * inv), 0), nc - 1)
        fx, fy, fz = G[0], G[1], G[2]  # mass 1
        for qz in range(max(cz - 1, 0), min(cz + 2, nc)):
            for qy in range(max(cy - 1, 0), min(cy + 2, nc)):
                row = nc * (qy + nc * qz)
                for j in range(start[row + max(cx - 1, 0)], start[row + min(cx + 2, nc)]):
                    dx = xi - pos[j, 0]
                    dy = yi - pos[j, 1]
                    dz = zi - pos[j, 2]
                    d2 = dx * dx + dy * dy + dz * dz
                    if d2 >= h2 or j == i:
                        continue
                    d = np.sqrt(d2)
                    inv_d = 1.0 / d
                    ux, uy, uz = dx * inv_d, dy * inv_d, dz * inv_d
                    f = 0.0
                    if d < 2.0 * RADIUS:
                        f = K * (2.0 * RADIUS - d)
                    vn = (vel[j, 0] - vel[i, 0]) * ux + (vel[j, 1] - vel[i, 1]) * uy + (vel[j, 2] - vel[i, 2]) * uz
                    f += C * vn * (1.0 - d * inv)
                    fx += f * ux
                    fy += f * uy
                    fz += f * uz
        v = (vel[i, 0] + DT * fx, vel[i, 1] + DT * fy, vel[i, 2] + DT * fz)
        for k in range(3):
            x = pos[i, k] + DT * v[k]
            vk = v[k]
            if x < 0.0:
                x = 0.0
                vk = -vk if vk < 0.0 else vk
            elif x > side:
                x = side
                vk = -vk if vk > 0.0 else vk
            out_pos[i, k] = x
            out_vel[i, k] = vk


class Yardstick:
    """The hand-written loop on the fluid-box start of n³ particles."""

    def __init__(self, n: int, spacing: float = 0.9):
        self.pos, self.vel = lattice(n, spacing)
        self.side = n * spacing
        self.nc = max(int(self.side / H), 1)
        self.cell = np.empty(len(self.pos), np.int64)
        self.order = np.empty(len(self.pos), np.int64)
        self.start = np.zeros(self.nc ** 3 + 1, np.int64)
        self.spos, self.svel = np.empty_like(self.pos), np.empty_like(self.vel)

    @property
    def n(self) -> int:
        return len(self.pos)

    def step(self):
        _cells(self.pos, self.nc / self.side, self.nc, self.cell)
        _sort(self.cell, self.nc ** 3, self.start, self.order)
        _reorder(self.order, self.pos, self.vel, self.spos, self.svel)
        _step(self.spos, self.svel, self.pos, self.vel, self.start, self.nc, self.side)

    def kinetic_energy(self) -> float:
        return 0.5 * float(np.sum(self.vel ** 2))


def measure(n: int, steps: int = 200, repeat: int = 2, warmup: int = 10) -> dict:
    """Particle-steps per second of the hand-written loop, best of ``repeat`` passes."""
    y = Yardstick(n)
    for _ in range(warmup):
        y.step()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(steps):
            y.step()
        best = min(best, time.perf_counter() - t0)
    return {"particles": y.n, "steps": steps, "seconds": best, "particle_steps_per_second": y.n * steps / best}
