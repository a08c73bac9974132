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
    """Particle arrays by field name (``state.position`` is an ``(n, 3)`` float64 array)."""

    def __init__(self, n: int, extra_fields=()):
        self.specs = {f.name: f for f in CORE_FIELDS + tuple(extra_fields)}
        self.arrays: dict[str, np.ndarray] = {}
        for f in self.specs.values():
            self.arrays[f.name] = np.full((n,) + tuple(f.shape), f.default, dtype=np.float64)
        for name, dtype in INDEX_FIELDS.items():
            self.arrays[name] = np.zeros(n, dtype=dtype)
        self.time = 0.0
        self.step = 0
        self.frame = 0

    @property
    def n(self) -> int:
        return len(self.arrays["id"])

    def __getattr__(self, name):
        try:
            return self.__dict__["arrays"][name]
        except KeyError:
            raise AttributeError(name) from None

    def copy(self) -> "State":
        other = State.__new__(State)
        other.specs = dict(self.specs)
        other.arrays = {k: v.copy() for k, v in self.arrays.items()}
        other.time, other.step, other.frame = self.time, self.step, self.frame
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

    def dynamic(self, name):
        for d in self.dynamics:
            if d.spec.name == name:
                return d
        raise KeyError(name)
