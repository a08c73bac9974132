"""``multi-scope``: the global cell grid cut into tiles, each tile a scope of its own particles
and a halo, the tiles run in parallel over numba threads (fisxkit/backends/tiles.py).

Every force pass: the grid (cell size: the largest reach), the tile size (a tile count per
axis, an edge in metres, or automatic: a tile's particles about fill one core's L2 cache),
the scopes (owned rows, halo rows, far rows for geometry vertices), faces and cylinders binned
per tile; then per phase the fields are copied into the scopes' rows, each tile's traversal
runs serially in its own rows (``tiles_phase<P>`` of the generated module), and every
particle's accumulators become the sum of its copies' in a fixed order. Bonds and body forces
run on the state's rows as in ``single-scope``. Results match ``single-scope`` to round-off and
do not depend on the thread count.
"""
from __future__ import annotations

import numpy as np

from ..errors import ParamError, PluginError
from .single_scope import SingleScope
from .tiles import Tiling, add_copies, add_copies_scalar, cache_bytes, global_grid, tile_cells


class MultiScope(SingleScope):
    @staticmethod
    def check(params):
        """Scene validation of the backend section."""
        tiles = params.get("tiles")
        if tiles is not None and (not isinstance(tiles, list) or len(tiles) != 3 or not all(
                isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 4096 for v in tiles)):
            raise ParamError("tiles", "tiles must be three whole numbers from 1 to 4096: tiles along x, y and z")
        if tiles is not None and params.get("tile_size") is not None:
            raise ParamError("tile_size", "give tiles or tile_size, not both")

    def __init__(self, model, state, params):
        super().__init__(model, state, params)
        self.tiles, self.tile_size = params.get("tiles"), params.get("tile_size")
        self.cache = params.get("cache_bytes") or cache_bytes()
        self.tiling = None  # the scopes of the last force pass
        self._scratch = {}  # sorted copies and accumulators over the scopes' rows, grown as needed
        if self.tile_size is not None and self.plan.phases and state.n:
            cutoff = self.reach(state)
            if self.tile_size < cutoff:
                raise PluginError(f"backend.tile_size ({self.tile_size:g} m) is smaller than the interaction cutoff "
                                  f"({cutoff:.3g} m, the largest reach of the scene's pair dynamics); a tile must hold "
                                  f"at least one cell: give a tile_size >= {cutoff:.3g} m")

    def _room(self, key, rows, tail, dtype):
        a = self._scratch.get(key)
        if a is None or len(a) < rows:
            a = self._scratch[key] = np.zeros((max(rows, int(1.25 * rows), 64),) + tail, dtype)
        return a[:rows]

    def pair_phases(self, state, t0):
        n = state.n
        k = self.kernels
        rc = self.reach(state)
        grid = global_grid(state.position, rc)
        tiling = Tiling(state.position, grid, tile_cells(grid, n, self.tiles, self.tile_size, self.cache))
        if self._shadow:
            sh = self._shadow
            tiling.add_geometry(sh.get("tri"), sh.get("tri_node"), sh.get("seg"), sh.get("seg_node"),
                                self.shadow_reach(state), state.position)
        self.tiling = tiling
        args = {**tiling.kernel_args(), **tiling.shadow}
        t0 = self.timings.tick("tiles and halos", t0)
        rows = tiling.rows
        for phase, terms in self.plan.phases.items():
            gather = getattr(k, f"GATHER_phase{phase}")
            fields = [self.static[f][:n] if f in self.static else state.arrays[f] for f in gather]
            copies = [self._room(f"s_{f}", rows, a.shape[1:], a.dtype) for f, a in zip(gather, fields)]
            getattr(k, f"gather_phase{phase}")(tiling.src, *fields, *copies)
            env = dict(args, rc2=rc * rc, **self.params, **{f"s_{f}": a for f, a in zip(gather, copies)})
            outputs = self.plan.outputs(terms)
            for o in outputs:
                acc = env[f"own_{o.name}"] = self._room(f"own_{o.name}", rows, tuple(o.shape), np.float64)
                acc.fill(0.0)
            self._call(f"tiles_phase{phase}", env, terms)
            for o in outputs:
                add = add_copies if o.shape else add_copies_scalar
                add(tiling.copy_start, tiling.copy_rows, env[f"own_{o.name}"], state.arrays[o.name])
            t0 = self.timings.tick(self.labels[phase], t0)
        return t0

    def near(self, state, skin):
        """As ``single-scope``'s, from a cell list built for the question (the tiles hold none)."""
        if self.plan.phases and state.n:
            self.cells.build(state.position, self.reach(state))
            if self._shadow:
                self._bin_shadows(state, self.shadow_reach(state))
        return super().near(state, skin)

    def scopes(self) -> list:
        """Per tile of the last force pass, the rows of the state it owns."""
        t = self.tiling
        return [] if t is None else [t.src[r0:r0 + m] for r0, m in zip(t.tile_row, t.tile_owned)]

    def describe(self) -> dict:
        out = super().describe()
        t = self.tiling
        if t is not None:
            out.update(tiles=int(np.count_nonzero(t.tile_owned)), cells_per_tile=list(t.k),
                       rows_per_particle=round(t.rows / max(len(t.copy_start) - 1, 1), 3))
        return out

