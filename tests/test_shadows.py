"""Shadow particles: closest points, contact ownership, momentum, no tunnelling."""
import math

import numpy as np
import pytest

from conftest import crossing_rods, scene
from fisxkit.backends.cells import edge_sharing
from fisxkit_plugins.kernels import shadows as sh

pytestmark = pytest.mark.usefixtures("backend")  # every test on every backend (conftest.py)

RNG = np.random.default_rng(2024)


def _triangles(count):
    """Random triangles, three in eight of them degenerate (collinear, coincident vertices, a point)."""
    for k in range(count):
        a, b, c = RNG.normal(size=(3, 3))
        if k % 8 == 1:
            c = a + 0.3 * (b - a)  # collinear
        elif k % 8 == 2:
            b = a.copy()  # two coincident vertices
        elif k % 8 == 3:
            b = a.copy()
            c = a.copy()  # a point
        yield a, b, c


def test_closest_point_on_triangle_against_brute_force():
    u, v = np.meshgrid(np.linspace(0, 1, 301), np.linspace(0, 1, 301))
    keep = u + v <= 1 + 1e-12
    u, v = u[keep], v[keep]
    for a, b, c in _triangles(64):
        samples = a + u[:, None] * (b - a) + v[:, None] * (c - a)
        for p in RNG.normal(scale=1.5, size=(6, 3)):
            x, y, z, wa, wb, wc, region = sh.closest_on_triangle(*p, *a, *b, *c)
            q = np.array([x, y, z])
            assert np.all(np.isfinite(q)) and 0 <= region <= 6
            assert min(wa, wb, wc) >= -1e-12 and abs(wa + wb + wc - 1) < 1e-12
            np.testing.assert_allclose(wa * a + wb * b + wc * c, q, atol=1e-12)
            brute = np.min(np.linalg.norm(samples - p, axis=1))
            ours = np.linalg.norm(q - p)
            assert ours <= brute + 1e-12
            assert brute - ours < 0.02 * (1 + np.ptp([a, b, c]))  # grid resolution


def test_closest_point_on_segment_against_brute_force():
    t = np.linspace(0, 1, 20001)
    for k in range(100):
        a, b = RNG.normal(size=(2, 3))
        if k % 5 == 0:
            b = a.copy()  # zero length
        p = RNG.normal(scale=2, size=3)
        x, y, z, s, region = sh.closest_on_segment(*p, *a, *b)
        brute = np.min(np.linalg.norm(a + t[:, None] * (b - a) - p, axis=1))
        assert np.isfinite([x, y, z, s]).all()
        assert np.linalg.norm([x - p[0], y - p[1], z - p[2]]) <= brute + 1e-12


def test_closest_points_between_segments_against_brute_force():
    grid = np.linspace(0, 1, 401)
    S, T = np.meshgrid(grid, grid)
    for k in range(60):
        p1, q1, p2, q2 = RNG.normal(size=(4, 3))
        if k % 6 == 1:
            q2 = p2 + 0.7 * (q1 - p1)  # parallel
        elif k % 6 == 2:
            q1 = p1.copy()  # zero length
        elif k % 6 == 3:
            q1, q2 = p1.copy(), p2.copy()  # both points
        elif k % 6 == 4:
            p2, q2 = p1 + 0.5 * (q1 - p1), q1 + 0.5 * (q1 - p1)  # collinear, overlapping
        s, t = sh.closest_between_segments(*p1, *q1, *p2, *q2)
        assert np.isfinite([s, t]).all() and 0 <= s <= 1 and 0 <= t <= 1
        ours = np.linalg.norm((p1 + s * (q1 - p1)) - (p2 + t * (q2 - p2)))
        pts1 = p1 + S.ravel()[:, None] * (q1 - p1)
        pts2 = p2 + T.ravel()[:, None] * (q2 - p2)
        brute = np.min(np.linalg.norm(pts1 - pts2, axis=1))
        assert ours <= brute + 1e-12
        assert brute - ours < 0.01 * (1 + np.linalg.norm(q1 - p1) + np.linalg.norm(q2 - p2))


