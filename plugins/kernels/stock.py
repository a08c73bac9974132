"""Stock geometry: surfaces of faces and chains of cylinders whose vertices are particles.

Every generator returns ``positions`` (node frame), ``faces`` (triangles of local indices,
counter-clockwise seen from outside) and/or ``cylinders`` (segments); a node's binders may
follow their edges (``binders: {connect: edges}``). Coincident vertices are merged.
"""
import math

import numpy as np

from fisxkit.errors import ParamError


def _merge(points, cells, tol):
    """Merge points closer than ``tol`` (grid rounding); returns (points, cells remapped)."""
    key = np.round(points / tol).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    remap = np.empty(len(first), np.int64)
    remap[order] = np.arange(len(first))
    return points[first[order]], remap[inverse.ravel()][cells]


def _grid_faces(nu, nv, offset=0):
    """Two triangles per cell of an nu x nv vertex grid (row-major, u fastest)."""
    i, j = np.meshgrid(np.arange(nu - 1), np.arange(nv - 1), indexing="xy")
    a = (j * nu + i).ravel() + offset
    b, c, d = a + 1, a + nu + 1, a + nu
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


def _count(length, spacing):
    return max(int(round(length / spacing)), 1) + 1


def _bound(length, spacing) -> float:
    """``_count`` in floats: never overflows, for estimates."""
    with np.errstate(over="ignore", invalid="ignore"):
        return max(float(np.round(np.float64(length) / spacing)), 1.0) + 1.0


def sheet_count(params, material) -> float:
    """Terrain, blanket: vertices of one grid over size x, y (an upper bound, in floats)."""
    spacing = _spacing(params, material)
    return _bound(params["size"][0], spacing) * _bound(params["size"][1], spacing)


def box_count(params, material) -> float:
    """Box, tray: vertices of the six sides (an upper bound)."""
    spacing = _spacing(params, material)
    x, y, z = (_bound(v, spacing) for v in params["size"])
    return 2 * (x * y + x * z + y * z)


def funnel_count(params, material) -> float:
    spacing = _spacing(params, material)
    r = max(params["bottom_radius"], params["top_radius"])
    return max(2 * math.pi * r / spacing + 1, 6.0) * _bound(math.hypot(params["height"], r), spacing)


def chain_count(params, material) -> float:
    return params["links"] + 1.0


def winged_count(params, material) -> float:
    """Body rings of 8, two wings and a fin, each at most span x span vertices."""
    spacing, L = _spacing(params, material), params["length"]
    return 8 * max(_bound(L, spacing), 4.0) + 3 * max(_bound(0.55 * L, spacing), 2.0) ** 2


def _spacing(params, material):
    return params["spacing"] or 2.0 * material["radius"]


def _box_sides(size, spacing, sides):
    sx, sy, sz = (float(v) for v in size)
    pts, faces, offset = [], [], 0
    # each side: origin, u axis, v axis (u x v points outward)
    table = {
        "bottom": ((-sx / 2, -sy / 2, -sz / 2), (0, sy, 0), (sx, 0, 0)),
        "top": ((-sx / 2, -sy / 2, sz / 2), (sx, 0, 0), (0, sy, 0)),
        "south": ((-sx / 2, -sy / 2, -sz / 2), (sx, 0, 0), (0, 0, sz)),
        "north": ((-sx / 2, sy / 2, -sz / 2), (0, 0, sz), (sx, 0, 0)),
        "west": ((-sx / 2, -sy / 2, -sz / 2), (0, 0, sz), (0, sy, 0)),
        "east": ((sx / 2, -sy / 2, -sz / 2), (0, sy, 0), (0, 0, sz)),
    }
    for side in sides:
        o, u, v = (np.asarray(x, dtype=np.float64) for x in table[side])
        nu, nv = _count(np.linalg.norm(u), spacing), _count(np.linalg.norm(v), spacing)
        s, t = np.meshgrid(np.linspace(0, 1, nu), np.linspace(0, 1, nv), indexing="xy")
        pts.append(o + s.ravel()[:, None] * u + t.ravel()[:, None] * v)
        faces.append(_grid_faces(nu, nv, offset))
        offset += nu * nv
    return _merge(np.concatenate(pts), np.concatenate(faces), spacing * 1e-3)


