"""Damped spring: F_A = -(k s + c ṡ) u, s = d - R, ṡ = (v_A - v_B)·u (analytic, not the paper's
finite difference). Tables: columns a, b (particle indices), rest, stiffness, damping."""
import numpy as np


def bond(d, ux, uy, uz, vn, rest, stiffness, damping):
    f = -(stiffness * (d - rest) + damping * vn)
    return f * ux, f * uy, f * uz


def potential_energy(state, constants, tables):
    t = tables.get("binders")
    if t is None or len(t["a"]) == 0:
        return 0.0
    d = np.linalg.norm(state.position[t["a"]] - state.position[t["b"]], axis=1)
    return float(0.5 * (t["stiffness"] * (d - t["rest"]) ** 2).sum())


_LATTICE_OFFSETS = [(1, 0, 0), (0, 1, 0), (0, 0, 1)]
_DIAGONAL_OFFSETS = [(1, 1, 0), (1, -1, 0), (1, 0, 1), (1, 0, -1), (0, 1, 1), (0, 1, -1),
                     (1, 1, 1), (1, 1, -1), (1, -1, 1), (1, -1, -1)]


def build_table(positions, lattice, radius, params, edges=None):
    """Binders of one node (indices local to the node); ``edges``: the generator's mesh edges."""
    from fisxkit.errors import ParamError  # a complaint about one key, located at its line

    n = len(positions)
    mode = params["connect"]
    if mode == "pairs":
        if params["pairs"] is None:
            raise ParamError("pairs", "connect: pairs needs a 'pairs' list [[a, b], ...]")
        pairs = params["pairs"]
        if not all(isinstance(p, (list, tuple)) and len(p) == 2
                   and all(isinstance(i, int) and not isinstance(i, bool) for i in p) for p in pairs):
            raise ParamError("pairs", "pairs must be a list of [a, b] pairs of integer particle indices")
        ab = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
        bad = np.unique(ab[(ab < 0) | (ab >= n)])
        if len(bad):
            raise ParamError("pairs", f"pairs name particle{'s' * (len(bad) > 1)} "
                             f"{', '.join(map(str, bad[:5]))}{' ...' if len(bad) > 5 else ''}, but the node "
                             f"has {n} particle{'s' * (n != 1)} (indices 0 to {n - 1})")
        if np.any(ab[:, 0] == ab[:, 1]):
            i = int(ab[ab[:, 0] == ab[:, 1]][0, 0])
            raise ParamError("pairs", f"pairs may not bind a particle to itself ([{i}, {i}])")
        key = np.sort(ab, axis=1)
        uniq, counts = np.unique(key, axis=0, return_counts=True)
        if np.any(counts > 1):
            a0, b0 = uniq[counts > 1][0]
            raise ParamError("pairs", f"pairs lists the binder between {a0} and {b0} more than once")
        a, b = ab[:, 0], ab[:, 1]
    elif mode == "edges":
        if edges is None or len(edges) == 0:
            raise ParamError("connect", "connect: edges needs a node with mesh edges (faces or cylinders: "
                             "a blanket, chain, mesh, box, ...); use connect: within")
        a, b = np.asarray(edges, dtype=np.int64).T
    elif mode == "lattice":
        if lattice is None:
            raise ParamError("connect", "connect: lattice needs a node on a cubic lattice (a block or bed "
                             "with packing: cubic); use connect: within")
        a, b = _lattice_pairs(lattice, params["diagonals"])
    else:
        distance = params["distance"] or 1.5 * 2.0 * float(np.mean(radius))
        a, b = pairs_within(positions, distance)
    if len(a) == 0:
        if mode == "pairs":
            raise ParamError("pairs", "pairs is empty: the binders connect no particles")
        if mode == "lattice":
            raise ParamError("connect", "the lattice binders connect no particles: the node has no "
                             "neighbouring lattice sites")
        raise ParamError("distance", f"the binders connect no particles: no two particles are closer than "
                         f"{distance:g} m; increase distance")
    rest = (np.full(len(a), params["rest"]) if params["rest"] is not None
            else np.linalg.norm(positions[a] - positions[b], axis=1))
    return {"a": a.astype(np.int64), "b": b.astype(np.int64), "rest": rest,
            "stiffness": np.full(len(a), params["stiffness"]), "damping": np.full(len(a), params["damping"])}


def _lattice_pairs(lattice, diagonals):
    lattice = np.asarray(lattice, dtype=np.int64)
    lo = lattice.min(axis=0)
    dims = lattice.max(axis=0) - lo + 3
    key = lambda c: ((c[:, 2] - lo[2] + 1) * dims[1] + (c[:, 1] - lo[1] + 1)) * dims[0] + (c[:, 0] - lo[0] + 1)
    keys = key(lattice)
    order = np.argsort(keys)
    sorted_keys = keys[order]
    a_all, b_all = [], []
    for off in _LATTICE_OFFSETS + (_DIAGONAL_OFFSETS if diagonals else []):
        k2 = key(lattice + np.asarray(off))
        pos = np.searchsorted(sorted_keys, k2)
        pos = np.minimum(pos, len(sorted_keys) - 1)
        hit = sorted_keys[pos] == k2
        a_all.append(np.nonzero(hit)[0])
        b_all.append(order[pos[hit]])
    return np.concatenate(a_all), np.concatenate(b_all)


def pairs_within(positions, distance):
    """All pairs (a < b) closer than ``distance``: a grid hash, each pair once."""
    cell = np.floor((positions - positions.min(axis=0)) / distance).astype(np.int64)
    dims = cell.max(axis=0) + 3
    key = lambda c: ((c[:, 2] + 1) * dims[1] + (c[:, 1] + 1)) * dims[0] + (c[:, 0] + 1)
    keys = key(cell)
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    a_all, b_all = [], []
    offsets = [(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)]
    for off in offsets:
        k2 = key(cell + np.asarray(off))
        lo = np.searchsorted(sorted_keys, k2, "left")
        hi = np.searchsorted(sorted_keys, k2, "right")
        counts = hi - lo
        a = np.repeat(np.arange(len(positions)), counts)
        starts = np.repeat(lo - np.cumsum(counts) + counts, counts)
        b = order[np.arange(len(a)) + starts]
        keep = (a < b) & (np.sum((positions[a] - positions[b]) ** 2, axis=1) < distance * distance)
        a_all.append(a[keep])
        b_all.append(b[keep])
    return np.concatenate(a_all), np.concatenate(b_all)


def time_step(state, constants, tables):
    """Binder: min over binders of sqrt(μ/k) (μ the pair's reduced mass; a fixed end counts as
    infinitely heavy)."""
    t = tables.get("binders")
    if t is None or len(t["a"]) == 0:
        return {}
    inv_mu = state.inv_mass[t["a"]] + state.inv_mass[t["b"]]
    live = (inv_mu > 0) & (t["stiffness"] > 0)
    if not live.any():
        return {}
    return {"binder": float(np.sqrt(1.0 / (inv_mu[live] * t["stiffness"][live])).min())}
