"""Throughput of the fluid-box workloads (docs/performance.md), in particle-steps/s.

Run:  pytest tests/benchmarks -o addopts="" --benchmark-autosave
(the default test run skips benchmarks). Compilation and 10 warm-up steps happen in setup,
outside the timed region; each round times 200 steps. ``extra_info`` records particle-steps
per second, the mean neighbour count and the seconds of each part of the step.
"""
import pytest

from fisxkit.bench import fluid_box, mean_neighbours

STEPS = 200
CASES = [("fluid-box", 20), ("fluid-box", 32), ("fluid-box", 50), ("fluid", 50), ("fluid-thermal", 50),
         ("fluid", 37), ("fluid-container", 37)]


@pytest.mark.parametrize("workload,n", CASES, ids=[f"{w}-{n}" for w, n in CASES])
def test_throughput(benchmark, workload, n):
    held = {}

    def setup():
        sim = fluid_box(n, threads=2, workload=workload)
        held.setdefault("neighbours", mean_neighbours(sim.positions))
        for _ in range(10):
            sim.step()
        sim.timings.clear()
        held["sim"] = sim
        return (sim,), {}

    def steps(sim):
        for _ in range(STEPS):
            sim.step()

    benchmark.pedantic(steps, setup=setup, rounds=3, iterations=1)
    sim = held["sim"]
    benchmark.extra_info.update(particles=sim.state.n, threads=sim.backend.threads,
                                mean_neighbours=held["neighbours"],
                                particle_steps_per_second=sim.state.n * STEPS / benchmark.stats.stats.min,
                                seconds_by_part=dict(sim.timings))
    assert sim.kinetic_energy() > 0  # the workload ran and stayed finite
