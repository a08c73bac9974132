"""Turn a validated scene into a Model (static) and an initial State.

Nodes are built in declaration order (parents before children); each generator returns
particles in the node's local frame, placed by the node's world transform (parent transforms
compose). Random draws (jitter, velocity spread) come from one generator seeded by
``scene.seed``, in node order, so a scene is reproducible.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import ParamError, PluginError, Problem, SceneError
from .registry import load
from .state import BoundDynamic, Model, State


def rotation(degrees) -> np.ndarray:
    """Rotation matrix: about x, then y, then z (angles in degrees)."""
    ax, ay, az = (math.radians(a) for a in degrees)
    cx, sx, cy, sy, cz, sz = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay), math.cos(az), math.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def affine(transform) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rotation(transform["rotate"]) * transform["scale"]
    m[:3, 3] = transform["translate"]
    return m


def bind_dynamics(config, registry) -> list:
    """Import the kernel module of every declared dynamic (and only those)."""
    bound = []
    for name, params in config.dynamics.items():
        spec = registry.get("dynamic", name)
        module = load(spec.kernel, spec)
        try:
            constants = module.constants(params) if hasattr(module, "constants") else dict(params)
        except Exception as exc:  # the plugin's own code: named, with its error, not a traceback
            from .fusion import who
            raise PluginError(f"{who(spec)}: its constants(params) raised {type(exc).__name__}: {exc}") from None
        bound.append(BoundDynamic(spec, params, module, constants))
    return bound


def field_defaults(config, registry) -> dict:
    """Settable plugin fields and their scene-wide default: the owning dynamic's parameter of
    the same name, else the field descriptor's default."""
    from .scene.schema import field_params
    out = {}
    for p in field_params(registry, config.dynamics):
        for name, params in config.dynamics.items():
            spec = registry.get("dynamic", name)
            f = next((f for f in spec.fields if f.name == p.name), None)
            if f is not None:
                out[p.name] = params.get(p.name, f.default)
                break
    return out


def field_values(defaults, node, material) -> dict:
    """Initial field values of a node's particles: the node's own, else its material's, else
    the scene-wide default."""
    return {name: node.fields.get(name, material.get(name) if material.get(name) is not None else value)
            for name, value in defaults.items()}


def mesh_edges(made):
    """Unique edges (local indices) of a generator's faces and cylinders, or None."""
    parts = []
    if made.get("faces") is not None and len(made["faces"]):
        f = np.asarray(made["faces"], dtype=np.int64)
        parts.append(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]))
    if made.get("cylinders") is not None and len(made["cylinders"]):
        parts.append(np.asarray(made["cylinders"], dtype=np.int64))
    if not parts:
        return None
    e = np.sort(np.concatenate(parts), axis=1)
    e = e[e[:, 0] != e[:, 1]]
    return np.unique(e, axis=0)


def material_mass(material, radius):
    """A particle's mass from its material: ``mass`` if given, else density x the sphere's volume."""
    return material["mass"] if material.get("mass") is not None else material["density"] * 4.0 / 3.0 * math.pi * radius ** 3


