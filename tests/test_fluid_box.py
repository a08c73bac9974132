"""The fluid-box benchmark workload reproduces the reference physics (FLUID-BOX.md)."""
import numpy as np

from fisxkit.bench import fluid_box, mean_neighbours


def test_fluid_box_matches_reference_after_50_steps():
    sim = fluid_box(20)
    assert sim.state.n == 8000
    assert abs(mean_neighbours(sim.positions) - 35.8) < 1.0
    for _ in range(50):
        sim.step()
    assert abs(sim.kinetic_energy() / sim.state.n - 0.256735) < 5e-6
    np.testing.assert_allclose(sim.positions.mean(axis=0), [8.999583, 8.999639, 8.987557], atol=5e-6)
