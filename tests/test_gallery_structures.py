"""The structure and surface figures of the gallery (the paper's Figs. 1, 25, 26, 28 and 29)
do what the figures show, in numbers: a blanket sags under a stream, holds it and springs back
when it drains; a funnel passes every particle through its neck and none through its wall, on
the clock that free fall and orifice flow predict; a viscous fluid spreads more slowly than a
thin one, all of it kept in the tray; a surface dents under tetrahedral clusters, holds them
and hands their weight to its rails; per-node binder settings stretch and ring as the spring
law says. Runs are shortened where the scene's own is long."""

import numpy as np
from conftest import bundled

G = 9.81

def ids_of(sim, path):
    s = sim.state
    return s.id[s.node == sim.model.node_paths.index(path)].copy()


def record(sim, frames, every, fn):
    """Run ``frames`` frames; ``fn(sim)`` every ``every`` steps, returned as (times, values)."""
    samples = []
    sim.add_callback(lambda s: samples.append((s.state.time, fn(s))), every=every, on="step")
    sim.run(frames)
    return np.array([t for t, _ in samples]), [v for _, v in samples]


def window(times, values, lo, hi):
    values = np.asarray(values)
    return values[(times >= lo) & (times <= hi)]


def surface_height(verts, faces, points):
    """Height of the triangulated surface ``verts[faces]`` over the points' (x, y), by
    barycentric interpolation in the xy plane (nan where no triangle lies under a point)."""
    a, b, c = (verts[faces[:, k]] for k in range(3))
    e1, e2 = (b - a)[:, :2], (c - a)[:, :2]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    q = points[:, None, :2] - a[None, :, :2]
    u = (q[..., 0] * e2[:, 1] - q[..., 1] * e2[:, 0]) / det
    v = (e1[:, 0] * q[..., 1] - e1[:, 1] * q[..., 0]) / det
    inside = (u >= 0) & (v >= 0) & (u + v <= 1)
    z = a[:, 2] + u * (b - a)[:, 2] + v * (c - a)[:, 2]
    z = np.where(inside, z, -np.inf).max(axis=1)
    return np.where(np.isfinite(z), z, np.nan)


# Fig. 1 -------------------------------------------------------------------------------------

def test_blanket_sags_under_the_stream_holds_it_and_springs_back():
    sim = bundled("blanket-catch")
    s = sim.state
    blanket = ids_of(sim, "/rig/blanket")
    faces = s.tables["faces"]
    own = faces["node"] == sim.model.node_paths.index("/rig/blanket")
    tri = np.stack([faces[k][own] for k in "abc"], 1)  # rows = ids: nothing removed yet
    centre = blanket[np.argmin(np.linalg.norm(s.position[blanket] - s.position[blanket].mean(0), axis=1))]
    th = np.radians(10.0)  # the rig's frame: world = R local + (0, 0, 0.8)
    rot = np.array([[np.cos(th), 0, np.sin(th)], [0, 1, 0], [-np.sin(th), 0, np.cos(th)]])
    water_type = sim.model.material_names.index("water")

    def sample(sim):
        s = sim.state
        local = (s.position - [0, 0, 0.8]) @ rot
        verts = np.full((s.id.max() + 1, 3), np.nan)
        verts[s.id] = local
        water = local[s.material == water_type]
        under = surface_height(verts, tri, water)  # the blanket beneath each water particle
        gap = water[:, 2] - under
        return (s.position[s.rows([centre])[0], 2], np.nanmin(gap) if np.isfinite(gap).any() else np.inf,
                sim.ctx.ledger["emitted"], sim.ctx.ledger["removed"])

    t, v = record(sim, 60, 20, sample)  # 3 s, the whole story, every 10 ms
    height, gap, emitted, removed = (np.array(x) for x in zip(*v))
    before = window(t, height, 0.2, 0.6).mean()     # settled under its own weight, before the water lands
    loaded = window(t, height, 1.3, 1.6).mean()     # the stream has stopped; the pocket is full
    after = window(t, height, 2.6, 3.0).mean()      # drained
    assert emitted[-1] == 180                        # 20 shots of 9 from 0.4 s to 1.2 s
    assert before - loaded > 0.35 * before           # the pocket: the centre a third lower (0.72 m unloaded)
    assert abs(after - before) < 0.02 * before       # sprung back to within 2 % of its unloaded height
    held = (t >= 1.2) & (t <= 1.6)
    assert np.all(removed[held] == 0)                # while loaded it holds every particle of the stream
    assert np.all(gap >= 0.0)                        # and none ever gets below the blanket's faces
    assert removed[-1] >= 0.95 * 180                 # drained over the open end by 3 s


