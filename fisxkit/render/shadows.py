"""Shadow particles for pictures: where free particles touch faces and cylinders.

The .vtp frames hold no shadow particles (the kernels make them on the fly each step), so
they are recomputed here in NumPy, after the face and cylinder dynamics' rule: a free particle
within contact of a face or cylinder (distance from its centre to the closest point of the
triangle or segment less than its radius plus the geometry's radius there, interpolated from
the vertices) has a shadow at that closest point. Each particle shows one shadow, on its
nearest face or cylinder (the kernel counts a contact shared by pieces of one mesh once;
particles touching two separate meshes show only one here).
"""
from __future__ import annotations

import numpy as np

DRAWN = 0.5  # shadows are drawn at this fraction of their radius, so the face stays visible


def closest_on_triangles(p, a, b, c):
    """Closest points of triangles (a, b, c) to points ``p`` (all (k, 3)), and their barycentric
    weights (k, 3) (Ericson, Real-Time Collision Detection, 5.1.5)."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp = p - b
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    cp = p - c
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    w = np.zeros((len(p), 3))
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v, u = vb / denom, vc / denom  # interior: weights (1 - v - u, v, u)
        w[:] = np.stack([1 - v - u, v, u], 1)
        # edges (checked before vertices, which override them)
        e_bc = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        w[e_bc] = np.stack([np.zeros_like(t), 1 - t, t], 1)[e_bc]
        e_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t = d2 / (d2 - d6)
        w[e_ac] = np.stack([1 - t, np.zeros_like(t), t], 1)[e_ac]
        e_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t = d1 / (d1 - d3)
        w[e_ab] = np.stack([1 - t, t, np.zeros_like(t)], 1)[e_ab]
    for k, m in enumerate(((d1 <= 0) & (d2 <= 0), (d3 >= 0) & (d4 <= d3), (d6 >= 0) & (d5 <= d6))):
        w[m] = np.eye(3)[k]
    w = np.nan_to_num(w)
    return w[:, :1] * a + w[:, 1:2] * b + w[:, 2:] * c, w


def _candidates(p, lo, hi):
    """Pairs (particle i, triangle j) with point ``p[i]`` inside box ``lo[j]..hi[j]``: particles
    binned in a grid whose cells are at least as large as any box, so each box meets at most
    2 x 2 x 2 cells."""
    cell = max(float((hi - lo).max()), 1e-9)
    origin = np.minimum(p.min(axis=0), lo.min(axis=0))
    pc = np.floor((p - origin) / cell).astype(np.int64)
    dims = np.maximum(pc.max(axis=0), np.floor((hi.max(axis=0) - origin) / cell).astype(np.int64)) + 2
    key = np.ravel_multi_index(pc.T, dims)
    order = np.argsort(key, kind="stable")
    sorted_key = key[order]
    first = np.floor((lo - origin) / cell).astype(np.int64)
    i_all, j_all = [], []
    for off in np.ndindex(2, 2, 2):
        k = np.ravel_multi_index((first + off).T, dims)
        a, b = np.searchsorted(sorted_key, k, "left"), np.searchsorted(sorted_key, k, "right")
        counts = b - a
        j = np.repeat(np.arange(len(lo)), counts)
        starts = np.repeat(a - np.cumsum(counts) + counts, counts)
        i_all.append(order[np.arange(len(j)) + starts])
        j_all.append(j)
    i, j = np.concatenate(i_all), np.concatenate(j_all)
    inside = np.all((p[i] >= lo[j]) & (p[i] <= hi[j]), axis=1)
    return i[inside], j[inside]


def closest_on_segments(p, a, b):
    """Closest points of segments ab to points ``p`` (all (k, 3)), and their weights (k, 2)."""
    e = b - a
    ee = (e * e).sum(1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(np.nan_to_num(((p - a) * e).sum(1) / ee), 0.0, 1.0)  # a zero-length segment: its end a
    w = np.stack([1 - t, t], 1)
    return a + t[:, None] * e, w


def _contacts(frame, who, cells, closest):
    """(particle, contact point, contact radius, distance) of every touching (particle, cell)
    pair of ``frame``'s ``cells`` (faces or cylinders), for the particles ``who``."""
    radius = frame.arrays["radius"]
    p, rp = frame.points[who], radius[who]
    corners = frame.points[cells]  # (m, k, 3)
    reach = rp.max() + radius[cells].max()
    i, j = _candidates(p, corners.min(1) - reach, corners.max(1) + reach)
    q, w = closest(p[i], *(corners[j, c] for c in range(cells.shape[1])))
    rq = (w * radius[cells[j]]).sum(1)
    d = np.linalg.norm(p[i] - q, axis=1)
    k = np.flatnonzero(d < rp[i] + rq)
    return i[k], q[k], rq[k], d[k]


def shadows(frame):
    """Shadow positions (k, 3) and radii (k,) (already scaled by :data:`DRAWN`) of ``frame``:
    one for each free particle touching a face or a cylinder, on the nearest."""
    who = np.flatnonzero(~frame.fixed & ~frame.geometry_vertices())
    found = [_contacts(frame, who, cells, closest) for cells, closest in
             ((frame.faces, closest_on_triangles), (frame.cylinders, closest_on_segments)) if len(cells) and len(who)]
    if not found:
        return np.zeros((0, 3)), np.zeros(0)
    i, q, rq, d = (np.concatenate(parts) for parts in zip(*found))
    order = np.lexsort((d, i))  # by particle, nearest first
    _, first = np.unique(i[order], return_index=True)
    sel = order[first]
    return q[sel], rq[sel] * DRAWN
