"""Verlet neighbour lists with a skin over the cell-sorted rows of ``single-scope``.

Built from a cell list of edge ``reach + skin``: for each sorted row every other row within
``reach + skin`` (``half``: only the rows after it, so each pair is listed once), leaving out
the pairs no pair law may act on (a geometry vertex and a particle of another node). Every phase
of a step reads the same list, and the list is reused across steps while it stays exact: no
particle has moved farther than half the skin since the build, and the reach has not grown
into the skin (``reach + 2 max displacement <= reach at build + skin``, as LAMMPS checks).
The same margin holds each row's list of faces and segments (built by the backend), as the
shadow reach at build plus the skin.

One pass writes each block of rows into a slab of fixed size (5 % above the last build's
count, scaled to the new cutoff's volume); a block that overflows its slab is counted to its real
size and filled again, alone, into a slab after the others (the first build: every block).

Unless a scene gives it, the skin is tuned at each rebuild that the particles' motion forced:
a thicker skin lists more pairs (every step's traversal and each rebuild grow as
``(1 + skin)^3``) and is rebuilt less often (steps between rebuilds grow as the skin, at a
steady drift). With ``L`` steps per unit skin (a running mean of what the run showed) and a
rebuild costing ``REBUILD_COST`` steps of traversal, the cost per step
``(1 + s)^3 (1 + REBUILD_COST / (L s))`` is least at ``3 s^2 + 2 a s - a = 0``, ``a =
REBUILD_COST / L``; the skin moves to the rung of a ladder nearest that (``RUNGS``). It depends
on step counts only, never on timings: a run is reproducible.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

BUILD_CHUNKS = 64  # slabs written in parallel (any number gives the same lists)
SLACK = 1.05  # room per slab above the last build's need
# a tuned skin takes values 0.1 x 2^(k/4) (a change re-bins static geometry, so it moves only
# when the best skin is 1.5 rungs or more away), k within RUNGS; it starts thin, at 0.05: a thin
# skin is corrected within a few short-lived lists, a thick one only after a long-lived one
RUNGS = (-11, 6)  # 0.0149 .. 0.283
START = -4
# a rebuild's cost in steps of pair traversal: timers give 2.2-3.2 (2 threads, fluid-box at
# 125,000, the flood scene) but the first steps on new lists are slower too; 4 puts the
# optimum where fluid-box measured it (skins 0.03, 0.05, 0.07, 0.1: 0.05 fastest). The optimum
# is flat: a factor 2 off moves the skin by about 1.4 and costs a few per cent
REBUILD_COST = 4.0
_NO_NODES = (np.zeros(0, np.int32), np.zeros(0, np.int64))  # the types of (node, geometry node): one compilation


@njit(parallel=True, cache=True)
def _fill(spos, scell, cell_lo, cell_hi, nx, ny, nz, cut2, half, masked, snode, sgeom, row_lo, row_hi, slab_lo, slab_hi,
          items, nb_start, nb_end, need, far):
    nxy = nx * ny
    for k in prange(row_lo.shape[0]):
        p = slab_lo[k]
        end = slab_hi[k]
        reach_k = 0
        for i in range(row_lo[k], row_hi[k]):
            nb_start[i] = p
            c = scell[i]
            cz = c // nxy
            cy = (c - cz * nxy) // nx
            cx = c - cz * nxy - cy * nx
            xi, yi, zi = spos[i, 0], spos[i, 1], spos[i, 2]
            for qz in range(max(cz - 1, 0), min(cz + 2, nz)):
                for qy in range(max(cy - 1, 0), min(cy + 2, ny)):
                    row = nx * (qy + ny * qz)
                    j0 = cell_lo[row + max(cx - 1, 0)]
                    j1 = cell_hi[row + min(cx + 1, nx - 1)]
                    if half and j0 <= i:
                        j0 = i + 1
                    for j in range(j0, j1):
                        if j == i:
                            continue
                        if masked and snode[i] != snode[j] and (sgeom[i] >= 0 or sgeom[j] >= 0):
                            continue  # a geometry vertex and another node's particle: they meet through shadows
                        dx = xi - spos[j, 0]
                        dy = yi - spos[j, 1]
                        dz = zi - spos[j, 2]
                        if dx * dx + dy * dy + dz * dz < cut2:
                            if p < end:
                                items[p] = j
                            p += 1
                            if j - i > reach_k:
                                reach_k = j - i
            nb_end[i] = p
        need[k] = p - slab_lo[k]
        far[k] = reach_k


@njit(parallel=True, cache=True)
def _largest_move2(pos, ref):
    m = 0.0
    for i in prange(pos.shape[0]):
        m = max(m, (pos[i, 0] - ref[i, 0]) ** 2 + (pos[i, 1] - ref[i, 1]) ** 2 + (pos[i, 2] - ref[i, 2]) ** 2)
    return m


class NeighbourList:
    """The rows within ``cutoff`` of each sorted row (``items[start[i]:end[i]]``, ascending
    within each cell of the stencil) and ``span``, the largest ``j - i`` listed."""

    def __init__(self, half: bool):
        self.half = half
        self.items = np.zeros(0, np.int32)
        self.start = self.end = np.zeros(0, np.int64)
        self.per_row = 0.0  # entries per row at the last build (the first build counts, then fills)
        self.need = np.zeros(0, np.int64)  # entries per block of rows at the last build
        self.cutoff = 0.0  # the last build's
        self.span = 0

    def build(self, cells, spos, cutoff, nodes=None):
        """``nodes``: (node, geometry node) of each sorted row, where the scene has faces or
        cylinders: a geometry vertex is then listed only with particles of its own node."""
        n = len(spos)
        masked = nodes is not None
        snode, sgeom = nodes if masked else _NO_NODES
        bounds = np.linspace(0, n, min(BUILD_CHUNKS, max(n, 1)) + 1).astype(np.int64)
        rows = np.diff(bounds)
        need = np.zeros(len(rows), np.int64)
        far = np.zeros(len(rows), np.int64)
        if len(self.start) != n:
            self.start, self.end = np.empty(n, np.int64), np.empty(n, np.int64)
        grid = (spos, cells.scell, cells.cell_start[:-1], cells.cell_start[1:], *cells.dims, cutoff * cutoff,
                self.half, masked, snode, sgeom)
        # each block's room from its own count at the last build (density varies between blocks),
        # scaled to this cutoff's volume
        grown = (cutoff / self.cutoff) ** 3 if self.cutoff > 0.0 else 1.0
        room = ((self.need if len(self.need) == len(rows) else rows * self.per_row) * (SLACK * grown)).astype(np.int64) + 16
        slab = np.concatenate([[0], np.cumsum(room)])
        if not slab[-1] <= len(self.items) <= 1.1 * slab[-1]:  # grown, or shrunk by a tenth
            self.items = np.empty(int(slab[-1]), np.int32)
        _fill(*grid, bounds[:-1], bounds[1:], slab[:-1], slab[1:], self.items, self.start, self.end, need, far)
        over = np.nonzero(need > room)[0]
        if len(over):  # those blocks again, exactly, after the others' slabs
            top = slab[-1] + np.concatenate([[0], np.cumsum(need[over])])
            if top[-1] > len(self.items):
                items = np.empty(int(slab[-1] + SLACK * (top[-1] - slab[-1])), np.int32)
                items[:slab[-1]] = self.items[:slab[-1]]
                self.items = items
            _fill(*grid, bounds[over], bounds[over + 1], top[:-1], top[1:], self.items, self.start, self.end,
                  need[over], far[over])  # copies: the first pass counted them already
        self.per_row = float(need.sum()) / max(n, 1)
        self.need = need
        self.cutoff = cutoff
        self.span = int(far.max()) if len(far) else 0
        self.entries = int(need.sum())

    @property
    def nbytes(self) -> int:
        return self.items.nbytes + self.start.nbytes + self.end.nbytes


def _rung_skin(k) -> float:
    return 0.1 * 2.0 ** (k / 4)


def _nearest_rung(skin) -> int:
    return round(4.0 * math.log2(skin / 0.1))


class Verlet:
    """When to rebuild, and what the rebuilds were: ``rebuilds`` and ``dangerous`` (rebuilds
    where some particle had moved more than the whole margin ``skin * reach`` since the build:
    at least half the margin in the one step since the last check; checked less often than
    every step, the list would have missed pairs; often, the skin is thin for the speeds)."""

    def __init__(self, skin: float | None = None):
        self.tuned = skin is None
        self.rung = START  # tuned: the skin is 0.1 x 2^(rung/4)
        self.skin = _rung_skin(START) if skin is None else skin  # a fraction of the reach
        self.per_skin = None  # tuned: steps between rebuilds per unit skin (a running mean)
        self._drifted = False  # the last stale list: stale by the particles' motion
        self._measured = True  # whether the list in use counts (not one that spans a checkpoint)
        self._built_at = 0
        self.cutoff = 0.0
        self.shadow_cutoff = math.inf  # the faces' and segments' lists: the shadow reach at build + the same margin
        self.ref = np.zeros((0, 3))
        self.key = None
        self.rebuilds = self.dangerous = self.steps = 0

    def current(self, key, n) -> bool:
        """Whether the lists were built on these rows (``key``: the state's generation)."""
        return key == self.key and n == len(self.ref)

    def stale(self, pos, reach, key, shadow=None, move2=None) -> bool:
        """Whether the lists must be rebuilt for positions ``pos``, ``reach`` and (where faces
        or segments are listed) the shadow reach ``shadow``, on rows of ``key`` (the state's
        generation). A particle and a face's vertices each moved at most ``move``: their
        distance changed by at most ``2 move``. ``move2``: the largest squared move since the
        build (``ref``), where the caller measured it (single-scope: with its sorted copies)."""
        self.steps += 1
        if not self.current(key, len(pos)):
            return True
        move = math.sqrt(_largest_move2(pos, self.ref) if move2 is None else move2)
        room = self.cutoff - reach if shadow is None else min(self.cutoff - reach, self.shadow_cutoff - shadow)
        if 2.0 * move <= room:
            return False
        if move > room:
            self.dangerous += 1
        self._drifted = True
        return True

    def built(self, pos, reach, key, shadow=None):
        if self.tuned and self._drifted and self._measured:
            self.skin = self._tuned(self.steps - self._built_at)
        self._drifted, self._measured, self._built_at = False, True, self.steps
        self.cutoff = reach * (1.0 + self.skin)
        self.shadow_cutoff = math.inf if shadow is None else shadow + self.skin * reach
        if len(self.ref) != len(pos):
            self.ref = np.empty_like(pos)
        self.ref[:] = pos
        self.key = key
        self.rebuilds += 1

    def _tuned(self, steps) -> float:
        """The skin for the next list, after one that lasted ``steps`` checks."""
        rate = steps / self.skin
        self.per_skin = rate if self.per_skin is None else 0.5 * (self.per_skin + rate)
        a = REBUILD_COST / self.per_skin
        best = _nearest_rung((math.sqrt(a * a + 3.0 * a) - a) / 3.0)
        if abs(best - self.rung) >= 2:
            self.rung = min(max(best, self.rung - 4, RUNGS[0]), self.rung + 4, RUNGS[1])  # at most a factor 2
        return _rung_skin(self.rung)

    def checkpoint(self) -> dict:
        """What the tuning learned, for a checkpoint. The list in use then is not measured: a
        run resumed from the checkpoint starts with a list of its own, not measured either, so
        the two make the same choices after it."""
        self._measured = False
        return {"rung": self.rung, "per_skin": self.per_skin} if self.tuned else {}

    def restore(self, saved: dict):
        """Take up a checkpoint's tuning (``checkpoint``); ValueError if it is not one."""
        if not self.tuned or not saved:
            return
        rung, rate = saved.get("rung"), saved.get("per_skin")
        if not (type(rung) is int and RUNGS[0] <= rung <= RUNGS[1]) or not (
                rate is None or type(rate) in (int, float) and math.isfinite(rate) and rate > 0):
            raise ValueError(f"not a skin tuning: {saved!r:.80}")
        self.rung, self.per_skin = rung, None if rate is None else float(rate)
        self.skin = _rung_skin(rung)
        self._measured = False

    def describe(self) -> dict:
        return {"skin": round(self.skin, 4), "skin_tuned": self.tuned, "steps": self.steps, "rebuilds": self.rebuilds, "dangerous_rebuilds": self.dangerous}
