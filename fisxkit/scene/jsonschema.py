"""A JSON Schema (draft 2020-12) of scene files, generated from the installed plugins'
descriptors, for editors (yaml-language-server, VS Code's YAML extension) to complete and
check scenes as they are typed.

It accepts every scene :func:`fisxkit.scene.schema.validate` accepts and refuses what a schema
can say: unknown keys and names, wrong types, bounds, choices, required keys, the keys of each
node kind, backend and controller (``if``/``then`` on ``kind`` or ``type``), and keys that need
a declared dynamic. The checks that matter use draft-07 keywords, which editors implement;
``prefixItems`` and ``dependentRequired`` add checks that older engines skip. The validator
remains the authority (sibling names, declared materials, controllers' own rules, geometry).
"""
from __future__ import annotations

import json
import math
from dataclasses import replace

from .. import __version__
from ..render.options import CAMERA, RENDER
from ..signal import FUNCTIONS
from ..spec import Param
from .bounds import NAME
from .schema import (BACKEND, CORE_FIELD_NAMES, INTEGRATOR, MATERIAL, NODE, OUTPUT, REFERENCE, SCENE, TIME,
                     TRANSFORM)

DIALECT = "https://json-schema.org/draft/2020-12/schema"
NAME_PATTERN = f"^{NAME.pattern}$"
SECTION_DOCS = {
    "scene": "name, description, random seed, particle budget",
    "time": "number of frames and the simulated time per frame",
    "integrator": "integration method, step controller and stability limits",
    "backend": "backend plugin and its settings",
    "materials": "material name -> particle radius, mass or density, and per-particle field values",
    "nodes": "the scene graph: nodes whose kind (a generator plugin) makes particles",
    "dynamics": "dynamic plugin name -> its parameters ({} takes every default)",
    "controllers": "plugins run at fixed points of each step, each with a 'type'",
    "output": "where and how often frames and checkpoints are written",
    "reference": "an analytic solution for fisxkit report accuracy",
    "render": "pictures, fluid surfaces and a movie drawn during the run",
}


def generate(reg=None) -> dict:
    """The schema of scenes for the plugins of ``reg`` (default: those installed)."""
    from ..registry import registry
    reg = reg or registry()
    fields = _settable_fields(reg)
    defs = {"node": _node(reg, fields)}
    rules = _field_rules(reg, fields, defs) + _component_rules(reg, defs) + _controller_rules(reg)
    rules.append({"if": {"required": ["render"]}, "then": {"properties": {"output": {"properties": {
        "vtp": {"const": True, "description": "the render section draws the .vtp frames"}}}}}})
    sections = {
        "scene": _section(SCENE, {"name": {"pattern": NAME_PATTERN}}),
        "time": _section(TIME), "integrator": _section(INTEGRATOR), "backend": _backend(reg),
        "materials": {"type": ["object", "null"], "additionalProperties": _material(fields)},
        "nodes": {"type": ["array", "null"], "items": {"$ref": "#/$defs/node"}},
        "dynamics": _dynamics(reg), "controllers": _controllers(reg),
        "output": _section(OUTPUT), "reference": _section(REFERENCE), "render": _render(reg),
    }
    for name, doc in SECTION_DOCS.items():
        sections[name]["description"] = doc
    plugins = ", ".join(f"{s.name} ({s.kind}, {s.dist})" for s in reg.all())
    return {"$schema": DIALECT, "$id": f"urn:fisxkit:scene:{__version__}", "title": "fisxkit scene",
            "description": f"A fisxkit scene file, for fisxkit {__version__} with the plugins installed when "
                           f"this schema was generated: {plugins}. fisxkit validate remains the authority.",
            "type": "object", "properties": sections, "additionalProperties": False,
            "allOf": rules, "$defs": defs}


def dumps(schema) -> str:
    return json.dumps(schema, indent=2, allow_nan=False) + "\n"


