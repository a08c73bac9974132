"""Shadow particles for pictures: where fluid particles touch faces.

The .vtp frames hold no shadow particles (the kernels make them on the fly each step), so
they are recomputed here in NumPy, after the face dynamic's rule: a free particle within
contact of a face (distance from its centre to the closest point of the triangle less than
its radius plus the face's radius there, barycentrically interpolated) has a shadow at that
closest point. Each particle shows one shadow, on its nearest face (the kernel counts a contact
shared by faces of one mesh once; particles touching two separate meshes show only one here).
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


def face_shadows(frame):
    """Shadow positions (k, 3) and radii (k,) (already scaled by :data:`DRAWN`) of ``frame``."""
    faces = frame.faces
    radius = frame.arrays["radius"]
    who = np.flatnonzero(~frame.fixed & ~frame.geometry_vertices())
    if not len(who) or not len(faces):
        return np.zeros((0, 3)), np.zeros(0)
    p, rp = frame.points[who], radius[who]
    tri = frame.points[faces]  # (m, 3, 3)
    reach = rp.max() + radius[faces].max()
    i, j = _candidates(p, tri.min(1) - reach, tri.max(1) + reach)
    q, w = closest_on_triangles(p[i], tri[j, 0], tri[j, 1], tri[j, 2])
    rq = (w * radius[faces[j]]).sum(1)
    d = np.linalg.norm(p[i] - q, axis=1)
    k = np.flatnonzero(d < rp[i] + rq)
    order = k[np.lexsort((d[k], i[k]))]  # by particle, nearest first
    _, first = np.unique(i[order], return_index=True)
    sel = order[first]  # each touching particle's nearest face
    return q[sel], rq[sel] * DRAWN