def make_particles(config, registry, rng, modules=None):
    """Run every node's generator and topology builders (numpy only).

    Returns ``(chunks, topology, problems)``: per particle-making node a dict of particle arrays,
    per table the list of its parts (indices already global), and every geometry problem
    (:class:`~fisxkit.errors.Problem`) found. Nodes that failed validation (``node.ok`` false)
    are skipped. ``modules`` maps a table name to the kernel module that builds it (by default
    imported from the declared dynamic's spec).
    """
    if modules is None:
        modules = {}
        for name in config.dynamics:
            spec = registry.get("dynamic", name)
            if spec is not None and spec.form == "bond" and spec.table:
                modules[spec.table] = load(spec.kernel)
    materials = list(config.materials)
    defaults = field_defaults(config, registry)
    world, turn = {}, {}  # node path -> world transform, world rotation
    chunks, topology, problems = [], {}, []
    offset = 0

    def problem(node, sub, where, key, message):
        problems.append(Problem(config.file, *config.mark(node.source + sub, node.mark), where, key, message))

    for node_index, node in enumerate(config.nodes):
        if not node.ok or (node.parent and node.parent not in world):
            continue
        local = affine(node.transform)
        world[node.path] = (world[node.parent] @ local) if node.parent else local
        turn[node.path] = (turn[node.parent] @ rotation(node.transform["rotate"])) if node.parent else \
            rotation(node.transform["rotate"])
        gen = registry.get("generator", node.kind)
        if not gen.makes_particles:
            continue
        mat = config.materials[node.material]
        try:
            made = load(gen.kernel)(node.params, mat, rng)
        except ParamError as exc:
            problem(node, (exc.key,), node.path, exc.key, str(exc))
            continue
        except ValueError as exc:
            problem(node, (), node.path, "", str(exc))
            continue
        pos = np.asarray(made["positions"], dtype=np.float64).reshape(-1, 3)
        n = len(pos)
        if n == 0:
            problem(node, (), node.path, "", "the node makes no particles; check its size and spacing")
            continue
        m = world[node.path]
        pos = pos @ m[:3, :3].T + m[:3, 3]
        radius = np.broadcast_to(np.asarray(made.get("radius", mat["radius"]), dtype=np.float64), (n,)).copy()
        with np.errstate(over="ignore", under="ignore"):
            mass = np.broadcast_to(np.asarray(made["mass"] if "mass" in made else material_mass(mat, radius),
                                              dtype=np.float64), (n,)).copy()
        vel = np.empty((n, 3))
        vel[:] = node.velocity
        if "velocities" in made:
            vel += np.asarray(made["velocities"], dtype=np.float64) @ turn[node.path].T
        if node.velocity_sigma:
            vel += rng.normal(0.0, node.velocity_sigma, size=(n, 3))
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            derived = np.isfinite(pos).all() and np.isfinite(vel).all() and np.isfinite(radius).all() and \
                np.all(radius > 0) and np.isfinite(mass).all() and np.all(mass > 0) and np.isfinite(1.0 / mass).all()
        if not derived:
            problem(node, (), node.path, "", "the node's particles get non-finite or non-positive positions, "
                    "velocities, radii or masses (check its sizes, transform, radii and material)")
            continue
        fixed = gen.fixed if node.fixed is None else node.fixed
        for table, cparams in node.components.items():
            try:
                built = modules[table].build_table(pos, made.get("lattice"), radius, cparams, mesh_edges(made))
            except ParamError as exc:
                problem(node, (table, exc.key), f"{node.path} ({table})", exc.key, str(exc))
                continue
            except ValueError as exc:
                problem(node, (table,), node.path, table, str(exc))
                continue
            built["a"] = built["a"] + offset
            built["b"] = built["b"] + offset
            topology.setdefault(table, []).append(built)
        for table, columns in (("faces", ("a", "b", "c")), ("cylinders", ("a", "b"))):
            cells = made.get(table)
            if cells is not None and len(cells):
                cells = np.asarray(cells, dtype=np.int64).reshape(-1, len(columns)) + offset
                part = {col: cells[:, k] for k, col in enumerate(columns)}
                part["node"] = np.full(len(cells), node_index, dtype=np.int32)
                topology.setdefault(table, []).append(part)
        chunk = dict(position=pos, velocity=vel, radius=radius, mass=mass,
                     fixed=np.full(n, fixed), material=np.full(n, materials.index(node.material)),
                     node=np.full(n, node_index))
        for name, value in field_values(defaults, node, mat).items():
            chunk[name] = np.full(n, value)
        chunks.append(chunk)
        offset += n
    return chunks, topology, problems


def build(config, registry):
    """Model and State for ``config``; geometry problems raise :class:`SceneError`."""
    rng = np.random.default_rng(config.scene["seed"])
    materials = list(config.materials)
    dynamics = bind_dynamics(config, registry)
    modules = {d.spec.table: d.module for d in dynamics if d.spec.form == "bond" and d.spec.table}
    chunks, topology, problems = make_particles(config, registry, rng, modules)
    if problems:
        raise SceneError(problems)
    offset = sum(len(c["position"]) for c in chunks)
    fields = tuple({f.name: f for d in reversed(dynamics) for f in d.spec.fields}.values())
    tables = {name: {col: np.concatenate([p[col] for p in parts]) for col in parts[0]}
              for name, parts in topology.items()}  # particle columns: ids (= the first rows)
    state = State(offset, fields, tables)
    for key in chunks[0] if chunks else ():
        state.arrays[key][:] = np.concatenate([c[key] for c in chunks])
    state.arrays["id"][:] = np.arange(offset)
    state.inv_mass[:] = np.where(state.fixed, 0.0, 1.0 / state.mass)
    state.velocity[state.fixed] = 0.0
    defaults = field_defaults(config, registry)
    per_material = {m: {name: config.materials[m].get(name) if config.materials[m].get(name) is not None else value
                        for name, value in defaults.items()} for m in materials}
    model = Model(config, tuple(dynamics), tuple(node_paths(config, registry)), tuple(materials), fields, per_material)
    return model, state


def node_paths(config, registry) -> list:
    """The scene's node paths, then those of the nodes controllers fill (an emitter's /NAME)."""
    paths = [n.path for n in config.nodes]
    for name, params in config.controllers:
        spec = registry.get("controller", name)
        if spec.makes_node and "/" + params[spec.makes_node] not in paths:
            paths.append("/" + params[spec.makes_node])
    return paths
