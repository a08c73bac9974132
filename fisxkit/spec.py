"""Plugin descriptors: what a plugin says about itself without importing its kernel.

A plugin's entry module returns these from the ``fisxkit_plugins`` hook. They are plain
frozen dataclasses, cheap to build, so ``fisxkit plugins`` imports no kernel. The module
named by ``kernel`` is imported only when a scene declares the plugin (validation runs the
declared generators and topology builders, plain NumPy; numba code compiles only to run).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

REQUIRED = object()  # sentinel default: the scene must give the parameter

PARAM_TYPES = ("float", "int", "bool", "vec3", "choice", "str", "path", "list", "mapping", "signal")


@dataclass(frozen=True)
class Param:
    """One scene parameter: validated from this descriptor, documented by ``fisxkit plugins``.

    ``min``/``max`` bound numbers (inclusive unless ``open_min``); ``choices`` lists the
    accepted strings of a ``choice``.
    """

    name: str
    type: str
    default: Any = REQUIRED
    unit: str = ""
    doc: str = ""
    choices: tuple = ()
    min: float | None = None
    max: float | None = None
    open_min: bool = False

    def __post_init__(self):
        if self.type not in PARAM_TYPES:
            raise ValueError(f"parameter {self.name!r}: unknown type {self.type!r}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass(frozen=True)
class FieldSpec:
    """A per-particle state field a plugin needs allocated (``shape`` ``()`` or ``(3,)``)."""

    name: str
    shape: tuple = ()
    default: float = 0.0
    unit: str = ""
    doc: str = ""
    min: float | None = None  # bounds on the values a material or node may give
    open_min: bool = False


@dataclass(frozen=True)
class Output:
    """An accumulator a dynamic adds to, and what its partner receives.

    ``reaction``: ``"opposite"`` (partner gets the negative: Newton's third law, conserved
    heat flow), ``"equal"`` (partner gets the same: a symmetric density sum), or ``None``
    (no rule: the traversal must visit each pair from both sides).
    """

    name: str
    shape: tuple = (3,)
    reaction: str | None = "opposite"


FORCE = Output("force", (3,), "opposite")


@dataclass(frozen=True)
class Stage:
    """One pass of a pair dynamic: in traversal ``phase``, kernel ``function`` (with range
    function ``reach``) adds to ``outputs``. A dynamic with several stages (attraction: a
    density pass, then a force pass) runs each in its phase's fused traversal."""

    phase: int
    function: str = "pair"
    reach: str = "reach"
    outputs: tuple = (FORCE,)


@dataclass(frozen=True)
class PluginSpec:
    """Common descriptor fields. ``kind`` is one of dynamic, controller, generator, backend."""

    name: str
    kind: str
    doc: str = ""
    params: tuple = ()
    reads: tuple = ()
    writes: tuple = ()
    fields: tuple = ()
    kernel: str = ""  # import path of the module holding the implementation
    dist: str = field(default="", compare=False)  # filled in by the registry

    def param(self, name: str) -> Param:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)


@dataclass(frozen=True)
class DynamicSpec(PluginSpec):
    """A force (or heat, density) law.

    ``form``: ``"pair"`` (neighbour traversal; kernel module defines ``pair`` and ``reach``),
    ``"bond"`` (topology table; kernel defines ``bond``), ``"body"`` (per particle; kernel
    defines ``body``), ``"shadow"`` (faces, cylinders: geometry through which the phase's pair
    dynamics marked ``shadows`` act on particles). ``phase`` orders pair traversals: every pair dynamic of one phase runs
    in one fused loop. ``outputs`` are the accumulators it adds to. ``fields`` are allocated
    only when a scene declares the dynamic; materials and nodes may set their values.
    """

    kind: str = "dynamic"
    form: str = "pair"
    phase: int = 1
    outputs: tuple = (FORCE,)
    stages: tuple = ()  # several pair passes; default one Stage(phase, "pair", "reach", outputs)
    table: str = ""  # topology table a bond dynamic iterates (e.g. "binders")
    component: tuple = ()  # node-level parameters (under the key ``table``) that build the table
    advances: tuple = ()  # fields its kernel's advance() updates after each step (temperature)
    shadows: bool = False  # a pair dynamic that also acts between particles and shadow particles
    between_particles: bool = True  # False: acts only through shadows (a wall law: wall-friction)

    def all_stages(self) -> tuple:
        if self.form != "pair":
            return (Stage(0, self.form, "", self.outputs),)
        return self.stages or (Stage(self.phase, "pair", "reach", self.outputs),)

    def all_outputs(self) -> tuple:
        seen = {}
        for stage in self.all_stages():
            for o in stage.outputs:
                seen.setdefault(o.name, o)
        return tuple(seen.values())


@dataclass(frozen=True)
class ControllerSpec(PluginSpec):
    """Runs at ``at`` points of the step; ``kernel`` is ``module:Class``."""

    kind: str = "controller"
    at: tuple = ("end-of-step",)
    makes_node: str = ""  # a parameter naming the node /NAME the controller adds particles to


@dataclass(frozen=True)
class SceneInfo:
    """What a controller's ``check(params, scene)`` may look at: names declared in the scene."""

    materials: dict  # name -> validated parameters (radius, mass, density, fields)
    nodes: list  # node paths, e.g. "/tank/lid"
    dynamics: list
    fields: frozenset  # particle fields the declared dynamics bring, with the core ones
    filled: tuple = ()  # the node paths in ``nodes`` that controllers fill (an emitter's /NAME)


@dataclass(frozen=True)
class GeneratorSpec(PluginSpec):
    """Builds a scene node's particles (and topology); ``kernel`` is ``module:function``.
    ``count`` (``module:function``, optional) bounds from above the particles a node will make,
    from ``(params, material)`` alone, so a scene too large for memory is refused before the
    generator allocates anything; without it the node is counted once it is built."""

    kind: str = "generator"
    count: str = ""
    makes_particles: bool = True
    fixed: bool = False  # whether its particles are fixed unless the node says otherwise


@dataclass(frozen=True)
class BackendSpec(PluginSpec):
    """Where and in what order kernels run; ``kernel`` is ``module:Class``.
    ``bytes_per_particle``: what the backend allocates per particle beyond the state fields
    (sorted copies, reduction buffers, cell lists), for the memory estimate."""

    kind: str = "backend"
    bytes_per_particle: int = 0
