"""The winged-model figures of the gallery (the paper's Figs. 4, 17, 27, 30 and 31) do what the
figures show, in numbers: the model crosses its particle field intact, the field takes up the
momentum it loses (exactly, with the thrust's impulse where there is one), no field particle
passes through its faces; a thrust map turns it; two models exchange momentum; a high-energy
impact scatters the field and stays finite. Runs are shortened where the scene's own is long."""

import numpy as np
import pytest
from conftest import bundled
from fisxkit_plugins.kernels.stock import winged


def rows(sim, path):
    return sim.state.node == sim.model.node_paths.index(path)


def momentum(sim, mask):
    s = sim.state
    return (s.mass[mask, None] * s.velocity[mask]).sum(axis=0)


def angular_momentum(sim, mask):
    """About the selection's centre of mass."""
    s = sim.state
    m, q = s.mass[mask], s.position[mask] - centre(sim, mask)
    v = s.velocity[mask] - momentum(sim, mask) / m.sum()
    return (m[:, None] * np.cross(q, v)).sum(axis=0)


def centre(sim, mask):
    s = sim.state
    return (s.mass[mask, None] * s.position[mask]).sum(axis=0) / s.mass[mask].sum()


def rigid_fit(p0, p):
    """The rotation R that best carries the pose p0 to p (Kabsch: p - centre = R (p0 - centre0)),
    and the RMS distance left after it."""
    a, b = p0 - p0.mean(0), p - p.mean(0)
    u, _, vt = np.linalg.svd(a.T @ b)
    r = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt
    return r.T, float(np.sqrt(((a @ r - b) ** 2).sum(1).mean()))


def shape_error(p0, p):
    return rigid_fit(p0, p)[1]


def face_distance(p, a, b, c):
    """Distance from each point p (k, 3) to its triangle (a, b, c) (k, 3 each): the nearest of
    the triangle's interior (when the foot of the perpendicular falls inside) and its three edges."""
    def segment(a, b):
        ab = b - a
        t = np.clip(np.sum((p - a) * ab, -1) / np.sum(ab * ab, -1), 0.0, 1.0)
        return np.linalg.norm(p - a - t[:, None] * ab, axis=-1)

    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    h = np.sum((p - a) * n, -1)
    q = p - h[:, None] * n
    inside = np.ones(len(p), bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.sum(np.cross(v - u, q - u) * n, -1) >= 0.0
    return np.minimum.reduce([np.where(inside, np.abs(h), np.inf), segment(a, b), segment(b, c), segment(c, a)])


class FaceWatch:
    """Every ``every`` steps, the smallest distance from a field particle's centre to the model's
    faces. A particle passing through a face crosses the band within half the contact distance
    of it (a band one contact distance wide). Between two looks it moves relative to the face by
    at most ``slip``: the largest speed of a nearby particle relative to the model's centre of
    mass, plus the largest of a model vertex's, times the time between looks; held below half
    the band (checked at each look; speeds may rise between looks), a pass is seen as a look
    closer than half the contact distance."""

    def __init__(self, sim, field, model, every):
        s = sim.state
        faces = s.tables["faces"]
        own = faces["node"] == sim.model.node_paths.index(model)
        self.faces = np.stack([faces["a"][own], faces["b"][own], faces["c"][own]])
        self.field, self.model, self.every = rows(sim, field), rows(sim, model), every
        self.contact = s.radius[self.field].max() + s.radius[self.model].max()
        self.nearest, self.slip, self.looks = np.inf, 0.0, 0
        sim.add_callback(self, every=every, on="step")

    def __call__(self, sim):
        s = sim.state
        a, b, c = (s.position[k] for k in self.faces)
        reach = self.contact  # only pairs in contact count; a pass is caught within contact
        lo, hi = np.minimum(np.minimum(a, b), c) - reach, np.maximum(np.maximum(a, b), c) + reach
        grains = np.flatnonzero(self.field & np.all((s.position > lo.min(0)) & (s.position < hi.max(0)), axis=1))
        v = s.velocity - momentum(sim, self.model) / s.mass[self.model].sum()
        speed = np.linalg.norm(v, axis=1)
        self.slip = max(self.slip, (speed[grains].max(initial=0.0) + speed[self.model].max()) * self.every * sim.last_dt)
        assert self.slip < 0.5 * self.contact  # the looks are close enough to catch a pass
        self.looks += 1
        p = s.position[grains]
        g, f = np.nonzero((p[:, None, 0] > lo[None, :, 0]) & (p[:, None, 0] < hi[None, :, 0]))
        keep = np.all((p[g, 1:] > lo[f, 1:]) & (p[g, 1:] < hi[f, 1:]), axis=1)  # the pairs within the face's box
        g, f = g[keep], f[keep]
        n = np.cross(b - a, c - a)
        keep = np.abs(np.sum((p[g] - a[f]) * n[f], axis=1)) < reach * np.linalg.norm(n[f], axis=1)  # and its plane
        g, f = g[keep], f[keep]
        if len(g):
            self.nearest = min(self.nearest, float(face_distance(p[g], a[f], b[f], c[f]).min()))


def test_face_distance_is_the_distance_to_the_nearest_point_of_the_triangle():
    rng = np.random.default_rng(4)
    tri = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.2], [0.3, 0.8, -0.1]])
    u, v = np.meshgrid(np.linspace(0, 1, 301), np.linspace(0, 1, 301))
    keep = u + v <= 1
    dense = tri[0] + u[keep, None] * (tri[1] - tri[0]) + v[keep, None] * (tri[2] - tri[0])
    p = rng.uniform(-0.5, 1.5, (40, 3))
    brute = np.linalg.norm(p[:, None] - dense[None], axis=2).min(1)
    got = face_distance(p, *(np.repeat(x[None], len(p), 0) for x in tri))
    assert np.all(got <= brute + 1e-12) and np.allclose(got, brute, atol=3e-3)


