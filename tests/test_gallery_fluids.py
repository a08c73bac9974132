"""The paper's fluid gallery figures, each shipped scene run (shortened) and held to what its
figure shows, in numbers: Fig. 32 (scenes/terrain-pools.yaml), Fig. 33 (mushroom-jet) and
Fig. 35 (wall-penetration)."""
import numpy as np
import pytest
from conftest import bundled

SINGLE = ("backend: {type: multi-scope, threads: 1}", "backend: {type: single-scope, threads: 1}")


def by_id(state, rows):
    """Rows of the live state in id order (the backends may sort particles differently)."""
    order = np.argsort(state.id[rows])
    return {k: getattr(state, k)[rows][order] for k in ("position", "velocity", "temperature", "viscosity")
            if hasattr(state, k)}


# -- Fig. 32: terrain on the multiple-scope backend ------------------------------------------

def mesh_height(vertices, x, y):
    """Height of the terrain's faces (33 x 33 grid, x fastest, cells split along a-c) at x, y."""
    n = round(np.sqrt(len(vertices)))
    v = vertices[np.lexsort((vertices[:, 0], vertices[:, 1]))]
    h, lo, hi = v[:, 2].reshape(n, n), v[0, 0], v[-1, 0]
    fx, fy = (x - lo) / (hi - lo) * (n - 1), (y - lo) / (hi - lo) * (n - 1)
    i, j = np.clip(fx.astype(int), 0, n - 2), np.clip(fy.astype(int), 0, n - 2)
    tx, ty = fx - i, fy - j
    a, b, c, d = h[j, i], h[j, i + 1], h[j + 1, i + 1], h[j + 1, i]
    return np.where(tx >= ty, a + tx * (b - a) + ty * (c - b), a + tx * (c - d) + ty * (d - a))


@pytest.fixture(scope="module")
def terrain():
    multi, single = bundled("terrain-pools"), bundled("terrain-pools", SINGLE)
    s = multi.state
    fluid = s.node == 2
    ground = s.position[s.node == 0].copy()
    start = {"mass": s.mass[fluid].sum(), "under": mesh_height(ground, *s.position[fluid, :2].T)}
    multi.run(10), single.run(10)  # 0.5 s: the fluid runs down the hills into the basins
    early = by_id(multi.state, multi.state.node == 2), by_id(single.state, single.state.node == 2)
    multi.run(6)  # 0.8 s
    return multi, ground, start, early


def test_terrain_pools_runs_on_multi_scope_and_matches_single_scope(terrain):
    multi, ground, _, (m, s) = terrain
    assert multi.config.backend["type"] == "multi-scope"
    assert len(m["position"]) == 4500 and len(ground) == 33 * 33
    # decomposition invariance after 500 steps with a hundred contacts on the faces: the
    # backends differ by round-off, which the collisions amplify about twentyfold every 0.1 s
    # (measured 4e-13 m at 0.4 s, 7e-12 m at 0.5 s, 1e-10 m at 0.6 s)
    assert np.abs(m["position"] - s["position"]).max() < 1e-9
    assert np.abs(m["velocity"] - s["velocity"]).max() < 1e-7
    clearance = m["position"][:, 2] - mesh_height(ground, *m["position"][:, :2].T)
    assert np.sum(clearance < 0.12) > 100  # on the faces (touching at 0.07 m along their normal)


def test_terrain_pools_keeps_its_fluid_above_the_faces_and_fills_the_basins(terrain):
    multi, ground, start, _ = terrain
    s = multi.state
    fluid = s.node == 2
    p = s.position[fluid]
    assert fluid.sum() == 4500 and abs(s.mass[fluid].sum() / start["mass"] - 1) < 1e-14
    under = mesh_height(ground, p[:, 0], p[:, 1])
    assert np.all(np.abs(p[:, :2]) < 2.05)  # inside the tray
    assert (p[:, 2] - under).min() > 0.035  # none below the faces (touching at 0.07 m): no leak
    # released over hills and basins alike (a sixth over ground higher than 0.3 m), the water
    # has run off the hills into the basins
    assert np.mean(start["under"] > 0.3) > 0.15 and np.mean(start["under"] < 0) < 0.75
    assert np.mean(under > 0.3) < 0.002
    assert np.mean(under < 0) > 0.9
    assert under.mean() < start["under"].mean() - 0.25