def _param(p: Param) -> dict:
    """One descriptor as a property schema: type, description, default, bounds, choices."""
    out = {"description": _describe(p)}
    if p.type == "signal":
        out.update(_signal(p))
    else:
        out.update(_TYPES[p.type](p))
    if p.type in ("float", "int"):
        if p.min is not None:
            out["exclusiveMinimum" if p.open_min else "minimum"] = p.min
        if p.max is not None:
            out["maximum"] = p.max
    default = _json(p.default) if not p.required else None
    if default is not None:
        out["default"] = default
    return out


def _settable_fields(reg) -> dict:
    """Per-particle fields a material or node may set -> (Param, the dynamics that bring it);
    a field two dynamics bound differently is left unbounded (either may be declared)."""
    found = {}
    for name in reg.names("dynamic"):
        spec = reg.get("dynamic", name)
        produced = {o.name for o in spec.all_outputs()}
        for f in spec.fields:
            if f.name in produced or f.shape != ():
                continue
            p = Param(f.name, "float", None, f.unit, f.doc or f"initial {f.name} (from {name})",
                      min=f.min, open_min=f.open_min)
            if f.name in found:
                known, owners = found[f.name]
                if (known.min, known.open_min) != (p.min, p.open_min):
                    known = Param(f.name, "float", None, known.unit, known.doc)
                found[f.name] = (known, owners + [name])
            else:
                found[f.name] = (p, [name])
    return found


