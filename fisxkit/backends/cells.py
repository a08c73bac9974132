"""Cell list over spatially sorted particles: bin, counting sort, CSR of cell ranges."""
import math

import numpy as np
from numba import njit, prange

MAX_CELLS_PER_PARTICLE = 8  # cap on grid size for sparse scenes: cells grow instead


@njit(parallel=True, cache=True)
def _bin(pos, ox, oy, oz, inv_cell, nx, ny, nz, cell):
    for i in prange(pos.shape[0]):
        cx = min(max(int((pos[i, 0] - ox) * inv_cell), 0), nx - 1)
        cy = min(max(int((pos[i, 1] - oy) * inv_cell), 0), ny - 1)
        cz = min(max(int((pos[i, 2] - oz) * inv_cell), 0), nz - 1)
        cell[i] = cx + nx * (cy + ny * cz)


@njit(cache=True)
def _counting_sort(cell, ncells, cell_start, order, scell):
    cell_start[:] = 0
    for i in range(cell.shape[0]):
        cell_start[cell[i] + 1] += 1
    for c in range(ncells):
        cell_start[c + 1] += cell_start[c]
    cursor = cell_start[:-1].copy()
    for i in range(cell.shape[0]):
        c = cell[i]
        order[cursor[c]] = i
        scell[cursor[c]] = c
        cursor[c] += 1


@njit(cache=True)
def _bounds(pos):
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for i in range(pos.shape[0]):
        for k in range(3):
            v = pos[i, k]
            if v < lo[k]:
                lo[k] = v
            if v > hi[k]:
                hi[k] = v
    return lo, hi


class CellList:
    """Rebuilt every step: ``order[s]`` is the state index of sorted particle ``s``; particles of
    cell ``c`` are ``cell_start[c]:cell_start[c+1]`` in sorted order."""

    def __init__(self, n):
        self.cell = np.empty(n, np.int64)
        self.order = np.empty(n, np.int64)
        self.scell = np.empty(n, np.int64)
        self.cell_start = np.zeros(2, np.int64)
        self.dims = (1, 1, 1)
        self.size = 1.0

    def build(self, pos, reach):
        n = pos.shape[0]
        lo, hi = _bounds(pos)
        extent = np.maximum(hi - lo, 1e-12)
        size = max(reach, 1e-12)
        cap = max(MAX_CELLS_PER_PARTICLE * n, 27)
        while math.prod(int(e / size) + 1 for e in extent) > cap:
            size *= 1.26  # grow cells (about 2x volume) until the grid fits the cap
        dims = tuple(int(e / size) + 1 for e in extent)
        ncells = dims[0] * dims[1] * dims[2]
        if self.cell_start.shape[0] != ncells + 1:
            self.cell_start = np.zeros(ncells + 1, np.int64)
        _bin(pos, lo[0], lo[1], lo[2], 1.0 / size, dims[0], dims[1], dims[2], self.cell)
        _counting_sort(self.cell, ncells, self.cell_start, self.order, self.scell)
        self.dims, self.size = dims, size
