"""Repulsion: head-on collisions, restitution and momentum."""
import numpy as np
import pytest

from conftest import scene

pytestmark = pytest.mark.usefixtures("backend")  # every test on every backend (conftest.py)


def collision(e, dt=2e-5):
    return scene(f"""
        scene: {{name: collision}}
        time: {{frames: 1, frame_time: 0.4}}
        integrator: {{step: fixed, dt: {dt}}}
        materials:
          ball: {{radius: 0.5, mass: 1.0}}
        nodes:
          - name: balls
            kind: particles
            material: ball
            points: [[-0.6, 0, 0], [0.6, 0, 0]]
            velocities: [[1.0, 0, 0], [-0.5, 0, 0]]
            masses: [1.0, 3.0]
        dynamics:
          repulsion: {{stiffness: 1.0e4, restitution: {e}}}
        """)


@pytest.mark.parametrize("e", [1.0, 0.5, 0.0])
def test_head_on_collision(e):
    sim = collision(e)
    m = sim.state.mass
    p0 = (m[:, None] * sim.velocities).sum(axis=0)
    approach = sim.velocities[0, 0] - sim.velocities[1, 0]
    sim.run(1)
    p1 = (m[:, None] * sim.velocities).sum(axis=0)
    assert np.all(np.abs(p1 - p0) <= 1e-14 * np.abs(m[:, None] * sim.velocities).sum())
    separation = sim.velocities[1, 0] - sim.velocities[0, 0]
    if e > 0:
        assert abs(separation / approach / e - 1) < 0.02
        assert sim.positions[1, 0] - sim.positions[0, 0] > 1.0  # they did part
    else:
        assert abs(separation) < 1e-3 * approach


def test_coincident_particles_push_apart_without_nan():
    sim = scene("""
        scene: {name: coincident}
        integrator: {step: fixed, dt: 1.0e-4}
        materials: {ball: {radius: 0.5, mass: 1.0}}
        nodes:
          - {name: two, kind: particles, material: ball, points: [[0, 0, 0], [0, 0, 0]]}
        dynamics:
          repulsion: {stiffness: 1.0e3, restitution: 1.0}
        """)
    sim.step()
    assert np.all(np.isfinite(sim.positions))
    assert sim.positions[0, 0] != sim.positions[1, 0]
    assert sim.momentum() == pytest.approx(0.0, abs=1e-15)