def _plate(faces, points, extra="", ball="[[0.1, 0.0, 0.3]]", v="[[0, 0, -10]]", dt=1e-4, fixed="true",
           stiffness=1.0e5, e=1.0, frame=0.01, plate_mass=1.0):
    return scene(f"""
        scene: {{name: plate}}
        time: {{frames: 10, frame_time: {frame}}}
        integrator: {{step: fixed, dt: {dt}, max_move: 5.0}}
        materials:
          ball: {{radius: 0.05, mass: 1.0}}
          plate: {{radius: 0.02, mass: {plate_mass}}}
        nodes:
          - {{name: plate, kind: particles, material: plate, fixed: {fixed}, points: {points}, faces: {faces}{extra}}}
          - {{name: ball, kind: particles, material: ball, points: {ball}, velocities: {v}}}
        dynamics:
          repulsion: {{stiffness: {stiffness}, restitution: {e}}}
          face: {{}}
        """)


TRI = "[[-1, -1, 0], [1, -1, 0], [0, 1.5, 0]]"


def _owner_reference(f, region, q, tri, pos):
    """face_counts by its definition: the contact of face f on a shared edge or vertex counts
    unless a face sharing it has a different (so closer) closest point of its own, and then only
    for the lowest-numbered of the faces that find the same point."""
    if region == 0:
        return True
    corners = [tri[f, region - 1], tri[f, region % 3]] if region <= 3 else [tri[f, region - 4]]
    x = sh.closest_on_triangle(*q, *pos[tri[f, 0]], *pos[tri[f, 1]], *pos[tri[f, 2]])[:3]
    for g in range(len(tri)):
        if g == f or not all(v in tri[g] for v in corners):
            continue
        y = sh.closest_on_triangle(*q, *pos[tri[g, 0]], *pos[tri[g, 1]], *pos[tri[g, 2]])[:3]
        if np.linalg.norm(np.subtract(x, y)) > 1e-9 or g < f:
            return False
    return True


def _keys(q, tri, pos):
    """Each face's ``feature_key`` for the point q (a unique negative number for its interior)."""
    keys = []
    for g in range(len(tri)):
        r = sh.feature(*sh.closest_on_triangle(*q, *pos[tri[g, 0]], *pos[tri[g, 1]], *pos[tri[g, 2]])[3:6])
        keys.append(sh.feature_key(r, *tri[g]) if r else -1 - g)
    return np.array(keys, np.int64)


def _shared(f, region, tri, start):
    """How many other faces have the edge or vertex ``region`` of face f."""
    if region > 3:
        u = tri[f, region - 4]
        return start[u + 1] - start[u] - 1
    return int(edge_sharing(tri)[f, region - 1])


def test_edge_sharing_counts_the_other_faces_of_each_edge():
    tri = np.array([[0, 1, 2], [2, 1, 3], [1, 0, 4], [0, 1, 5]])  # edge 01 in three faces, 12 in two
    assert edge_sharing(tri).tolist() == [[2, 1, 0], [1, 0, 0], [2, 0, 0], [2, 0, 0]]


