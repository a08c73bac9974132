"""``multi-scope``: the global cell grid cut into tiles, each tile a scope of its own particles
and a halo, the tiles run in parallel over numba threads (fisxkit/backends/tiles.py), and,
under ``mpiexec -n K``, the tiles shared among the K ranks (fisxkit/backends/ranks.py).

Every force pass: the grid (cell size: the largest reach; bounds and counts over all ranks),
the tile size (a tile count per axis, an edge in metres, or automatic: a tile's particles about
fill one core's L2 cache), on several ranks the tiles' owners, migration and ghosts; then the
scopes (owned rows, halo rows, far rows for geometry vertices) and faces and cylinders binned
per tile; then per phase the fields are copied into the scopes' rows, each tile's traversal
runs serially in its own rows (``tiles_phase<P>`` of the generated module), every particle's
accumulators become the sum of its copies' in a fixed order, and what was added to ghosts goes
back to their owners. Bonds and body forces run on the rank's rows (bond partners from other
ranks are ghosts). Results match ``single-scope`` to round-off and do not depend on the thread
count.
"""
from __future__ import annotations

import os
import time

import numpy as np

from ..comm import world
from ..errors import ParamError, PluginError
from ..state import PARTICLE_COLUMNS
from . import ranks
from .single_scope import SingleScope
from .tiles import (Tiling, _cell_coords, add_copies, add_copies_scalar, bounds, cache_bytes, global_grid,
                    tile_cells, tile_counts)


