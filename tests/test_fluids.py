"""Fluids: attraction (pseudo-density), viscosity, thermal, and their fused combinations."""
import itertools
import math
from pathlib import Path

import numpy as np
import pytest

import fisxkit
from conftest import scene
from fisxkit.backends import scratch

pytestmark = pytest.mark.usefixtures("backend")  # every test on every backend (conftest.py)

ROOT = Path(__file__).resolve().parents[1]


def test_slab_in_zero_gravity_settles_into_a_round_droplet():
    sim = fisxkit.load_scene(ROOT / "scenes" / "droplet.yaml")
    def shape():
        q = sim.positions - sim.positions.mean(axis=0)
        sigma = np.sqrt(np.linalg.eigvalsh(q.T @ q / len(q)))  # principal radii of gyration
        return sigma.max() / sigma.min(), math.sqrt(5.0) * sigma.mean(), np.linalg.norm(q, axis=1)
    assert shape()[0] > 1.9  # it starts as a 2:1:1 slab
    sim.run()  # 8 s
    ratio, radius, r = shape()  # radius of the uniform ball with the same gyration
    rest = sim.model.dynamic("attraction").params["rest_density"]
    assert abs(sim.state.pseudo_density.mean() / rest - 1) < 0.05
    assert ratio < 1.2
    assert r.max() < 2 * radius  # nothing ejected
    rms_speed = math.sqrt(2 * sim.kinetic_energy() / sim.state.mass.sum())
    assert rms_speed < 0.02  # m/s: settled (the loosening slab peaks near 0.9 m/s)


FLUID = """
scene: {name: fluid, seed: 5}
integrator: {step: fixed, dt: 1.0e-3}
materials:
  water: {radius: 0.05, mass: 0.5%(water)s}
  oil: {radius: 0.06, mass: 0.4%(oil)s}
nodes:
  - {name: w, kind: block, material: water, size: [0.5, 0.5, 0.5], spacing: 0.095, jitter: 0.02,
     velocity_sigma: 0.3%(hot)s}
  - {name: o, kind: block, material: oil, size: [0.4, 0.4, 0.4], spacing: 0.11, jitter: 0.02,
     velocity_sigma: 0.3%(cold)s, transform: {translate: [0.42, 0, 0]}}
dynamics:
%(dynamics)s
"""
DYNAMICS = {
    "repulsion": "  repulsion: {stiffness: 800.0, restitution: 0.3}",
    "attraction": "  attraction: {range: 0.24, stiffness: 5.0, rest_density: 4.5}",
    "viscosity": "  viscosity: {}",
    "thermal": "  thermal: {}",
}


def fluid_text(names):
    """The two-material fluid with the named dynamics; fields set only where declared."""
    visc, heat = "viscosity" in names, "thermal" in names
    return FLUID % {
        "water": (", viscosity: 0.7" if visc else "") + (", heat_capacity: 2.0, conductance: 1.5" if heat else ""),
        "oil": (", viscosity: 2.0" if visc else "") + (", heat_capacity: 0.7, conductance: 0.4" if heat else ""),
        "hot": ", temperature: 350.0" if heat else "", "cold": ", temperature: 280.0" if heat else "",
        "dynamics": "\n".join(DYNAMICS[n] for n in names)}


def fluid(names):
    return scene(fluid_text(names))


@np.errstate(invalid="ignore", divide="ignore")
def naive(s, model, names):
    """Force and heat of each named dynamic, from its formula over all pairs (O(N²))."""
    p, v, r = s.position, s.velocity, s.radius
    dx = p[:, None, :] - p[None, :, :]
    d = np.linalg.norm(dx, axis=2)
    np.fill_diagonal(d, np.inf)
    u = dx / d[:, :, None]
    vn = np.einsum("ijk,ijk->ij", v[:, None, :] - v[None, :, :], u)
    rsum = r[:, None] + r[None, :]
    force, heat = np.zeros_like(p), np.zeros(len(p))
    if "repulsion" in names:
        par = model.dynamic("repulsion").params
        e = par["restitution"]
        zeta = -np.log(e) / np.sqrt(np.pi ** 2 + np.log(e) ** 2)
        mu = 1 / (s.inv_mass[:, None] + s.inv_mass[None, :])
        fn = np.where(rsum - d > 0, par["stiffness"] * (rsum - d) - 2 * zeta * np.sqrt(par["stiffness"] * mu) * vn, 0)
        force += (fn[:, :, None] * u).sum(axis=1)
    if "attraction" in names:
        par = model.dynamic("attraction").params
        h = par["range"]
        w = np.where(d < h, 1 - d / h, 0.0)
        density = (w ** 2).sum(axis=1)
        np.testing.assert_allclose(s.pseudo_density, density, rtol=1e-12)
        fa = par["stiffness"] * (0.5 * (density[:, None] + density[None, :]) - par["rest_density"]) * w
        force += (fa[:, :, None] * u).sum(axis=1)
    if "viscosity" in names:
        half = 0.5 * rsum
        gap = d - rsum
        wv = np.where(gap < half, (1 - gap / half) ** 2, 0.0)
        fv = -0.5 * (s.viscosity[:, None] + s.viscosity[None, :]) * vn * wv
        force += (fv[:, :, None] * u).sum(axis=1)
    if "thermal" in names:
        g = 0.5 * (s.conductance[:, None] + s.conductance[None, :])
        q = np.where(d < 2 * rsum, g * (s.temperature[None, :] - s.temperature[:, None]), 0.0)
        heat += q.sum(axis=1)
    return force, heat