def _check_size(params, key="size"):
    if any(v <= 0 for v in params[key]):
        raise ParamError(key, f"{key} must be positive along every axis, got {list(params[key])}")


def box(params, material, rng):
    """A closed box surface of faces, centred on the node."""
    _check_size(params)
    pts, faces = _box_sides(params["size"], _spacing(params, material),
                            ("bottom", "top", "south", "north", "west", "east"))
    return {"positions": pts, "faces": faces}


def tray(params, material, rng):
    """An open-topped box: floor at z = 0, walls up to the height size[2]."""
    _check_size(params)
    pts, faces = _box_sides(params["size"], _spacing(params, material), ("bottom", "south", "north", "west", "east"))
    pts[:, 2] += params["size"][2] / 2
    return {"positions": pts, "faces": faces}


def funnel(params, material, rng):
    """A frustum open at both ends: radius ``bottom_radius`` at z = 0, ``top_radius`` at z = height."""
    r0, r1, h = params["bottom_radius"], params["top_radius"], params["height"]
    spacing = _spacing(params, material)
    around = max(int(math.ceil(2 * math.pi * max(r0, r1) / spacing)), 6)
    rings = _count(math.hypot(h, r1 - r0), spacing)
    theta = np.linspace(0, 2 * math.pi, around, endpoint=False)
    pts = []
    for k in range(rings):
        s = k / (rings - 1)
        r, z = r0 + s * (r1 - r0), s * h
        pts.append(np.stack([r * np.cos(theta), r * np.sin(theta), np.full(around, z)], 1))
    pts = np.concatenate(pts)
    faces = []
    for k in range(rings - 1):
        for i in range(around):
            a, b = k * around + i, k * around + (i + 1) % around
            faces += [(a, b, b + around), (a, b + around, a + around)]
    return {"positions": pts, "faces": np.asarray(faces, np.int64)}


def l_membrane(m=16):
    """First eigenmode of the L-shaped membrane (the MATLAB logo) on [-1, 1]^2 without the
    quadrant x > 0, y < 0: 5-point Laplacian, Dirichlet edges, dense symmetric eigensolve.
    Returns (axis, values) with values on the (2m + 1)^2 grid, maximum 1, zero outside the L."""
    axis = np.linspace(-1.0, 1.0, 2 * m + 1)
    x, y = np.meshgrid(axis, axis, indexing="xy")
    inside = (np.abs(x) < 1 - 1e-12) & (np.abs(y) < 1 - 1e-12) & ~((x > -1e-12) & (y < 1e-12))
    index = -np.ones(x.shape, np.int64)
    index[inside] = np.arange(inside.sum())
    n = int(inside.sum())
    lap = np.zeros((n, n))
    for (j, i), k in np.ndenumerate(index):
        if k < 0:
            continue
        lap[k, k] = 4.0
        for dj, di in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            q = index[j + dj, i + di]
            if q >= 0:
                lap[k, q] = -1.0
    _, vectors = np.linalg.eigh(lap)
    mode = vectors[:, 0]
    mode = mode / mode[np.argmax(np.abs(mode))]
    values = np.zeros(x.shape)
    values[inside] = mode
    return axis, values


def _height_function(name, x, y):
    """Named height functions on [-1, 1]^2 (dimensionless, about unit amplitude)."""
    if name == "l-membrane":
        axis, values = l_membrane()
        return _bilinear(axis, values, x, y)
    if name == "peaks":  # MATLAB's peaks, scaled from [-3, 3]^2 to [-1, 1]^2 and by 1/8
        X, Y = 3 * x, 3 * y
        z = (3 * (1 - X) ** 2 * np.exp(-X ** 2 - (Y + 1) ** 2) - 10 * (X / 5 - X ** 3 - Y ** 5) *
             np.exp(-X ** 2 - Y ** 2) - np.exp(-(X + 1) ** 2 - Y ** 2) / 3)
        return z / 8.0
    if name == "bowl":
        return x ** 2 + y ** 2
    return np.zeros_like(x)  # flat