# Fig. 25 ------------------------------------------------------------------------------------

def test_funnel_passes_every_particle_through_its_neck_on_time():
    sim = bundled("funnel-shadows")
    water = ids_of(sim, "/water")
    assert len(water) == 200                         # the paper's "approximately 200 particles"
    z0, z1, r0, r1 = 0.35, 0.65, 0.1, 0.3            # the funnel: neck and mouth

    def sample(sim):
        p = sim.state.position[sim.state.rows(water)]
        return p[:, 2].copy(), np.hypot(p[:, 0], p[:, 1])

    t, v = record(sim, 25, 10, sample)               # 1.25 s, samples every 5 ms
    z, r = (np.array(x) for x in zip(*v))
    inside = (z > z0) & (z < z1)
    wall = r0 + (z - z0) / (z1 - z0) * (r1 - r0)
    assert np.all(r[inside] < wall[inside])          # no centre ever reaches the wall: no leak
    crossed = (z[:-1] >= z0) & (z[1:] < z0)          # through the neck's plane, downwards
    assert np.all(crossed.sum(axis=0) == 1)          # every particle once, none back up
    assert np.all(r[1:][crossed] < r0)               # inside the neck
    exits = t[1:][np.argmax(crossed, axis=0)]
    first, last = exits.min(), exits.max()
    # the middle of the lowest layer (z = 0.81) falls freely through the neck
    assert abs(first - np.sqrt(2 * (0.81 - z0) / G)) < 0.01
    # the last one no sooner than the top layer (z = 1.09) could fall there, and no later than the
    # lowest layer's arrival plus Torricelli's time to drain the funnel from rest
    # (discharge coefficient 0.6, the neck less a contact distance 0.04 m, packing 0.6)
    vol = 200 * 4 / 3 * np.pi * 0.02 ** 3 / 0.6
    u = np.linspace(0, 1, 20001)
    radius = lambda h: r0 + h * (r1 - r0) / (z1 - z0)
    h0 = u[np.searchsorted(np.cumsum(np.pi * radius(u * 0.3) ** 2) * 0.3 / len(u), vol)] * 0.3
    w = np.linspace(0, np.sqrt(h0), 20001)              # h = w^2 takes the 1/sqrt(h) away
    drain = np.trapezoid(2 * np.pi * radius(w ** 2) ** 2, w) / (0.6 * np.pi * (r0 - 0.04) ** 2 * np.sqrt(2 * G))
    assert np.sqrt(2 * (1.09 - z0) / G) < last < first + drain
    end = sim.state.position[sim.state.rows(water)]
    assert np.all((np.abs(end[:, :2]) < 0.4).all(axis=1) & (end[:, 2] > 0) & (end[:, 2] < 0.15))  # all in the tray


# Fig. 26 ------------------------------------------------------------------------------------

def floor_spread(sim):
    """Median distance from the axis of the fluid on the tray floor (centres below 0.1 m)."""
    s = sim.state
    p = s.position[s.material == sim.model.material_names.index("fluid")]
    return float(np.median(np.hypot(p[p[:, 2] < 0.1, 0], p[p[:, 2] < 0.1, 1])))


def test_viscous_fluid_spreads_slower_and_stays_in_the_tray():
    thick = bundled("viscous-tray")
    thin = bundled("viscous-tray", ("fluid: {radius: 0.02, density: 1000, viscosity: 5.0}",
                                  "fluid: {radius: 0.02, density: 1000, viscosity: 0.1}"))
    spread = {}
    for name, sim in (("thick", thick), ("thin", thin)):
        sim.run(16)                                  # 0.8 s: 21 shots of 25
        s = sim.state
        fluid = s.material == sim.model.material_names.index("fluid")
        p = s.position[fluid]
        assert sim.ctx.ledger["emitted"] == 21 * 25 == fluid.sum() and sim.ctx.ledger["removed"] == 0
        assert np.isclose(s.mass[fluid].sum(), 525 * 1000 * 4 / 3 * np.pi * 0.02 ** 3)
        assert np.all((np.abs(p[:, :2]) < 0.5).all(axis=1) & (p[:, 2] > 0))  # mass kept in the tray
        spread[name] = floor_spread(sim)
    # the thin fluid runs out faster: 0.27 against 0.20 m (0.36 against 0.21 while the emitter's
    # diagonal columns, exactly above the floor's diagonal edges, were pushed by both faces)
    assert spread["thin"] > 1.25 * spread["thick"]
    emitter = thick.config.controllers[0][1]
    assert (emitter["nx"], emitter["ny"], emitter["max_particles"]) == (5, 5, 2500)  # the paper's counts


