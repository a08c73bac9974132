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
a symmetric sum: ``equal``), each pair is visited once (half stencil) and the partner's share
goes to a per-chunk buffer, reduced after the loop: race-free and deterministic. Otherwise each
particle visits all its neighbours and writes only its own accumulator.
"""
from __future__ import annotations

import hashlib
import inspect
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np

from .cache import import_source, kernel_folder, write_verified
from .errors import PluginError

GEOMETRY = ("d", "ux", "uy", "uz", "dx", "dy", "dz", "vn", "dvx", "dvy", "dvz")
DV = {"vn", "dvx", "dvy", "dvz"}  # geometry that needs the velocities
HALF_STENCIL = [(0, 0, 0), (1, 0, 0), (-1, 1, 0), (0, 1, 0), (1, 1, 0)] + [
    (x, y, 1) for y in (-1, 0, 1) for x in (-1, 0, 1)]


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
    fields: dict  # field name -> shape, for every state field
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
                    raise PluginError(f"dynamic {t.bound.spec.name!r} declares output {o.name!r} as {o}, but "
                                      f"another dynamic of the phase declares it as {seen[o.name]}")
        return list(seen.values())

    def half(self, phase) -> bool:
        return all(o.reaction in ("opposite", "equal") for o in self.outputs(self.phases[phase]))


def _flatten_constants(spec, constants):
    """(name, width) per constant: width 0 for a number, 3 for a vector."""
    layout = []
    for name, value in constants.items():
        values = value if isinstance(value, (tuple, list)) else [value]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) or v is None for v in values) or None in values:
            raise PluginError(f"dynamic {spec.name!r}: constant {name!r} = {value!r} is not a number; its "
                              f"kernel module must define constants(params) that turns parameters into numbers")
        layout.append((name, len(value) if isinstance(value, (tuple, list)) else 0))
    return layout


def param_array(constants) -> np.ndarray:
    vals = []
    for value in constants.values():
        vals.extend(value if isinstance(value, (tuple, list)) else [value])
    return np.asarray(vals, dtype=np.float64) if vals else np.zeros(1)


def plan(model, state) -> Plan:
    fields = {name: arr.shape[1:] for name, arr in state.arrays.items()}
    fields["geom_node"] = ()  # backend-provided: node of the geometry a particle is a vertex of
    phases, bonds, bodies, advances, params, shadows = {}, [], [], [], {}, {}
    for index, bound in enumerate(model.dynamics):
        spec, module = bound.spec, bound.module
        known = set(bound.constants)
        table = state.tables.get(spec.table, {}) if spec.form == "bond" else {}
        params[index] = _flatten_constants(spec, bound.constants)
        if spec.form == "shadow":
            kind = "cylinder_pairs" if spec.name == "cylinder-cylinder" else spec.table
            shadows.setdefault(spec.phase, {})[kind] = index
            continue
        for number, stage in enumerate(spec.all_stages()):
            fn = getattr(module, stage.function, None)
            if fn is None:
                raise PluginError(f"dynamic {spec.name!r}: kernel module {spec.kernel} defines no "
                                  f"{stage.function}() function")
            args = list(inspect.signature(fn).parameters)
            for a in args:
                if spec.form == "body":
                    ok = a in known or a in fields
                else:
                    ok = (a in known or a in GEOMETRY or a in table
                          or (a[-2:] in ("_i", "_j") and a[:-2] in fields))
                if not ok:
                    raise PluginError(f"dynamic {spec.name!r}: {stage.function}() needs {a!r}, which is no "
                                      f"geometry quantity, particle field, table column or constant of the plugin")
            term = Term(index, f"{index}_{number}", bound, stage, args)
            if spec.form == "pair":
                reach = getattr(module, stage.reach, None)
                if reach is None:
                    raise PluginError(f"dynamic {spec.name!r}: kernel module {spec.kernel} defines no "
                                      f"{stage.reach}() function")
                term.reach_args = list(inspect.signature(reach).parameters)
                for a in term.reach_args:
                    if a not in known and not (a[-2:] in ("_i", "_j") and plan_scalar(fields, a[:-2])):
                        raise PluginError(f"dynamic {spec.name!r}: {stage.reach}() needs {a!r}; a range may "
                                          f"depend only on constants and scalar particle fields (radius_i)")
                phases.setdefault(stage.phase, []).append(term)
            elif spec.form == "bond":
                bonds.append(term)
            else:
                bodies.append(term)
        if spec.advances:
            fn = getattr(module, "advance", None)
            if fn is None:
                raise PluginError(f"dynamic {spec.name!r} advances {', '.join(spec.advances)} but its kernel "
                                  f"module {spec.kernel} defines no advance() function")
            args = list(inspect.signature(fn).parameters)
            for a in args:
                if a != "dt" and a not in known and a not in fields:
                    raise PluginError(f"dynamic {spec.name!r}: advance() needs {a!r}, which is no particle "
                                      f"field or constant of the plugin")
            advances.append(Term(index, f"{index}_a", bound, None, args))
    for phase, kinds in shadows.items():
        names = ", ".join(model.dynamics[i].spec.name for i in kinds.values())
        acting = [t for t in phases.get(phase, []) if t.bound.spec.shadows]
        if not acting:
            raise PluginError(f"{names}: no dynamic of phase {phase} acts through shadow particles; declare "
                              f"one that does (repulsion, viscosity, thermal, pair-damping)")
        if not all(o.reaction in ("opposite", "equal") for t in phases[phase] for o in t.outputs):
            raise PluginError(f"{names}: every dynamic of phase {phase} must have a reaction rule to feed "
                              f"shadow contacts back to the vertices")
    return Plan(dict(sorted(phases.items())), shadows, bonds, bodies, advances, fields, params, list(model.dynamics))


def plan_scalar(fields, name) -> bool:
    return name in fields and fields[name] == ()


class _Writer:
    def __init__(self):
        self.lines = []

    def __call__(self, depth, text=""):
        self.lines.append("    " * depth + text if text else "")

    def text(self):
        return "\n".join(self.lines) + "\n"


def _unpack_params(w, depth, plan, terms):
    for t in {t.index: t for t in terms}.values():
        pos = 0
        for name, width in plan.params[t.index]:
            if width:
                w(depth, f"c{t.index}_{name} = ({', '.join(f'P{t.index}[{pos + k}]' for k in range(width))})")
            else:
                w(depth, f"c{t.index}_{name} = P{t.index}[{pos}]")
            pos += width or 1


def _components(shape):
    return [""] if shape == () else [f"_{k}" for k in range(shape[0])]


def _field_reads(plan, terms):
    """Fields read with _i/_j suffix by the terms of a pair phase (besides position)."""
    names = []
    for t in terms:
        for a in t.args + t.reach_args:
            if a[-2:] in ("_i", "_j") and a[:-2] in plan.fields and a[:-2] not in names:
                names.append(a[:-2])
    return names


def _geometry_needed(terms):
    return {a for t in terms for a in t.args if a in GEOMETRY}


def _arg_expr(t, a, side_vars):
    if a in GEOMETRY:
        return a
    if a in side_vars:
        return side_vars[a]
    return f"c{t.index}_{a}"


def _emit_separation(w, depth, x, y, z, cutoff):
    """dx, dy, dz and d2 from particle i to the point (x, y, z); skip it at or beyond the cutoff."""
    w(depth, f"dx = xi - {x}")
    w(depth, f"dy = yi - {y}")
    w(depth, f"dz = zi - {z}")
    w(depth, "d2 = dx * dx + dy * dy + dz * dz")
    w(depth, f"if d2 >= {cutoff}:")
    w(depth + 1, "continue")


def _emit_unit_vector(w, depth, below, fallback):
    """d and u from dx, dy, dz; ``fallback`` (an expression of three values) when d <= below."""
    w(depth, "d = np.sqrt(d2)")
    w(depth, f"if d > {below}:")
    w(depth + 1, "inv_d = 1.0 / d")
    w(depth + 1, "ux = dx * inv_d")
    w(depth + 1, "uy = dy * inv_d")
    w(depth + 1, "uz = dz * inv_d")
    w(depth, "else:")
    w(depth + 1, f"ux, uy, uz = {fallback}")


def _emit_pair_geometry(w, depth, need, jidx, fallback_cmp, vel="s_velocity"):
    # coincident particles: a direction fixed by their ids, opposite for the two
    _emit_unit_vector(w, depth, "0.0", f"(1.0 if {fallback_cmp} else -1.0), 0.0, 0.0")
    if need & DV:
        w(depth, f"dvx = vix - {vel}[{jidx}, 0]")
        w(depth, f"dvy = viy - {vel}[{jidx}, 1]")
        w(depth, f"dvz = viz - {vel}[{jidx}, 2]")
        w(depth, "vn = dvx * ux + dvy * uy + dvz * uz")


def _emit_terms(w, depth, terms, outputs, side_vars, guard):
    """Call every term; sum contributions per output into p_<out><comp>."""
    for o in outputs:
        for comp in _components(o.shape):
            w(depth, f"p_{o.name}{comp} = 0.0")
    for t in terms:
        inner = depth
        if guard:
            rargs = ", ".join(_arg_expr(t, a, side_vars) for a in t.reach_args)
            w(depth, f"if d < _reach{t.key}({rargs}):")
            inner = depth + 1
        _emit_call(w, inner, t, ", ".join(_arg_expr(t, a, side_vars) for a in t.args))


def _emit_call(w, depth, t, args):
    """``result = kernel(args)``, unpacked per output (one value or 3-tuple each; a tuple of
    them for several outputs), then added to the pair sums ``p_<output>``."""
    targets = []
    for o in t.outputs:
        comps = [f"r{t.key}_{o.name}{c}" for c in _components(o.shape)]
        targets.append(comps[0] if o.shape == () else "(" + ", ".join(comps) + ")")
    lhs = targets[0] if len(targets) == 1 else "(" + ", ".join(targets) + ")"
    if len(targets) == 1 and t.outputs[0].shape != ():
        lhs = lhs[1:-1]
    w(depth, f"{lhs} = _f{t.key}({args})")
    for o in t.outputs:
        for c in _components(o.shape):
            w(depth, f"p_{o.name}{c} += r{t.key}_{o.name}{c}")


def _side_vars(plan, names, idx, suffix, arr="s_"):
    """Local variable assignments for particle fields of one side of a pair."""
    lines, mapping = [], {}
    for f in names:
        shape = plan.fields[f]
        var = f"{f}{suffix}"
        if shape == ():
            lines.append(f"{var} = {arr}{f}[{idx}]")
        else:
            lines.append(f"{var} = ({', '.join(f'{arr}{f}[{idx}, {k}]' for k in range(shape[0]))})")
        mapping[var] = var
    return lines, mapping


def _phase_source(w, plan, phase):
    terms = plan.phases[phase]
    outputs = plan.outputs(terms)
    half = plan.half(phase)
    reads = _field_reads(plan, terms)
    need = _geometry_needed(terms)
    gathered = ["position", "id"] + (["velocity"] if need & DV or "velocity" in reads else []) + \
        [f for f in reads if f not in ("position", "id", "velocity")]
    sorted_args = [f"s_{f}" for f in gathered]
    state_args = list(gathered)
    out_args = [o.name for o in outputs]
    buf_args = [f"buf_{o.name}" for o in outputs] if half else []
    kinds = plan.shadows.get(phase, {})
    sterms = [t for t in terms if t.bound.spec.shadows]
    geometry = bool(plan.shadows)  # vertex particles meet other nodes' particles only through shadows
    if geometry:
        for f in ("node", "geom_node"):
            if f not in gathered:
                gathered.append(f)
                sorted_args.append(f"s_{f}")
                state_args.append(f)
    p_args = list(dict.fromkeys([f"P{t.index}" for t in terms] + [f"P{i}" for i in kinds.values()]))
    shadow_args = ["rank", "sh2"] if kinds else []  # sh2: squared reach of the shadow dynamics
    if "faces" in kinds:
        shadow_args += ["tri", "tri_node", "fc_start", "fc_items", "fc_lo", "fc_hi", "fv_start", "fv_items"]
    if "cylinders" in kinds or "cylinder_pairs" in kinds:
        shadow_args += ["seg", "seg_node", "sc_start", "sc_items", "sc_ranges", "sc_lo", "sc_hi", "sv_start", "sv_items"]
    sig = (["n", "nchunks", "order", "scell", "cell_start", "nx", "ny", "nz", "rc2"] + sorted_args + p_args +
           shadow_args + buf_args + out_args)
    w(0, f"ARGS_phase{phase} = {tuple(sig)!r}")
    w(0, f"GATHER_phase{phase} = {tuple(state_args)!r}")
    w(0, f"HALF_phase{phase} = {half!r}")
    w(0)
    w(0, "@njit(parallel=True, cache=True, fastmath=True)")
    w(0, f"def gather_phase{phase}(order, {', '.join(state_args)}, {', '.join(sorted_args)}):")
    w(1, "for s in prange(order.shape[0]):")
    w(2, "o = order[s]")
    for f in gathered:
        shape = plan.fields[f]
        if shape == ():
            w(2, f"s_{f}[s] = {f}[o]")
        else:
            for k in range(shape[0]):
                w(2, f"s_{f}[s, {k}] = {f}[o, {k}]")
    w(0)
    w(0)
    w(0, "@njit(parallel=True, cache=True, fastmath=True)")
    w(0, f"def phase{phase}({', '.join(sig)}):")
    w(1, "nxy = nx * ny")
    i_lines, i_vars = _side_vars(plan, reads, "i", "_i")
    j_lines, j_vars = _side_vars(plan, reads, "j", "_j")
    side = {**i_vars, **j_vars}
    _unpack_params(w, 1, plan, terms)
    for kind, index in kinds.items():
        w(1, f"self_{kind} = P{index}[0] > 0.0")
    if half:
        w(1, "for k in prange(nchunks):")
        w(2, "lo = k * n // nchunks")
        w(2, "hi = (k + 1) * n // nchunks")
        w(2, "for i in range(lo, hi):")
        stencil, d = "_HALF", 2
    else:
        w(1, "for i in prange(n):")
        stencil, d = "_FULL", 1
    d += 1
    w(d, "xi = s_position[i, 0]")
    w(d, "yi = s_position[i, 1]")
    w(d, "zi = s_position[i, 2]")
    w(d, "id_i_ = s_id[i]")
    if geometry:
        w(d, "node_i_ = s_node[i]")
        w(d, "geom_i_ = s_geom_node[i] >= 0")
    if "velocity" in gathered:
        w(d, "vix = s_velocity[i, 0]")
        w(d, "viy = s_velocity[i, 1]")
        w(d, "viz = s_velocity[i, 2]")
    for line in i_lines:
        w(d, line)
    for o in outputs:
        for comp in _components(o.shape):
            w(d, f"a_{o.name}{comp} = 0.0")
    w(d, "c = scell[i]")
    w(d, "cz = c // nxy")
    w(d, "cy = (c - cz * nxy) // nx")
    w(d, "cx = c - cz * nxy - cy * nx")
    w(d, f"for t in range({stencil}.shape[0]):")
    w(d + 1, f"qx = cx + {stencil}[t, 0]")
    w(d + 1, f"qy = cy + {stencil}[t, 1]")
    w(d + 1, f"qz = cz + {stencil}[t, 2]")
    w(d + 1, "if qx < 0 or qx >= nx or qy < 0 or qy >= ny or qz < 0 or qz >= nz:")
    w(d + 2, "continue")
    w(d + 1, "q = qx + nx * (qy + ny * qz)")
    w(d + 1, "j0 = cell_start[q]")
    if half:
        w(d + 1, "if t == 0:")
        w(d + 2, "j0 = i + 1")
    w(d + 1, "for j in range(j0, cell_start[q + 1]):")
    dd = d + 2
    if not half:
        w(dd, "if j == i:")
        w(dd + 1, "continue")
    _emit_separation(w, dd, "s_position[j, 0]", "s_position[j, 1]", "s_position[j, 2]", "rc2")
    if geometry:
        w(dd, "if (geom_i_ or s_geom_node[j] >= 0) and node_i_ != s_node[j]:")
        w(dd + 1, "continue  # a geometry vertex: the pair meets through the shadow instead")
    _emit_pair_geometry(w, dd, need, "j", "id_i_ < s_id[j]")
    for line in j_lines:
        w(dd, line)
    _emit_terms(w, dd, terms, outputs, side, guard=True)
    for o in outputs:
        for comp in _components(o.shape):
            w(dd, f"a_{o.name}{comp} += p_{o.name}{comp}")
            if half:
                sign = "-=" if o.reaction == "opposite" else "+="
                idx = "k, j" + (f", {comp[1:]}" if comp else "")
                w(dd, f"buf_{o.name}[{idx}] {sign} p_{o.name}{comp}")
    if "faces" in kinds:
        _emit_shadow(w, d, plan, sterms, outputs, "faces", need)
    if "cylinders" in kinds:
        _emit_shadow(w, d, plan, sterms, outputs, "cylinders", need)
    for o in outputs:
        for comp in _components(o.shape):
            if half:
                idx = "k, i" + (f", {comp[1:]}" if comp else "")
                w(d, f"buf_{o.name}[{idx}] += a_{o.name}{comp}")
            else:
                idx = "order[i]" + (f", {comp[1:]}" if comp else "")
                w(d, f"{o.name}[{idx}] += a_{o.name}{comp}")
    if "cylinder_pairs" in kinds:
        _emit_cylinder_pairs(w, plan, sterms, outputs, need)
    if half:
        w(1, "for s in prange(n):")
        w(2, "o = order[s]")
        for o in outputs:
            for comp in _components(o.shape):
                sub = f", {comp[1:]}" if comp else ""
                w(2, "acc = 0.0")
                w(2, "for k in range(nchunks):")
                w(3, f"acc += buf_{o.name}[k, s{sub}]")
                w(3, f"buf_{o.name}[k, s{sub}] = 0.0")
                w(2, f"{o.name}[o{sub}] += acc")
    w(0)
    w(0)


def _interpolated(plan, fields, suffix, ranks, weights):
    """Lines setting ``<field><suffix>`` on a shadow: the vertex values weighted, except the
    inverse mass, sum w² / m (the effective inverse mass of a point of the simplex)."""
    lines = []
    for f in fields:
        def mix(sub=""):
            return " + ".join(f"{wt}{' * ' + wt if f == 'inv_mass' else ''} * s_{f}[{r}{sub}]"
                              for r, wt in zip(ranks, weights))
        shape = plan.fields[f]
        if shape == ():
            lines.append(f"{f}{suffix} = {mix()}")
        else:
            lines.append(f"{f}{suffix} = ({', '.join(mix(f', {k}') for k in range(shape[0]))})")
    return lines


def _emit_contact(w, d, plan, sterms, outputs, need, i_ranks, i_weights, j_ranks, j_weights, reads, fallback):
    """Geometry, fields, terms and scatter for one shadow contact; dx, dy, dz, d2 are set."""
    _emit_unit_vector(w, d, "1e-12", fallback)  # on the surface itself (round-off aside): the normal
    if need & DV:
        for k, c in enumerate("xyz"):
            vi = f"vi{c}" if i_ranks is None else " + ".join(f"{wt} * s_velocity[{r}, {k}]" for r, wt in zip(i_ranks, i_weights))
            vj = " + ".join(f"{wt} * s_velocity[{r}, {k}]" for r, wt in zip(j_ranks, j_weights))
            w(d, f"dv{c} = ({vi}) - ({vj})")
        w(d, "vn = dvx * ux + dvy * uy + dvz * uz")
    if i_ranks is not None:
        for line in _interpolated(plan, reads, "_i", i_ranks, i_weights):
            w(d, line)
    for line in _interpolated(plan, reads, "_j", j_ranks, j_weights):
        w(d, line)
    side = {f"{f}{s}": f"{f}{s}" for f in reads for s in ("_i", "_j")}
    _emit_terms(w, d, sterms, outputs, side, guard=True)
    for o in outputs:
        for comp in _components(o.shape):
            sub = f", {comp[1:]}" if comp else ""
            same = "+=" if o.reaction == "equal" else "-="
            if i_ranks is None:
                w(d, f"a_{o.name}{comp} += p_{o.name}{comp}")
            else:
                for r, wt in zip(i_ranks, i_weights):
                    w(d, f"buf_{o.name}[k, {r}{sub}] += {wt} * p_{o.name}{comp}")
            for r, wt in zip(j_ranks, j_weights):
                w(d, f"buf_{o.name}[k, {r}{sub}] {same} {wt} * p_{o.name}{comp}")


def _emit_shadow(w, d, plan, sterms, outputs, kind, need):
    """Inside particle i's loop: contacts with the faces (or cylinders) listed in its cell."""
    reads = _field_reads(plan, sterms)
    faces = kind == "faces"
    start, items, verts = ("fc_start", "fc_items", "tri") if faces else ("sc_start", "sc_items", "seg")
    w(d, "oi = order[i]")
    w(d, f"for e in range({start}[c], {start}[c + 1]):")
    d += 1
    w(d, f"f = {items}[e]")
    names = ["va", "vb", "vc"] if faces else ["va", "vb"]
    for k, v in enumerate(names):
        w(d, f"{v} = {verts}[f, {k}]")
    w(d, f"if {' or '.join(f'{v} == oi' for v in names)}:")
    w(d + 1, "continue")
    pre = "fc" if faces else "sc"
    w(d, f"if (xi < {pre}_lo[f, 0] or xi > {pre}_hi[f, 0] or yi < {pre}_lo[f, 1] or yi > {pre}_hi[f, 1]"
         f" or zi < {pre}_lo[f, 2] or zi > {pre}_hi[f, 2]):")
    w(d + 1, "continue  # outside the grown box: too far")
    w(d, f"if not self_{kind} and {verts}_node[f] == node_i_:")
    w(d + 1, "continue")
    ranks = ["ra", "rb", "rc_"] if faces else ["ra", "rb"]
    for r, v in zip(ranks, names):
        w(d, f"{r} = rank[{v}]")
    coords = ", ".join(f"s_position[{r}, {k}]" for r in ranks for k in range(3))
    if faces:
        w(d, f"px, py, pz, wa, wb, wc, region = _tri(xi, yi, zi, {coords})")
        weights = ["wa", "wb", "wc"]
    else:
        w(d, f"px, py, pz, tt, region = _seg(xi, yi, zi, {coords})")
        w(d, "wa = 1.0 - tt")
        weights = ["wa", "tt"]
    _emit_separation(w, d, "px", "py", "pz", "sh2")
    if faces:
        w(d, "if not _face_counts(f, region, xi, yi, zi, px, py, pz, tri, fv_start, fv_items, s_position, rank):")
        fallback = f"_normal({coords})"
    else:
        w(d, "if not _seg_counts(f, region, xi, yi, zi, px, py, pz, seg, sv_start, sv_items, s_position, rank):")
        fallback = "(1.0, 0.0, 0.0)"
    w(d + 1, "continue")
    _emit_contact(w, d, plan, sterms, outputs, need, None, None, ranks, weights, reads, fallback)


