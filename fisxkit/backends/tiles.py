"""Tiles with halos: the scopes of the multi-scope backend, rebuilt every force pass.

One global cell grid (one origin, one cell size: the largest reach) is cut into tiles of
``kx x ky x kz`` cells. A tile's scope holds a copy of each of its particles (owned rows, in
cell order), then of each particle in the ring of cells around its block (halo rows, in cell
order), then of each vertex of the faces and cylinders its cells list that is not there yet
(far rows, in no cell). Its local grid is its block plus that ring; the rows of each local
cell are one run of the scope's rows (``cell_lo``, ``cell_hi``). Every particle is owned by
exactly one scope.

Every row is a copy of one particle (``src``); a particle's copies are listed in row order
(tile by tile), then its far copies (``copy_start``, ``copy_rows``): an order that depends only
on the particle's cell and the tiling. After the kernels each particle's accumulators are
the sum of its copies' in that order, so results do not depend on the thread schedule.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit, prange

from .cells import MAX_CELLS_PER_PARTICLE, _bin_boxes, _bounds, _box_cells, vertex_lists


@dataclass
class Grid:
    """The global cell grid: ``origin``, cell ``size`` and ``dims`` (cells along x, y, z)."""

    origin: np.ndarray
    size: float
    dims: tuple


def bounds(pos):
    """(lowest, highest) coordinates of the particles ((inf, -inf) without any)."""
    return _bounds(pos)


def global_grid(lo, hi, n, reach) -> Grid:
    """Cells of at least ``reach`` over the bounds ``lo``, ``hi`` of ``n`` particles (grown, as
    the single-scope cell list does, until there are at most max(8 n, 27) cells), the origin
    snapped to whole cells."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    extent = np.maximum(hi - lo, 1e-12)
    size = max(reach, 1e-12)
    cap = max(MAX_CELLS_PER_PARTICLE * n, 27)
    while math.prod(int(e / size) + 1 for e in extent) > cap:
        size *= 1.26
    lo = np.floor(lo / size) * size
    extent = np.maximum(hi - lo, 1e-12)
    return Grid(lo, size, tuple(int(e / size) + 1 for e in extent))


def cache_bytes() -> int:
    """The L2 cache of one core, from sysfs (1 MiB if unknown)."""
    try:
        text = Path("/sys/devices/system/cpu/cpu0/cache/index2/size").read_text().strip().upper()
        scale = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}.get(text[-1], 1)
        return int(text.rstrip("KMG")) * scale
    except (OSError, ValueError, IndexError):
        return 1 << 20


