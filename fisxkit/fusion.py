"""Kernel fusion: one generated neighbour traversal per phase for a scene's composition.

A pair dynamic's kernel module defines plain functions (testable in Python, jitted here):

* ``pair(...)`` returns its contribution to particle A, one value per output (a 3-tuple for a
  vector output), for the pair (A = i, B = j); ``reach(...)`` returns the distance beyond which
  the pair does not interact.
* ``bond(...)`` does the same for a row of a topology table; ``body(...)`` for one particle.

Arguments are matched **by name**: geometry (``d``, ``ux uy uz`` the unit vector from j to i,
``dx dy dz``, ``vn = (v_i - v_j)·u``, ``dvx dvy dvz``), particle fields with ``_i``/``_j``
(``radius_i``) or bare for ``body``, table columns for ``bond``, and the kernel's constants
(``constants(params)``, or the parameters themselves). An unknown name fails at load time.

The generated module runs from its source in memory; a file of the same content, named by the
hash of that source and of every plugin kernel module it uses (so editing a plugin invalidates
it), is kept in the kernel cache (``fisxkit/cache.py``: folders only the user can write) so that
``cache=True`` works: a second run of the scene loads machine code from numba's cache.

Traversal: when every output of a phase has a reaction rule (Newton's third law: ``opposite``;
a symmetric sum: ``equal``), each pair is visited once (a half list, or a half stencil in a
tile) and the partner's share is written in a race-free order (fisxkit/pairgen.py).
Otherwise each particle visits all its neighbours and writes only its own accumulator.
"""
from __future__ import annotations

import hashlib
import inspect
import itertools
import re
import sys
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

from .backends import chunk_sums, scratch
from .cache import import_source, kernel_folder, write_verified
from .emit import (DV, GEOMETRY, Writer, components, emit_call, emit_pair_geometry, emit_terms, geometry_needed,
                   side_vars, unpack_params)
from .errors import PluginError
from .pairgen import pair_sources
from .scene.params import did_you_mean



@dataclass
class Term:
    """One stage of one dynamic inside a generated loop. ``index`` is the dynamic's position
    in the model (its constants arrive as ``P<index>``); ``key`` names its functions."""

    index: int
    key: str
    bound: object  # BoundDynamic
    stage: object  # spec.Stage
    args: list  # argument names of the kernel function
    reach_args: list = field(default_factory=list)

    @property
    def outputs(self):
        return self.stage.outputs


@dataclass
class Plan:
    """What the scene's dynamics need: pair phases, bond loops, one body loop."""

    phases: dict  # phase number -> [Term]
    shadows: dict  # phase number -> {"faces" | "cylinders" | "cylinder_pairs": dynamic index}
    bonds: list  # [Term]
    bodies: list  # [Term]
    advances: list  # [Term]: per-particle updates after the step (temperature)
    fields: dict  # field name -> shape: every state field, and geom_node when shadows are declared
    params: dict  # term index -> [(constant name, width)]
    dynamics: list = field(default_factory=list)  # the model's BoundDynamics

    def shadow_params(self, index) -> dict:
        return self.dynamics[index].params

    def outputs(self, terms):
        """Output descriptors of ``terms`` in first-seen order, merged by name."""
        seen = {}
        for t in terms:
            for o in t.outputs:
                if seen.setdefault(o.name, o) != o:
                    raise PluginError(f"{who(t.bound.spec)} declares output {o.name!r} as {o}, but another "
                                      f"dynamic of its loop declares it as {seen[o.name]}")
        return list(seen.values())

    def half(self, phase) -> bool:
        return all(o.reaction in ("opposite", "equal") for o in self.outputs(self.phases[phase]))


def who(spec) -> str:
    """How a plugin error names the plugin: ``plugin 'NAME' of distribution 'DIST'``."""
    return f"plugin {spec.name!r} of distribution {spec.dist!r}"


def _flatten_constants(spec, constants):
    """(name, width) per constant: width 0 for a number, 3 for a vector."""
    if not isinstance(constants, dict):
        raise PluginError(f"{who(spec)}: constants(params) in {spec.kernel} returned {type(constants).__name__}, "
                          f"not a dict of numbers")
    layout = []
    for name, value in constants.items():
        values = value if isinstance(value, (tuple, list)) else [value]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
            raise PluginError(f"{who(spec)}: constant {name!r} = {value!r} is not a number; its "
                              f"kernel module {spec.kernel} must define constants(params) that turns parameters "
                              f"into numbers")
        layout.append((name, len(value) if isinstance(value, (tuple, list)) else 0))
    return layout