def test_contact_ownership_on_a_folded_mesh_against_its_definition():
    """A pyramid on a square base (convex edges and vertices, faces meeting at several angles)
    and a wavy fan around one vertex: for random points near them, every face's contact counts
    exactly as the definition says, and the mesh's nearest point always counts for one face."""
    pyramid = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 0.7]], float)
    pyramid_tri = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4], [0, 2, 1], [0, 3, 2]])
    fan = np.array([[0, 0, 0]] + [[math.cos(a), math.sin(a), 0.05 * math.sin(3 * a)]
                                  for a in np.linspace(0, 2 * math.pi, 7)[:-1]], float)
    fan_tri = np.array([[0, k, k % 6 + 1] for k in range(1, 7)])
    for pos, tri in ((pyramid, pyramid_tri), (fan, fan_tri)):
        rank = np.arange(len(pos))
        order = np.argsort(tri.ravel(), kind="stable")
        start = np.searchsorted(tri.ravel()[order], np.arange(len(pos) + 1))
        items = (order // 3).astype(np.int64)
        for q in RNG.uniform(-0.6, 1.6, size=(3000, 3)):
            counted, nearest = [], []
            for f in range(len(tri)):
                x, y, z, wa, wb, wc, region = sh.closest_on_triangle(*q, *pos[tri[f, 0]], *pos[tri[f, 1]], *pos[tri[f, 2]])
                mine = sh.face_counts(f, wa, wb, wc, *q, tri, start, items, pos, rank)
                assert mine == _owner_reference(f, region, q, tri, pos), (q, f, region)
                # the listed kernels' form: the features of some faces known (-1: not known)
                known = np.array([sh.feature(*sh.closest_on_triangle(*q, *pos[tri[g, 0]], *pos[tri[g, 1]],
                                                                     *pos[tri[g, 2]])[3:6]) if g % 2 else -1
                                  for g in range(len(tri))])
                listed = np.arange(len(tri), dtype=np.int64)
                assert sh.face_counts_known(f, wa, wb, wc, *q, tri, start, items, pos, rank, listed, 0, len(tri),
                                            known) == mine
                # every face listed (a particle that is no vertex of the mesh): counting the faces
                # that found the same edge or vertex against those that share it
                if region:
                    assert sh.listed_face_counts(f, len(tri), _keys(q, tri, pos), listed, 0, f,
                                                 _shared(f, sh.feature(wa, wb, wc), tri, start)) == mine
                counted.append(mine)
                nearest.append(np.linalg.norm(q - (x, y, z)))
            closest = np.flatnonzero(np.isclose(nearest, min(nearest), rtol=0, atol=1e-12))
            assert sum(counted[f] for f in closest) == 1, q  # the nearest point is pushed once


def test_ownership_reads_the_features_it_is_given():
    """Above the shared edge of two faces: the contact counts for face 0 alone; told that face 1
    finds its interior (a closer point), it counts for neither; told nothing, it finds it."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    tri = np.array([[0, 1, 2], [1, 3, 2]])
    start, items = np.array([0, 1, 3, 5, 6]), np.array([0, 0, 1, 0, 1, 1], np.int64)
    q = (0.5, 0.5, 0.2)
    rank = np.arange(4)
    w = [sh.closest_on_triangle(*q, *pos[tri[f, 0]], *pos[tri[f, 1]], *pos[tri[f, 2]])[3:6] for f in (0, 1)]
    assert [sh.face_counts(f, *w[f], *q, tri, start, items, pos, rank) for f in (0, 1)] == [True, False]
    listed = np.array([1, 0], np.int64)
    told = [sh.face_counts_known(0, *w[0], *q, tri, start, items, pos, rank, listed, 0, 2, np.array(feats))
            for feats in ([0, -1], [-1, -1], [sh.feature(*w[1]), -1])]
    assert told == [False, True, True]


def test_a_point_above_a_lattice_edge_or_vertex_counts_once():
    """A flat mesh on a lattice (the terrain's: spacing 0.1, corners at -2.05, both diagonals)
    and points exactly above its vertices, edges and diagonals: round-off puts such a point
    inside a face or two by 1e-16, yet the mesh counts exactly one contact; so does a chain of
    segments at its joints."""
    n, h = 6, 0.1
    grid = np.array([[-2.05 + h * i, -2.05 + h * j, 0.0] for j in range(n) for i in range(n)])
    tri = []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = i + n * j, i + 1 + n * j, i + 1 + n * (j + 1), i + n * (j + 1)
            tri += [[a, b, c], [a, c, d]] if (i + j) % 2 else [[a, b, d], [b, c, d]]
    tri = np.array(tri)
    rank = np.arange(len(grid))
    order = np.argsort(tri.ravel(), kind="stable")
    start = np.searchsorted(tri.ravel()[order], np.arange(len(grid) + 1))
    items = (order // 3).astype(np.int64)
    ks = np.arange(1, 2 * (n - 1)) / 2.0  # vertices and edge midpoints of the interior, in spacings
    points = [(-2.05 + h * x, -2.05 + h * y, z) for x in ks for y in ks for z in (0.04, 0.01, -0.03)]
    for q in points:
        counted = sum(sh.face_counts(f, *sh.closest_on_triangle(*q, *grid[tri[f, 0]], *grid[tri[f, 1]], *grid[tri[f, 2]])[3:6],
                                     *q, tri, start, items, grid, rank) for f in range(len(tri)))
        assert counted == 1, q
    chain = np.array([[0.1 * k - 2.05, 0.3 * k - 0.7, 0.0] for k in range(6)])
    seg = np.array([[k, k + 1] for k in range(5)])
    order = np.argsort(seg.ravel(), kind="stable")
    start = np.searchsorted(seg.ravel()[order], np.arange(len(chain) + 1))
    items = (order // 2).astype(np.int64)
    for q in chain[1:-1] + (0.0, 0.0, 0.04):
        counted = sum(sh.segment_counts(k, sh.closest_on_segment(*q, *chain[seg[k, 0]], *chain[seg[k, 1]])[3], *q, seg, start, items,
                                        chain, np.arange(len(chain))) for k in range(len(seg)))
        assert counted == 1, q


def test_free_triangle_struck_by_a_particle_conserves_momentum():
    sim = _plate("[[0, 1, 2]]", TRI, fixed="false", plate_mass=0.4, ball="[[0.3, -0.2, 0.2]]", v="[[0.5, 0, -3]]")
    p0 = sim.momentum()
    hit = False
    for _ in range(2000):
        sim.step()
        f = sim.state.force
        if np.abs(f[3]).max() > 0:
            hit = True
            # the three vertex forces sum to the shadow's force: minus the particle's
            np.testing.assert_allclose(f[:3].sum(axis=0), -f[3], rtol=1e-12, atol=1e-12 * np.abs(f[3]).max())
    assert hit
    assert np.abs(sim.momentum() - p0).max() < 1e-12 * np.abs(p0).max()
    assert sim.velocities[3, 2] > 0  # it bounced
    assert sim.velocities[:3, 2].mean() < 0  # and pushed the triangle down


@pytest.mark.parametrize("radii_per_frame", [0.5, 10, 100])
@pytest.mark.parametrize("target", ["interior", "edge", "vertex"])
def test_no_tunnelling_through_a_static_face(radii_per_frame, target):
    """Fired at a fan of faces (interior, a shared edge, the shared vertex) at up to 100 radii
    per frame, the particle bounces and never ends on the other side."""
    r, frame = 0.05, 0.01
    speed = radii_per_frame * r / frame
    fan = "[[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]"
    faces = "[[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]]"
    aim = {"interior": "[0.3, 0.2, 0.3]", "edge": "[0.4, 0.0, 0.3]", "vertex": "[0.0, 0.0, 0.3]"}[target]
    k = max(1e5, 4 * speed ** 2 / r ** 2)  # stiff enough that the overlap stays below half a radius
    dt = min(1e-4, 0.05 * math.sqrt(1.0 / k))
    sim = _plate(faces, fan, ball=f"[{aim}]", v=f"[[0, 0, {-speed}]]", dt=dt, stiffness=k, frame=frame)
    frames = math.ceil(2 * 0.3 / speed / frame) + 1  # there and back again
    for _ in range(frames):
        sim.advance_frame()
        assert sim.positions[5, 2] > 0.0
    assert sim.positions[5, 2] > r and sim.velocities[5, 2] > 0.9 * speed  # bounced back, elastic
    np.testing.assert_allclose(sim.velocities[5, :2], 0.0, atol=1e-9 * speed)  # straight back: no double push


def test_shared_edge_contact_counts_once():
    """A particle resting on the shared edge of two coplanar faces feels the same force as on
    the interior of one face."""
    square = "[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]"
    on_edge = _plate("[[0, 1, 2], [0, 2, 3]]", square, ball="[[0.5, 0.5, 0.04]]", v="[[0, 0, 0]]")
    inside = _plate("[[0, 1, 2], [0, 2, 3]]", square, ball="[[0.7, 0.3, 0.04]]", v="[[0, 0, 0]]")
    corner = _plate("[[0, 1, 2], [0, 2, 3]]", square, ball="[[0.0, 0.0, 0.04]]", v="[[0, 0, 0]]")
    forces = []
    for sim in (on_edge, inside, corner):
        sim.backend.forces(sim.state)
        forces.append(sim.state.force[4].copy())
    np.testing.assert_allclose(forces[0], forces[1], rtol=1e-12)
    np.testing.assert_allclose(forces[2], forces[1], rtol=1e-12)
    assert forces[1][2] == pytest.approx(1e5 * (0.07 - 0.04))  # k (r_ball + r_shadow - d)


def test_particle_slides_down_a_tilted_face_and_stays_above_it():
    angle = math.radians(20)
    c, s = math.cos(angle), math.sin(angle)
    # a plane through the origin, tilted about y: normal (-sin, 0, cos)
    pts = [[-2 * c, -2, -2 * s], [2 * c, -2, 2 * s], [2 * c, 2, 2 * s], [-2 * c, 2, -2 * s]]
    n = np.array([-s, 0, c])
    start = 0.0699 * n  # resting contact: r_ball + r_shadow = 0.07
    sim = scene(f"""
        scene: {{name: slope}}
        integrator: {{step: fixed, dt: 1.0e-4}}
        materials:
          ball: {{radius: 0.05, mass: 1.0}}
          plate: {{radius: 0.02, mass: 1.0}}
        nodes:
          - {{name: slope, kind: particles, material: plate, fixed: true, points: {pts}, faces: [[0, 1, 2], [0, 2, 3]]}}
          - {{name: ball, kind: particles, material: ball, points: [{start.tolist()}]}}
        dynamics:
          repulsion: {{stiffness: 1.0e5, restitution: 0.1}}
          face: {{}}
          gravity: {{g: [0, 0, -9.81]}}
        """)
    t = 0.5
    for _ in range(round(t / 1e-4)):
        sim.step()
        assert np.dot(sim.positions[4], n) > 0.05  # above the face
    down = -np.array([c, 0, s])  # the down-slope direction
    travelled = np.dot(sim.positions[4] - start, down)
    assert travelled == pytest.approx(0.5 * 9.81 * s * t ** 2, rel=0.02)


CHAIN = """
scene: {{name: chain}}
time: {{frame_time: 0.01}}
integrator: {{step: fixed, dt: 1.0e-4}}
materials:
  rod: {{radius: 0.03, mass: 1.0}}
  ball: {{radius: 0.05, mass: 1.0}}
nodes:
  - {{name: rod, kind: particles, material: rod, fixed: {fixed}, points: [[-1, 0, 0], [0, 0, 0], [1, 0, 0]],
     cylinders: [[0, 1], [1, 2]]}}
  - {{name: ball, kind: particles, material: ball, points: [{ball}], velocities: [{v}]}}
dynamics:
  repulsion: {{stiffness: 1.0e5, restitution: 1.0}}
  cylinder: {{}}
"""


def test_chain_joint_contact_counts_once():
    forces = []
    for ball in ("[0.0, 0.0, 0.07]", "[0.4, 0.0, 0.07]"):
        sim = scene(CHAIN.format(fixed="true", ball=ball, v="[0, 0, 0]"))
        sim.backend.forces(sim.state)
        forces.append(sim.state.force[3].copy())
    np.testing.assert_allclose(forces[0], forces[1], rtol=1e-12)
    assert forces[0][2] == pytest.approx(1e5 * 0.01)


def test_free_cylinder_struck_conserves_momentum_and_feeds_back_linearly():
    sim = scene(CHAIN.format(fixed="false", ball="[0.5, 0.0, 0.3]", v="[0, 0, -2]"))
    p0 = sim.momentum()
    hit = False
    for _ in range(3000):
        sim.step()
        f = sim.state.force
        if np.abs(f[3]).max() > 0:
            hit = True
            np.testing.assert_allclose(f[:3].sum(axis=0), -f[3], rtol=1e-12, atol=1e-12 * np.abs(f[3]).max())
    assert hit and sim.velocities[3, 2] > 0
    assert np.abs(sim.momentum() - p0).max() < 1e-12 * np.abs(p0).max()


def test_crossing_cylinders_collide_and_conserve_momentum():
    sim = scene(crossing_rods(1.0e-4))
    p0 = sim.momentum()
    for _ in range(4000):
        sim.step()
    assert np.abs(sim.momentum() - p0).max() < 1e-12
    assert sim.velocities[:2, 2].mean() < 0 < sim.velocities[2:, 2].mean()  # they bounced apart
    ke = sim.kinetic_energy()
    assert ke == pytest.approx(2.0, rel=0.02)  # elastic


def test_two_thousand_particles_poured_into_a_closed_box_stay_inside():
    """A closed box of faces (its edges and corners included) holds 2,000 lively particles."""
    sim = scene("""
        scene: {name: boxed, seed: 9}
        integrator: {step: fixed, dt: 2.0e-4}
        materials:
          grain: {radius: 0.02, mass: 0.01}
          wall: {radius: 0.01, mass: 1.0}
        nodes:
          - {name: box, kind: box, material: wall, size: [0.6, 0.6, 0.6], spacing: 0.1}
          - {name: grains, kind: block, material: grain, size: [0.52, 0.52, 0.52], spacing: 0.04,
             velocity_sigma: 1.5, jitter: 0.002}
        dynamics:
          repulsion: {stiffness: 2.0e3, restitution: 0.9}
          gravity: {g: [0.0, 4.0, -9.81]}
          face: {}
        """)
    grains = ~sim.state.fixed
    assert grains.sum() >= 2000 and sim.state.tables["faces"]["a"].size == 432
    for _ in range(1500):  # 0.3 s: thousands of wall, edge and corner hits
        sim.step()
    inside = np.all(np.abs(sim.positions[grains]) < 0.3, axis=1)
    assert inside.all(), np.nonzero(~inside)[0]


@pytest.mark.parametrize("radii_per_frame", [0.5, 10, 100])
@pytest.mark.parametrize("target", ["interior", "joint"])
def test_no_tunnelling_through_a_cylinder(radii_per_frame, target):
    r, frame = 0.05, 0.01
    speed = radii_per_frame * r / frame
    k = max(1e5, 4 * speed ** 2 / r ** 2)
    dt = min(1e-4, 0.05 * math.sqrt(1.0 / k))
    ball = {"interior": "0.4, 0.0, 0.3", "joint": "0.0, 0.0, 0.3"}[target]
    sim = scene(CHAIN.format(fixed="true", ball=f"[{ball}]", v=f"[0, 0, {-speed}]")
                .replace("dt: 1.0e-4", f"dt: {dt}").replace("stiffness: 1.0e5", f"stiffness: {k}"))
    frames = math.ceil(2 * 0.3 / speed / frame) + 1
    for _ in range(frames):
        sim.advance_frame()
        assert sim.positions[3, 2] > 0.0
    assert sim.velocities[3, 2] > 0.9 * speed


def test_an_exploding_step_near_a_face_is_reported_with_its_dynamic():
    from fisxkit.errors import SimulationFailure
    sim = _plate("[[0, 1, 2]]", TRI, ball="[[0.1, 0.0, 0.06]]", v="[[0, 0, 0]]", dt=0.05, stiffness=1.0e9)
    with pytest.raises(SimulationFailure, match=r"particle ids 3; dynamic 'repulsion' \(\|F\| = 1e\+07 N\)"):
        sim.step()


def test_moving_faces_are_rebinned_only_past_their_skin_and_nothing_changes(monkeypatch):
    """A free triangle struck by a particle: binned again only when a vertex has moved farther
    than the boxes' extra growth (not every step), with the trajectory bit for bit that of
    re-binning every step."""
    import fisxkit.backends.single_scope as ss
    calls = []
    counting = lambda *a, **k: calls.append(1) or bin_boxes(*a, **k)
    from fisxkit.backends.cells import bin_boxes
    monkeypatch.setattr(ss, "bin_boxes", counting)
    runs = {}
    for skin in (0.0, ss.GEOMETRY_SKIN):
        monkeypatch.setattr(ss, "GEOMETRY_SKIN", skin)
        calls.clear()
        sim = _plate("[[0, 1, 2]]", TRI, fixed="false", plate_mass=0.4, ball="[[0.3, -0.2, 0.2]]", v="[[0.5, 0, -3]]")
        b = sim.backend
        for _ in range(1500):
            before = sim.state.position.copy()  # where the step's force pass found the vertices
            sim.step()
            if "fc" in getattr(b, "_binned", {}):  # single-scope: the kept boxes hold the faces' tight ones
                kept = b._binned["fc"][1]
                corners = before[b._shadow["tri"]]
                reach = b.shadow_reach(sim.state)
                assert np.all(kept["fc_lo"] <= corners.min(axis=1) - reach)
                assert np.all(kept["fc_hi"] >= corners.max(axis=1) + reach)
        runs[skin] = (sim.state.position.copy(), len(calls))
    (every, n_every), (kept, n_kept) = runs.values()
    assert np.array_equal(every, kept)
    assert abs(every[:3, 2].mean()) > 0.05  # the triangle was knocked well past its boxes' growth
    if n_every:  # single-scope (multi-scope bins into tiles)
        assert n_every > 1000 and 2 <= n_kept < n_every / 10, (n_every, n_kept)


@pytest.mark.parametrize("backend", ["single-scope", "multi-scope"])
def test_self_contact_decides_whether_a_node_meets_its_own_faces(backend):
    """A small triangle of a sheet's own vertices hangs 0.035 above the sheet's large triangle
    (within the repulsion's reach 0.04): without self-contact nothing pushes it, with it the
    face pushes it up, and switching it on during the run takes effect on the next step (the
    rows' lists of faces, built without the node's own faces, are rebuilt)."""
    def sheet(self_contact):
        return scene(f"""
            backend: {{type: {backend}}}
            scene: {{name: sheet}}
            time: {{frames: 1, frame_time: 0.001}}
            integrator: {{step: fixed, dt: 1.0e-4}}
            materials: {{m: {{radius: 0.02, mass: 1.0}}}}
            nodes:
              - {{name: sheet, kind: particles, material: m, faces: [[0, 1, 2], [3, 4, 5]],
                 points: [[-1, -1, 0], [1, -1, 0], [0, 1.5, 0], [-0.1, -0.05, 0.035], [0.1, -0.05, 0.035], [0, 0.12, 0.035]]}}
            dynamics:
              repulsion: {{stiffness: 1.0e4}}
              face: {{self_contact: {self_contact}}}
            """)
    lifted = []
    for on in ("false", "true"):
        sim = sheet(on)
        sim.step()
        lifted.append(sim.state.velocity[3:, 2].copy())
    assert np.all(lifted[0] == 0.0)
    np.testing.assert_allclose(lifted[1], 1.0e4 * 0.005 * 1e-4, rtol=1e-9)  # k (0.04 - 0.035) dt / m, at rest
    sim = sheet("false")
    for _ in range(3):
        sim.step()
    sim.set_params("face", self_contact=True)
    sim.step()
    assert np.all(sim.state.velocity[3:, 2] > 0.0)