def test_fig4_the_model_crosses_the_field_of_2048_particles():
    """Fig. 4: the model coasts through the floating field; what it loses the field gains."""
    sim = bundled("winged-field")
    field, model = rows(sim, "/field"), rows(sim, "/pegasus")
    assert field.sum() == 2048 and model.sum() == 169
    hull0, p0 = sim.state.position[model].copy(), momentum(sim, model)
    lo, hi = sim.state.position[field, 0].min(), sim.state.position[field, 0].max()
    assert centre(sim, model)[0] < lo - 0.5  # it starts before the field
    watch = FaceWatch(sim, "/field", "/pegasus", every=10)
    sim.run(25)  # 0.5 s
    assert centre(sim, model)[0] > hi  # its centre of mass has passed through
    gained, lost = momentum(sim, field), p0 - momentum(sim, model)
    assert np.allclose(gained, lost, rtol=0, atol=1e-12 * np.linalg.norm(p0))  # no gravity, no thrust
    assert 0.02 < lost[0] / p0[0] < 0.15  # it ploughs through: slowed, not stopped
    assert gained[0] > 5 * np.hypot(gained[1], gained[2])  # the field is pushed along the flight
    assert shape_error(hull0, sim.state.position[model]) < 1e-3  # the airframe arrives intact
    assert watch.nearest < watch.contact  # grains touched its faces ...
    assert watch.nearest > 0.5 * watch.contact  # ... and none passed through