def param_array(constants) -> np.ndarray:
    vals = []
    for value in constants.values():
        vals.extend(value if isinstance(value, (tuple, list)) else [value])
    return np.asarray(vals, dtype=np.float64) if vals else np.zeros(1)


BOTH_SIDES = ("_i", "_j")


def vocabulary(role, constants, fields, columns=()) -> list:
    """The argument names a kernel function may take: the rules of matching by name. ``role``
    is ``pair`` (a pair stage's function), ``reach``, ``bond``, ``body`` or ``advance``;
    ``fields`` maps the particle fields the kernels can read to their shapes. Returns
    ``(what, names, suffixes)`` groups: each name is taken with one of its suffixes."""
    if role == "reach":
        groups = [("scalar particle fields (as NAME_i or NAME_j)", sorted(f for f, s in fields.items() if s == ()),
                   BOTH_SIDES)]
    elif role in ("pair", "bond"):
        groups = [("geometry", list(GEOMETRY), ("",)),
                  ("particle fields (as NAME_i or NAME_j)", sorted(fields), BOTH_SIDES)]
        if role == "bond":
            groups.append(("table columns", sorted(columns), ("",)))
    else:
        groups = ([("the step", ["dt"], ("",))] if role == "advance" else []) + \
            [("particle fields", sorted(fields), ("",))]
    return groups + [("constants of the plugin", list(constants), ("",))]


def check_args(spec, function, args, groups):
    """Every name in ``args`` (those of ``function``) is one of ``groups``; else a plugin error
    that lists what the function may take and the closest name."""
    allowed = [n + s for _, names, suffixes in groups for n in names for s in suffixes]
    for a in args:
        if a not in allowed:
            offer = "; ".join(f"{what}: {', '.join(names)}" for what, names, _ in groups if names)
            raise PluginError(f"{who(spec)}: {function}() in {spec.kernel} takes {a!r}, which matches no name "
                              f"fisxkit passes; it may take {offer}" + did_you_mean(a, allowed))


def kernel_args(spec, module, name, because=""):
    """The argument names of function ``name`` of a plugin's kernel module (which must define it)."""
    fn = getattr(module, name, None)
    if not callable(fn):
        defined = [k for k, v in vars(module).items() if callable(v) and not k.startswith("_")]
        raise PluginError(f"{who(spec)}: kernel module {spec.kernel} defines no {name}() function{because}"
                          + did_you_mean(name, defined))
    return list(inspect.signature(fn).parameters)


