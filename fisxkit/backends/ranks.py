"""The multi-scope decomposition across MPI ranks: which rank owns which tiles, moving
particles to their owners (migration), and the ghosts a rank needs from the others.

Every force pass, on every rank, from values all ranks agree on (the global grid and the
tiles' particle counts, summed over ranks):

1. **Tiles to ranks.** The tiles, in Morton (Z-curve) order, are cut into contiguous runs of
   about equal particle counts, one run per rank: compact blocks, whose surface (and so ghost
   count) grows as the 2/3 power of their volume. The assignment follows the particles, so a
   rank whose share grows hands tiles to its neighbours along the curve (load balance).
2. **Migration.** A particle whose tile belongs to another rank moves there with all its
   fields. A state every rank holds whole (just built or restored from a checkpoint) is cut
   instead: each rank keeps what it owns.
3. **Ghosts.** Each rank receives copies of other ranks' particles: those in the ring of cells
   around its tiles (distance), every vertex of the faces and cylinders (geometry: any face
   may reach any tile), and the bond partners of its particles (topology, on request). They
   are stored after its own rows (``State.extended``); ``Exchange`` refreshes them (owner to
   ghost) and returns what kernels added to them (ghost to owner), in rank order, so a run's
   results depend on its decomposition only through the order of sums.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..state import PARTICLE_COLUMNS


def morton(T) -> np.ndarray:
    """The tiles of a ``T = (tx, ty, tz)`` grid in Z-curve order (tile indices, x fastest)."""
    t = np.arange(int(np.prod(T)), dtype=np.int64)
    coords = (t % T[0], (t // T[0]) % T[1], t // (T[0] * T[1]))
    code = np.zeros_like(t)
    for bit in range(21):
        for axis, c in enumerate(coords):
            code |= ((c >> bit) & 1) << (3 * bit + axis)
    return np.argsort(code, kind="stable")


def assign_tiles(counts, size, order=None) -> np.ndarray:
    """Rank of every tile: contiguous runs of tiles (along ``order``, default index order) with
    about ``total / size`` particles each."""
    order = np.arange(len(counts)) if order is None else order
    c = counts[order]
    edges = np.cumsum(c) - c / 2.0  # each tile by its middle particle
    rank = np.empty(len(counts), np.int64)
    rank[order] = np.minimum((edges * size / max(c.sum(), 1)).astype(np.int64), size - 1)
    return rank


@njit(cache=True)
def _tile_of(cxyz, kx, ky, kz, tx, ty):
    out = np.empty(cxyz.shape[0], np.int64)
    for p in range(cxyz.shape[0]):
        out[p] = cxyz[p, 0] // kx + tx * (cxyz[p, 1] // ky + ty * (cxyz[p, 2] // kz))
    return out


@njit(cache=True)
def _ring_ranks(cxyz, kx, ky, kz, tx, ty, tz, tile_rank, me, size):
    """Per particle, a bit mask of the other ranks whose tiles' rings hold its cell
    (as a boolean matrix: particle x rank)."""
    n = cxyz.shape[0]
    out = np.zeros((n, size), np.bool_)
    for p in range(n):
        ax, ay, az = cxyz[p, 0] // kx, cxyz[p, 1] // ky, cxyz[p, 2] // kz
        for dz in range(-1, 2):
            bz = az + dz
            if bz < 0 or bz >= tz or (dz == -1 and cxyz[p, 2] - az * kz != 0) or (dz == 1 and cxyz[p, 2] - az * kz != kz - 1):
                continue
            for dy in range(-1, 2):
                by = ay + dy
                if by < 0 or by >= ty or (dy == -1 and cxyz[p, 1] - ay * ky != 0) or (dy == 1 and cxyz[p, 1] - ay * ky != ky - 1):
                    continue
                for dx in range(-1, 2):
                    bx = ax + dx
                    if bx < 0 or bx >= tx or (dx == -1 and cxyz[p, 0] - ax * kx != 0) or (dx == 1 and cxyz[p, 0] - ax * kx != kx - 1):
                        continue
                    r = tile_rank[bx + tx * (by + ty * bz)]
                    if r != me:
                        out[p, r] = True
    return out


class Exchange:
    """The ghosts of one force pass: ``send[r]`` the rows sent to rank r; the ghosts from rank
    r fill rows ``[first[r], first[r + 1])`` after this rank's own."""

    def __init__(self, comm, n, send, received):
        self.comm, self.n, self.send = comm, n, send
        self.first = n + np.concatenate([[0], np.cumsum(received)])

    @property
    def ghosts(self) -> int:
        return int(self.first[-1] - self.n)

    def refresh(self, array):
        """Owner values into the ghost rows (after a phase changed them)."""
        parts = self.comm.alltoallv([array[rows] for rows in self.send])
        for r, part in enumerate(parts):
            array[self.first[r]:self.first[r + 1]] = part

    def add_back(self, array):
        """What the kernels added to ghost rows, added to their owners' rows, in rank order."""
        parts = self.comm.alltoallv([array[self.first[r]:self.first[r + 1]] for r in range(self.comm.size)])
        for r, part in enumerate(parts):
            if len(part):
                array[self.send[r]] += part