def _emit_cylinder_pairs(w, plan, sterms, outputs, need):
    """After the particle loop: every pair of cylinders whose grown boxes share a cell, once
    (in the cell of the larger of their lower corners)."""
    reads = _field_reads(plan, sterms)
    w(1, "m = seg.shape[0]")
    w(1, "for k in prange(nchunks):")
    w(2, "for A in range(k * m // nchunks, (k + 1) * m // nchunks):")
    d = 3
    w(d, "a0 = seg[A, 0]")
    w(d, "a1 = seg[A, 1]")
    w(d, "ra0 = rank[a0]")
    w(d, "ra1 = rank[a1]")
    w(d, "for z in range(sc_ranges[A, 4], sc_ranges[A, 5] + 1):")
    w(d + 1, "for y in range(sc_ranges[A, 2], sc_ranges[A, 3] + 1):")
    w(d + 2, "for x in range(sc_ranges[A, 0], sc_ranges[A, 1] + 1):")
    d += 3
    w(d, "cell = x + nx * (y + ny * z)")
    w(d, "for e in range(sc_start[cell], sc_start[cell + 1]):")
    d += 1
    w(d, "B = sc_items[e]")
    w(d, "if B <= A:")
    w(d + 1, "continue")
    w(d, "b0 = seg[B, 0]")
    w(d, "b1 = seg[B, 1]")
    w(d, "if b0 == a0 or b0 == a1 or b1 == a0 or b1 == a1:")
    w(d + 1, "continue")
    w(d, "if not self_cylinder_pairs and seg_node[A] == seg_node[B]:")
    w(d + 1, "continue")
    w(d, "if (max(sc_ranges[A, 0], sc_ranges[B, 0]) != x or max(sc_ranges[A, 2], sc_ranges[B, 2]) != y"
         " or max(sc_ranges[A, 4], sc_ranges[B, 4]) != z):")
    w(d + 1, "continue  # this pair is handled in another cell")
    w(d, "rb0 = rank[b0]")
    w(d, "rb1 = rank[b1]")
    args = ", ".join(f"s_position[{r}, {k}]" for r in ("ra0", "ra1", "rb0", "rb1") for k in range(3))
    w(d, f"ss, tt = _segseg({args})")
    w(d, "ws = 1.0 - ss")
    w(d, "wt = 1.0 - tt")
    for k, c in enumerate("xyz"):
        w(d, f"d{c} = (ws * s_position[ra0, {k}] + ss * s_position[ra1, {k}]) - "
             f"(wt * s_position[rb0, {k}] + tt * s_position[rb1, {k}])")
    w(d, "d2 = dx * dx + dy * dy + dz * dz")
    w(d, "if d2 >= sh2:")
    w(d + 1, "continue")
    _emit_contact(w, d, plan, sterms, outputs, need, ["ra0", "ra1"], ["ws", "ss"], ["rb0", "rb1"], ["wt", "tt"],
                  reads, "(1.0, 0.0, 0.0)")


