"""Throughput of the benchmark workloads (docs/performance.md) through pytest-benchmark, with
the hand-written loop's figure measured in the same test (``extra_info``: particle-steps per
second of both, their ratio, bytes of arrays per particle, seconds of each part of the step).

Run:  pytest tests/benchmarks -o addopts="" --benchmark-autosave
(the default test run skips these; the short regression gate in test_regression_gate.py runs
in CI). Compilation and 10 warm-up steps happen in setup, outside the timed region; each round
times 100 steps (flood: after the bench's 1,000 steps of warm-up, its hand-written loop on the
fluid-box of the nearest n³).
"""
import numpy as np
import pytest

from fisxkit import yardstick
from fisxkit.bench import FLOOD_WARMUP, fluid_box, footprint, mean_neighbours

STEPS = 100
CASES = [(w, n) for n in (20, 50) for w in ("fluid-box", "fluid", "fluid-thermal", "fluid-container", "binders",
                                            "cylinders")] + [("fluid-box", 100), ("fluid", 100), ("flood", 0)]


@pytest.mark.parametrize("workload,n", CASES, ids=[w if w == "flood" else f"{w}-{n}" for w, n in CASES])
def test_throughput(benchmark, workload, n):
    held = {}

    def setup():
        sim = fluid_box(n, threads=2, workload=workload)
        held.setdefault("neighbours", mean_neighbours(sim))
        held.setdefault("box", (sim.positions.min(axis=0), sim.positions.max(axis=0), 2.0 * sim.state.radius.max()))
        for _ in range(FLOOD_WARMUP if workload == "flood" else 10):
            sim.step()
        sim.timings.clear()
        held["sim"] = sim
        return (sim,), {}

    def steps(sim):
        for _ in range(STEPS):
            sim.step()

    benchmark.pedantic(steps, setup=setup, rounds=3, iterations=1)
    sim = held["sim"]
    rate = sim.state.n * STEPS / benchmark.stats.stats.min
    hand = yardstick.measure(n or round(sim.state.n ** (1 / 3)), steps=STEPS, repeat=3)["particle_steps_per_second"]
    benchmark.extra_info.update(particles=sim.state.n, threads=sim.backend.threads, mean_neighbours=held["neighbours"],
                                particle_steps_per_second=rate, reference_per_second=hand, ratio=rate / hand,
                                bytes_per_particle=footprint(sim) / sim.state.n, seconds_by_part=dict(sim.timings))
    # the workload stayed physical: finite, and inside the box the start filled (walls, container or tray:
    # two radii of slack)
    lo, hi, slack = held["box"]
    assert np.isfinite(sim.kinetic_energy()) and sim.kinetic_energy() > 0
    free = ~sim.state.fixed
    assert np.all(sim.positions[free] > lo - slack) and np.all(sim.positions[free] < hi + slack)