def _bilinear(axis, values, x, y):
    n = len(axis)
    fx = np.clip((x - axis[0]) / (axis[-1] - axis[0]) * (n - 1), 0, n - 1 - 1e-9)
    fy = np.clip((y - axis[0]) / (axis[-1] - axis[0]) * (n - 1), 0, n - 1 - 1e-9)
    i, j = fx.astype(int), fy.astype(int)
    tx, ty = fx - i, fy - j
    return ((1 - tx) * (1 - ty) * values[j, i] + tx * (1 - ty) * values[j, i + 1] +
            (1 - tx) * ty * values[j + 1, i] + tx * ty * values[j + 1, i + 1])


def terrain(params, material, rng):
    """A heightfield of faces over ``size`` (x, y), heights ``height`` times a named function
    or a grayscale image (PNG via matplotlib, or .npy)."""
    sx, sy = params["size"][0], params["size"][1]
    if sx <= 0 or sy <= 0:
        raise ParamError("size", f"size must be positive along x and y, got {list(params['size'])}")
    spacing = _spacing(params, material)
    nu, nv = _count(sx, spacing), _count(sy, spacing)
    u, v = np.meshgrid(np.linspace(-1, 1, nu), np.linspace(-1, 1, nv), indexing="xy")
    if params["image"] is not None:
        z = _image_heights(params["image"], u, v)
    else:
        z = _height_function(params["function"], u, v)
    pts = np.stack([u.ravel() * sx / 2, v.ravel() * sy / 2, params["height"] * z.ravel()], 1)
    return {"positions": pts, "faces": _grid_faces(nu, nv)}


def _image_heights(path, u, v):
    from fisxkit.files import IMAGE_PIXELS, InputError, load_npy, png_size
    try:
        if str(path).endswith(".npy"):
            img = load_npy(path, "height image", limit=8 * IMAGE_PIXELS)
        else:
            png_size(path, "height image")
            import matplotlib.image
            img = matplotlib.image.imread(path, format="png")
    except InputError as exc:
        raise ParamError("image", str(exc)) from None
    except ImportError:
        raise ParamError("image", "reading a PNG height image needs matplotlib (pip install matplotlib); "
                                  "or give the heights as a .npy array") from None
    except Exception as exc:  # the PNG decoder raises many kinds for a damaged file
        raise ParamError("image", f"cannot read the height image {path}: {str(exc)[:200]}") from None
    if img.dtype.kind not in "biuf":
        raise ParamError("image", f"the height image {path} holds {img.dtype} values, not numbers")
    img = np.asarray(img, dtype=np.float64)
    if not np.all(np.isfinite(img)):
        raise ParamError("image", f"the height image {path} holds non-finite heights (NaN or infinite)")
    if img.ndim == 3:
        img = img[..., :3].mean(axis=2)
    if img.ndim != 2 or min(img.shape) < 2:
        raise ParamError("image", f"the height image {path} must be a 2-D grayscale image")
    img = (img - img.min()) / (np.ptp(img) or 1.0)
    img = img[::-1]  # image rows run top to bottom
    ny, nx = img.shape
    ax_x, ax_y = np.linspace(-1, 1, nx), np.linspace(-1, 1, ny)
    fx = np.interp(u, ax_x, np.arange(nx))
    fy = np.interp(v, ax_y, np.arange(ny))
    i, j = np.minimum(fx.astype(int), nx - 2), np.minimum(fy.astype(int), ny - 2)
    tx, ty = fx - i, fy - j
    return ((1 - tx) * (1 - ty) * img[j, i] + tx * (1 - ty) * img[j, i + 1] +
            (1 - tx) * ty * img[j + 1, i] + tx * ty * img[j + 1, i + 1])


def blanket(params, material, rng):
    """A flat grid of particles in the node's xy plane linked by faces and cylinders (every grid
    edge); give it ``binders: {connect: edges}`` to hold its shape."""
    sx, sy = params["size"][0], params["size"][1]
    if sx <= 0 or sy <= 0:
        raise ParamError("size", f"size must be positive along x and y, got {list(params['size'])}")
    spacing = _spacing(params, material)
    nu, nv = _count(sx, spacing), _count(sy, spacing)
    u, v = np.meshgrid(np.linspace(-sx / 2, sx / 2, nu), np.linspace(-sy / 2, sy / 2, nv), indexing="xy")
    pts = np.stack([u.ravel(), v.ravel(), np.zeros(nu * nv)], 1)
    faces = _grid_faces(nu, nv)
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
    out = {"positions": pts}
    if params["faces"]:
        out["faces"] = faces
    if params["cylinders"]:
        out["cylinders"] = edges
    return out