def _bond_source(w, plan, t, tables):
    spec = t.bound.spec
    outputs = plan.outputs([t])
    cols = [a for a in t.args if a in tables.get(spec.table, {})]
    reads = [a[:-2] for a in t.args if a[-2:] in ("_i", "_j") and a[:-2] in plan.fields]
    reads = list(dict.fromkeys(reads))
    need = _geometry_needed([t])
    fields = ["position", "id"] + (["velocity"] if need & DV or "velocity" in reads else []) + \
        [f for f in reads if f not in ("position", "id", "velocity")]
    sig = ["n", "bond_start", "bond_other", "bond_row"] + fields + [f"t_{c}" for c in cols] + [f"P{t.index}"] + [o.name for o in outputs]
    w(0, f"ARGS_bond{t.key} = {tuple(sig)!r}")
    w(0)
    w(0, "@njit(parallel=True, cache=True, fastmath=True)")
    w(0, f"def bond{t.key}({', '.join(sig)}):")
    _unpack_params(w, 1, plan, [t])
    w(1, "for i in prange(n):")
    w(2, "xi = position[i, 0]")
    w(2, "yi = position[i, 1]")
    w(2, "zi = position[i, 2]")
    if "velocity" in fields:
        w(2, "vix = velocity[i, 0]")
        w(2, "viy = velocity[i, 1]")
        w(2, "viz = velocity[i, 2]")
    i_lines, i_vars = _side_vars(plan, reads, "i", "_i", arr="")
    j_lines, j_vars = _side_vars(plan, reads, "j", "_j", arr="")
    for line in i_lines:
        w(2, line)
    for o in outputs:
        for comp in _components(o.shape):
            w(2, f"a_{o.name}{comp} = 0.0")
    w(2, "for e in range(bond_start[i], bond_start[i + 1]):")
    w(3, "j = bond_other[e]")
    w(3, "row = bond_row[e]")
    w(3, "dx = xi - position[j, 0]")
    w(3, "dy = yi - position[j, 1]")
    w(3, "dz = zi - position[j, 2]")
    w(3, "d2 = dx * dx + dy * dy + dz * dz")
    _emit_pair_geometry(w, 3, need, "j", "id[i] < id[j]", vel="velocity")
    for c in cols:
        w(3, f"{c} = t_{c}[row]")
    for line in j_lines:
        w(3, line)
    side = {**i_vars, **j_vars, **{c: c for c in cols}}
    _emit_terms(w, 3, [t], outputs, side, guard=False)
    for o in outputs:
        for comp in _components(o.shape):
            w(3, f"a_{o.name}{comp} += p_{o.name}{comp}")
    for o in outputs:
        for comp in _components(o.shape):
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
    w(0, "@njit(parallel=True, cache=True, fastmath=True)")
    w(0, f"def bodies({', '.join(sig)}):")
    _unpack_params(w, 1, plan, terms)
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
        for comp in _components(o.shape):
            w(2, f"p_{o.name}{comp} = 0.0")
    for t in terms:
        _emit_call(w, 2, t, ", ".join(a if a in side else f"c{t.index}_{a}" for a in t.args))
    for o in outputs:
        for comp in _components(o.shape):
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
    w(0, "@njit(parallel=True, cache=True, fastmath=True)")
    w(0, f"def advance{t.key}({', '.join(sig)}):")
    _unpack_params(w, 1, plan, [t])
    w(1, "for i in prange(n):")
    args = ", ".join("dt" if a == "dt" else f"f_{a}[i]" if a in plan.fields else f"c{t.index}_{a}" for a in t.args)
    w(2, f"{', '.join(f'r_{f}' for f in targets)} = _adv{t.key}({args})")
    for f in targets:
        w(2, f"f_{f}[i] = r_{f}")
    w(0)
    w(0)


