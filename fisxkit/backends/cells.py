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
    """Rebuilt every step: ``order[s]`` is the state index of sorted particle ``s`` (``rank`` the
    inverse); particles of cell ``c`` are ``cell_start[c]:cell_start[c+1]`` in sorted order."""

    def __init__(self):
        self._room = np.empty((4, 0), np.int32)  # cell, order, scell, rank; grown by doubling (int32: 2^31 rows)
        self.cell_start = np.zeros(2, np.int64)
        self.origin = np.zeros(3)
        self.cell = self.order = self.scell = self.rank = self._room[0]
        self.dims = (1, 1, 1)
        self.size = 1.0

    def build(self, pos, reach):
        n = pos.shape[0]
        if n > self._room.shape[1]:
            self._room = np.empty((4, max(n, 2 * self._room.shape[1])), np.int32)
        if len(self.order) != n:
            self.cell, self.order, self.scell, self.rank = (a[:n] for a in self._room)
        lo, hi = _bounds(pos)
        extent = np.maximum(hi - lo, 1e-12)
        size = max(reach, 1e-12)
        cap = max(MAX_CELLS_PER_PARTICLE * n, 27)
        while math.prod(int(e / size) + 1 for e in extent) > cap:
            size *= 1.26  # grow cells (about 2x volume) until the grid fits the cap
        lo = np.floor(lo / size) * size  # snapped: the grid changes only when the bounds cross a cell
        extent = np.maximum(hi - lo, 1e-12)
        dims = tuple(int(e / size) + 1 for e in extent)
        ncells = dims[0] * dims[1] * dims[2]
        if self.cell_start.shape[0] != ncells + 1:
            self.cell_start = np.zeros(ncells + 1, np.int64)
        _bin(pos, lo[0], lo[1], lo[2], 1.0 / size, dims[0], dims[1], dims[2], self.cell)
        _counting_sort(self.cell, ncells, self.cell_start, self.order, self.scell)
        self.rank[self.order] = np.arange(n)
        self.dims, self.size, self.origin = dims, size, lo


@njit(cache=True)
def _box_cells(lo, hi, ox, oy, oz, inv_cell, nx, ny, nz):
    """Cell index ranges [x0, x1] x [y0, y1] x [z0, z1] of every box, clipped to the grid."""
    m = lo.shape[0]
    r = np.empty((m, 6), np.int64)
    for f in range(m):
        r[f, 0] = min(max(int((lo[f, 0] - ox) * inv_cell), 0), nx - 1)
        r[f, 1] = min(max(int((hi[f, 0] - ox) * inv_cell), 0), nx - 1)
        r[f, 2] = min(max(int((lo[f, 1] - oy) * inv_cell), 0), ny - 1)
        r[f, 3] = min(max(int((hi[f, 1] - oy) * inv_cell), 0), ny - 1)
        r[f, 4] = min(max(int((lo[f, 2] - oz) * inv_cell), 0), nz - 1)
        r[f, 5] = min(max(int((hi[f, 2] - oz) * inv_cell), 0), nz - 1)
    return r


@njit(cache=True)
def _bin_boxes(r, nx, ny, ncells):
    start = np.zeros(ncells + 1, np.int64)
    for f in range(r.shape[0]):
        for z in range(r[f, 4], r[f, 5] + 1):
            for y in range(r[f, 2], r[f, 3] + 1):
                for x in range(r[f, 0], r[f, 1] + 1):
                    start[x + nx * (y + ny * z) + 1] += 1
    for c in range(ncells):
        start[c + 1] += start[c]
    items = np.empty(start[ncells], np.int64)
    cursor = start[:-1].copy()
    for f in range(r.shape[0]):
        for z in range(r[f, 4], r[f, 5] + 1):
            for y in range(r[f, 2], r[f, 3] + 1):
                for x in range(r[f, 0], r[f, 1] + 1):
                    c = x + nx * (y + ny * z)
                    items[cursor[c]] = f
                    cursor[c] += 1
    return start, items


def bin_boxes(cells: "CellList", lo, hi):
    """Every box (faces, segments: their vertex bounds grown by the reach) listed in each cell it
    overlaps: (cell_start, items, cell ranges); items in increasing box order per cell."""
    nx, ny, nz = cells.dims
    ranges = _box_cells(lo, hi, cells.origin[0], cells.origin[1], cells.origin[2], 1.0 / cells.size, nx, ny, nz)
    start, items = _bin_boxes(ranges, nx, ny, nx * ny * nz)
    return start, items, ranges