# Fig. 28 ------------------------------------------------------------------------------------

def test_surface_dents_under_the_clusters_and_holds_them():
    sim = bundled("dented-surface")
    s = sim.state
    node = sim.model.node_paths.index("/frame/surface")
    surface = ids_of(sim, "/frame/surface")
    faces = s.tables["faces"]
    tri = np.stack([faces[k][faces["node"] == node] for k in "abc"], 1)
    xy = np.hypot(s.position[surface, 0], s.position[surface, 1])
    centre, ring = surface[np.argmin(xy)], surface[(xy > 0.25) & (xy < 0.3)]
    rails = s.id[np.isin(s.node, [i for i, p in enumerate(sim.model.node_paths) if "/rail-" in p])]
    water_type = sim.model.material_names.index("water")

    def sample(sim):
        s = sim.state
        verts = np.full((s.id.max() + 1, 3), np.nan)
        verts[s.id] = s.position
        water = s.material == water_type
        gap = s.position[water, 2] - surface_height(verts, tri, s.position[water])
        lowest = surface[np.argmin(verts[surface, 2])]
        held = s.rows(rails)
        reaction = -(s.force[held, 2] + G * s.mass[held]).sum()   # what the rails push up with
        carried = G * (s.mass[s.rows(surface)].sum() + s.mass[water].sum())
        return (verts[ring, 2].mean() - verts[centre, 2], np.nanmin(gap) if water.any() else np.inf,
                np.hypot(*verts[lowest, :2]), reaction, carried)

    t, v = record(sim, 50, 20, sample)               # the whole scene, 2.5 s, every 10 ms
    dent, gap, lowest_r, reaction, carried = (np.array(x) for x in zip(*v))
    assert sim.ctx.ledger["emitted"] == 10 * 14 and sim.ctx.ledger["removed"] == 0  # 14 clusters of 10
    unloaded = window(t, dent, 0.2, 0.6).mean()      # its own weight's bowl, before the first cluster lands (0.67 s)
    loaded = window(t, dent, 1.9, 2.5).mean()        # all landed
    assert loaded > unloaded + 0.1                   # a dent 10 cm deeper under the clusters
    assert np.all(lowest_r[t > 1.9] < 0.1)           # right under the emitter
    assert np.all(gap >= 0.0)                        # no particle below the surface
    rest = (t > 1.9)
    assert abs(reaction[rest].mean() / carried[rest].mean() - 1) < 0.03  # the rails carry it all


# Fig. 29 ------------------------------------------------------------------------------------

def chain_stiffness(k, links, reach=1, top=0.0):
    """Stiffness matrix of a rope of ``links + 1`` particles, springs k between particles up to
    ``reach`` apart along it, its top particle on a spring ``top`` to the ground."""
    K = np.zeros((links + 1, links + 1))
    for d in range(1, reach + 1):
        for i in range(links + 1 - d):
            K[np.ix_([i, i + d], [i, i + d])] += k * np.array([[1, -1], [-1, 1]])
    K[0, 0] += top
    return K


RAIL = 5.0e3  # the top particle rests on the rail's floor: the linear repulsion's stiffness


def chain_mode(k, c, m, links, reach=1):
    """Decay rate and angular frequency of the hanging rope's fundamental mode; its dashpots c
    sit on its springs k, a damping matrix (c / k) K without the rail's spring."""
    w2, modes = np.linalg.eigh(chain_stiffness(k, links, reach, RAIL) / m)
    mode = modes[:, 0]
    sigma = c / k * (mode @ chain_stiffness(k, links, reach) @ mode) / (2 * m)
    return sigma, np.sqrt(w2[0] - sigma ** 2)


