"""What a valid scene may ask of the machine, checked before anything is built: names that can
only name a folder under the output root, a bounded number of steps per frame, finite derived
values (a particle's mass), and memory (an estimate from the description, before allocating).
Each check adds problems to the scene's :class:`~fisxkit.scene.params.Checker`."""
from __future__ import annotations

import math
import re

from .. import memory
from ..registry import load as load_plugin

NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,99}")
MAX_STEPS_PER_FRAME = 10_000_000


def name_problem(name):
    """Why ``name`` cannot name a scene, node or output folder, or None."""
    if NAME.fullmatch(name):
        return None
    return (f"{name[:40]!r} is not a plain name: use at most 100 letters, digits and _ . + - (not starting with "
            f"'.' or '-'), so that it names a folder under the output root and nothing else")


def check_names(c, scene):
    if isinstance(scene.get("name"), str):
        problem = name_problem(scene["name"])
        if problem:
            c.add(("scene", "name"), "scene", "name", problem)


def default_name(stem: str) -> str:
    """A scene's name from its file's stem, made plain (``my scene`` -> ``my_scene``)."""
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", stem)[:100].lstrip(".-")
    return name or "scene"


def check_steps(c, time, integrator):
    """A fixed step that would make more than :data:`MAX_STEPS_PER_FRAME` steps a frame."""
    frame_time, dt = time.get("frame_time"), integrator.get("dt")
    if integrator.get("step") != "fixed" or not frame_time or not dt:
        return
    steps = frame_time / dt
    if steps > MAX_STEPS_PER_FRAME:
        c.add(("integrator", "dt"), "integrator", "dt",
              f"a fixed step of {dt:.3g} s makes {steps:.3g} steps per frame of {frame_time:g} s; at most "
              f"{MAX_STEPS_PER_FRAME:,} are allowed: raise dt or shorten time.frame_time")


def check_masses(c, materials, mass_of):
    """Every material's particle mass (given, or density x volume) finite, positive, and with
    a finite inverse."""
    for name, m in materials.items():
        if m.get("radius") is None or m.get("density") is None:
            continue
        try:
            mass = mass_of(m, m["radius"])
        except OverflowError:
            mass = math.inf
        if not (math.isfinite(mass) and mass > 0 and math.isfinite(1.0 / mass)):
            if m.get("mass") is not None:
                c.add(("materials", name, "mass"), f"materials/{name}", "mass",
                      f"a particle mass of {mass:g} kg has no finite inverse")
            else:
                c.add(("materials", name, "radius"), f"materials/{name}", "radius",
                      f"radius {m['radius']:g} m and density {m['density']:g} kg/m^3 give a particle mass of "
                      f"{mass:g} kg, which is not a finite positive number with a finite inverse")


def check_memory(c, config, reg, field_shapes, made=None):
    """Refuse a scene whose estimated memory exceeds what this machine has available (or
    ``scene.max_memory``); returns whether the geometry may be built. Node counts come from
    the generators' ``count`` bounds, or, once built, from ``made`` (node index -> count)."""
    backend = reg.get("backend", config.backend.get("type") or "single-scope")
    per = memory.particle_bytes(field_shapes) + (backend.bytes_per_particle if backend else 0)
    parts = []  # (count, bytes, YAML path, where, key)
    for index, node in enumerate(config.nodes):
        if not node.ok:
            continue
        gen = reg.get("generator", node.kind)
        if made is not None:
            count = made.get(index, 0)
        elif not gen.makes_particles or not gen.count:
            continue
        else:
            try:
                count = load_plugin(gen.count, gen)(node.params, config.materials[node.material])
            except (ValueError, TypeError, ZeroDivisionError, KeyError, AttributeError):
                continue  # its parameters' own problems are reported
        rows = 13 if node.components else 0  # lattice binders with diagonals: at most 13 per particle
        parts.append((count, count * (per + rows * memory.TABLE_ROW_BYTES), node.source, node.path, ""))
    duration = (config.time.get("frames") or 0) * (config.time.get("frame_time") or 0)
    emitted = 0.0
    for i, (name, params) in enumerate(config.controllers):
        spec = reg.get("controller", name)
        bound = getattr(load_plugin(spec.kernel, spec), "most_particles", None)
        try:
            count = bound(params, config.materials, duration) if bound else None
        except (ValueError, TypeError, ZeroDivisionError, KeyError, AttributeError):
            continue  # its parameters' own problems are reported
        if count:
            emitted += count
            parts.append((count, 2 * count * per, ("controllers", i), f"controllers[{i}] ({name})", ""))
    budget = config.scene.get("max_particles")
    if budget is not None and emitted:
        initial = sum(p[0] for p in parts) - emitted
        parts = [p for p in parts if p[2][0] != "controllers"]
        extra = max(min(emitted, budget - initial), 0.0)
        parts.append((extra, 2 * extra * per, ("scene", "max_particles"), "scene", "max_particles"))
    need = sum(p[1] for p in parts)
    cap = config.scene.get("max_memory")
    limit = cap * (1 << 30) if cap else memory.available()
    if need <= limit:
        return True
    count, _, source, where, key = max(parts, key=lambda p: p[1])
    total = sum(p[0] for p in parts)
    c.add(source, where, key,
          f"the scene needs about {memory.gib(need)} ({total:.3g} particles at about {per} bytes each), more than "
          f"the {memory.gib(limit)} {'of scene.max_memory' if cap else 'available on this machine'}; this "
          f"{'node' if source[0] == 'nodes' else 'part'} alone makes about {count:.3g} particles: "
          + ("use a larger spacing or a smaller size" if source[0] == "nodes" else
             "lower the rate, or set scene.max_particles to bound what emitters add (sinks are not counted)"))
    return False