def chain(params, material, rng):
    """A rope: ``links`` cylinders along x from the node origin, ``spacing`` apart."""
    spacing = _spacing(params, material)
    n = params["links"] + 1
    pts = np.stack([np.arange(n) * spacing, np.zeros(n), np.zeros(n)], 1)
    return {"positions": pts, "cylinders": np.stack([np.arange(n - 1), np.arange(1, n)], 1)}


def mesh(params, material, rng):
    """A mesh file read with trimesh (OBJ, STL, PLY, OFF, GLB): vertices become particles,
    triangles faces and (``cylinders: true``) edges cylinders; ``scale`` sizes it."""
    from fisxkit.files import MESH_BYTES, InputError, regular_file
    try:
        regular_file(params["file"], "mesh file", MESH_BYTES)
        import trimesh
        loaded = trimesh.load(params["file"], force="mesh", process=True)
    except InputError as exc:
        raise ParamError("file", str(exc)) from None
    except Exception as exc:  # trimesh raises many kinds for unreadable files
        raise ParamError("file", f"cannot read the mesh {params['file']}: {str(exc)[:200]}") from None
    if len(loaded.faces) == 0:
        raise ParamError("file", f"the mesh {params['file']} has no triangles")
    if not np.all(np.isfinite(loaded.vertices)):
        raise ParamError("file", f"the mesh {params['file']} has non-finite vertex coordinates")
    pts = np.asarray(loaded.vertices, dtype=np.float64) * params["scale"]
    out = {"positions": pts, "faces": np.asarray(loaded.faces, np.int64)}
    if params["cylinders"]:
        out["cylinders"] = np.asarray(loaded.edges_unique, np.int64)
    return out


def winged(params, material, rng):
    """A procedural winged model (the paper's flight scenes): a body of faces around the x axis,
    two swept wings and a tail fin, all faces, nose at +x. ``length`` sets the size."""
    L = params["length"]
    spacing = _spacing(params, material)
    around = 8
    rings = max(_count(L, spacing), 4)
    s = np.linspace(0, 1, rings)
    radius = 0.09 * L * np.sin(np.pi * np.clip(s, 0.02, 0.98)) ** 0.7
    theta = np.linspace(0, 2 * np.pi, around, endpoint=False)
    body = np.concatenate([np.stack([np.full(around, (si - 0.5) * L), r * np.cos(theta), r * np.sin(theta)], 1)
                           for si, r in zip(s, radius)])
    faces = []
    for k in range(rings - 1):
        for i in range(around):
            a, b = k * around + i, k * around + (i + 1) % around
            faces += [(a, b + around, b), (a, a + around, b + around)]
    pts = [body]
    offset = len(body)

    def surface(corners, nu, nv):
        nonlocal offset
        c = np.asarray(corners, dtype=np.float64)
        g, h = np.meshgrid(np.linspace(0, 1, nu), np.linspace(0, 1, nv), indexing="xy")
        g, h = g.ravel()[:, None], h.ravel()[:, None]
        p = (1 - g) * (1 - h) * c[0] + g * (1 - h) * c[1] + g * h * c[2] + (1 - g) * h * c[3]
        pts.append(p)
        faces.extend(map(tuple, _grid_faces(nu, nv, offset)))
        offset += len(p)

    span, chord = 0.55 * L, 0.22 * L
    nu, nv = max(_count(span, spacing), 2), max(_count(chord, spacing), 2)
    for side in (1, -1):  # wings: root at the body, swept back
        surface([(0.1 * L, 0, 0), (-0.05 * L, side * span, 0.03 * L),
                 (-0.05 * L - chord, side * span, 0.03 * L), (0.1 * L - chord, 0, 0)], nv, nu)
    fin = 0.18 * L
    surface([(-0.32 * L, 0, 0.02 * L), (-0.5 * L, 0, 0.02 * L), (-0.52 * L, 0, fin), (-0.42 * L, 0, fin)],
            max(_count(0.18 * L, spacing), 2), max(_count(fin, spacing), 2))
    pts, faces = _merge(np.concatenate(pts), np.asarray(faces, np.int64), spacing * 1e-3)
    return {"positions": pts, "faces": faces}