def tile_cells(grid: Grid, n: int, tiles=None, tile_size=None, cache=None, row_bytes=256, at_least=1) -> tuple:
    """Cells per tile edge: from a tile count per axis, a tile edge in metres, or automatic: a
    tile's particles about fill ``cache`` bytes at ``row_bytes`` a row, in at least
    ``at_least`` tiles (one per rank) where the grid has that many cells."""
    dims = np.asarray(grid.dims)
    if tiles is not None:
        k = np.ceil(dims / np.asarray(tiles)).astype(np.int64)
    elif tile_size is not None:
        k = np.full(3, max(int(tile_size / grid.size), 1))
    else:
        per_cell = max(n / float(np.prod(dims)), 1e-9)
        k = np.full(3, max(int(round((cache / row_bytes / per_cell) ** (1 / 3))), 1))
        k = np.clip(k, 1, dims)
        while np.prod(-(-dims // k)) < at_least and k.max() > 1:
            k[np.argmax(k)] -= 1  # more tiles, so every rank has some
    return tuple(int(v) for v in np.clip(k, 1, dims))


def tile_counts(dims, k) -> tuple:
    """Tiles along each axis."""
    return tuple(-(-int(d) // int(c)) for d, c in zip(dims, k))


@njit(parallel=True, cache=True)
def _cell_coords(pos, ox, oy, oz, inv, gx, gy, gz, out):
    for i in prange(pos.shape[0]):
        out[i, 0] = min(max(int((pos[i, 0] - ox) * inv), 0), gx - 1)
        out[i, 1] = min(max(int((pos[i, 1] - oy) * inv), 0), gy - 1)
        out[i, 2] = min(max(int((pos[i, 2] - oz) * inv), 0), gz - 1)


@njit(cache=True)
def _by_cell(cxyz, gx, gy, gz):
    """Particles counting-sorted by global cell: (cell_start over gx*gy*gz cells + 1, order)."""
    n = cxyz.shape[0]
    ncells = gx * gy * gz
    start = np.zeros(ncells + 1, np.int64)
    cell = np.empty(n, np.int64)
    for p in range(n):
        cell[p] = cxyz[p, 0] + gx * (cxyz[p, 1] + gy * cxyz[p, 2])
        start[cell[p] + 1] += 1
    for c in range(ncells):
        start[c + 1] += start[c]
    order = np.empty(n, np.int64)
    cursor = start[:-1].copy()
    for p in range(n):
        order[cursor[cell[p]]] = p
        cursor[cell[p]] += 1
    return start, order


@njit(parallel=True, cache=True)
def _layout(cxyz, kx, ky, kz, gx, gy, gz, mine):
    """Tiles, their local grids and the owned and halo rows of every particle, for the tiles
    where ``mine`` is true (the others, another rank's, get no cells and no rows). The rows of
    each tile are filled in parallel from the particles sorted by global cell."""
    n = cxyz.shape[0]
    start, order = _by_cell(cxyz, gx, gy, gz)
    tx, ty, tz = (gx + kx - 1) // kx, (gy + ky - 1) // ky, (gz + kz - 1) // kz
    ntiles = tx * ty * tz
    tile_org = np.empty((ntiles, 3), np.int64)
    tile_dims = np.empty((ntiles, 3), np.int64)
    tile_block = np.empty((ntiles, 6), np.int64)
    tile_cell = np.zeros(ntiles + 1, np.int64)
    for t in range(ntiles):
        a, b, c = t % tx, (t // tx) % ty, t // (tx * ty)
        sx, sy, sz = min(kx, gx - a * kx), min(ky, gy - b * ky), min(kz, gz - c * kz)
        tile_org[t, 0], tile_org[t, 1], tile_org[t, 2] = a * kx - 1, b * ky - 1, c * kz - 1
        tile_dims[t, 0], tile_dims[t, 1], tile_dims[t, 2] = sx + 2, sy + 2, sz + 2
        tile_block[t, 0], tile_block[t, 1] = a * kx, a * kx + sx
        tile_block[t, 2], tile_block[t, 3] = b * ky, b * ky + sy
        tile_block[t, 4], tile_block[t, 5] = c * kz, c * kz + sz
        tile_cell[t + 1] = tile_cell[t] + ((sx + 2) * (sy + 2) * (sz + 2) if mine[t] else 0)
    tile_owned = np.zeros(ntiles, np.int64)
    tile_rows = np.zeros(ntiles, np.int64)
    for t in prange(ntiles):
        if not mine[t]:
            continue
        own, all_ = 0, 0
        for lc in range(tile_cell[t + 1] - tile_cell[t]):
            x, y, z, ring, c = _local_cell(t, lc, tile_org, tile_dims, gx, gy, gz)
            if c >= 0:
                m = start[c + 1] - start[c]
                all_ += m
                if not ring:
                    own += m
        tile_owned[t] = own
        tile_rows[t] = all_ if own else 0  # a tile with no particles of its own needs no halo
    tile_row = np.zeros(ntiles, np.int64)
    for t in range(1, ntiles):
        tile_row[t] = tile_row[t - 1] + tile_rows[t - 1]
    rows = tile_row[ntiles - 1] + tile_rows[ntiles - 1] if ntiles else 0
    src = np.empty(rows, np.int64)
    scell = np.empty(rows, np.int64)
    ncell = tile_cell[ntiles]
    cell_lo = np.zeros(ncell, np.int64)
    cell_hi = np.zeros(ncell, np.int64)
    for t in prange(ntiles):
        r = tile_row[t]
        if tile_rows[t] == 0:
            for lc in range(tile_cell[t + 1] - tile_cell[t]):
                cell_lo[tile_cell[t] + lc] = r
                cell_hi[tile_cell[t] + lc] = r
            continue
        for want_ring in range(2):  # owned cells first, then the ring
            for lc in range(tile_cell[t + 1] - tile_cell[t]):
                x, y, z, ring, c = _local_cell(t, lc, tile_org, tile_dims, gx, gy, gz)
                if ring != (want_ring == 1):
                    continue
                cell_lo[tile_cell[t] + lc] = r
                if c >= 0:
                    for e in range(start[c], start[c + 1]):
                        src[r] = order[e]
                        scell[r] = lc
                        r += 1
                cell_hi[tile_cell[t] + lc] = r
    copies, copy_rows = _copy_lists(src, n)
    return (tile_row, tile_rows, tile_owned, tile_cell, tile_dims, tile_org, tile_block,
            src, scell, cell_lo, cell_hi, copies, copy_rows)


@njit(cache=True)
def _local_cell(t, lc, tile_org, tile_dims, gx, gy, gz):
    """Local cell ``lc`` of tile ``t``: its global coordinates, whether it is in the ring, and
    its global cell index (-1 outside the grid)."""
    sx, sy, sz = tile_dims[t, 0], tile_dims[t, 1], tile_dims[t, 2]
    lx, ly, lz = lc % sx, (lc // sx) % sy, lc // (sx * sy)
    ring = lx == 0 or ly == 0 or lz == 0 or lx == sx - 1 or ly == sy - 1 or lz == sz - 1
    x, y, z = tile_org[t, 0] + lx, tile_org[t, 1] + ly, tile_org[t, 2] + lz
    if x < 0 or y < 0 or z < 0 or x >= gx or y >= gy or z >= gz:
        return x, y, z, ring, -1
    return x, y, z, ring, x + gx * (y + gy * z)


@njit(cache=True)
def _copy_lists(src, n):
    """Every particle's rows, in increasing row order: (start + 1 per particle, rows)."""
    start = np.zeros(n + 1, np.int64)
    for r in range(src.shape[0]):
        start[src[r] + 1] += 1
    for p in range(n):
        start[p + 1] += start[p]
    rows = np.empty(src.shape[0], np.int64)
    cursor = start[:-1].copy()
    for r in range(src.shape[0]):
        rows[cursor[src[r]]] = r
        cursor[src[r]] += 1
    return start, rows


@njit(cache=True)
def _tile_items(start, items, tile_block, active, gx, gy, count):
    """Per ``active`` tile, the items (faces or segments) listed in its owned cells of the
    global binning, each once, in increasing order: (pointer per tile, items)."""
    ntiles = tile_block.shape[0]
    seen = np.full(count, -1, np.int64)
    ptr = np.zeros(ntiles + 1, np.int64)
    for sweep in range(2):
        if sweep == 1:
            for t in range(ntiles):
                ptr[t + 1] += ptr[t]
            out = np.empty(ptr[ntiles], np.int64)
            seen[:] = -1
        for t in range(ntiles):
            if not active[t]:
                continue
            m = ptr[t]
            for z in range(tile_block[t, 4], tile_block[t, 5]):
                for y in range(tile_block[t, 2], tile_block[t, 3]):
                    for x in range(tile_block[t, 0], tile_block[t, 1]):
                        cell = x + gx * (y + gy * z)
                        for e in range(start[cell], start[cell + 1]):
                            f = items[e]
                            if seen[f] != t:
                                seen[f] = t
                                if sweep == 0:
                                    ptr[t + 1] += 1
                                else:
                                    out[m] = f
                                    m += 1
            if sweep == 1:
                out[ptr[t]:ptr[t + 1]] = np.sort(out[ptr[t]:ptr[t + 1]])
    return ptr, out


@njit(cache=True)
def _vertex_rows(tile_row, tile_rows, src, n, face_ptr, faces, tri, seg_ptr, segs, seg):
    """The rows of the tiles' face and segment vertices, adding a far row for a vertex a tile
    does not hold: (tri rows, seg rows, far src, far tile)."""
    ntiles = tile_row.shape[0]
    local = np.full(n, -1, np.int64)
    tri_rows = np.empty((faces.shape[0], 3), np.int64)
    seg_rows = np.empty((segs.shape[0], 2), np.int64)
    far_src = np.empty(3 * faces.shape[0] + 2 * segs.shape[0], np.int64)
    far_tile = np.empty(far_src.shape[0], np.int64)
    nfar = 0
    base = src.shape[0]
    for t in range(ntiles):
        for r in range(tile_row[t], tile_row[t] + tile_rows[t]):
            local[src[r]] = r
        first_far = nfar
        nfar = _rows_of(t, face_ptr, faces, tri, tri_rows, local, base, far_src, far_tile, nfar)
        nfar = _rows_of(t, seg_ptr, segs, seg, seg_rows, local, base, far_src, far_tile, nfar)
        for r in range(tile_row[t], tile_row[t] + tile_rows[t]):
            local[src[r]] = -1
        for e in range(first_far, nfar):
            local[far_src[e]] = -1
    return tri_rows, seg_rows, far_src[:nfar], far_tile[:nfar]


@njit(cache=True)
def _rows_of(t, ptr, items, cells, out, local, base, far_src, far_tile, nfar):
    """Tile ``t``'s rows of the vertices of its items, a new far row for a vertex it lacks;
    returns the far row count."""
    for e in range(ptr[t], ptr[t + 1]):
        for k in range(cells.shape[1]):
            v = cells[items[e], k]
            if local[v] < 0:
                local[v] = base + nfar
                far_src[nfar] = v
                far_tile[nfar] = t
                nfar += 1
            out[e, k] = local[v]
    return nfar


@njit(cache=True)
def _with_far(copies, copy_rows, far_src, base, n):
    """The copy lists with the far rows (rows ``base`` on) appended to their particles'."""
    extra = np.zeros(n + 1, np.int64)
    for e in range(far_src.shape[0]):
        extra[far_src[e] + 1] += 1
    start = np.zeros(n + 1, np.int64)
    for p in range(n):
        start[p + 1] = start[p] + (copies[p + 1] - copies[p]) + extra[p + 1]
    rows = np.empty(start[n], np.int64)
    cursor = start[:-1].copy()
    for p in range(n):
        for e in range(copies[p], copies[p + 1]):
            rows[cursor[p]] = copy_rows[e]
            cursor[p] += 1
    for e in range(far_src.shape[0]):
        p = far_src[e]
        rows[cursor[p]] = base + e
        cursor[p] += 1
    return start, rows


@njit(cache=True)
def _cell_lists(ptr, items, gstart, gitems, tile_block, tile_cell, tile_org, tile_dims, active, gx, gy, count):
    """Per local cell of every ``active`` tile (owned cells only), the tile's items binned
    there, as indices into the tiles' item list: (start over all local cells + 1, items)."""
    ntiles = tile_block.shape[0]
    ncell = tile_cell[ntiles]
    start = np.zeros(ncell + 1, np.int64)
    local = np.full(count, -1, np.int64)
    for sweep in range(2):
        if sweep == 1:
            for c in range(ncell):
                start[c + 1] += start[c]
            out = np.empty(start[ncell], np.int64)
            cursor = start[:-1].copy()
        for t in range(ntiles):
            if not active[t]:
                continue  # another rank's tile, or nothing to list
            for e in range(ptr[t], ptr[t + 1]):
                local[items[e]] = e
            for z in range(tile_block[t, 4], tile_block[t, 5]):
                for y in range(tile_block[t, 2], tile_block[t, 3]):
                    for x in range(tile_block[t, 0], tile_block[t, 1]):
                        lc = tile_cell[t] + (x - tile_org[t, 0]) + tile_dims[t, 0] * (
                            (y - tile_org[t, 1]) + tile_dims[t, 1] * (z - tile_org[t, 2]))
                        cell = x + gx * (y + gy * z)
                        for e in range(gstart[cell], gstart[cell + 1]):
                            if sweep == 0:
                                start[lc + 1] += 1
                            else:
                                out[cursor[lc]] = local[gitems[e]]
                                cursor[lc] += 1
            for e in range(ptr[t], ptr[t + 1]):
                local[items[e]] = -1
    return start, out


@njit(parallel=True, cache=True)
def add_copies(copy_start, copy_rows, acc, out):
    """out[p] += the sum of its copies' accumulators, in their listed order (vector outputs)."""
    for p in prange(out.shape[0]):
        for k in range(out.shape[1]):
            s = 0.0
            for e in range(copy_start[p], copy_start[p + 1]):
                s += acc[copy_rows[e], k]
            out[p, k] += s


@njit(parallel=True, cache=True)
def add_copies_scalar(copy_start, copy_rows, acc, out):
    for p in prange(out.shape[0]):
        s = 0.0
        for e in range(copy_start[p], copy_start[p + 1]):
            s += acc[copy_rows[e]]
        out[p] += s


class Tiling:
    """The scopes of one force pass (see the module docstring); ``kernel_args`` are the
    arguments of the generated ``tiles_phase`` drivers."""

    def __init__(self, pos, grid: Grid, k, mine=None):
        n = pos.shape[0]
        mine = np.ones(int(np.prod(tile_counts(grid.dims, k))), np.bool_) if mine is None else mine
        self.mine = mine
        self.grid, self.k = grid, k
        gx, gy, gz = grid.dims
        cxyz = np.empty((n, 3), np.int64)
        _cell_coords(pos, grid.origin[0], grid.origin[1], grid.origin[2], 1.0 / grid.size, gx, gy, gz, cxyz)
        (self.tile_row, self.tile_rows, self.tile_owned, self.tile_cell, self.tile_dims, self.tile_org,
         self.tile_block, self.src, self.scell, self.cell_lo, self.cell_hi, self.copy_start,
         self.copy_rows) = _layout(cxyz, k[0], k[1], k[2], gx, gy, gz, mine)
        self.rows = len(self.src)
        self.tile_seg = np.zeros((len(self.tile_row), 2), np.int64)
        self.shadow = {}

    def add_geometry(self, tri=None, tri_node=None, seg=None, seg_node=None, reach=0.0, pos=None, pairs=False):
        """Faces (``tri``: (m, 3) state rows) and segments binned into the tiles, grown by
        ``reach``; their vertices become rows (far rows where a tile lacks them). Faces go to
        the tiles with particles (only particles meet them); with cylinder pairs (``pairs``)
        segments go to every tile of this rank: a pair is counted by the tile of its cell,
        whether that tile has particles or not."""
        grid = self.grid
        gx, gy, gz = grid.dims
        empty = np.zeros((0, 3), np.int64)
        parts = {}
        for name, cells in (("fc", tri), ("sc", seg)):
            if cells is None or not len(cells):
                continue
            corners = pos[cells]
            lo, hi = corners.min(axis=1) - reach, corners.max(axis=1) + reach
            ranges = _box_cells(lo, hi, grid.origin[0], grid.origin[1], grid.origin[2], 1.0 / grid.size, gx, gy, gz)
            gstart, gitems = _bin_boxes(ranges, gx, gy, gx * gy * gz)
            active = self.mine if (name == "sc" and pairs) else self.tile_owned > 0
            ptr, items = _tile_items(gstart, gitems, self.tile_block, active, gx, gy, len(cells))
            start, local = _cell_lists(ptr, items, gstart, gitems, self.tile_block, self.tile_cell, self.tile_org,
                                       self.tile_dims, active, gx, gy, len(cells))
            parts[name] = (cells, ptr, items, lo, hi, ranges, start, local)
        fc = parts.get("fc")
        sc = parts.get("sc")
        zero_ptr = np.zeros(len(self.tile_row) + 1, np.int64)
        tri_rows, seg_rows, far_src, far_tile = _vertex_rows(
            self.tile_row, self.tile_rows, self.src, len(self.copy_start) - 1,
            fc[1] if fc else zero_ptr, fc[2] if fc else np.zeros(0, np.int64), tri if fc else empty,
            sc[1] if sc else zero_ptr, sc[2] if sc else np.zeros(0, np.int64), seg if sc else empty[:, :2])
        base = self.rows
        self.copy_start, self.copy_rows = _with_far(self.copy_start, self.copy_rows, far_src, base,
                                                    len(self.copy_start) - 1)
        self.src = np.concatenate([self.src, far_src])
        self.scell = np.concatenate([self.scell, np.full(len(far_src), -1, np.int64)])
        self.rows = len(self.src)
        out = {"rank": np.arange(self.rows, dtype=np.int64), "sh2": reach * reach}
        if fc:
            cells, ptr, items, lo, hi, ranges, start, local = fc
            fv_start, fv_items = vertex_lists(tri_rows, self.rows)
            out.update(tri=tri_rows, tri_node=tri_node[items], fc_start=start, fc_items=local, fc_lo=lo[items],
                       fc_hi=hi[items], fv_start=fv_start, fv_items=fv_items)
        if sc:
            cells, ptr, items, lo, hi, ranges, start, local = sc
            sv_start, sv_items = vertex_lists(seg_rows, self.rows)
            out.update(seg=seg_rows, seg_node=seg_node[items], sc_start=start, sc_items=local, sc_ranges=ranges[items],
                       sc_lo=lo[items], sc_hi=hi[items], sv_start=sv_start, sv_items=sv_items)
            self.tile_seg = np.stack([ptr[:-1], ptr[1:]], axis=1)
        self.shadow = out
        return out

    def kernel_args(self) -> dict:
        return dict(ntiles=len(self.tile_row), tile_row=self.tile_row, tile_owned=self.tile_owned,
                    tile_cell=self.tile_cell, tile_dims=self.tile_dims, tile_org=self.tile_org,
                    tile_block=self.tile_block, tile_seg=self.tile_seg, ident=np.arange(self.rows, dtype=np.int64),
                    scell=self.scell, cell_lo=self.cell_lo, cell_hi=self.cell_hi)

    def owners(self) -> np.ndarray:
        """The tile that owns each state row (every particle is owned by exactly one)."""
        out = np.full(len(self.copy_start) - 1, -1, np.int64)
        for t, (r0, m) in enumerate(zip(self.tile_row, self.tile_owned)):
            rows = self.src[r0:r0 + m]
            if np.any(out[rows] >= 0):
                raise AssertionError("a particle is owned by two tiles")
            out[rows] = t
        return out
