"""Integrators and step controllers: convergence order, CFL stability, step accounting."""
import math

import numpy as np
import pytest

from conftest import scene
from fisxkit.errors import SimulationFailure

K, M1, M2 = 100.0, 1.0, 2.0
MU = M1 * M2 / (M1 + M2)
OMEGA = math.sqrt(K / MU)


def oscillator(method, step="fixed", dt=1e-3, stiffness=K, extra="", frame=0.1, frames=5):
    return scene(f"""
        scene: {{name: oscillator}}
        time: {{frames: {frames}, frame_time: {frame}}}
        integrator: {{method: {method}, step: {step}, dt: {dt}{extra}}}
        materials: {{m: {{radius: 0.1, mass: 1.0}}}}
        nodes:
          - {{name: pair, kind: particles, material: m, points: [[0, 0, 0], [1.0, 0, 0]], masses: [{M1}, {M2}],
             binders: {{connect: pairs, pairs: [[0, 1]], rest: 0.8, stiffness: {stiffness}, damping: 0.0}}}}
        dynamics:
          binders: {{}}
        """)


def exact_stretch(t):
    return 0.2 * math.cos(OMEGA * t)  # released at rest from a stretch of 0.2


@pytest.mark.parametrize("method,order", [("semi-implicit-euler", 1.0), ("velocity-verlet", 2.0), ("forest-ruth", 4.0)])
def test_convergence_order_on_the_oscillator(method, order):
    errors, steps = [], [2e-3, 1e-3, 5e-4, 2.5e-4]
    for dt in steps:
        sim = oscillator(method, dt=dt)
        sim.run()  # 0.5 s, about 1.4 periods
        d = np.linalg.norm(sim.positions[1] - sim.positions[0]) - 0.8
        errors.append(abs(d - exact_stretch(0.5)))
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(slope - order) < 0.2, (slope, errors)


def test_cfl_keeps_a_stiff_binder_stable_where_fixed_diverges():
    """With dt = 1.8 ms requested, a binder with sqrt(μ/k) = 0.82 ms (limit 2 sqrt(μ/k)): a fixed
    step diverges and the failure is reported; cfl limits the step by the binder and stays bounded."""
    stiff = 1.0e6
    fixed = oscillator("semi-implicit-euler", dt=1.8e-3, stiffness=stiff)
    with pytest.raises(SimulationFailure) as failure:
        fixed.run()
    message = str(failure.value)
    assert "would move a particle" in message and "particle ids" in message and "dynamic 'binders'" in message
    cfl = oscillator("semi-implicit-euler", step="cfl", dt=1.8e-3, stiffness=stiff, extra=", criteria: [binder]")
    e0 = cfl.kinetic_energy() + cfl.potential_energies()["binders"]
    energies = []
    for _ in range(5):
        cfl.advance_frame()
        energies.append(cfl.kinetic_energy() + cfl.potential_energies()["binders"])
    assert max(abs(e / e0 - 1) for e in energies) < 0.15  # symplectic at a constant step: bounded
    assert cfl.stepper.counts["binder"] > 0.9 * cfl.state.step  # the binder limited the steps
    assert cfl.state.time == pytest.approx(0.5, rel=1e-15)


def test_cfl_records_which_criterion_limited_each_step():
    sim = oscillator("semi-implicit-euler", step="cfl", dt=1.0, stiffness=100.0)
    sim.run()
    counts = sim.stepper.counts
    assert sum(counts.values()) == sim.state.step
    assert set(counts) <= {"speed", "force", "binder"} and counts.get("binder", 0) > 0


def test_forest_ruth_keeps_energy_and_momentum():
    sim = oscillator("forest-ruth", dt=2e-3, frames=20)  # 2 s, about 4 periods
    e0 = sim.kinetic_energy() + sim.potential_energies()["binders"]
    sim.run()
    assert abs(sim.kinetic_energy() + sim.potential_energies()["binders"] - e0) / e0 < 1e-6
    np.testing.assert_allclose((sim.state.mass[:, None] * sim.velocities).sum(axis=0), 0.0, atol=1e-12)
    assert sim.state.step == 1000  # one step of dt, three force passes each


def test_verlet_frames_end_synchronized():
    """Velocity Verlet's velocities are whole-step at the end of every frame: energy is the
    physical one, not a half-step one."""
    sim = oscillator("velocity-verlet", dt=1e-4)
    e0 = sim.kinetic_energy() + sim.potential_energies()["binders"]
    sim.run()
    e1 = sim.kinetic_energy() + sim.potential_energies()["binders"]
    assert abs(e1 / e0 - 1) < 1e-6
    momentum = (sim.state.mass[:, None] * sim.velocities).sum(axis=0)
    np.testing.assert_allclose(momentum, 0.0, atol=1e-12)


def drop(step, dt, k=1.0e7):
    return scene(f"""
        scene: {{name: drop}}
        time: {{frames: 10, frame_time: 0.1}}
        integrator: {{method: semi-implicit-euler, step: {step}, dt: {dt}}}
        materials: {{m: {{radius: 0.05, mass: 0.1}}}}
        nodes:
          - {{name: floor, kind: particles, material: m, fixed: true, points: [[0, 0, 0]]}}
          - {{name: ball, kind: particles, material: m, points: [[0, 0, 1.0]]}}
        dynamics:
          repulsion: {{stiffness: {k}, restitution: 1.0}}
          gravity: {{}}
        """)


def test_cfl_rides_a_brief_stiff_contact_where_fixed_at_its_mean_step_diverges():
    """A ball falls 0.9 m onto a stiff contact (sqrt(m/k) = 0.1 ms) and bounces. cfl's contact
    limit binds only particles near a contact, so it takes long steps in flight and short ones
    at the bounce; a fixed step equal to cfl's mean step is far too long for the contact, and
    the failure is reported."""
    cfl = drop("cfl", 0.1)
    e0 = cfl.kinetic_energy() + sum(cfl.potential_energies().values())
    cfl.run()
    e1 = cfl.kinetic_energy() + sum(cfl.potential_energies().values())
    assert cfl.positions[1, 2] > 0.5  # it bounced back up
    assert abs(e1 / e0 - 1) < 0.05  # elastic contact: energy kept through the event
    counts = cfl.stepper.counts
    assert counts["contact"] > 0 and counts["contact"] < 0.9 * cfl.state.step  # the contact limit acted briefly
    mean = cfl.state.time / cfl.state.step
    assert mean > 4 * math.sqrt(0.1 / 1.0e7)  # far beyond a linear contact's limit, 2 sqrt(m/k)
    fixed = drop("fixed", mean)
    with pytest.raises(SimulationFailure) as failure:
        fixed.run()
    message = str(failure.value)
    assert "would move a particle" in message and "particle ids 1" in message and "dynamic 'repulsion'" in message
