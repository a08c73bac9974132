"""Thermal coupling: conservation of heat, direction of flow, analytic relaxation, reservoirs."""
import math

import numpy as np
import pytest

from conftest import scene

pytestmark = pytest.mark.usefixtures("backend")  # every test on every backend (conftest.py)

CLOUD = """
scene: {name: heat, seed: 11}
integrator: {step: fixed, dt: 1.0e-3}
materials:
  light: {radius: 0.05, mass: 0.1, heat_capacity: 0.5, conductance: 2.0}
  heavy: {radius: 0.05, mass: 0.3, heat_capacity: 4.0, conductance: 0.5}
nodes:
  - {name: hot, kind: block, material: light, size: [0.4, 0.4, 0.4], jitter: 0.01, temperature: 400.0}
  - {name: cold, kind: block, material: heavy, size: [0.4, 0.4, 0.4], jitter: 0.01, temperature: 250.0,
     velocity_sigma: 0.05, transform: {translate: [0.35, 0.05, 0.0]}}
dynamics:
  repulsion: {stiffness: 500.0, restitution: 0.8}
  thermal: {}
"""


def total_heat(s):
    return float(np.sum(s.heat_capacity * s.temperature))


def test_total_heat_conserved_with_mixed_capacities():
    sim = scene(CLOUD)
    s = sim.state
    assert set(np.unique(s.heat_capacity)) == {0.5, 4.0}
    q0 = total_heat(s)
    hot = s.node == 0
    t_hot0 = s.temperature[hot].mean()
    for _ in range(500):
        sim.step()
    assert abs(total_heat(s) / q0 - 1) < 1e-12
    assert s.temperature[hot].mean() < t_hot0 - 1.0  # heat flowed from hot to cold ...
    assert s.temperature[~hot].mean() > 250.0 + 0.1
    assert s.temperature.max() <= 400.0 and s.temperature.min() >= 250.0  # ... never past the extremes


PAIR = """
scene: {name: pair}
integrator: {step: fixed, dt: %g}
materials:
  a: {radius: 0.1, mass: 1.0, heat_capacity: 2.0, conductance: 3.0, temperature: 500.0}
  b: {radius: 0.1, mass: 1.0, heat_capacity: 0.5, conductance: 1.0, temperature: 300.0}
nodes:
  - {name: a, kind: particles, material: a, points: [[0, 0, 0]]}
  - {name: b, kind: particles, material: %s, points: [[0.3, 0, 0]]%s}
dynamics:
  thermal: {}
"""


def test_isolated_pair_relaxes_at_analytic_rate():
    dt = 1e-4
    sim = scene(PAIR % (dt, "b", ""))
    g, ca, cb = 0.5 * (3.0 + 1.0), 2.0, 0.5
    rate = g * (1 / ca + 1 / cb)  # d(Ta - Tb)/dt = -rate (Ta - Tb)
    t = 0.2
    for _ in range(round(t / dt)):
        sim.step()
    diff = sim.state.temperature[0] - sim.state.temperature[1]
    measured = -math.log(diff / 200.0) / t
    assert abs(measured / rate - 1) < 0.01, (measured, rate)
    # mean temperature weighted by capacity is the fixed point
    assert total_heat(sim.state) == pytest.approx(2.0 * 500 + 0.5 * 300, rel=1e-13)


def test_out_of_range_pair_exchanges_nothing():
    sim = scene((PAIR % (1e-3, "b", "")).replace("[0.3, 0, 0]", "[0.41, 0, 0]"))  # d > 2 (r_a + r_b)
    for _ in range(10):
        sim.step()
    np.testing.assert_array_equal(sim.state.temperature, [500.0, 300.0])


def test_fixed_particle_holds_its_temperature():
    sim = scene(PAIR % (1e-3, "b", ", fixed: true"))
    for _ in range(200):
        sim.step()
    assert sim.state.temperature[1] == 300.0  # the reservoir
    excess = sim.state.temperature[0] - 300.0  # relaxes at g / c_a = 2 / 2 per second
    assert abs(excess / (200.0 * math.exp(-1.0 * 0.2)) - 1) < 1e-3


def test_a_lattice_shell_on_the_reach_is_out_for_every_particle():
    """A cubic block at its default spacing s = 2r puts the 2s shell exactly on the reach 4r: with
    T = x^2 every interior particle takes q = g sum_j dx_j^2 = 18 g s^2 (26 neighbours within the
    reach; with the 2s shell 26 g s^2), the same for all, whatever the positions' round-off."""
    sim = scene("""
        scene: {name: lattice}
        integrator: {step: fixed, dt: 1.0e-3}
        materials: {m: {radius: 0.05, mass: 1.0, conductance: 1.0}}
        nodes: [{name: b, kind: block, material: m, size: [0.9, 0.9, 0.9], transform: {translate: [0.274, -0.46, -0.918]}}]
        dynamics: {thermal: {}}
        """)
    s = sim.state
    s.temperature[:] = 300.0 + 1e3 * s.position[:, 0] ** 2
    sim.backend.forces(s)
    lo, hi = s.position.min(axis=0), s.position.max(axis=0)
    inner = np.all((s.position > lo + 0.25) & (s.position < hi - 0.25), axis=1)
    assert inner.sum() >= 8
    np.testing.assert_allclose(s.heat[inner], 1e3 * 18 * 0.1 ** 2, rtol=1e-9)  # g (T_j - T_i) summed