_TYPES = {
    "float": lambda p: {"type": "number"},
    "int": lambda p: {"type": "integer"},
    "bool": lambda p: {"type": "boolean"},
    "vec3": lambda p: {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
    "str": lambda p: {"type": "string", "minLength": 1},
    "path": lambda p: {"type": "string", "minLength": 1},
    "choice": lambda p: _choice(p.choices),
    "list": lambda p: {"type": "array"},
    "mapping": lambda p: {"type": "object"},
}


def _choice(choices) -> dict:
    types = {type(c) for c in choices}
    out = {"enum": list(choices)}
    if types == {str}:
        out["type"] = "string"
    return out


def _describe(p: Param) -> str:
    text = p.doc or p.name
    return f"{text} [{p.unit}]" if p.unit else text


def _json(value):
    """``value`` as JSON data, or None where it has none (no default, a non-finite number)."""
    if isinstance(value, (list, tuple)):
        items = [_json(v) for v in value]
        return None if any(i is None for i in items) else items
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value if isinstance(value, (bool, int, float, str)) else None


def _signal(p: Param) -> dict:
    """A number or a time function (fisxkit/signal.py), ``p.min`` bounding every value the
    signal takes where a schema can tell (not the low point of a sine)."""
    bound = {} if p.min is None else {"exclusiveMinimum" if p.open_min else "minimum": p.min}
    number = {"type": "number"}
    positive = {"type": "number", "exclusiveMinimum": 0}
    frame = {"type": "array", "minItems": 2, "maxItems": 2, "items": number,
             "prefixItems": [number, {**number, **bound}]}
    branches = [{**number, **bound},
                {"type": "object", "required": ["keyframes"], "additionalProperties": False,
                 "properties": {"keyframes": {"type": "array", "minItems": 1, "items": frame,
                                              "description": "[[time s, value], ...], times not decreasing"}}}]
    for name, keys in FUNCTIONS.items():
        props = {k: {**number, **(bound if name == "exponential" and k in ("start", "end") else {})} for k in keys}
        if name in ("sine", "exponential"):
            props[keys[2]] = positive  # period, tau
        branches.append({"type": "object", "additionalProperties": False,
                         "required": ["function"] + [k for k in keys if k not in ("mean", "phase")],
                         "properties": {"function": {"const": name}, **props}})
    return {"type": ["number", "object"], "anyOf": branches}


def _properties(params) -> dict:
    return {p.name: _param(p) for p in params}


def _object(props, required=(), nullable=False) -> dict:
    """A mapping of exactly these keys; ``nullable``: an empty key (``time:``) reads as ``{}``."""
    out = {"type": ["object", "null"] if nullable and not required else "object", "properties": props,
           "additionalProperties": False}
    if required:
        out["required"] = list(dict.fromkeys(required))
    return out


def _section(params, extra=None) -> dict:
    props = _properties(params)
    for name, more in (extra or {}).items():
        props[name].update(more)
    return _object(props, [p.name for p in params if p.required], nullable=True)


def _when(key, value, then) -> dict:
    """``then`` applies to a mapping whose ``key`` is ``value``."""
    return {"if": {"type": "object", "required": [key], "properties": {key: {"const": value}}}, "then": then}


def _backend(reg) -> dict:
    names = reg.names("backend")
    core = _properties(BACKEND)
    core["type"].update({"enum": names})
    fallback = BACKEND[0].default  # the backend of a section without 'type'
    branches = []
    for name in names:
        spec = reg.get("backend", name)
        props = {**_properties(spec.params), **dict.fromkeys(core, {})}
        then = _object(props, [p.name for p in spec.params if p.required], nullable=True)
        then["description"] = spec.doc
        branches.append(_when("type", name, then))
        if name == fallback:
            branches.append({"if": {"type": "object", "not": {"required": ["type"]}}, "then": then})
    if fallback not in names:
        branches.append({"required": ["type"]})
    return {"type": ["object", "null"], "properties": core, "allOf": branches}


def _material(fields) -> dict:
    props = {**{name: _param(p) for name, (p, _) in fields.items()}, **_properties(MATERIAL)}
    return _object(props, [p.name for p in MATERIAL if p.required])


def _node(reg, fields) -> dict:
    """A node: the core keys, and per kind its generator's keys (and components, if it makes
    particles); the core keys win a shared name, as in the validator."""
    core = _properties(NODE)
    core["name"]["pattern"] = NAME_PATTERN
    core["kind"]["enum"] = reg.names("generator")
    core["transform"].update(_object(_properties(TRANSFORM)))
    core["children"]["items"] = {"$ref": "#/$defs/node"}
    field_props = {name: _param(p) for name, (p, _) in fields.items()}
    branches = []
    for kind in reg.names("generator"):
        gen = reg.get("generator", kind)
        props = _properties(gen.params)
        extra = {**(_components(reg) if gen.makes_particles else {}), **field_props}
        for name, schema in extra.items():
            props[name] = {"description": f"{name}: see the validator (two plugins use this key)"} \
                if name in props else schema
        props.update(dict.fromkeys(core, {}))  # checked once, by the node's own properties
        required = [p.name for p in gen.params if p.required and p.name not in core]
        then = _object(props, required + (["material"] if gen.makes_particles else []))
        then["description"] = gen.doc
        branches.append(_when("kind", kind, then))
    return {"type": "object", "required": ["name", "kind"], "properties": core, "allOf": branches}


def _components(reg) -> dict:
    """Node keys such as ``binders:`` that build a bond dynamic's table; a parameter the
    dynamic also has defaults to the dynamic's value."""
    out = {}
    for name in reg.names("dynamic"):
        spec = reg.get("dynamic", name)
        if spec.form != "bond" or not spec.table:
            continue
        own = {p.name: p for p in spec.params}
        props, required = {}, []
        for p in spec.component:
            if p.name in own:
                props[p.name] = _param(replace(p, default=own[p.name].default))
                props[p.name]["description"] += f" (default: the value under dynamics: {name}:)"
            else:
                props[p.name] = _param(p)
                required += [p.name] if p.required else []
        out[spec.table] = {**_object(props, required, nullable=True),
                           "description": f"the {name!r} dynamic's {spec.table} between this node's particles"}
    return out


def _dynamics(reg) -> dict:
    props = {}
    for name in reg.names("dynamic"):
        spec = reg.get("dynamic", name)
        props[name] = {**_object(_properties(spec.params), [p.name for p in spec.params if p.required], True),
                       "description": f"{spec.doc} ({spec.form} dynamic from {spec.dist})"}
    return {"type": ["object", "null"], "properties": props, "additionalProperties": False}


def _controllers(reg) -> dict:
    names = reg.names("controller")
    branches = []
    for name in names:
        spec = reg.get("controller", name)
        props = {**_properties(spec.params), "type": {}}
        then = _object(props, ["type"] + [p.name for p in spec.params if p.required])
        then["description"] = f"{spec.doc} (from {spec.dist})"
        branches.append(_when("type", name, then))
    item = {"type": "object", "required": ["type"], "allOf": branches,
            "properties": {"type": {"type": "string", "enum": names, "description": "controller plugin name"}}}
    return {"type": ["array", "null"], "items": item}


def _render(reg) -> dict:
    frame_fields = CORE_FIELD_NAMES - {"inv_mass"} | {"speed"} | {
        f.name for d in reg.names("dynamic") for f in reg.get("dynamic", d).fields}
    props = _properties(RENDER)
    props["field"]["enum"] = sorted(frame_fields)
    props["camera"].update(_object(_properties(CAMERA)))
    props["camera"]["dependentRequired"] = {"position": ["focal_point"]}
    props["size"].update({"items": {"type": "integer", "minimum": 16}, "minItems": 2, "maxItems": 2})
    props["range"].update({"items": {"type": "number"}, "minItems": 2, "maxItems": 2})
    props["movie"]["pattern"] = r"\.([Mm][Pp]4|[Gg][Ii][Ff])$"
    return _object(props, nullable=True)


def _declares(dynamics) -> dict:
    """The scene declares one of ``dynamics``."""
    return {"required": ["dynamics"], "properties": {"dynamics": {
        "type": "object", "anyOf": [{"required": [d]} for d in dynamics]}}}


def _refused(reason) -> dict:
    """A value no scene may have here (``not: {}`` rather than ``false``, whose errors some
    validators place at the parent)."""
    return {"not": {}, "description": reason}


def _without(key, reason, defs) -> dict:
    """A reference to the nodes (and their children) that do not have ``key``."""
    name = f"node-without-{key}"
    defs[name] = {"properties": {key: _refused(reason), "children": {"items": {"$ref": _ref(name)}}}}
    return {"$ref": _ref(name)}


def _ref(name) -> str:
    return "#/$defs/" + name.replace("~", "~0").replace("/", "~1")


def _field_rules(reg, fields, defs) -> list:
    """A field key on a material or node needs a declared dynamic that brings it (unless the
    key is also a core key or a generator's, which the validator reads as such)."""
    gen_keys = {p.name for g in reg.names("generator") for p in reg.get("generator", g).params}
    node_keys = {p.name for p in NODE} | gen_keys
    rules = []
    for name, (_, owners) in fields.items():
        forbid = {}
        reason = f"{name!r} is a particle field of {' or '.join(owners)}: declare one of them under dynamics"
        if name not in {p.name for p in MATERIAL}:
            forbid["materials"] = {"additionalProperties": {"properties": {name: _refused(reason)}}}
        if name not in node_keys:
            forbid["nodes"] = {"items": _without(name, reason, defs)}
        if forbid:
            rules.append({"if": _declares(owners), "else": {"properties": forbid}})
    return rules


def _component_rules(reg, defs) -> list:
    """A node's component (``binders:``) needs its dynamic declared."""
    rules = []
    for name in reg.names("dynamic"):
        spec = reg.get("dynamic", name)
        if spec.form == "bond" and spec.table:
            reason = f"{spec.table!r} needs the {name!r} dynamic under dynamics"
            nodes = {"items": _without(spec.table, reason, defs)}
            rules.append({"if": _declares([name]), "else": {"properties": {"nodes": nodes}}})
    return rules


def _controller_rules(reg) -> list:
    """A controller that reads or writes a plugin field needs a declared dynamic that brings it."""
    rules = []
    for name in reg.names("controller"):
        spec = reg.get("controller", name)
        for f in dict.fromkeys(spec.reads + spec.writes):
            if f in CORE_FIELD_NAMES:
                continue
            providers = [d for d in reg.names("dynamic") if any(x.name == f for x in reg.get("dynamic", d).fields)]
            used = {"type": "object", "required": ["type"], "properties": {"type": {"const": name}}}
            uses = {"required": ["controllers"], "properties": {"controllers": {"type": "array", "contains": used}}}
            rules.append({"if": uses, "then": _declares(providers) if providers else
                          _refused(f"{name!r} needs the particle field {f!r}, which no installed dynamic brings")})
    return rules
