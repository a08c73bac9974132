"""Shadow particles: closest points on triangles and segments, and which contact counts.

The geometry functions are numba-jitted (they call each other); the fused kernels call them and
tests call them directly. Degenerate triangles (zero area) and zero-length segments never
divide by zero.

Closest point on a triangle (Ericson, Real-Time Collision Detection, 5.1.5): the region of the
answer is 0 (interior), 1, 2, 3 (edges ab, bc, ca) or 4, 5, 6 (vertices a, b, c); weights are
the barycentric coordinates of the point. Contact ownership: a contact on an edge or vertex
shared by several faces of a mesh counts once, for the lowest-numbered face among those whose
own closest point is that same point; if any sharing face has a closer point of its own, that
face's contact is the mesh's contact and this one does not count. Which feature a point is on
is read from its weights with a tolerance (``feature``), so round-off never makes two faces
both count a point above their shared edge, nor neither.

Every function here is compiled with fast math: numba gives a function first compiled inside
a fast-math kernel that kernel's flags, and keeps them (numba issue 7168), so without its own
the same call would round one way or the other depending on what compiled it first.
"""
import math

import numpy as np
from numba import njit

EPS = 1e-300
ON_EDGE = 1e-9  # a weight (of one) this small puts a contact on the edge or vertex: round-off


def constants(params):
    return {"self_contact": 1.0 if params["self_contact"] else 0.0}


@njit(cache=True, fastmath=True)
def _seg(px, py, pz, ax, ay, az, bx, by, bz):
    """Closest point on segment ab: (t, x, y, z); t = 0 for a zero-length segment."""
    ex, ey, ez = bx - ax, by - ay, bz - az
    ee = ex * ex + ey * ey + ez * ez
    t = 0.0
    if ee > EPS:
        t = ((px - ax) * ex + (py - ay) * ey + (pz - az) * ez) / ee
        t = min(max(t, 0.0), 1.0)
    return t, ax + t * ex, ay + t * ey, az + t * ez


@njit(cache=True, fastmath=True)
def closest_on_segment(px, py, pz, ax, ay, az, bx, by, bz):
    """(x, y, z, t, region): region 0 interior, 4 at a (t = 0), 5 at b (t = 1)."""
    t, x, y, z = _seg(px, py, pz, ax, ay, az, bx, by, bz)
    region = 4 if t <= 0.0 else (5 if t >= 1.0 else 0)
    return x, y, z, t, region


@njit(cache=True, fastmath=True)
def closest_on_triangle(px, py, pz, ax, ay, az, bx, by, bz, cx, cy, cz):
    """(x, y, z, wa, wb, wc, region) of the point of triangle abc closest to p."""
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    apx, apy, apz = px - ax, py - ay, pz - az
    nx, ny, nz = aby * acz - abz * acy, abz * acx - abx * acz, abx * acy - aby * acx
    area2 = nx * nx + ny * ny + nz * nz
    scale = (abx * abx + aby * aby + abz * abz) + (acx * acx + acy * acy + acz * acz)
    if area2 <= 1e-24 * scale * scale or scale <= EPS:
        # degenerate: the closest of the three edges
        t1, x1, y1, z1 = _seg(px, py, pz, ax, ay, az, bx, by, bz)
        t2, x2, y2, z2 = _seg(px, py, pz, bx, by, bz, cx, cy, cz)
        t3, x3, y3, z3 = _seg(px, py, pz, cx, cy, cz, ax, ay, az)
        d1 = (px - x1) ** 2 + (py - y1) ** 2 + (pz - z1) ** 2
        d2 = (px - x2) ** 2 + (py - y2) ** 2 + (pz - z2) ** 2
        d3 = (px - x3) ** 2 + (py - y3) ** 2 + (pz - z3) ** 2
        if d1 <= d2 and d1 <= d3:
            return x1, y1, z1, 1.0 - t1, t1, 0.0, (4 if t1 <= 0.0 else (5 if t1 >= 1.0 else 1))
        if d2 <= d3:
            return x2, y2, z2, 0.0, 1.0 - t2, t2, (5 if t2 <= 0.0 else (6 if t2 >= 1.0 else 2))
        return x3, y3, z3, t3, 0.0, 1.0 - t3, (6 if t3 <= 0.0 else (4 if t3 >= 1.0 else 3))
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az, 1.0, 0.0, 0.0, 4
    bpx, bpy, bpz = px - bx, py - by, pz - bz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return bx, by, bz, 0.0, 1.0, 0.0, 5
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return ax + v * abx, ay + v * aby, az + v * abz, 1.0 - v, v, 0.0, 1
    cpx, cpy, cpz = px - cx, py - cy, pz - cz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return cx, cy, cz, 0.0, 0.0, 1.0, 6
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return ax + w * acx, ay + w * acy, az + w * acz, 1.0 - w, 0.0, w, 3
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return bx + w * (cx - bx), by + w * (cy - by), bz + w * (cz - bz), 0.0, 1.0 - w, w, 2
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    return ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w, 1.0 - v - w, v, w, 0


