"""Throughput of the fluid-box workload (shared/bench/FLUID-BOX.md), in particle-steps/s.

Run:  pytest tests/benchmarks -o addopts="" --benchmark-autosave
(the default test run skips benchmarks). Compilation and 10 warm-up steps happen in setup,
outside the timed region; each round times 200 steps. The figure is written to
``extra_info`` with the mean neighbour count.
"""
import pytest

from fisxkit.bench import fluid_box, mean_neighbours

STEPS = 200


@pytest.mark.parametrize("n", [20, 32, 50])
def test_fluid_box(benchmark, n):
    sims = {}

    def setup():
        sim = fluid_box(n, threads=2)
        sims.setdefault("neighbours", mean_neighbours(sim.positions))
        for _ in range(10):
            sim.step()
        sims["sim"] = sim
        return (sim,), {}

    def steps(sim):
        for _ in range(STEPS):
            sim.step()

    benchmark.pedantic(steps, setup=setup, rounds=3, iterations=1)
    sim = sims["sim"]
    best = benchmark.stats.stats.min
    benchmark.extra_info.update(particles=sim.state.n, threads=sim.backend.threads,
                                mean_neighbours=sims["neighbours"],
                                particle_steps_per_second=sim.state.n * STEPS / best)
    assert sim.kinetic_energy() > 0  # the workload ran and stayed finite