def plan(model, state) -> Plan:
    """The scene's loops, with every plugin's contract checked (each function present, each
    argument a name fisxkit passes, each constant a number, each output declared alike by the
    dynamics of one loop); nothing is compiled."""
    fields = {name: arr.shape[1:] for name, arr in state.arrays.items()}
    shadowed = any(d.spec.form == "shadow" for d in model.dynamics)
    pair_fields = dict(fields, geom_node=()) if shadowed else fields  # backend-provided with shadows
    phases, bonds, bodies, advances, params, shadows = {}, [], [], [], {}, {}
    for index, bound in enumerate(model.dynamics):
        spec, module = bound.spec, bound.module
        params[index] = _flatten_constants(spec, bound.constants)
        if spec.form == "shadow":
            kind = "cylinder_pairs" if spec.name == "cylinder-cylinder" else spec.table
            shadows.setdefault(spec.phase, {})[kind] = index
            continue
        if spec.form == "pair" and not spec.between_particles and not spec.shadows:
            raise PluginError(f"{who(spec)}: between_particles=False needs shadows=True (it would act nowhere)")
        columns = state.tables.get(spec.table, {}) if spec.form == "bond" else {}
        for number, stage in enumerate(spec.all_stages()):
            args = kernel_args(spec, module, stage.function)
            check_args(spec, stage.function, args,
                       vocabulary(spec.form, bound.constants, pair_fields if spec.form == "pair" else fields, columns))
            term = Term(index, f"{index}_{number}", bound, stage, args)
            if spec.form == "pair":
                term.reach_args = kernel_args(spec, module, stage.reach)
                check_args(spec, stage.reach, term.reach_args, vocabulary("reach", bound.constants, fields))
                phases.setdefault(stage.phase, []).append(term)
            elif spec.form == "bond":
                bonds.append(term)
            else:
                bodies.append(term)
        if spec.advances:
            args = kernel_args(spec, module, "advance", f", which it needs to advance {', '.join(spec.advances)}")
            check_args(spec, "advance", args, vocabulary("advance", bound.constants, fields))
            advances.append(Term(index, f"{index}_a", bound, None, args))
    for phase, kinds in shadows.items():
        names = ", ".join(model.dynamics[i].spec.name for i in kinds.values())
        acting = [t for t in phases.get(phase, []) if t.bound.spec.shadows]
        if not acting:
            raise PluginError(f"{names}: no dynamic of phase {phase} acts through shadow particles; declare "
                              f"one that does (repulsion, viscosity, thermal, pair-damping, wall-friction)")
        if not all(o.reaction in ("opposite", "equal") for t in phases[phase] for o in t.outputs):
            raise PluginError(f"{names}: every dynamic of phase {phase} must have a reaction rule to feed "
                              f"shadow contacts back to the vertices")
    planned = Plan(dict(sorted(phases.items())), shadows, bonds, bodies, advances, pair_fields, params,
                   list(model.dynamics))
    for terms in [*planned.phases.values(), bodies]:
        planned.outputs(terms)  # the dynamics of one loop declare each output alike
    return planned


def _bond_source(w, plan, t, tables):
    spec = t.bound.spec
    outputs = plan.outputs([t])
    cols = [a for a in t.args if a in tables.get(spec.table, {})]
    reads = [a[:-2] for a in t.args if a[-2:] in ("_i", "_j") and a[:-2] in plan.fields]
    reads = list(dict.fromkeys(reads))
    need = geometry_needed([t])
    fields = ["position", "id"] + (["velocity"] if need & DV or "velocity" in reads else []) + \
        [f for f in reads if f not in ("position", "id", "velocity")]
    sig = ["n", "bond_start", "bond_other", "bond_row"] + fields + [f"t_{c}" for c in cols] + [f"P{t.index}"] + [o.name for o in outputs]
    w(0, f"ARGS_bond{t.key} = {tuple(sig)!r}")
    w(0)
    w(0, "@njit(parallel=True, cache=True, fastmath=True, error_model='numpy')")
    w(0, f"def bond{t.key}({', '.join(sig)}):")
    unpack_params(w, 1, plan, [t])
    w(1, "for i in prange(n):")
    w(2, "xi = position[i, 0]")
    w(2, "yi = position[i, 1]")
    w(2, "zi = position[i, 2]")
    if "velocity" in fields:
        w(2, "vix = velocity[i, 0]")
        w(2, "viy = velocity[i, 1]")
        w(2, "viz = velocity[i, 2]")
    i_lines, i_vars = side_vars(plan, reads, "i", "_i", arr="")
    j_lines, j_vars = side_vars(plan, reads, "j", "_j", arr="")
    for line in i_lines:
        w(2, line)
    for o in outputs:
        for comp in components(o.shape):
            w(2, f"a_{o.name}{comp} = 0.0")
    w(2, "for e in range(bond_start[i], bond_start[i + 1]):")
    w(3, "j = bond_other[e]")
    w(3, "row = bond_row[e]")
    w(3, "dx = xi - position[j, 0]")
    w(3, "dy = yi - position[j, 1]")
    w(3, "dz = zi - position[j, 2]")
    w(3, "d2 = dx * dx + dy * dy + dz * dz")
    emit_pair_geometry(w, 3, need, "j", "id[i] < id[j]", vel="velocity")
    for c in cols:
        w(3, f"{c} = t_{c}[row]")
    for line in j_lines:
        w(3, line)
    side = {**i_vars, **j_vars, **{c: c for c in cols}}
    emit_terms(w, 3, [t], outputs, side, guard=False)
    for o in outputs:
        for comp in components(o.shape):
            w(3, f"a_{o.name}{comp} += p_{o.name}{comp}")
    for o in outputs:
        for comp in components(o.shape):
            w(2, f"{o.name}[i{', ' + comp[1:] if comp else ''}] += a_{o.name}{comp}")
    w(0)
    w(0)


