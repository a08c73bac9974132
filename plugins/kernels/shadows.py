"""Shadow particles: closest points on triangles and segments, and which contact counts.

The geometry functions are numba-jitted (they call each other); the fused kernels call them and
tests call them directly. Degenerate triangles (zero area) and zero-length segments never
divide by zero.

Closest point on a triangle (Ericson, Real-Time Collision Detection, 5.1.5): the region of the
answer is 0 (interior), 1, 2, 3 (edges ab, bc, ca) or 4, 5, 6 (vertices a, b, c); weights are
the barycentric coordinates of the point. Contact ownership: a contact on an edge or vertex
shared by several faces of a mesh counts once, for the lowest-numbered face among those whose
own closest point is that same point; if any sharing face has a closer point of its own, that
face's contact is the mesh's contact and this one does not count.
"""
import math

from numba import njit

EPS = 1e-300


def constants(params):
    return {"self_contact": 1.0 if params["self_contact"] else 0.0}


@njit(cache=True)
def _seg(px, py, pz, ax, ay, az, bx, by, bz):
    """Closest point on segment ab: (t, x, y, z); t = 0 for a zero-length segment."""
    ex, ey, ez = bx - ax, by - ay, bz - az
    ee = ex * ex + ey * ey + ez * ez
    t = 0.0
    if ee > EPS:
        t = ((px - ax) * ex + (py - ay) * ey + (pz - az) * ez) / ee
        t = min(max(t, 0.0), 1.0)
    return t, ax + t * ex, ay + t * ey, az + t * ez


@njit(cache=True)
def closest_on_segment(px, py, pz, ax, ay, az, bx, by, bz):
    """(x, y, z, t, region): region 0 interior, 4 at a (t = 0), 5 at b (t = 1)."""
    t, x, y, z = _seg(px, py, pz, ax, ay, az, bx, by, bz)
    region = 4 if t <= 0.0 else (5 if t >= 1.0 else 0)
    return x, y, z, t, region


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def _same_feature(qx, qy, qz, pos, u, v, w, edge):
    """Whether the closest point of triangle (u, v, w) (rows of ``pos``) to q is its vertex u
    (``edge`` false) or lies on its edge uv (``edge`` true): q in that feature's Voronoi region
    (Ericson 5.1.5's tests, boundaries included). -1 if the triangle is degenerate (no region
    test: compare closest points instead)."""
    ux, uy, uz = pos[u, 0], pos[u, 1], pos[u, 2]
    ex, ey, ez = pos[v, 0] - ux, pos[v, 1] - uy, pos[v, 2] - uz
    fx, fy, fz = pos[w, 0] - ux, pos[w, 1] - uy, pos[w, 2] - uz
    nx, ny, nz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
    ee, ff = ex * ex + ey * ey + ez * ez, fx * fx + fy * fy + fz * fz
    if nx * nx + ny * ny + nz * nz <= 1e-24 * (ee + ff) ** 2:
        return -1
    px, py, pz = qx - ux, qy - uy, qz - uz
    d1 = ex * px + ey * py + ez * pz
    d2 = fx * px + fy * py + fz * pz
    if not edge:
        return 1 if d1 <= 0.0 and d2 <= 0.0 else 0
    d3 = d1 - ee  # e . (q - v)
    d4 = d2 - (ex * fx + ey * fy + ez * fz)  # f . (q - v)
    return 1 if d1 * d4 - d3 * d2 <= 0.0 else 0  # outside the triangle across uv (the projection on uv is shared)


@njit(cache=True)
def face_counts(f, region, qx, qy, qz, x, y, z, tri, vert_start, vert_faces, pos, rank):
    """Whether face f's contact at (x, y, z) in ``region`` counts for the particle at q."""
    if region == 0:
        return True
    if region <= 3:
        u = tri[f, region - 1]
        v = tri[f, region % 3]
    else:
        u = tri[f, region - 4]
        v = -1
    ex = pos[rank[tri[f, 1]], 0] - pos[rank[tri[f, 0]], 0]
    ey = pos[rank[tri[f, 1]], 1] - pos[rank[tri[f, 0]], 1]
    ez = pos[rank[tri[f, 1]], 2] - pos[rank[tri[f, 0]], 2]
    tol = 1e-18 * (ex * ex + ey * ey + ez * ez) + 1e-30
    for e in range(vert_start[u], vert_start[u + 1]):
        g = vert_faces[e]
        if g == f:
            continue
        if v >= 0 and tri[g, 0] != v and tri[g, 1] != v and tri[g, 2] != v:
            continue  # shares only the vertex u, not the edge uv
        a, b, c = rank[tri[g, 0]], rank[tri[g, 1]], rank[tri[g, 2]]
        # g's other vertices: its third one (w) and, at a vertex, the two beside u
        ru = rank[u]
        if v >= 0:
            rv = rank[v]
            w = a if a != ru and a != rv else (b if b != ru and b != rv else c)
            same = _same_feature(qx, qy, qz, pos, ru, rv, w, True)
        else:
            o1, o2 = (b, c) if a == ru else ((a, c) if b == ru else (a, b))
            same = _same_feature(qx, qy, qz, pos, ru, o1, o2, False)
        if same < 0:  # degenerate g: its own closest point, compared
            gx, gy, gz, wa, wb, wc, rg = closest_on_triangle(
                qx, qy, qz, pos[a, 0], pos[a, 1], pos[a, 2], pos[b, 0], pos[b, 1], pos[b, 2], pos[c, 0], pos[c, 1], pos[c, 2])
            same = 0 if (gx - x) ** 2 + (gy - y) ** 2 + (gz - z) ** 2 > tol else 1
        if same == 0:
            return False  # g has a closer point of its own: the contact is g's
        if g < f:
            return False  # the same point: the lowest-numbered face counts it
    return True


@njit(cache=True)
def segment_counts(k, region, qx, qy, qz, x, y, z, seg, vert_start, vert_segs, pos, rank):
    """Whether segment k's contact at (x, y, z) counts: at an end shared by several segments
    (a chain), once, for the lowest-numbered segment whose own closest point is that end."""
    if region == 0:
        return True
    u = seg[k, region - 4]
    for e in range(vert_start[u], vert_start[u + 1]):
        g = vert_segs[e]
        if g == k:
            continue
        a, b = rank[seg[g, 0]], rank[seg[g, 1]]
        gx, gy, gz, t, rg = closest_on_segment(qx, qy, qz, pos[a, 0], pos[a, 1], pos[a, 2], pos[b, 0], pos[b, 1], pos[b, 2])
        scale = (pos[a, 0] - pos[b, 0]) ** 2 + (pos[a, 1] - pos[b, 1]) ** 2 + (pos[a, 2] - pos[b, 2]) ** 2
        if (gx - x) ** 2 + (gy - y) ** 2 + (gz - z) ** 2 > 1e-18 * scale + 1e-30:
            return False
        if g < k:
            return False
    return True


@njit(cache=True)
def normal(ax, ay, az, bx, by, bz, cx, cy, cz):
    """Unit normal of triangle abc ((1, 0, 0) if degenerate)."""
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = cx - ax, cy - ay, cz - az
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    m = math.sqrt(nx * nx + ny * ny + nz * nz)
    if m <= EPS:
        return 1.0, 0.0, 0.0
    return nx / m, ny / m, nz / m