CHECK_SCOPES = bool(os.environ.get("FISXKIT_CHECK_SCOPES"))  # tests: every particle owned once, every pass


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

    def compile_fixed(self):
        """As single-scope's, less the shared sums: the tiles' drivers do not call them."""
        self._compile_geometry()

    def __init__(self, model, state, params, comm=None):
        self.comm = comm or world()
        super().__init__(model, state, params)
        self.tiles, self.tile_size = params.get("tiles"), params.get("tile_size")
        self.cache = params.get("cache_bytes") or cache_bytes()
        self.tiling = None  # the scopes of the last force pass
        self.exchange = None  # the ghosts of the last force pass (several ranks)
        self._scratch = {}  # sorted copies and accumulators over the scopes' rows, grown as needed
        self.balance = {"passes": 0, "imbalance_sum": 0.0, "imbalance_max": 0.0}
        if self.tiles is not None and int(np.prod(self.tiles)) < self.comm.size:
            raise PluginError(f"backend.tiles {self.tiles} makes {int(np.prod(self.tiles))} tiles for "
                              f"{self.comm.size} ranks; every rank needs a tile: give at least {self.comm.size}")
        if self.tile_size is not None and self.plan.phases:
            cutoff = self.reach(state)
            if self.tile_size < cutoff:
                raise PluginError(f"backend.tile_size ({self.tile_size:g} m) is smaller than the interaction cutoff "
                                  f"({cutoff:.3g} m, the largest reach of the scene's pair dynamics); a tile must hold "
                                  f"at least one cell: give a tile_size >= {cutoff:.3g} m")

    def run_state(self) -> dict:
        return {}  # no neighbour lists: no skin tuned

    def size_buffers(self, state, cap):
        pass  # the tiles keep their own copies and accumulators (_room), sized to their rows

    def alone(self, model, state):
        """Failure diagnosis runs on a whole (gathered) state, in one process."""
        return SingleScope(model, state, self.params) if self.comm.size > 1 else super().alone(model, state)

    def field_max(self, state, name, rows=None) -> float:
        # over every particle (``rows`` ignored: the vertex rows may name other ranks' copies), on every rank
        local = float(state.arrays[name].max()) if state.n else -np.inf
        value = self.comm.max(local) if self.comm.size > 1 else local
        return value if np.isfinite(value) else 0.0

    def bond_fields(self, state) -> dict:
        return self._fields if self.exchange is not None else state.arrays

    def _room(self, key, rows, tail, dtype):
        a = self._scratch.get(key)
        if a is None or len(a) < rows:
            a = self._scratch[key] = np.zeros((max(rows, int(1.25 * rows), 64),) + tail, dtype)
        return a[:rows]

    def forces(self, state):
        t0 = time.perf_counter()
        for name in self.accumulators:
            state.arrays[name].fill(0.0)
        t0 = self.timings.tick("zero accumulators", t0)
        if self.comm.size > 1 or (self.plan.phases and state.n):  # every rank takes part in the exchanges
            t0 = self.pair_phases(state, t0)
        self.bonds_and_bodies(state, t0)

    def _grid(self, state, rc):
        lo, hi = bounds(state.position)
        total = state.n
        if self.comm.size > 1:
            lo, hi = self.comm.min(lo), self.comm.max(hi)
            total = state.n if getattr(state, "replicated", False) else self.comm.sum(state.n)
        return global_grid(lo, hi, total, rc), total

    def pair_phases(self, state, t0):
        rc = self.reach(state)
        grid, total = self._grid(state, rc)
        if total == 0:
            return t0
        # several ranks: automatic tiles small enough for 8 a rank, so that the tiles can balance the load
        k = tile_cells(grid, total, self.tiles, self.tile_size, self.cache, at_least=8 * self.comm.size if
                       self.comm.size > 1 else 1)
        fields, mine = state.arrays, None
        if self.comm.size > 1:
            fields, mine, t0 = self._decompose(state, grid, k, t0)
        if not self.plan.phases:
            return t0
        kernels = self.kernels
        tiling = Tiling(fields["position"], grid, k, mine)
        if self._shadow:
            sh = self._shadow
            tiling.add_geometry(sh.get("tri"), sh.get("tri_node"), sh.get("seg"), sh.get("seg_node"),
                                self.shadow_reach(state), fields["position"], pairs="cylinder_pairs" in self.kinds)
        self.tiling = tiling
        args = {**tiling.kernel_args(), **tiling.shadow}
        t0 = self.timings.tick("tiles and halos", t0)
        rows, n_ext = tiling.rows, len(fields["id"])
        copied = {}  # the sorted copies, shared by the phases (a phase copies only what is new to it)
        for phase, terms in self.plan.phases.items():
            gather = getattr(kernels, f"GATHER_phase{phase}")
            arrays = [self.static[f][:n_ext] if f in self.static else fields[f] for f in gather]
            copies = [self._room(f"s_{f}", rows, a.shape[1:], a.dtype) for f, a in zip(gather, arrays)]
            ref = [fields["position"]] if not copied else []  # the first copies' move measure: none here
            getattr(kernels, f"gather_phase{phase}")(tiling.src, *ref, *arrays, *copies)
            copied.update((f"s_{f}", a) for f, a in zip(gather, copies))
            env = dict(args, rc2=rc * rc, **self.constant_arrays, **copied)
            outputs = self.plan.outputs(terms)
            for o in outputs:
                acc = env[f"own_{o.name}"] = self._room(f"own_{o.name}", rows, tuple(o.shape), np.float64)
                acc.fill(0.0)
            self._call(f"tiles_phase{phase}", env, terms)
            for o in outputs:
                if self.exchange is not None:
                    fields[o.name][state.n:] = 0.0  # a ghost's value from an earlier phase went home already
                add = add_copies if o.shape else add_copies_scalar
                add(tiling.copy_start, tiling.copy_rows, env[f"own_{o.name}"], fields[o.name])
            t0 = self.timings.tick(self.labels[phase], t0)
            if self.exchange is not None:
                for o in outputs:
                    self.exchange.add_back(fields[o.name])  # what the ghosts got, to their owners
                    self.exchange.refresh(fields[o.name])  # and the owners' sums back to the ghosts
                t0 = self.timings.tick("halo exchange (accumulators)", t0)
        return t0

    def _decompose(self, state, grid, k, t0):
        """Several ranks: the tiles' owners, migration, ghosts; the rows the kernels see are
        this rank's followed by its ghosts (returned as views, with the mask of its tiles and
        the clock)."""
        comm = self.comm
        T = tile_counts(grid.dims, k)
        ntiles = int(np.prod(T))
        if ntiles < comm.size:
            raise PluginError(f"the grid makes only {ntiles} tiles of at least one cell for {comm.size} ranks; run on "
                              f"at most {ntiles} ranks (or give smaller backend.tile_size or more backend.tiles)")
        cxyz = self._cells(state.position, grid)
        tile = ranks._tile_of(cxyz, k[0], k[1], k[2], T[0], T[1])
        counts = np.bincount(tile, minlength=ntiles).astype(np.float64)
        counts = counts if getattr(state, "replicated", False) else comm.sum(counts)
        tile_rank = ranks.assign_tiles(counts, comm.size, ranks.morton(T))
        before = float(counts.sum())  # particles in all
        ranks.migrate(comm, state, tile_rank[tile])
        if CHECK_SCOPES:
            ranks.check_ownership(comm, state, before)
        owned = comm.allgather(state.n)
        mean = max(sum(owned) / comm.size, 1e-300)
        self.balance["passes"] += 1
        self.balance["imbalance_sum"] += max(owned) / mean
        self.balance["imbalance_max"] = max(self.balance["imbalance_max"], max(owned) / mean)
        t0 = self.timings.tick("migration", t0)
        cxyz = self._cells(state.position, grid)
        for name in self.accumulators:
            state.arrays[name].fill(0.0)  # arrivals carry their sender's zeros; all rows start clean
        self.exchange, self._fields = ranks.ghosts(comm, state, cxyz, k, T, tile_rank)
        t0 = self.timings.tick("halo exchange (ghosts)", t0)
        self._localise(state, self._fields)
        for name in self.accumulators:
            self._fields[name][state.n:] = 0.0
        return self._fields, tile_rank == comm.rank, t0

    def _cells(self, pos, grid):
        out = np.empty((pos.shape[0], 3), np.int64)
        _cell_coords(pos, grid.origin[0], grid.origin[1], grid.origin[2], 1.0 / grid.size, *grid.dims, out)
        return out

    def _localise(self, state, fields):
        """Bonds, geometry vertices and ``geom_node`` over this rank's rows and ghosts."""
        ids = fields["id"]
        order = np.argsort(ids, kind="stable")
        sorted_ids = ids[order]

        def rows(v):
            if not len(ids):
                return np.full(len(v), -1, np.int64)
            at = np.minimum(np.searchsorted(sorted_ids, v), len(ids) - 1)
            return np.where(sorted_ids[at] == v, order[at], -1)
        self._tables = {name: {c: rows(v) if c in PARTICLE_COLUMNS else v for c, v in cols.items()}
                        for name, cols in state.tables.items()}
        self.index_rows(self._tables, len(ids), fields["fixed"])

    def near(self, state, skin):
        """As ``single-scope``'s, from a cell list built for the question (the tiles hold none);
        on several ranks over this rank's particles and its ghosts."""
        if not self.plan.phases:
            return np.zeros(state.n, bool)
        reach = self.reach(state)  # collective under MPI: before anything a rank may skip
        shadow = self.shadow_reach(state) if self._shadow else 0.0
        f = self._fields if self.exchange is not None else state.arrays
        if not len(f["id"]):
            return np.zeros(state.n, bool)
        self.cells.build(f["position"], reach)
        if self._shadow:
            self._bin_shadows(state, shadow, f["position"])
        free = np.zeros(len(f["id"]), bool)
        free[:state.n] = ~state.fixed
        return self._near(f["position"], f["radius"], free, skin, skin * shadow)[:state.n]

    def step_view(self, state):
        """On several ranks, the limits read this rank's rows and ghosts (so a binder to a
        ghost partner counts), and the bonds whose first particle this rank holds."""
        if self.exchange is None:
            return super().step_view(state)
        n = state.n
        tables = {}
        for name, cols in self._tables.items():
            keep = np.ones(len(next(iter(cols.values()))), bool)
            if "a" in cols:
                keep = (cols["a"] >= 0) & (cols["a"] < n)
                for c in PARTICLE_COLUMNS[1:]:
                    if c in cols:
                        keep &= cols[c] >= 0
            tables[name] = {c: v[keep] for c, v in cols.items()}
        return _Rows(self._fields), tables

    def scopes(self) -> list:
        """Per tile of the last force pass, the rows it owns (this rank's rows)."""
        t = self.tiling
        return [] if t is None else [t.src[r0:r0 + m] for r0, m in zip(t.tile_row, t.tile_owned) if m]

    def describe(self) -> dict:
        out = super().describe()
        t = self.tiling
        if t is not None:
            out.update(tiles=int(np.count_nonzero(t.tile_owned)), cells_per_tile=list(t.k),
                       rows_per_particle=round(t.rows / max(len(t.copy_start) - 1, 1), 3))
        if self.comm.size > 1:
            b = self.balance
            out.update(ranks=self.comm.size, ghosts=self.exchange.ghosts if self.exchange else 0,
                       imbalance_mean=round(b["imbalance_sum"] / max(b["passes"], 1), 4),
                       imbalance_max=round(b["imbalance_max"], 4))
        return out


class _Rows:
    """Fields over a rank's rows and ghosts, read as attributes (``view.mass``): what the
    step controller's limits see."""

    def __init__(self, fields):
        self.arrays, self.n = fields, len(fields["id"])

    def __getattr__(self, name):
        try:
            return self.__dict__["arrays"][name]
        except KeyError:
            raise AttributeError(name) from None