def _body_source(w, plan, terms):
    outputs = plan.outputs(terms)
    reads = list(dict.fromkeys(a for t in terms for a in t.args if a in plan.fields))
    sig = ["n"] + [f"f_{f}" for f in reads] + list(dict.fromkeys(f"P{t.index}" for t in terms)) + \
        [o.name for o in outputs]
    w(0, f"ARGS_bodies = {tuple(sig)!r}")
    w(0)
    w(0, "@njit(parallel=True, cache=True, fastmath=True, error_model='numpy')")
    w(0, f"def bodies({', '.join(sig)}):")
    unpack_params(w, 1, plan, terms)
    w(1, "for i in prange(n):")
    side = {}
    for f in reads:
        shape = plan.fields[f]
        if shape == ():
            w(2, f"{f} = f_{f}[i]")
        else:
            w(2, f"{f} = ({', '.join(f'f_{f}[i, {k}]' for k in range(shape[0]))})")
        side[f] = f
    for o in outputs:
        for comp in components(o.shape):
            w(2, f"p_{o.name}{comp} = 0.0")
    for t in terms:
        emit_call(w, 2, t, ", ".join(a if a in side else f"c{t.index}_{a}" for a in t.args))
    for o in outputs:
        for comp in components(o.shape):
            w(2, f"{o.name}[i{', ' + comp[1:] if comp else ''}] += p_{o.name}{comp}")
    w(0)
    w(0)


def _advance_source(w, plan, t):
    """Per particle: the dynamic's advance() returns the new values of the fields it advances."""
    reads = [a for a in t.args if a in plan.fields]
    targets = list(t.bound.spec.advances)
    sig = ["n", "dt"] + [f"f_{f}" for f in dict.fromkeys(reads + targets)] + [f"P{t.index}"]
    w(0, f"ARGS_advance{t.key} = {tuple(sig)!r}")
    w(0)
    w(0, "@njit(parallel=True, cache=True, fastmath=True, error_model='numpy')")
    w(0, f"def advance{t.key}({', '.join(sig)}):")
    unpack_params(w, 1, plan, [t])
    w(1, "for i in prange(n):")
    args = ", ".join("dt" if a == "dt" else f"f_{a}[i]" if a in plan.fields else f"c{t.index}_{a}" for a in t.args)
    w(2, f"{', '.join(f'r_{f}' for f in targets)} = _adv{t.key}({args})")
    for f in targets:
        w(2, f"f_{f}[i] = r_{f}")
    w(0)
    w(0)


def generate(plan: Plan, tables) -> str:
    """The source of the scene's fused kernel module."""
    w = Writer()
    w(0, '"""Generated by fisxkit for one scene composition. Do not edit: regenerated on change."""')
    w(0, "import numpy as np")
    w(0, "from numba import carray, njit, prange")
    w(0, "from fisxkit.backends.scratch import BLOCK as _BLOCK, stack_block as _stack_block, stack_rows as _stack_rows")
    w(0, "from fisxkit.backends.chunk_sums import add_chunks as _add_chunks, add_vertex_chunks as _add_vertex_chunks, "
         "scatter_sorted as _scatter_sorted, set_sorted as _set_sorted")
    w(0)
    w(0)
    w(0, "def _jit(fn):")
    w(1, "return fn if hasattr(fn, 'py_func') else njit(fastmath=True, error_model='numpy')(fn)  # plain plugin functions are jitted here")
    w(0)
    w(0)
    terms = [t for ts in plan.phases.values() for t in ts] + plan.bonds + plan.bodies
    if plan.shadows:
        kernel = next(plan.dynamics[i].spec.kernel for kinds in plan.shadows.values() for i in kinds.values())
        for fn, alias in (("closest_on_triangle", "_tri"), ("closest_on_segment", "_seg"),
                          ("closest_between_segments", "_segseg"), ("face_counts", "_face_counts"),
                          ("face_counts_known", "_face_counts_known"), ("feature", "_feature"),
                          ("feature_key", "_feature_key"), ("listed_face_counts", "_listed_face_counts"),
                          ("segment_counts", "_seg_counts"), ("normal", "_normal")):
            w(0, f"from {kernel} import {fn} as _py{alias}")
            w(0, f"{alias} = _jit(_py{alias})")
    for t in plan.advances:
        w(0, f"from {t.bound.spec.kernel} import advance as _py_adv{t.key}")
        w(0, f"_adv{t.key} = _jit(_py_adv{t.key})")
    for t in sorted(terms, key=lambda t: t.key):
        module = t.bound.spec.kernel
        w(0, f"from {module} import {t.stage.function} as _py_f{t.key}")
        w(0, f"_f{t.key} = _jit(_py_f{t.key})")
        if t.bound.spec.form == "pair":
            w(0, f"from {module} import {t.stage.reach} as _py_reach{t.key}")
            w(0, f"_reach{t.key} = _jit(_py_reach{t.key})")
    w(0)
    pair_sources(w, plan)
    for t in plan.bonds:
        _bond_source(w, plan, t, tables)
    if plan.bodies:
        _body_source(w, plan, plan.bodies)
    for t in plan.advances:
        _advance_source(w, plan, t)
    return w.text()


