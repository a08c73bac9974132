"""The fluid-box benchmark workload reproduces the reference physics (docs/performance.md),
in fisxkit and in the hand-written loop every throughput ratio divides by."""
import numpy as np

from fisxkit import yardstick
from fisxkit.bench import fluid_box, mean_neighbours


def test_fluid_box_matches_reference_after_50_steps():
    sim = fluid_box(20)
    assert sim.state.n == 8000
    assert abs(mean_neighbours(sim.positions) - 35.8) < 1.0
    for _ in range(50):
        sim.step()
    assert abs(sim.kinetic_energy() / sim.state.n - 0.256735) < 5e-6
    np.testing.assert_allclose(sim.positions.mean(axis=0), [8.999583, 8.999639, 8.987557], atol=5e-6)


def test_the_hand_written_loop_computes_the_same_workload():
    hand, sim = yardstick.Yardstick(20), fluid_box(20)
    np.testing.assert_allclose(np.sort(hand.pos, axis=0), np.sort(sim.positions, axis=0), atol=1e-12)  # one start
    for _ in range(50):
        hand.step()
        sim.step()
    assert abs(hand.kinetic_energy() / hand.n - 0.256735) < 5e-6
    np.testing.assert_allclose(hand.pos.mean(axis=0), [8.999583, 8.999639, 8.987557], atol=5e-6)
    assert abs(hand.kinetic_energy() / sim.kinetic_energy() - 1) < 1e-12  # the same physics to round-off