@njit(cache=True, fastmath=True)
def closest_between_segments(p1x, p1y, p1z, q1x, q1y, q1z, p2x, p2y, p2z, q2x, q2y, q2z):
    """Parameters (s, t) of the closest points p1 + s (q1 - p1) and p2 + t (q2 - p2)
    (Ericson 5.1.9); parallel and zero-length segments handled."""
    d1x, d1y, d1z = q1x - p1x, q1y - p1y, q1z - p1z
    d2x, d2y, d2z = q2x - p2x, q2y - p2y, q2z - p2z
    rx, ry, rz = p1x - p2x, p1y - p2y, p1z - p2z
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    if a <= EPS and e <= EPS:
        return 0.0, 0.0
    if a <= EPS:
        return 0.0, min(max(f / e, 0.0), 1.0)
    c = d1x * rx + d1y * ry + d1z * rz
    if e <= EPS:
        return min(max(-c / a, 0.0), 1.0), 0.0
    b = d1x * d2x + d1y * d2y + d1z * d2z
    denom = a * e - b * b
    s = 0.0
    if denom > 1e-12 * a * e:
        s = min(max((b * f - c * e) / denom, 0.0), 1.0)
    t = (b * s + f) / e
    if t < 0.0:
        t = 0.0
        s = min(max(-c / a, 0.0), 1.0)
    elif t > 1.0:
        t = 1.0
        s = min(max((b - c) / a, 0.0), 1.0)
    return s, t


@njit(cache=True, fastmath=True)
def feature(wa, wb, wc):
    """The region of a closest point from its weights, a weight at most ``ON_EDGE`` counting as
    zero: 0 interior, 1, 2, 3 edges ab, bc, ca, 4, 5, 6 vertices a, b, c. Round-off (of the
    arithmetic, or of fast-math contractions) puts a point above a shared edge inside one face
    or both by about 1e-16; from the weights, every face sharing it finds the same edge."""
    za, zb, zc = wa <= ON_EDGE, wb <= ON_EDGE, wc <= ON_EDGE
    if za + zb + zc == 0:
        return 0
    if za + zb + zc == 1:
        return 2 if za else (3 if zb else 1)
    return 4 if not za else (5 if not zb else 6)


@njit(cache=True, fastmath=True)
def face_counts(f, wa, wb, wc, qx, qy, qz, tri, vert_start, vert_faces, pos, rank):
    """Whether face f's contact, at weights (wa, wb, wc) of its vertices, counts for the
    particle at q: a contact on an edge or vertex counts unless a face sharing it finds another
    feature of its own (a closer point), and then for the lowest-numbered face that finds the
    same feature."""
    return face_counts_known(f, wa, wb, wc, qx, qy, qz, tri, vert_start, vert_faces, pos, rank, _NONE, 0, 0, _NONE)


_NONE = np.empty(0, np.int64)