def migrate(comm, state, dest):
    """Move every particle whose ``dest`` rank is another to it; a state held whole by every
    rank is cut to what this rank owns instead."""
    me = comm.rank
    leaving = dest != me
    if getattr(state, "replicated", False):
        state.replicated = False
        if leaving.any():
            state.remove(leaving)
        return
    rows = [np.nonzero(dest == r)[0] if r != me else np.zeros(0, np.int64) for r in range(comm.size)]
    arrivals = {}
    for name, arr in state.arrays.items():
        parts = comm.alltoallv([arr[r] for r in rows])
        arrivals[name] = np.concatenate(parts)
    if leaving.any():
        state.remove(leaving)
    if len(arrivals["id"]):
        state.put(arrivals)


def check_ownership(comm, state, expected):
    """Every particle owned by exactly one rank (``expected`` of them in all), or an error."""
    ids = np.concatenate(comm.allgather(state.id))
    if len(ids) != expected or len(np.unique(ids)) != len(ids):
        raise AssertionError(f"after migration the ranks own {len(ids)} particles ({len(np.unique(ids))} distinct), "
                             f"expected {expected:g}")


def ghosts(comm, state, cxyz, k, T, tile_rank):
    """Fill the ghost rows (distance, geometry, bond partners) after this rank's rows; returns
    the :class:`Exchange` and the extended views of every field."""
    me, size, n = comm.rank, comm.size, state.n
    ring = _ring_ranks(cxyz, k[0], k[1], k[2], T[0], T[1], T[2], tile_rank, me, size)
    send = [set(np.nonzero(ring[:, r])[0].tolist()) if r != me else set() for r in range(size)]
    vertex_ids, bonds = [], []
    for name, table in state.tables.items():
        cols = [table[c] for c in PARTICLE_COLUMNS if c in table]
        if name in ("faces", "cylinders"):
            vertex_ids.append(np.concatenate(cols))
        else:
            bonds.append(cols)
    if vertex_ids:  # geometry vertices go to every rank
        rows = state.rows(np.unique(np.concatenate(vertex_ids)))
        rows = rows[rows >= 0]
        for r in range(size):
            if r != me:
                send[r].update(rows.tolist())
    if bonds:  # bond partners, on request
        need = []
        for a, b in bonds:
            ra, rb = state.rows(a), state.rows(b)
            need += [b[(ra >= 0) & (rb < 0)], a[(rb >= 0) & (ra < 0)]]
        requests = comm.allgather(np.unique(np.concatenate(need)) if need else np.zeros(0, np.int64))
        for r, ids in enumerate(requests):
            if r != me and len(ids):
                rows = state.rows(ids)
                send[r].update(rows[rows >= 0].tolist())
    send = [np.array(sorted(s), dtype=np.int64) for s in send]
    received = comm.alltoall([len(s) for s in send])
    exchange = Exchange(comm, n, send, received)
    ext = state.extended(exchange.ghosts)
    for name, array in ext.items():
        exchange.refresh(array)
    return exchange, ext