def compile_failure(exc, module, kernel, terms) -> PluginError:
    """The error for numba's failure (``exc``) to compile ``kernel`` of a generated ``module``
    whose loops call ``terms``: the plugin function at fault, found from the generated lines
    numba names, and numba's explanation (what follows its "Failed in ... pipeline" lines)."""
    text = str(exc).strip()
    reason = "\n".join(itertools.dropwhile(lambda line: line.startswith("Failed in "), text.splitlines()))
    said = "; numba says:\n" + textwrap.indent(reason.strip() or type(exc).__name__, "    ")
    calls = {f"_f{t.key}": (t, t.stage.function) for t in terms if t.stage is not None}
    calls |= {f"_reach{t.key}": (t, t.stage.reach) for t in terms if t.stage is not None}
    calls |= {f"_adv{t.key}": (t, "advance") for t in terms if t.stage is None}
    source = module.SOURCE.splitlines()
    for match in re.finditer(rf'{re.escape(Path(module.SOURCE_PATH).name)}(?:", line | \()(\d+)', text):
        number = int(match.group(1))
        called = re.search(r"\b(_(?:f|reach|adv)\d+_\w+?)\(", source[number - 1]) if number <= len(source) else None
        if called and called.group(1) in calls:
            t, function = calls[called.group(1)]
            return PluginError(f"{who(t.bound.spec)}: {function}() in {t.bound.spec.kernel} does not compile in "
                               f"the fused kernel {kernel} (line {number} of {module.SOURCE_PATH}; `fisxkit kernel "
                               f"SCENE` prints it)" + said)
    names = ", ".join(sorted({who(t.bound.spec) for t in terms}))
    return PluginError(f"the fused kernel {kernel} of {module.SOURCE_PATH} failed to compile ({names})" + said)


def _source_hash(source: str, plan: Plan) -> str:
    h = hashlib.sha256(source.encode())
    h.update(numba.__version__.encode())
    modules = {t.bound.spec.kernel for ts in plan.phases.values() for t in ts} | \
        {t.bound.spec.kernel for t in plan.bonds + plan.bodies + plan.advances} | \
        {plan.dynamics[i].spec.kernel for kinds in plan.shadows.values() for i in kinds.values()}
    for name in sorted(modules) + [chunk_sums.__name__, scratch.__name__]:  # numba keys a caller's machine code on its own file only
        h.update(Path(inspect.getfile(sys.modules[name])).read_bytes())
    return h.hexdigest()[:20]


def compile_module(plan: Plan, tables):
    """The scene's kernel module, run from the generated source in memory; its file in the
    kernel cache (checked, rewritten if it differs) is what numba keys its machine code on."""
    source = generate(plan, tables)
    digest = _source_hash(source, plan)
    path = kernel_folder() / f"fused_{digest}.py"
    write_verified(path, source)
    module = import_source(f"fisxkit_fused_{digest}", source, path)
    module.SOURCE, module.SOURCE_PATH = source, str(path)
    return module
