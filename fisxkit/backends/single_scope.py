"""``single-scope``: one index space (particle i stays at index i); Verlet lists with a skin
over a cell-sorted order, rebuilt only when a particle has moved half the skin; each step the
fields a phase reads are copied into that order, the fused kernels run over the lists and
their sums go back to the state's rows."""
from __future__ import annotations

import time

import numba
from numba.core.errors import NumbaError
import numpy as np

from .. import fusion
from ..cache import cached_on_disk
from ..comm import local_ranks
from ..pairgen import SCALAR_GEOMETRY, unzeroed_outputs
from ..state import PARTICLE_COLUMNS
from ..timing import Timings
from . import chunk_sums
from .base import Backend
from .cells import CellList, bin_boxes, edge_sharing, near, vertex_lists
from .verlet import NeighbourList, Verlet

# chunks of rows per phase: numbers fixed by the rows and the lists (never by the thread count), so sums do not
# depend on it; coloured (each chunk a span long, no buffers) when that leaves at least COLOURED chunks
MAX_CHUNKS = 64
COLOURED = 8
BUFFERED = 8
# buffered chunks are cut to equal work, not rows (a thread takes a run of chunks): a row counts
# ROW_WORK plus its list entries plus SHADOW_WORK for each listed face or segment (flood, measured:
# a listed face costs about five particle pairs)
ROW_WORK, SHADOW_WORK = 2, 5
GEOMETRY_SKIN = 0.25  # moving faces and cylinders: their boxes' extra growth, of the shadow reach, before a re-binning
SERIAL_BELOW = 4096  # particles: fewer run on one thread (thread start-up costs more than the work)


