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


def face_shadows(frame, chunk=256):
    """Shadow positions (k, 3) and radii (k,) (already scaled by :data:`DRAWN`) of ``frame``."""
    faces = frame.faces
    radius = frame.arrays["radius"]
    geometry = frame.geometry_vertices()
    who = np.flatnonzero(~frame.fixed & ~geometry)
    if not len(who) or not len(faces):
        return np.zeros((0, 3)), np.zeros(0)
    p, rp = frame.points[who], radius[who]
    best = np.full(len(who), np.inf)
    where = np.zeros((len(who), 3))
    rad = np.zeros(len(who))
    tri = frame.points[faces]  # (m, 3, 3)
    reach = rp.max() + radius[faces].max()
    for start in range(0, len(faces), chunk):
        t = tri[start:start + chunk]
        lo, hi = t.min(1) - reach, t.max(1) + reach
        near = np.all((p[:, None] >= lo[None]) & (p[:, None] <= hi[None]), axis=2)
        i, j = np.nonzero(near)
        if not len(i):
            continue
        q, w = closest_on_triangles(p[i], t[j, 0], t[j, 1], t[j, 2])
        rq = (w * radius[faces[start + j]]).sum(1)
        d = np.linalg.norm(p[i] - q, axis=1)
        k = np.flatnonzero(d < rp[i] + rq)
        order = k[np.lexsort((d[k], i[k]))]  # by particle, nearest first
        mine, first = np.unique(i[order], return_index=True)
        sel = order[first]
        better = d[sel] < best[mine]
        mine, sel = mine[better], sel[better]
        best[mine], where[mine], rad[mine] = d[sel], q[sel], rq[sel]
    hit = np.isfinite(best)
    return where[hit], rad[hit] * DRAWN