def vertex_lists(cells, n):
    """CSR of the cells (faces or segments, rows of particle indices) that use each particle:
    (start, items), items in increasing cell order."""
    cells = np.asarray(cells, dtype=np.int64)
    owner = cells.ravel()
    item = np.repeat(np.arange(len(cells)), cells.shape[1])
    order = np.argsort(owner, kind="stable")
    start = np.zeros(n + 1, np.int64)
    np.add.at(start, owner + 1, 1)
    return np.cumsum(start), item[order].astype(np.int64)


def edge_sharing(tri):
    """For each face and each of its edges ab, bc, ca, how many other faces have that edge."""
    edges = np.sort(np.stack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]], axis=1).reshape(-1, 2), axis=1)
    _, inverse, counts = np.unique(edges, axis=0, return_inverse=True, return_counts=True)
    return (counts[inverse.ravel()] - 1).reshape(-1, 3).astype(np.int64)


@njit(cache=True)
def _cell_coords(c, nx, ny):
    cz = c // (nx * ny)
    cy = (c - cz * nx * ny) // nx
    return c - cz * nx * ny - cy * nx, cy, cz


@njit(cache=True)
def _touches_particle(i, pos, radius, cell, cell_start, order, nx, ny, nz, skin):
    """Another particle within (1 + skin) (r_i + r_j) of particle i, searched two cells away."""
    cx, cy, cz = _cell_coords(cell[i], nx, ny)
    for qz in range(max(cz - 2, 0), min(cz + 3, nz)):
        for qy in range(max(cy - 2, 0), min(cy + 3, ny)):
            for qx in range(max(cx - 2, 0), min(cx + 3, nx)):
                q = qx + nx * (qy + ny * qz)
                for s in range(cell_start[q], cell_start[q + 1]):
                    j = order[s]
                    reach = (1.0 + skin) * (radius[i] + radius[j])
                    d2 = (pos[i, 0] - pos[j, 0]) ** 2 + (pos[i, 1] - pos[j, 1]) ** 2 + (pos[i, 2] - pos[j, 2]) ** 2
                    if j != i and d2 < reach * reach:
                        return True
    return False


@njit(cache=True)
def _in_box(i, pos, cell, nx, ny, nz, box_start, box_items, box_lo, box_hi, margin):
    """Particle i inside a box (grown by ``margin``) binned in a cell up to two away."""
    cx, cy, cz = _cell_coords(cell[i], nx, ny)
    for qz in range(max(cz - 2, 0), min(cz + 3, nz)):
        for qy in range(max(cy - 2, 0), min(cy + 3, ny)):
            for qx in range(max(cx - 2, 0), min(cx + 3, nx)):
                q = qx + nx * (qy + ny * qz)
                for e in range(box_start[q], box_start[q + 1]):
                    f = box_items[e]
                    inside = True
                    for k in range(3):
                        if pos[i, k] < box_lo[f, k] - margin or pos[i, k] > box_hi[f, k] + margin:
                            inside = False
                    if inside:
                        return True
    return False


@njit(parallel=True, cache=True)
def _near_particles(pos, radius, candidates, cell, cell_start, order, nx, ny, nz, skin, out):
    for i in prange(pos.shape[0]):
        out[i] = candidates[i] and _touches_particle(i, pos, radius, cell, cell_start, order, nx, ny, nz, skin)


@njit(parallel=True, cache=True)
def _near_boxes(pos, candidates, cell, nx, ny, nz, box_start, box_items, box_lo, box_hi, margin, out):
    for i in prange(pos.shape[0]):
        if candidates[i] and not out[i]:
            out[i] = _in_box(i, pos, cell, nx, ny, nz, box_start, box_items, box_lo, box_hi, margin)


def near(cells: "CellList", pos, radius, candidates, skin, boxes=(), margin=0.0):
    """Mask of the ``candidates`` within (1 + skin) contact distance of another particle or, for
    each (start, items, lo, hi) binning in ``boxes``, inside a box grown by ``margin``. Cells two
    away are searched, so a skin up to one cell holds."""
    out = np.zeros(pos.shape[0], np.bool_)
    nx, ny, nz = cells.dims
    _near_particles(pos, radius, candidates, cells.cell, cells.cell_start, cells.order, nx, ny, nz, skin, out)
    for start, items, lo, hi in boxes:
        _near_boxes(pos, candidates, cells.cell, nx, ny, nz, start, items, lo, hi, margin, out)
    return out
