"""Per-step state (structure of arrays) and the static model it belongs to.

``State`` holds what changes during a run: one array per particle field, the topology tables
(binders, faces, cylinders) whose index columns name particles by **id**, time and counters.
Rows are this process's particles in some order (on one process: increasing id, stable
between additions and removals); ``rows(ids)`` maps ids to rows and ``local_tables()`` gives
the tables with their index columns as rows, both cached per ``generation``, which every
addition, removal, migration or re-sort bumps (selections and backends key on it).
``Model`` holds what is frozen when the scene loads: the declared dynamics with their kernel
constants, node and material names.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .spec import FieldSpec

CORE_FIELDS = (
    FieldSpec("position", (3,), unit="m"),
    FieldSpec("velocity", (3,), unit="m/s"),
    FieldSpec("force", (3,), unit="N", doc="accumulated every step"),
    FieldSpec("mass", (), 1.0, "kg"),
    FieldSpec("inv_mass", (), 1.0, "1/kg", "0 for fixed particles"),
    FieldSpec("radius", (), 1.0, "m"),
)
INDEX_FIELDS = {"id": np.int64, "fixed": np.bool_, "material": np.int32, "node": np.int32}
PARTICLE_COLUMNS = ("a", "b", "c")  # topology columns that name particles (by id in State.tables)


class State:
    """Particle arrays by field name (``state.position`` is an ``(n, 3)`` float64 array).

    Each array is a view of the first ``n`` rows of a store with room for ``capacity``
    particles: adding particles fills the spare rows and doubles the store only when full, so
    a run whose count changes does not reallocate every step. ``next_id`` is the id the next
    added particle gets (ids are never reused)."""

    def __init__(self, n: int, extra_fields=(), tables=None):
        self.specs = {f.name: f for f in CORE_FIELDS + tuple(extra_fields)}
        self.tables = tables or {}  # table -> {column: array}; PARTICLE_COLUMNS hold ids
        self.generation = 0
        self.replicated = True  # every process holds all of it (one process; or built, restored): a decomposition cuts it
        self._lookup = None  # (generation, sorted ids, their rows)
        self._local = None  # (generation, tables with rows for ids)
        self._store: dict[str, np.ndarray] = {}
        for f in self.specs.values():
            self._store[f.name] = np.full((n,) + tuple(f.shape), f.default, dtype=np.float64)
        for name, dtype in INDEX_FIELDS.items():
            self._store[name] = np.zeros(n, dtype=dtype)
        self.arrays: dict[str, np.ndarray] = dict(self._store)
        self.time = 0.0
        self.step = 0
        self.frame = 0
        self.next_id = n

    @property
    def n(self) -> int:
        return len(self.arrays["id"])

    @property
    def capacity(self) -> int:
        return len(self._store["id"])

    def __getattr__(self, name):
        try:
            return self.__dict__["arrays"][name]
        except KeyError:
            raise AttributeError(name) from None

    def changed(self):
        """The rows changed (added, removed, moved or re-sorted): caches keyed on rows expire."""
        self.generation += 1

    def rows(self, ids) -> np.ndarray:
        """Rows of the particles ``ids`` (-1 for an id this state does not hold)."""
        if self._lookup is None or self._lookup[0] != self.generation:
            ids_now = self.arrays["id"]
            order = np.argsort(ids_now, kind="stable")
            self._lookup = (self.generation, ids_now[order], order)
        _, sorted_ids, order = self._lookup
        ids = np.asarray(ids, dtype=np.int64)
        at = np.minimum(np.searchsorted(sorted_ids, ids), max(len(sorted_ids) - 1, 0))
        found = (sorted_ids[at] == ids) if len(sorted_ids) else np.zeros(ids.shape, bool)
        return np.where(found, order[at] if len(order) else -1, -1)

    def local_tables(self) -> dict:
        """The topology tables with their particle columns as rows of this state (-1 where a
        particle is not held here); the other columns are the tables' own arrays."""
        if self._local is None or self._local[0] != self.generation:
            local = {name: {c: self.rows(v) if c in PARTICLE_COLUMNS else v for c, v in cols.items()}
                     for name, cols in self.tables.items()}
            self._local = (self.generation, local)
        return self._local[1]

    def resize(self, n: int):
        """Make the arrays ``n`` long, keeping the first min(n, old n) rows; new rows hold
        stale values until the caller sets them."""
        self.changed()
        if n > self.capacity:
            room = max(n, 2 * self.capacity, 64)
            for k, a in self._store.items():
                grown = np.zeros((room,) + a.shape[1:], a.dtype)
                grown[:self.n] = a[:self.n]
                self._store[k] = grown
        for k, a in self._store.items():
            self.arrays[k] = a[:n]

    def append(self, values: dict) -> np.ndarray:
        """Add particles: every field from ``values`` (arrays of one length, or scalars), the
        rest from the field defaults; returns their indices. New particles get fresh ids."""
        k = len(values["position"])
        start = self.n
        self.resize(start + k)
        new = slice(start, start + k)
        for name, arr in self.arrays.items():
            default = self.specs[name].default if name in self.specs else 0
            arr[new] = values.get(name, default)
        self.arrays["id"][new] = np.arange(self.next_id, self.next_id + k)
        self.next_id += k
        return np.arange(start, start + k)

    def remove(self, drop) -> np.ndarray:
        """Remove the particles where the boolean mask ``drop`` is true, keeping the order of
        the rest; returns the map old index -> new index (-1 for removed particles)."""
        keep = ~np.asarray(drop, bool)
        m = int(keep.sum())
        for k, a in self._store.items():
            a[:m] = self.arrays[k][keep]
        remap = np.where(keep, np.cumsum(keep) - 1, -1)
        self.resize(m)
        return remap

    def take(self, rows) -> dict:
        """Copies of every field's values at ``rows`` (to send them elsewhere)."""
        return {k: a[rows] for k, a in self.arrays.items()}

    def put(self, values: dict) -> np.ndarray:
        """Append particles with all their fields, ids included (received from another
        process); returns their rows."""
        k = len(values["id"])
        start = self.n
        self.resize(start + k)
        for name, arr in self.arrays.items():
            arr[start:] = values[name]
        return np.arange(start, start + k)

    def extended(self, extra: int) -> dict:
        """Views of every field over the rows and ``extra`` rows after them (ghost copies of
        other processes' particles, kept past the end; anything appended overwrites them)."""
        n = self.n
        if n + extra > self.capacity:
            room = max(n + extra, 2 * self.capacity, 64)
            for k, a in self._store.items():
                grown = np.zeros((room,) + a.shape[1:], a.dtype)
                grown[:n] = a[:n]
                self._store[k] = grown
                self.arrays[k] = grown[:n]
            self.changed()
        return {k: a[:n + extra] for k, a in self._store.items()}

    def copy(self) -> "State":
        other = State.__new__(State)
        other.specs = dict(self.specs)
        other._store = {k: v.copy() for k, v in self.arrays.items()}
        other.arrays = dict(other._store)
        other.tables = {t: {c: v.copy() for c, v in cols.items()} for t, cols in self.tables.items()}
        other.generation, other._lookup, other._local, other.replicated = 0, None, None, True
        other.time, other.step, other.frame, other.next_id = self.time, self.step, self.frame, self.next_id
        return other


@dataclass
class BoundDynamic:
    """A declared dynamic: its descriptor, the scene's parameters and the kernel's constants."""

    spec: object
    params: dict
    module: object  # the imported kernel module
    constants: dict  # name -> float or tuple, as the kernel functions read them


@dataclass(frozen=True)
class Model:
    """Static structure of one simulation, frozen at load: the declared dynamics, the node
    paths (with the nodes controllers fill, such as an emitter's ``/NAME``), the materials."""

    config: object
    dynamics: tuple
    node_paths: tuple = ()
    material_names: tuple = ()
    fields: tuple = ()  # extra per-particle fields the declared plugins need
    material_fields: dict = field(default_factory=dict)  # material -> {settable field: default value}

    def dynamic(self, name):
        for d in self.dynamics:
            if d.spec.name == name:
                return d
        raise KeyError(name)