def test_fig17_the_thrust_map_turns_the_model_towards_its_weaker_wing():
    """Fig. 17: thrust shared by the `temperature` field (right wing 1.35, left 0.65, the rest 1)
    along the nose, turning with the body; lift cancels the weight."""
    sim = bundled("winged-flyover")
    s = sim.state
    model = rows(sim, "/pegasus")
    thrust, lift = sim.controller_list[2:4]
    p0, mom0, mass = s.position[model].copy(), momentum(sim, model), s.mass[model].sum()
    sim.run(5)  # 0.25 s
    w = s.temperature[model]
    assert sorted(set(np.round(w, 9))) == [0.65, 1.0, 1.35]  # the map: left wing, body and fin, right wing
    right, left = model & (s.temperature == 1.35), model & (s.temperature == 0.65)
    assert right.sum() == left.sum() == 24 and s.position[right, 1].max() < centre(sim, model)[1]
    # the torque the map predicts about the centre of mass, along the (barely turned) nose
    d = thrust.current_direction(sim.ctx)
    torque = (w[:, None] / w.sum() * np.cross(s.position[model] - centre(sim, model), 2.0 * d)).sum(0)
    L = angular_momentum(sim, model)
    assert torque[2] > 0.06 and L[2] == pytest.approx(torque[2] * s.time, rel=1e-3)  # a left turn
    turned, error = rigid_fit(p0, s.position[model])
    nose = turned @ [1.0, 0.0, 0.0]
    q = p0 - p0.mean(0)
    spin = (s.mass[model] * (q[:, 0] ** 2 + q[:, 1] ** 2)).sum()  # moment of inertia about z
    assert np.arctan2(nose[1], nose[0]) == pytest.approx(0.5 * torque[2] / spin * s.time ** 2, rel=0.02)  # to +y
    assert np.degrees(np.arccos(min(d @ nose, 1.0))) < 0.01 and error < 1e-4  # the thrust turned with it
    # the impulse and gravity budget: thrust and lift delivered, the weight taken
    g = np.array([0, 0, -9.81])
    expected = mom0 + thrust.delivered + lift.delivered + mass * g * s.time
    assert np.allclose(momentum(sim, model), expected, rtol=0, atol=1e-12 * mass)
    assert abs(lift.delivered[2] + mass * g[2] * s.time) < 1e-9  # lift = weight: level flight

    equal = bundled("winged-flyover", ("distribute: temperature   # the thrust map", "distribute: equal"))
    equal.run(5)
    Le = angular_momentum(equal, rows(equal, "/pegasus"))
    assert np.abs(Le).max() < 1e-9 * L[2]  # an equal split: no turn


def winged_edges(positions, faces):
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0)


def test_fig27_two_models_of_binders_and_cylinders_exchange_momentum():
    """Fig. 27: two wireframe models (the winged model's vertices, its edges as cylinders, held by
    binders) meet wing to wing; no gravity, so momentum is the collision's alone."""
    sim = bundled("winged-collision")
    s = sim.state
    a, b = rows(sim, "/pegasus-a"), rows(sim, "/pegasus-b")
    ref = winged({"length": 1.0, "spacing": 0.08}, {"radius": 0.04}, None)
    assert a.sum() == b.sum() == len(ref["positions"]) == 169
    cyl = s.tables["cylinders"]
    edges = np.sort(np.stack([cyl["a"], cyl["b"]], axis=1)[cyl["node"] == 0], axis=1)
    assert np.array_equal(np.unique(edges, axis=0), winged_edges(**ref)) and len(edges) == 451  # its edges
    assert len(cyl["a"]) == 902 and len(s.tables["binders"]["a"]) > 20_000
    assert np.abs(s.position[a] - s.position[a].mean(0) - (ref["positions"] - ref["positions"].mean(0))).max() < 1e-4
    pa, pb, total = momentum(sim, a), momentum(sim, b), momentum(sim, a | b)
    L0 = (s.mass[:, None] * np.cross(s.position, s.velocity)).sum(0)
    shapes = s.position[a].copy(), s.position[b].copy()
    sim.run(14)  # 0.28 s: they meet at about 0.17 s and part by 0.26 s
    qa, qb = momentum(sim, a), momentum(sim, b)
    assert np.allclose(qa + qb, total, rtol=0, atol=1e-13 * np.linalg.norm(pa))  # to round-off
    L = (s.mass[:, None] * np.cross(s.position, s.velocity)).sum(0)
    assert np.allclose(L, L0, rtol=0, atol=1e-12 * np.linalg.norm(pa))  # central contacts and binders
    assert np.linalg.norm(qa - pa) > 0.3 * np.linalg.norm(pb)  # a large exchange
    turn = lambda p, q: np.degrees(np.arccos(p @ q / np.linalg.norm(p) / np.linalg.norm(q)))
    assert turn(pa, qa) > 20 and turn(pb, qb) > 20  # both deflected
    assert np.linalg.norm(angular_momentum(sim, a)) > 0.1 and np.linalg.norm(angular_momentum(sim, b)) > 0.1  # spun
    assert shape_error(shapes[0], s.position[a]) < 0.01 and shape_error(shapes[1], s.position[b]) < 0.01