def generate(plan: Plan, tables) -> str:
    """The source of the scene's fused kernel module."""
    w = _Writer()
    w(0, '"""Generated by fisxkit for one scene composition. Do not edit: regenerated on change."""')
    w(0, "import numpy as np")
    w(0, "from numba import njit, prange")
    w(0)
    w(0)
    w(0, "def _jit(fn):")
    w(1, "return fn if hasattr(fn, 'py_func') else njit(fastmath=True)(fn)  # plain plugin functions are jitted here")
    w(0)
    w(0)
    terms = [t for ts in plan.phases.values() for t in ts] + plan.bonds + plan.bodies
    if plan.shadows:
        kernel = next(plan.dynamics[i].spec.kernel for kinds in plan.shadows.values() for i in kinds.values())
        for fn, alias in (("closest_on_triangle", "_tri"), ("closest_on_segment", "_seg"),
                          ("closest_between_segments", "_segseg"), ("face_counts", "_face_counts"),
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
    w(0, f"_HALF = np.array({HALF_STENCIL!r}, dtype=np.int64)")
    full = [(x, y, z) for z in (-1, 0, 1) for y in (-1, 0, 1) for x in (-1, 0, 1)]
    w(0, f"_FULL = np.array({full!r}, dtype=np.int64)")
    w(0)
    for phase in plan.phases:
        _phase_source(w, plan, phase)
    for t in plan.bonds:
        _bond_source(w, plan, t, tables)
    if plan.bodies:
        _body_source(w, plan, plan.bodies)
    for t in plan.advances:
        _advance_source(w, plan, t)
    return w.text()


def _source_hash(source: str, plan: Plan) -> str:
    h = hashlib.sha256(source.encode())
    h.update(numba.__version__.encode())
    modules = {t.bound.spec.kernel for ts in plan.phases.values() for t in ts} | \
        {t.bound.spec.kernel for t in plan.bonds + plan.bodies + plan.advances} | \
        {plan.dynamics[i].spec.kernel for kinds in plan.shadows.values() for i in kinds.values()}
    for name in sorted(modules):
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