@njit(cache=True, fastmath=True)
def face_counts_known(f, wa, wb, wc, qx, qy, qz, tri, vert_start, vert_faces, pos, rank, faces, k0, k1, features):
    """``face_counts``, reading the feature a sharing face g finds for q from ``features[k - k0]``
    where ``faces[k] == g`` for some k in [k0, k1) and that value is not negative (a row's
    listed faces, whose closest points the caller found already); any other g's is computed."""
    region = feature(wa, wb, wc)
    if region == 0:
        return True
    if region <= 3:
        u = tri[f, region - 1]
        v = tri[f, region % 3]
    else:
        u = tri[f, region - 4]
        v = -1
    for e in range(vert_start[u], vert_start[u + 1]):
        g = vert_faces[e]
        if g == f:
            continue
        if v >= 0 and tri[g, 0] != v and tri[g, 1] != v and tri[g, 2] != v:
            continue  # shares only the vertex u, not the edge uv
        rg = -1
        for k in range(k0, k1):
            if faces[k] == g:
                rg = features[k - k0]
                break
        if rg < 0:
            a, b, c = rank[tri[g, 0]], rank[tri[g, 1]], rank[tri[g, 2]]
            ga, gb, gc, wga, wgb, wgc, _ = closest_on_triangle(
                qx, qy, qz, pos[a, 0], pos[a, 1], pos[a, 2], pos[b, 0], pos[b, 1], pos[b, 2], pos[c, 0], pos[c, 1], pos[c, 2])
            rg = feature(wga, wgb, wgc)
        if rg == 0:
            return False  # g's point is inside it: closer
        if rg <= 3:
            s, t = tri[g, rg - 1], tri[g, rg % 3]
            same = v >= 0 and ((s == u and t == v) or (s == v and t == u))
        else:
            same = v < 0 and tri[g, rg - 4] == u
        if not same:
            return False  # g has a closer point of its own: the contact is g's
        if g < f:
            return False  # the same point: the lowest-numbered face counts it
    return True


@njit(cache=True, fastmath=True, inline="always")
def feature_key(region, a, b, c):
    """One number for the edge (``region`` 1-3) or vertex (4-6) of face abc a point lies on: the
    same for every face that has that edge or vertex (vertex numbers below 2**31)."""
    if region <= 3:
        s = a if region == 1 else (b if region == 2 else c)
        t = b if region == 1 else (c if region == 2 else a)
        return (min(s, t) << 32) | (max(s, t) + 1)
    return (a if region == 4 else (b if region == 5 else c)) << 32


@njit(cache=True, fastmath=True, inline="always")
def listed_face_counts(k, m, keys, faces, k0, f, shared):
    """``face_counts`` for the k-th of a row's m listed faces (``f = faces[k0 + k]``), its point
    on an edge or vertex of the mesh (``keys[k]``, ``feature_key``) that ``shared`` other faces
    have, when all of those are listed (the particle is a vertex of none): it counts when every
    one of them found the same point and f is the lowest-numbered."""
    key = keys[k]
    found = 0
    lowest = f
    for j in range(m):  # branch-free: which faces found the point is unpredictable
        same = keys[j] == key
        found += same
        lowest = min(lowest, faces[k0 + j] if same else lowest)
    return found == shared + 1 and lowest == f


@njit(cache=True, fastmath=True)
def _end(seg, k, t):
    """The vertex of segment k that parameter t is at (within ``ON_EDGE``), -1 between them."""
    return seg[k, 0] if t <= ON_EDGE else (seg[k, 1] if t >= 1.0 - ON_EDGE else -1)


@njit(cache=True, fastmath=True)
def segment_counts(k, t, qx, qy, qz, seg, vert_start, vert_segs, pos, rank):
    """Whether segment k's contact at parameter t counts: at an end shared by several segments
    (a chain), once, for the lowest-numbered segment whose own closest point is that end (a
    parameter within ``ON_EDGE`` of an end is at it)."""
    u = _end(seg, k, t)
    if u < 0:
        return True
    for e in range(vert_start[u], vert_start[u + 1]):
        g = vert_segs[e]
        if g == k:
            continue
        a, b = rank[seg[g, 0]], rank[seg[g, 1]]
        gx, gy, gz, tg, rg = closest_on_segment(qx, qy, qz, pos[a, 0], pos[a, 1], pos[a, 2], pos[b, 0], pos[b, 1], pos[b, 2])
        if _end(seg, g, tg) != u:
            return False
        if g < k:
            return False
    return True


@njit(cache=True, fastmath=True)
def normal(ax, ay, az, bx, by, bz, cx, cy, cz):
    """Unit normal of triangle abc ((1, 0, 0) if degenerate)."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = cx - ax, cy - ay, cz - az
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    m = math.sqrt(nx * nx + ny * ny + nz * nz)
    if m <= EPS:
        return 1.0, 0.0, 0.0
    return nx / m, ny / m, nz / m