class SingleScope(Backend):
    """One scope: the whole state, read through neighbour lists over a cell-sorted order that
    are rebuilt only when stale, each phase's fused kernel parallel over chunks of the sorted
    particles (the contract: fisxkit/backends/base.py)."""

    def __init__(self, model, state, params):
        super().__init__(model, state, params)
        # 0: every core, shared among the run's processes on this machine
        threads = params.get("threads") or max(numba.config.NUMBA_NUM_THREADS // local_ranks(), 1)
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        self.threads = numba.get_num_threads()
        self.float32 = params.get("precision", "float64") == "float32"
        self.verlet = Verlet(params.get("skin"))
        self.plan = fusion.plan(model, state)
        self.lists = {half: NeighbourList(half) for half in {self.plan.half(p) for p in self.plan.phases}}
        self.nchunks, self.chunk, self.coloured = 1, np.zeros(2, np.int64), True
        self.chunks = {}  # per phase: its chunks' row bounds (``chunk`` unless buffered)
        self._chunk_bufs = {}  # per output, when not coloured: the partners' shares of each chunk
        self.kernels = fusion.compile_module(self.plan, state.tables)
        self.cells = CellList()
        self.timings = Timings()
        self.labels = {p: f"pairs, phase {p} ({', '.join([t.bound.spec.name for t in terms] + [model.dynamics[i].spec.name for i in self.plan.shadows.get(p, {}).values()])})"
                       for p, terms in self.plan.phases.items()}
        self.accumulators = sorted({o.name for d in model.dynamics for o in d.spec.all_outputs()} | {"force"})
        self._unzeroed = unzeroed_outputs(self.plan)
        self._first = next(iter(self.plan.phases), None)  # its sorted copies also make the lists' check
        self._bonds = {}  # per bond term: (start, other row, table row), each bond under both ends
        self._shadow = {}  # shadow geometry: vertex tables and vertex -> cells lists
        self._static_geometry = {}  # "tri"/"seg": whether every vertex is fixed
        self._binned = {}  # "fc"/"sc": (grid key, binning, vertex positions binned, their margin)
        self.kinds = {k for ks in self.plan.shadows.values() for k in ks}
        self._listed = self.kinds & {"faces", "cylinders"}  # contacts read from each row's list
        self._slists = {}  # fl_/sl_ start, end, items: each sorted row's faces and segments; fe_shared
        self.static = {}  # per-particle arrays the kernels read that are not state fields
        self._sorted = {}
        self._buffers = {}  # per output: its sums over the sorted rows
        self._vertices = {}  # shadows: vertex slot per sorted row, the slots' rows, per-chunk buffers
        self._rows = None  # (capacity, the tables' particle rows) the row-indexed structures were built for
        self._vertex_rows = None  # the geometry vertices' state rows (shadows only)
        self._own_listed = None  # per listed kind: whether the lists hold a row's own node's geometry
        self._grown = {}  # "fc"/"sc": (the binning's items, lo, hi, growth, its entries' grown boxes)
        self.aside = None  # fisxkit.aside.Aside: while set, generated kernels compile in child processes
        self._heaviest = None  # the phase whose driver compiles longest (found on the first call aside)
        self.particles_changed(state)
        self.update_params()

    def particles_changed(self, state):
        """Follow a change of the state's rows. Per-particle arrays are sized to the state's
        capacity; what is indexed by row (bonds, geometry vertices) is rebuilt unless the
        change only appended particles no table uses."""
        cap = state.capacity
        tables = state.local_tables()
        rows = [c[k] for c in tables.values() for k in PARTICLE_COLUMNS if k in c]
        if self._rows is not None and self._rows[0] == cap and all(
                np.array_equal(a, b) for a, b in zip(self._rows[1], rows)):
            return  # appended particles only: the tables name the same rows
        self._rows = (cap, rows)
        self._binned.clear()
        self.index_rows(tables, cap, state.fixed)
        self.size_buffers(state, cap)

    def size_buffers(self, state, cap):
        """The sorted copies (float32 for real fields when ``precision: float32``) and sorted
        sums of the traversal, for ``cap`` rows."""
        for phase, terms in self.plan.phases.items():
            for f in getattr(self.kernels, f"GATHER_phase{phase}"):
                arr = self.static[f] if f in self.static else state._store[f]
                dtype = np.float32 if self.float32 and arr.dtype == np.float64 else arr.dtype
                if f not in self._sorted or len(self._sorted[f]) != cap:
                    self._sorted[f] = np.empty((cap,) + arr.shape[1:], dtype)
            for o in self.plan.outputs(terms):
                _kept(self._buffers, o.name, (cap,) + tuple(o.shape))
        if self.kinds:  # the geometry vertices' rows (state rows; their sorted rows change on every rebuild)
            self._vertex_rows = np.unique(np.concatenate([self._shadow[k].ravel() for k in ("tri", "seg")
                                                          if k in self._shadow]))

    def index_rows(self, tables, rows, fixed):
        """What is indexed by row, from ``tables`` whose particle columns are rows (of ``rows``,
        -1 for a particle not held): each bond under both of its ends (a bond with an end
        missing left out), ``geom_node`` (the node of the geometry a particle is a vertex of),
        the faces' and cylinders' vertex rows and the faces and cylinders of each row."""
        for t in self.plan.bonds:
            table = tables[t.bound.spec.table]
            self._bonds[t.key] = _bond_csr(table, rows, (table["a"] >= 0) & (table["b"] >= 0))
        if self.kinds:
            geom = np.full(rows, -1, np.int64)
            active = {"faces": "faces" in self.kinds, "cylinders": bool(self.kinds & {"cylinders", "cylinder_pairs"})}
            for table, cols in (("faces", "abc"), ("cylinders", "ab")):
                if active[table] and table in tables:
                    for col in cols:
                        geom[tables[table][col]] = tables[table]["node"]
            self.static["geom_node"] = geom
        for kind, table, cols, prefix in (("tri", "faces", "abc", "f"), ("seg", "cylinders", "ab", "s")):
            if kind == "tri" and "faces" not in self.kinds or kind == "seg" and not self.kinds & {"cylinders", "cylinder_pairs"}:
                continue
            t = tables[table]
            cells = np.stack([t[c] for c in cols], axis=1)
            start, items = vertex_lists(cells, rows)
            self._shadow.update({kind: cells, f"{kind}_node": t["node"], f"{prefix}v_start": start,
                                 f"{prefix}v_items": items})
            if kind == "tri" and "faces" in self._listed:
                self._slists["fe_shared"] = edge_sharing(cells)
            self._static_geometry[kind] = bool(np.all(fixed[cells]))

    def update_params(self):
        """Re-read every dynamic's constants (after a controller changed them); the rows' lists
        of faces and segments are rebuilt if self-contact changed (they leave out a row's own
        node's geometry without it)."""
        self.constant_arrays = {f"P{i}": fusion.param_array(d.constants) for i, d in enumerate(self.model.dynamics)}
        if self._own_listed is not None and self._own_listed != self._self_contact():
            self.verlet.key = None

    def run_state(self) -> dict:
        return {"skin": self.verlet.checkpoint()}

    def restore_run_state(self, saved: dict):
        self.verlet.restore(saved.get("skin", {}))

    def _self_contact(self) -> dict:
        """For each listed kind, whether some phase's shadow dynamic takes self-contact."""
        return {kind: any(self.constant_arrays[f"P{kinds[kind]}"][0] > 0.0
                          for kinds in self.plan.shadows.values() if kind in kinds) for kind in self._listed}

    def _bin_shadows(self, state, reach, pos=None, slack=0.0) -> dict:
        """Faces and cylinders binned into the cells their vertex boxes, grown by the shadow
        dynamics' reach and ``slack`` (how far a particle may have moved from the cell it was
        sorted into), touch (``pos``: the positions the vertex rows name, default the
        state's). Geometry whose vertices are all fixed keeps its binning while the grid stays
        the same; moving geometry's boxes are grown by ``GEOMETRY_SKIN`` of the reach more and
        kept until a vertex has moved farther than that along an axis (as the lists' skin)."""
        if not self._shadow:
            return {}
        out = dict(self._shadow, rank=self.cells.rank, sh2=reach * reach)
        grid = (self.cells.dims, self.cells.size, tuple(self.cells.origin), reach, slack)
        for verts, prefix in (("tri", "fc"), ("seg", "sc")):
            if verts not in self._shadow:
                continue
            cached = self._binned.get(prefix)
            static = self._static_geometry[verts]
            rows = state.position if pos is None else pos
            corners = None if static else rows[self._shadow[verts]]
            # moving geometry is kept only over the state's own rows (multi-scope passes others)
            kept = cached is not None and cached[0] == grid and (static or (
                pos is None and cached[2].shape == corners.shape
                and np.abs(corners - cached[2]).max(initial=0.0) <= cached[3]))
            if not kept:
                if corners is None:
                    corners = rows[self._shadow[verts]]
                margin = 0.0 if static or pos is not None else GEOMETRY_SKIN * reach
                lo, hi = corners.min(axis=1) - reach - margin, corners.max(axis=1) + reach + margin
                start, items, ranges = bin_boxes(self.cells, lo - slack, hi + slack)
                cached = self._binned[prefix] = (grid, {f"{prefix}_start": start, f"{prefix}_items": items,
                                                        f"{prefix}_ranges": ranges, f"{prefix}_lo": lo, f"{prefix}_hi": hi},
                                                 corners, margin)
            out.update(cached[1])
        return out

    def near(self, state, skin) -> np.ndarray:
        """Free particles within (1 + skin) contact distance of another particle, or of a face or
        cylinder, as the last force pass left them (its cell list and binning)."""
        n = state.n
        if not self.plan.phases or not n or len(self.cells.order) != n:
            return np.zeros(n, bool)
        return self._near(pos=state.position, radius=state.radius, free=~state.fixed, skin=skin,
                          margin=skin * self.shadow_reach(state) if self._binned else 0.0)

    def _near(self, pos, radius, free, skin, margin):
        """``near`` over rows ``pos``, ``radius`` (the cell list and binning built over them)."""
        boxes = [tuple(binning[f"{prefix}_{k}"] for k in ("start", "items", "lo", "hi"))
                 for prefix, (_, binning, *_) in sorted(self._binned.items())]
        return near(self.cells, pos, radius, free, skin, boxes, margin if boxes else 0.0)

    def step_view(self, state):
        """What the step controller's limits read: (the state, its tables by row)."""
        return state, state.local_tables()

    def shadow_reach(self, state) -> float:
        """Largest distance at which a dynamic acting through shadows reaches: a shadow's fields
        (the ``_j`` side) are weighted means of its vertices', so at most their largest value
        over the geometry's vertices."""
        return self.reach(state, lambda t: t.bound.spec.shadows, self._vertex_rows)

    def reach(self, state, which=lambda t: True, j_rows=None) -> float:
        """Largest interaction distance of any (selected) pair dynamic for the current radii
        (the ``_j`` fields' largest values over ``j_rows`` only, where given)."""
        r = 0.0
        for t in (t for terms in self.plan.phases.values() for t in terms if which(t)):
            args = {}
            for a in t.reach_args:
                if a[-2:] in ("_i", "_j"):
                    args[a] = self.field_max(state, a[:-2], j_rows if a[-2:] == "_j" else None)
                else:
                    args[a] = t.bound.constants[a]
            r = max(r, float(t.bound.module.reach(**args)))
        return r

    def field_max(self, state, name, rows=None) -> float:
        """The largest value of a particle field, over ``rows`` where given (0 without any)."""
        values = state.arrays[name] if rows is None else state.arrays[name][rows]
        return float(values.max()) if len(values) else 0.0

    def bond_fields(self, state) -> dict:
        """The arrays the bond loops read: every field over the rows ``self._bonds`` names."""
        return state.arrays

    def forces(self, state):
        numba.set_num_threads(1 if state.n < SERIAL_BELOW else self.threads)
        t0 = time.perf_counter()
        phases = bool(self.plan.phases and state.n)
        for name in self.accumulators:  # what a pair phase sets before any reads it is not zeroed (unless it compiles aside)
            if not (phases and self.aside is None and name in self._unzeroed):
                state.arrays[name].fill(0.0)
        t0 = self.timings.tick("zero accumulators", t0)
        if phases:
            t0 = self.pair_phases(state, t0)
        self.bonds_and_bodies(state, t0)

    def pair_phases(self, state, t0):
        """Every pair phase, into the state's accumulators; returns the clock after."""
        n = state.n
        rc = self.reach(state)
        sh = self.shadow_reach(state) if self._shadow else None
        listed = sh if self._listed else None
        first = self._first
        # the first phase's copies measure the largest move since the lists' build (on rows that changed, there is none)
        copied = self.verlet.current(state.generation, n)
        move2 = self._gather(first, state) if copied else None
        if self.verlet.stale(state.position, rc, state.generation, listed, move2):
            self._rebuild(state, rc, listed)
            copied = False
            t0 = self.timings.tick("neighbour lists (rebuilds)", t0)
        # a particle is within (cutoff - rc) / 2 of where it was sorted, a vertex within as much of
        # where it was at the rebuild: boxes grown by the whole margin hold what the rows' lists need
        shadow = self._bin_shadows(state, sh, slack=max(self.verlet.cutoff - rc, 0.0)) if self._shadow else {}
        t0 = self.timings.tick("skin check and binning", t0)
        c = self.cells
        base = dict(n=n, nchunks=self.nchunks, chunk=self.chunk, coloured=self.coloured, order=c.order, scell=c.scell,
                    nx=c.dims[0], ny=c.dims[1], nz=c.dims[2], rc2=rc * rc, **self.constant_arrays, **shadow,
                    **self._vertices, **{f"so_{name}": buf for name, buf in self._buffers.items()},
                    **{f"chunk_buf_{name}": buf for name, buf in self._chunk_bufs.items()},
                    **{name: state.arrays[name] for name in self.accumulators}, **self._slists,
                    **{f"s_{f}": a for f, a in self._sorted.items()})
        for phase, terms in self.plan.phases.items():
            if not (phase == first and copied):
                self._gather(phase, state)
            nl = self.lists[self.plan.half(phase)]
            env = dict(base, chunk=self.chunks.get(phase, self.chunk), nb_start=nl.start, nb_end=nl.end, nb_items=nl.items)
            self._call(f"phase{phase}", env, terms)
            t0 = self.timings.tick(self.labels[phase], t0)
        return t0

    def _gather(self, phase, state):
        """The sorted copies ``phase`` is the first to read; the first phase's also return the
        largest squared move since the lists' build (None while they compile aside)."""
        n = state.n
        gather = getattr(self.kernels, f"GATHER_phase{phase}")
        copy = getattr(self.kernels, f"gather_phase{phase}")
        ref = [self.verlet.ref] if phase == self._first else []
        args = [self.cells.order, *ref, *(self.static[f][:n] if f in self.static else state.arrays[f] for f in gather),
                *(self._sorted[f] for f in gather)]
        if self.aside is not None and self.aside.take(copy, args):
            return None
        return copy(*args)

    def _rebuild(self, state, rc, shadow):
        """Sort into cells of edge reach + skin, build the lists, cut the rows into chunks at
        least a span long, give the shadow vertices their slots."""
        pos = state.position
        self.verlet.built(pos, rc, state.generation, shadow)
        cutoff = self.verlet.cutoff
        self.cells.build(pos, cutoff)
        order = self.cells.order
        spos = pos[order]
        nodes = (state.arrays["node"][order], self.static["geom_node"][order]) if self.kinds else None
        for nl in self.lists.values():
            nl.build(self.cells, spos, cutoff, nodes)
        if self._listed:
            self._list_shadows(spos, state.arrays["node"][order], self._bin_shadows(state, shadow, slack=cutoff - rc), shadow)
        n = len(pos)
        span = max(nl.span for nl in self.lists.values())
        self.nchunks = max(1, min(MAX_CHUNKS, n // max(span, 1)))
        self.coloured = self.nchunks >= COLOURED
        if not self.coloured:
            self.nchunks = BUFFERED
        self.chunk = np.linspace(0, n, self.nchunks + 1).astype(np.int64)
        self.chunks = {} if self.coloured else {p: self._balanced(p, n) for p in self.plan.phases}
        shape = (1, 1) if self.coloured else (self.nchunks, n)  # coloured: unused placeholders
        for p in self.plan.phases:
            if self.plan.half(p):
                for o in self.plan.outputs(self.plan.phases[p]):
                    _kept(self._chunk_bufs, o.name, shape + tuple(o.shape))
        if self.kinds:
            vrows = self.cells.rank[self._vertex_rows]
            vslot = np.full(n, -1, np.int64)
            vslot[vrows] = np.arange(len(vrows))
            self._vertices.update(vslot=vslot, vrows=vrows)
            for p in self.plan.shadows:
                for o in self.plan.outputs(self.plan.phases[p]):
                    _kept(self._vertices, f"chunk_vbuf_{o.name}", (self.nchunks, len(vrows)) + tuple(o.shape))

    def _balanced(self, phase, n):
        """Bounds of ``nchunks`` runs of rows of about equal work in ``phase`` (its list entries,
        and its listed faces and segments)."""
        nl = self.lists[self.plan.half(phase)]
        work = nl.end - nl.start[:n] + ROW_WORK
        for kind, out in (("faces", "fl"), ("cylinders", "sl")):
            if kind in self.plan.shadows.get(phase, {}) and kind in self._listed:
                work += SHADOW_WORK * (self._slists[f"{out}_end"] - self._slists[f"{out}_start"][:n])
        total = np.concatenate([[0], np.cumsum(work)])
        return np.searchsorted(total, np.linspace(0, total[-1], self.nchunks + 1)).astype(np.int64)

    def _list_shadows(self, spos, snode, binning, shadow):
        """Each sorted row's faces and segments within the shadow reach plus the skin
        (``Verlet.shadow_cutoff``), from a binning grown by the whole skin: valid as long as
        the particle lists. A row's own node's are left out unless some phase's shadows take
        self-contact."""
        n = len(spos)
        handed = False
        self._own_listed = self._self_contact()
        grow = self.verlet.shadow_cutoff - shadow  # the binned boxes are grown by the shadow reach
        for kind, verts, prefix, out in (("faces", "tri", "fc", "fl"), ("cylinders", "seg", "sc", "sl")):
            if kind not in self._listed:
                continue
            fill = getattr(self.kernels, f"shadow_list_{kind}")
            binned, lo, hi = (binning[f"{prefix}_{k}"] for k in ("items", "lo", "hi"))
            own = self._own_listed[kind]
            boxes = self._grown.get(prefix)  # each binned entry's box, grown: kept with the binning
            if boxes is None or boxes[0] is not binned or boxes[1] is not lo or boxes[2] is not hi or boxes[3] != grow:
                boxes = self._grown[prefix] = (binned, lo, hi, grow, np.take(lo, binned, axis=0) - grow,
                                               np.take(hi, binned, axis=0) + grow)
            args = (spos, snode, self.cells.scell, binning[f"{prefix}_start"], binned, boxes[4], boxes[5],
                    self._shadow[verts], self._shadow[f"{verts}_node"], own, self.cells.rank,
                    self.verlet.shadow_cutoff ** 2)
            start, end = np.zeros(n + 1, np.int64), np.empty(n, np.int64)
            if self.aside is not None and self.aside.take(fill, args + (True, start, end, np.zeros(0, np.int32))):
                end[:] = 0  # empty lists of the right types; the next pass rebuilds them
                self._slists.update({f"{out}_start": start, f"{out}_end": end, f"{out}_items": np.zeros(0, np.int32)})
                handed = True
                continue
            fill(*args, True, start, end, np.zeros(0, np.int32))
            np.cumsum(start, out=start)
            items = self._slists.get(f"{out}_items")
            if items is None or not start[-1] <= len(items) <= 1.1 * start[-1] + 64:
                items = np.empty(int(1.05 * start[-1]) + 16, np.int32)
            fill(*args, False, start, end, items)
            self._slists.update({f"{out}_start": start, f"{out}_end": end, f"{out}_items": items})
        if handed:  # and counts that rebuild, not this one
            self.verlet.key = None
            self.verlet.rebuilds -= 1

    def bonds_and_bodies(self, state, t0):
        """The bond loops and the body forces, on the state's rows."""
        n = state.n
        for t in self.plan.bonds:
            start, other, row = self._bonds[t.key]
            table = state.local_tables()[t.bound.spec.table]
            env = dict(n=n, bond_start=start, bond_other=other, bond_row=row, **self.constant_arrays,
                       **self.bond_fields(state), **{f"t_{c}": table[c] for c in table})
            self._call(f"bond{t.key}", env, [t])
            t0 = self.timings.tick(f"bonds ({t.bound.spec.name})", t0)
        if self.plan.bodies:
            env = dict(n=n, **self.constant_arrays, **state.arrays, **{f"f_{f}": a for f, a in state.arrays.items()})
            self._call("bodies", env, self.plan.bodies)
            self.timings.tick(f"body forces ({', '.join(t.bound.spec.name for t in self.plan.bodies)})", t0)

    def advance(self, state, dt):
        """After the step: per-particle updates of advanced fields (temperature from heat)."""
        t0 = time.perf_counter()
        for t in self.plan.advances:
            env = dict(n=state.n, dt=dt, **self.constant_arrays, **{f"f_{f}": a for f, a in state.arrays.items()})
            self._call(f"advance{t.key}", env, [t])
            t0 = self.timings.tick(f"advance ({t.bound.spec.name})", t0)

    def compile_fixed(self):
        """Compile (or load) the fixed kernels whose types are known before a pass: in float64
        the shadow geometry's scalar functions that numba caches, then the shared sums the
        drivers call."""
        self._compile_geometry()
        sums = ["set_sorted", "scatter_sorted"]  # every driver; the chunks' buffers in a half list's, the vertices' with shadows
        if any(map(self.plan.half, self.plan.phases)):
            sums.append("add_chunks")
        if self.kinds:
            sums.append("add_vertex_chunks")
        chunk_sums.compile_all(sums)

    def _compile_geometry(self):
        if self.float32:
            return
        for kind in self.kinds:
            for name in SCALAR_GEOMETRY[kind]:
                function = getattr(self.kernels, name)
                if cached_on_disk(function):
                    function.compile((numba.types.float64,) * function.py_func.__code__.co_argcount)

    def _heavy(self, name) -> bool:
        """Whether kernel ``name`` is the driver of the phase with the longest pair loop (the
        longest compilation: the first run's critical path)."""
        if self._heaviest is None:
            text = self.kernels.SOURCE
            size = {p: len(text.partition(f"def _list_phase{p}(")[2].partition("\n@")[0]) for p in self.plan.phases}
            self._heaviest = max(size, key=size.get) if size else -1
        return name in (f"phase{self._heaviest}", f"tiles_phase{self._heaviest}")

    def _call(self, name, env, terms):
        """Run generated kernel ``name`` with arguments from ``env`` (or, while ``aside`` is set,
        have it compile them in another process); a compile error names the dynamics whose
        code it holds."""
        kernel = getattr(self.kernels, name)
        args = [env[a] for a in getattr(self.kernels, f"ARGS_{name}")]
        if self.aside is not None and self.aside.take(kernel, args, heavy=self._heavy(name)):
            return
        try:
            kernel(*args)
        except NumbaError as exc:
            raise fusion.compile_failure(exc, self.kernels, name, terms) from exc

    def describe(self) -> dict:
        out = super().describe()
        if self.verlet.steps:
            out["neighbour_lists"] = dict(self.verlet.describe(), chunks=self.nchunks, coloured=self.coloured,
                                          entries_per_particle=round(max(nl.per_row for nl in self.lists.values()), 2),
                                          precision="float32" if self.float32 else "float64")
        return out

    def kernel_source(self) -> str:
        return self.kernels.SOURCE

    @property
    def kernel_path(self) -> str:
        return self.kernels.SOURCE_PATH


def _kept(store, key, shape):
    """``store[key]``, a zeroed array of ``shape``, reused while its shape stays the same (the
    kernels leave their buffers zeroed)."""
    if key not in store or store[key].shape != shape:
        store[key] = np.zeros(shape)
    return store[key]


def _bond_csr(table, n, keep=None):
    """Each bond (where ``keep``) listed under both of its particles: (start, other particle,
    table row)."""
    rows = np.arange(len(table["a"])) if keep is None else np.nonzero(keep)[0]
    a, b = table["a"][rows], table["b"][rows]
    owner = np.concatenate([a, b])
    other = np.concatenate([b, a])
    row = np.concatenate([rows, rows])
    order = np.argsort(owner, kind="stable")
    start = np.zeros(n + 1, np.int64)
    np.add.at(start, owner + 1, 1)
    return np.cumsum(start), other[order].astype(np.int64), row[order].astype(np.int64)