def chain_stretch(k, m, links, reach=1):
    """How much longer than built the rope hangs, top to bottom, under m g on every particle."""
    u = np.linalg.solve(chain_stiffness(k, links, reach, RAIL), np.full(links + 1, m * G))
    return u[-1] - u[0]


def fit_mode(t, y, sigma, omega):
    """Least squares y = a + exp(-sigma t) (b cos wt + c sin wt): the rest value a, the
    residual's rms and the amplitude at t[0]."""
    decay = np.exp(-sigma * t)
    A = np.stack([np.ones_like(t), decay * np.cos(omega * t), decay * np.sin(omega * t)], 1)
    (a, b, c), *_ = np.linalg.lstsq(A, y, rcond=None)
    return a, np.sqrt(np.mean((y - A @ (a, b, c)) ** 2)), np.hypot(b, c) * decay[0]


def test_custom_binders_stretch_and_ring_as_the_spring_law_says():
    sim = bundled("binder-rack")
    s = sim.state
    assert (s.n, len(s.tables["cylinders"]["a"]), len(s.tables["binders"]["a"])) == (443, 883, 1300)
    b = s.tables["binders"]
    node_of = s.node[b["a"]]
    paths = sim.model.node_paths
    ropes = {"/rope-soft": (0.05, 150.0, 4.7, 1), "/rope-stiff": (0.05, 600.0, 4.7, 1),
             "/rope-short": (0.04, 150.0, 4.7, 1), "/rope-undamped": (0.05, 150.0, 0.0, 1),
             "/rope-braced": (None, 150.0, 4.7, 2)}
    for path, (rest, k, c, reach) in ropes.items():
        mine = node_of == paths.index(path)          # each binder carries its own node's settings
        assert mine.sum() == 20 * reach - (reach - 1)
        assert np.all(b["stiffness"][mine] == k) and np.all(b["damping"][mine] == c)
        if rest is not None:
            assert np.allclose(b["rest"][mine], rest)
    names = [p for p in paths if p != "/rail"]
    members = {p: ids_of(sim, p) for p in names}

    def sample(sim):  # each part's length, top particle to lowest particle
        z = {p: sim.state.position[sim.state.rows(i), 2] for p, i in members.items()}
        return [z[p].max() - z[p].min() for p in names]

    t, v = record(sim, 30, 5, sample)                # 1.5 s
    length = dict(zip(names, np.array(v).T))
    m, L = 0.01, 20
    law = m * G * L * (L + 1) / (2 * 150.0)          # link j from the bottom carries j m g: 0.137 m
    assert np.isclose(chain_stretch(150.0, m, L), law)
    late = t >= 0.4                                  # the higher modes have died out (they decay 9 times faster)
    for path, (rest, k, c, reach) in ropes.items():
        sigma, omega = chain_mode(k, c, m, L, reach)
        hang, rms, amp = fit_mode(t[late], length[path][late], sigma, omega)
        # each rope rings at its predicted rate and decay about the length the static spring law gives
        assert abs(hang - L * (rest or 0.05) - chain_stretch(k, m, L, reach)) < 0.01 * chain_stretch(k, m, L, reach)
        assert rms < (0.05 if c == 0 else 0.01) * amp  # undamped, its faster modes ring on too
        if c == 0:
            assert amp > 0.9 * law                   # still swinging through its whole stretch
    period = 2 * np.pi / chain_mode(150.0, 0.0, m, L)[1]   # 0.67 s
    first, last = (t > 0.16) & (t <= 0.16 + period), t > t[-1] - period

    def stretch(p):
        return length[p][last].mean() - 0.8

    # 4 times stiffer, a quarter of the stretch; a little less, as the soft one's braces turn
    # upright while it stretches 7 %
    assert 3.6 < stretch("/curtain-soft") / stretch("/curtain-stiff") < 4.0
    for path in ("/rope-undamped", "/curtain-dense"):  # no damping: they ring on undiminished
        assert np.ptp(length[path][last]) > 0.95 * np.ptp(length[path][first])
    for path in ("/rope-soft", "/curtain-soft"):       # damped: their swing falls by more than half
        assert np.ptp(length[path][last]) < 0.5 * np.ptp(length[path][first])
