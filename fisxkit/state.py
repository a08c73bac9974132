"""Per-step state (structure of arrays) and the static model it belongs to.

``State`` holds only what changes during a run: one array per particle field, in a stable
index space (index ``i`` is particle ``id[i]`` for the whole run on ``single-scope``), plus
time and counters. ``Model`` holds what is frozen when the scene loads: the declared dynamics
with their kernel constants, topology tables, node and material names.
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


class State:
    """Particle arrays by field name (``state.position`` is an ``(n, 3)`` float64 array).

    Each array is a view of the first ``n`` rows of a store with room for ``capacity``
    particles: adding particles fills the spare rows and doubles the store only when full, so
    a run whose count changes does not reallocate every step. ``next_id`` is the id the next
    added particle gets (ids are never reused)."""

    def __init__(self, n: int, extra_fields=()):
        self.specs = {f.name: f for f in CORE_FIELDS + tuple(extra_fields)}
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

    def resize(self, n: int):
        """Make the arrays ``n`` long, keeping the first min(n, old n) rows; new rows hold
        stale values until the caller sets them."""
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

    def copy(self) -> "State":
        other = State.__new__(State)
        other.specs = dict(self.specs)
        other._store = {k: v.copy() for k, v in self.arrays.items()}
        other.arrays = dict(other._store)
        other.time, other.step, other.frame, other.next_id = self.time, self.step, self.frame, self.next_id
        return other


@dataclass
class BoundDynamic:
    """A declared dynamic: its descriptor, the scene's parameters and the kernel's constants."""

    spec: object
    params: dict
    module: object  # the imported kernel module
    constants: dict  # name -> float or tuple, as the kernel functions read them


@dataclass
class Model:
    """Static structure of one simulation, frozen at load."""

    config: object
    dynamics: list
    tables: dict = field(default_factory=dict)  # table name -> {column: array}
    node_paths: list = field(default_factory=list)
    material_names: list = field(default_factory=list)
    fields: tuple = ()  # extra per-particle fields the declared plugins need
    material_fields: dict = field(default_factory=dict)  # material -> {settable field: default value}

    def dynamic(self, name):
        for d in self.dynamics:
            if d.spec.name == name:
                return d
        raise KeyError(name)