def test_fig30_the_thrust_drives_the_model_into_a_field_of_4129_particles():
    """Fig. 30: 4,129 particles in all; the field's gain plus the model's change is exactly the
    thrust's impulse."""
    sim = bundled("winged-propelled")
    s = sim.state
    field, model = rows(sim, "/field"), rows(sim, "/pegasus")
    assert s.n == 4129 and model.sum() == 169
    thrust = sim.controller_list[0]
    p0, hull0 = momentum(sim, model), s.position[model].copy()
    edge = s.position[field, 0].min()
    watch = FaceWatch(sim, "/field", "/pegasus", every=10)
    sim.run(20)  # 0.4 s: its nose is 1 m into the field
    assert s.position[model, 0].max() > edge + 0.9
    gained, change = momentum(sim, field), momentum(sim, model) - p0
    assert np.allclose(gained + change, thrust.delivered, rtol=0, atol=1e-12 * np.linalg.norm(thrust.delivered))
    assert thrust.delivered[0] == pytest.approx(6.0 * s.time, rel=1e-3)  # along the nose, which stays ahead
    assert gained[0] > 0.03 * thrust.delivered[0]  # the field takes up part of it
    assert change[0] > 0.5 * thrust.delivered[0]  # the model still accelerates
    assert shape_error(hull0, s.position[model]) < 1e-3
    assert watch.contact > watch.nearest > 0.5 * watch.contact


def test_fig31_a_high_energy_impact_scatters_the_field_and_stays_finite():
    """Fig. 31: the model strikes a dense block at 30 m/s (about 25 times the energy of Fig. 4)."""
    sim = bundled("winged-impact")
    s = sim.state
    field, model = rows(sim, "/field"), rows(sim, "/pegasus")
    e0, p0, hull0 = sim.kinetic_energy(), sim.momentum(), s.position[model].copy()
    spread0 = s.position[field].std(axis=0)
    energies = []
    sim.add_callback(lambda sim: energies.append(sim.kinetic_energy()), every=1)
    watch = FaceWatch(sim, "/field", "/pegasus", every=7)
    sim.run(25)  # 0.1 s
    assert np.isfinite(s.position).all() and np.isfinite(s.velocity).all()
    assert max(energies) < e0 * (1 + 1e-3) and energies[-1] < 0.95 * e0  # dissipated, never created
    assert np.allclose(sim.momentum(), p0, rtol=0, atol=1e-12 * np.linalg.norm(p0))
    v = s.velocity[field]
    moving = np.linalg.norm(v, axis=1) > 1.0
    assert moving.sum() > 0.25 * field.sum()  # a quarter of the block is in flight
    assert (v[moving, 1] > 1).sum() > 100 and (v[moving, 1] < -1).sum() > 100  # sprayed to both sides
    assert (v[moving, 2] > 1).sum() > 100 and (v[moving, 2] < -1).sum() > 100  # and up and down
    assert (v[:, 0] < -1).sum() > 100  # and back towards where the model came from
    assert np.all(s.position[field].std(axis=0) > 1.5 * spread0)  # the block has burst
    assert shape_error(hull0, s.position[model]) < 0.01  # bent elastically, not shredded
    assert watch.contact > watch.nearest > 0.5 * watch.contact  # no grain tunnelled through a face
