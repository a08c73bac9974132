"""Generators for particle nodes. Each returns ``positions`` in the node frame and, where the
particles sit on a cubic grid, their integer ``lattice`` coordinates (for lattice binders)."""
import numpy as np

from fisxkit.errors import ParamError


def _spacing(params, material):
    return params["spacing"] or 2.0 * material["radius"]


def _axis(count, spacing):
    return (np.arange(count) - (count - 1) / 2.0) * spacing


def _lattice(size, spacing, packing):
    """Centred lattice filling ``size``: (positions, lattice coords or None)."""
    size = np.asarray(size, dtype=np.float64)
    if packing == "cubic":
        counts = np.maximum(np.floor(size / spacing + 1e-9).astype(int), 1)
        k, j, i = np.meshgrid(*(np.arange(c) for c in counts[::-1]), indexing="ij")
        lattice = np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)  # x fastest: id = i + n(j + n k)
        pos = np.stack([_axis(c, spacing)[lattice[:, a]] for a, c in enumerate(counts)], axis=1)
        return pos, lattice
    # face-centred cubic with nearest-neighbour distance ``spacing``
    a = spacing * np.sqrt(2.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * a
    cells = np.maximum(np.ceil(size / a).astype(int) + 1, 1)
    k, j, i = np.meshgrid(*(np.arange(c) for c in cells[::-1]), indexing="ij")
    corners = np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1) * a
    pos = (corners[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    half = size / 2.0
    centre = (pos.max(axis=0) + pos.min(axis=0)) / 2.0
    # thinner than one layer (a/2) along an axis: centre a layer there instead, so the node
    # still makes one layer (as the cubic lattice does)
    thin = size < a / 2.0
    centre[thin] = np.round(centre[thin] / (a / 2.0)) * (a / 2.0)
    pos -= centre
    inside = np.all(np.abs(pos) <= half + 1e-9, axis=1)
    return pos[inside], None


def _lattice_count(size, spacing, packing) -> float:
    """Upper bound on the sites ``_lattice`` makes, computed in floats (never overflows)."""
    with np.errstate(over="ignore", invalid="ignore"):
        size = np.asarray(size, dtype=np.float64)
        if packing == "cubic":
            return float(np.prod(np.maximum(np.floor(size / spacing + 1e-9), 1.0)))
        a = spacing * np.sqrt(2.0)
        return 4.0 * float(np.prod(np.maximum(np.ceil(size / a) + 1.0, 1.0)))


def block_count(params, material) -> float:
    """Upper bound on a block's particles (the box lattice), from its parameters."""
    return _lattice_count(params["size"], _spacing(params, material), params["packing"])


def bed_count(params, material) -> float:
    spacing = _spacing(params, material)
    sx, sy, depth = params["size"]
    return _lattice_count((sx, sy, max(depth, spacing * 0.5)), spacing, params["packing"])


def particles_count(params, material) -> float:
    return float(len(params["points"])) if isinstance(params["points"], list) else 0.0


def _jitter(pos, params, rng):
    if params["jitter"]:
        pos = pos + rng.uniform(-params["jitter"], params["jitter"], size=pos.shape)
    return pos


def block(params, material, rng):
    spacing = _spacing(params, material)
    size = np.asarray(params["size"])
    if np.any(size <= 0):
        raise ParamError("size", f"size must be positive along every axis, got {list(params['size'])}")
    pos, lattice = _lattice(size, spacing, params["packing"])
    half = size / 2.0
    if params["shape"] == "sphere":
        keep = np.sum((pos / half) ** 2, axis=1) <= 1.0 + 1e-9
    elif params["shape"] == "cylinder":
        keep = np.sum((pos[:, :2] / half[:2]) ** 2, axis=1) <= 1.0 + 1e-9
    else:
        keep = slice(None)
    pos = pos[keep]
    out = {"positions": _jitter(pos, params, rng)}
    if lattice is not None:
        out["lattice"] = lattice[keep]
    return out


def bed(params, material, rng):
    spacing = _spacing(params, material)
    sx, sy, depth = params["size"]
    if sx <= 0 or sy <= 0 or depth < 0:
        raise ParamError("size", f"size must be positive along x and y and not negative along z, "
                                 f"got {list(params['size'])}")
    layers_depth = max(depth, spacing * 0.5)
    pos, lattice = _lattice((sx, sy, layers_depth), spacing, params["packing"])
    pos[:, 2] -= pos[:, 2].max()  # top layer's centres at z = 0
    out = {"positions": _jitter(pos, params, rng)}
    if lattice is not None:
        out["lattice"] = lattice
    return out


def particles(params, material, rng):
    points = _rows(params["points"], 3, "points")
    out = {"positions": points}
    for key, name, width in (("velocities", "velocities", 3), ("radii", "radius", 0), ("masses", "mass", 0)):
        if params[key] is not None:
            values = _rows(params[key], width, key)
            if len(values) != len(points):
                raise ParamError(key, f"{key} has {len(values)} entries but points has {len(points)}")
            if width == 0 and np.any(values <= 0):
                raise ParamError(key, f"every entry of {key} must be > 0")
            out[name] = values
    for key, width in (("faces", 3), ("cylinders", 2)):
        if params[key] is not None:
            out[key] = index_rows(params[key], width, key, len(points))
    return out


def index_rows(values, width, key, n):
    """Rows of ``width`` distinct particle indices below ``n``, or a ParamError on ``key``."""
    what = "[a, b, c] triples" if width == 3 else "[a, b] pairs"
    if not isinstance(values, list) or not all(
            isinstance(row, list) and len(row) == width and all(isinstance(i, int) and not isinstance(i, bool) for i in row)
            for row in values):
        raise ParamError(key, f"{key} must be a list of {what} of integer point indices")
    rows = np.asarray(values, dtype=np.int64).reshape(-1, width)
    bad = rows[(rows < 0) | (rows >= n)]
    if len(bad):
        raise ParamError(key, f"{key} name point {int(bad[0])}, but the node has points 0 to {n - 1}")
    if any(len(set(row)) < width for row in rows.tolist()):
        raise ParamError(key, f"each of the {key} must join {width} different points")
    return rows


def group(params, material, rng):
    return {"positions": np.empty((0, 3))}


def _rows(values, width, key):
    what = "[x, y, z] triples" if width else "numbers"
    if not _numbers_only(values):
        raise ParamError(key, f"{key} must be a list of {what}")
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParamError(key, f"{key} must be a list of {what}") from None
    if arr.size == 0:
        raise ParamError(key, f"{key} is empty; give at least one entry")
    if (width and (arr.ndim != 2 or arr.shape[1] != width)) or (not width and arr.ndim != 1):
        raise ParamError(key, f"{key} must be a list of {what}")
    if not np.all(np.isfinite(arr)):
        raise ParamError(key, f"{key} must hold finite numbers")
    return arr


def _numbers_only(values):
    """Nested lists whose leaves are all numbers (not text, not true/false)."""
    if isinstance(values, (list, tuple)):
        return all(_numbers_only(v) for v in values)
    return isinstance(values, (int, float, np.integer, np.floating)) and not isinstance(values, bool)