SUBSETS = [c for k in range(1, 5) for c in itertools.combinations(DYNAMICS, k)]


@pytest.mark.parametrize("names", SUBSETS, ids=["+".join(c) for c in SUBSETS])
def test_fused_combination_equals_naive_sum(names):
    sim = fluid(names)
    for _ in range(2):
        sim.step()
    s = sim.state
    sim.backend.forces(s)
    force, heat = naive(s, sim.model, names)
    if any(n != "thermal" for n in names):
        assert np.abs(force).max() > 0
        assert np.abs(s.force - force).max() <= 1e-12 * np.abs(force).max()
    if "thermal" in names:
        assert np.abs(s.heat - heat).max() <= 1e-12 * np.abs(heat).max()
    phases = sim.kernel_source().count("\ndef _scope_phase")
    assert phases == (2 if "attraction" in names else 1)  # one traversal per phase, whatever the mix


def test_rows_with_more_partners_than_a_scratch_block_meet_all_of_them(backend):
    """A half traversal meets a row's partners in blocks of scratch.BLOCK: a reach of 0.40 m at
    a spacing of 0.095 m lists up to 120 partners a row in single-scope (two blocks), every one
    counted; on both backends the forces are the O(N²) sum's."""
    sim = scene(fluid_text(["repulsion", "attraction", "viscosity"]).replace("range: 0.24", "range: 0.40"))
    sim.step()
    s = sim.state
    sim.backend.forces(s)
    if backend == "single-scope":
        longest = max(int((nl.end - nl.start)[:s.n].max()) for nl in sim.backend.lists.values())
        assert longest > scratch.BLOCK
    force, _ = naive(s, sim.model, ["repulsion", "attraction", "viscosity"])
    assert np.abs(s.force - force).max() <= 1e-12 * np.abs(force).max()


def test_momentum_conserved_with_attraction_and_viscosity():
    sim = fluid(["repulsion", "attraction", "viscosity"])
    p0 = sim.momentum()
    scale = np.sum(sim.state.mass[:, None] * np.abs(sim.velocities))
    for _ in range(1000):
        sim.step()
    assert np.abs(sim.momentum() - p0).max() <= 1e-12 * scale
    assert sim.kinetic_energy() > 0


def test_viscosity_damps_relative_velocity_at_the_law_rate():
    """Two overlapping particles drifting apart slowly: v_rel decays at c w (1/m_a + 1/m_b)."""
    ra, rb, d = 0.05, 0.07, 0.1  # gap -0.02, half mean diameter s = 0.06: weight (1 + 0.02/0.06)^2
    sim = scene(f"""
        scene: {{name: drag}}
        integrator: {{step: fixed, dt: 1.0e-4}}
        materials: {{m: {{radius: {ra}, mass: 1.0}}}}
        nodes:
          - {{name: two, kind: particles, material: m, points: [[0, 0, 0], [{d}, 0, 0]], radii: [{ra}, {rb}],
             masses: [1.0, 3.0], velocities: [[-1.0e-6, 0, 0], [1.0e-6, 0, 0]]}}
        dynamics:
          viscosity: {{viscosity: 0.4}}
        """)
    w = (1 + 0.02 / 0.06) ** 2
    rate = 0.4 * w * (1 / 1.0 + 1 / 3.0)
    t = 0.5
    for _ in range(round(t / 1e-4)):
        sim.step()
    vrel = sim.velocities[1, 0] - sim.velocities[0, 0]
    assert abs(-math.log(vrel / 2e-6) / t / rate - 1) < 0.005
    assert sim.momentum()[0] == pytest.approx(-1e-6 + 3e-6, abs=1e-18)


def test_temperature_viscosity_follows_the_declared_table():
    text = fluid_text(["viscosity", "thermal"])
    text += """controllers:
  - {type: temperature-viscosity, table: [[280, 3.0], [300, 2.0], [340, 0.5], [400, 0.1]]}
"""
    sim = scene(text)
    for _ in range(20):
        sim.step()  # heat moves: temperatures now spread between 280 and 350
    s = sim.state
    t = s.temperature.copy()
    assert len(np.unique(np.round(t, 6))) > 50
    sim.step()  # the map runs before the force pass, on the temperatures of the step start
    expected = np.interp(t, [280, 300, 340, 400], [3.0, 2.0, 0.5, 0.1])
    np.testing.assert_array_equal(s.viscosity, expected)
    hot = t > 340
    assert hot.any() and np.all(s.viscosity[hot] < 0.5)  # the heated region thinned


def test_temperature_viscosity_arrhenius_curve():
    text = fluid_text(["viscosity", "thermal"])
    text += """controllers:
  - {type: temperature-viscosity, curve: arrhenius, reference_viscosity: 1.0, reference_temperature: 300.0,
     activation: 2000.0, materials: [oil]}
"""
    sim = scene(text)
    s = sim.state
    water_before = s.viscosity[s.material == 0].copy()
    sim.step()
    oil = s.material == 1
    np.testing.assert_allclose(s.viscosity[oil], np.exp(2000.0 * (1 / 280.0 - 1 / 300.0)), rtol=1e-14)
    np.testing.assert_array_equal(s.viscosity[~oil], water_before)  # other materials untouched