# -- Fig. 33: a jet mushrooming under gravity -------------------------------------------------

def test_mushroom_jet_spreads_into_a_cap_wider_than_its_stem():
    sim = bundled("mushroom-jet")
    assert sim.config.backend["type"] == "multi-scope"
    sim.run(14)  # 0.7 s: the nozzle has just shot its last particles
    s = sim.state
    water = s.material == sim.model.material_names.index("water")
    assert sim.ctx.ledger["emitted"] == 3200 and water.sum() == 3200
    p, v = s.position[water], s.velocity[water]
    r = np.hypot(p[:, 0], p[:, 1])
    head = p[:, 2] > p[:, 2].max() - 0.25
    stem = (p[:, 2] > 0.2) & (p[:, 2] < 0.5)
    assert head.sum() > 500 and stem.sum() > 100
    cap, neck = np.quantile(r[head], 0.95), np.quantile(r[stem], 0.95)
    assert cap > 2.0 * neck  # the mushroom
    assert neck < 0.3  # the stem is as wide as the nozzle (8 x 8 at 0.05 m, half-diagonal 0.25 m)
    # why: the head has stalled under gravity while the stem still rises into it, and the
    # arriving fluid leaves sideways
    assert abs(v[head, 2].mean()) < 1.0 and v[stem, 2].mean() > 2.5
    radial = np.sum(p[head, :2] * v[head, :2], axis=1) / np.maximum(r[head], 1e-9)
    assert radial.mean() > 0.3


# -- Fig. 35: thermal wall penetration ----------------------------------------------------------

PLATE_X, HOLE = 0.706, 0.3  # the back plate and the half-width of its hole


def through(sim):
    """Melt particles that came through the hole: behind the plate, within the hole's span."""
    s = sim.state
    p = s.position[s.material == sim.model.material_names.index("melt")]
    return int(np.sum((p[:, 0] > PLATE_X + 0.1) & (np.abs(p[:, 1]) < 2 * HOLE) & (np.abs(p[:, 2]) < 2 * HOLE)))


def test_hot_jet_breaches_the_wall_only_after_heating_it_past_the_transition():
    hot = bundled("wall-penetration")
    s = hot.state
    wall = s.node == 0
    assert wall.sum() == 2184 and not s.fixed[wall].any()  # a wall of free particles
    plug = wall & np.all(np.abs(s.position[:, 1:]) < HOLE, axis=1)  # the wax in front of the hole
    ids = s.id[plug]
    assert plug.sum() > 50
    frames = 0
    while through(hot) < 10:
        hot.run(1)
        frames += 1
        assert frames <= 30, "no breach within 1.2 s"
    breach = s.time
    assert breach > 0.6  # the jet strikes at 0.15 s: the wall held at first
    mine = np.isin(s.id, ids)
    assert np.median(s.temperature[mine]) > 350.0  # the plug had heated past the transition
    assert np.median(s.viscosity[mine]) < 1.0  # and thinned from 500 N s/m

    # control: the same jet with heat exchange off never gets through; the cold wall holds
    off = ("conductance: 4.0}", "conductance: 0.0}"), ("conductance: 0.25}", "conductance: 0.0}")
    cold = bundled("wall-penetration", *off)
    c = cold.state
    start = by_id(c, c.node == 0)["position"]
    cold.run(frames + 5)  # 0.2 s past the hot run's breach
    assert through(cold) == 0
    wall = by_id(c, c.node == 0)
    assert len(wall["position"]) == 2184
    assert np.all(wall["temperature"] == 280.0) and np.all(wall["viscosity"] == 500.0)
    assert np.all(wall["position"][:, 0] < PLATE_X)  # nothing of the wall pushed through the hole
    assert np.abs(wall["position"] - start).max() < 0.2  # it creeps (11 cm at most)
