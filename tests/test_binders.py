"""Binders: the two-body damped oscillator against its analytic solution."""
import math

import numpy as np
import pytest

from conftest import scene

pytestmark = pytest.mark.usefixtures("backend")  # every test on every backend (conftest.py)

K, M1, M2, REST = 100.0, 1.0, 2.0, 0.8
MU = M1 * M2 / (M1 + M2)
OMEGA = math.sqrt(K / MU)
PERIOD = 2 * math.pi / OMEGA


def pair(damping, dt):
    return scene(f"""
        scene: {{name: oscillator}}
        time: {{frames: 1, frame_time: 1.0}}
        integrator: {{step: fixed, dt: {dt}}}
        materials:
          m: {{radius: 0.1, mass: 1.0}}
        nodes:
          - name: pair
            kind: particles
            material: m
            points: [[0, 0, 0], [1.0, 0, 0]]
            masses: [{M1}, {M2}]
            binders: {{connect: pairs, pairs: [[0, 1]], rest: {REST}, stiffness: {K}, damping: {damping}}}
        dynamics:
          binders: {{}}
        """)


def stretch(sim):
    return np.linalg.norm(sim.positions[0] - sim.positions[1]) - REST


def test_period_matches_two_body_formula():
    dt = 1e-4
    sim = pair(0.0, dt)
    crossings, prev, t = [], stretch(sim), 0.0
    while len(crossings) < 11:
        sim.step()
        t += dt
        s = stretch(sim)
        if prev > 0 >= s:  # downward zero crossing, interpolated
            crossings.append(t - dt * s / (s - prev))
        prev = s
    measured = (crossings[-1] - crossings[0]) / 10
    assert abs(measured / PERIOD - 1) < 0.005, (measured, PERIOD)


def test_undamped_energy_bounded_over_100_periods():
    dt = PERIOD / 200
    sim = pair(0.0, dt)
    e0 = sim.kinetic_energy() + sim.potential_energies()["binders"]
    energies = []
    for _ in range(int(100 * PERIOD / dt)):
        sim.step()
        energies.append(sim.kinetic_energy() + sim.potential_energies()["binders"])
    energies = np.array(energies)
    assert np.max(np.abs(energies / e0 - 1)) < 0.05  # symplectic: bounded oscillation
    first, last = energies[:2000].mean(), energies[-2000:].mean()
    assert abs(last / first - 1) < 1e-3  # and no drift


def test_damped_amplitude_decays_at_analytic_rate():
    c, dt = 0.5, 1e-4
    sim = pair(c, dt)
    peaks, t, prev2, prev = [], 0.0, None, stretch(sim)
    while t < 6.0:
        sim.step()
        t += dt
        s = stretch(sim)
        if prev2 is not None and prev > prev2 and prev >= s and prev > 0:
            peaks.append((t - dt, prev))
        prev2, prev = prev, s
    times, amps = np.array(peaks).T
    rate = -np.polyfit(times, np.log(amps), 1)[0]
    assert abs(rate / (c / (2 * MU)) - 1) < 0.01, rate
