"""``fisxkit bench``: the fluid-box workload (shared/bench/FLUID-BOX.md) as a scene.

N = n³ particles (radius 0.5, mass 1) on a cubic lattice of spacing 0.9 with jitter
U(-0.05, 0.05), velocities Normal(0, 0.1), ``default_rng(12345)``; repulsion k (2r - d) for
d < 2r, k = 100 (restitution 1: no dashpot); pair damping c = 0.5 within h = 2.0; gravity;
walls at the box; semi-implicit Euler with dt = 1e-3. Reported: particle-steps per second
over the timed steps (compilation and 10 warm-up steps excluded) and mean neighbours within h.
"""
from __future__ import annotations

import time

import numpy as np

SPACING = 0.9


def fluid_box_yaml(n: int, backend: str = "single-scope", threads: int = 0) -> str:
    side = n * SPACING
    return f"""
scene: {{name: fluid-box-{n}, seed: 12345}}
time: {{frames: 1, frame_time: 1.0}}
integrator: {{step: fixed, dt: 1.0e-3, max_move: 10.0}}
backend: {{type: {backend}, threads: {threads}}}
materials:
  fluid: {{radius: 0.5, mass: 1.0}}
nodes:
  - name: box
    kind: block
    material: fluid
    size: [{side}, {side}, {side}]
    spacing: {SPACING}
    jitter: 0.05
    velocity_sigma: 0.1
    transform: {{translate: [{side / 2}, {side / 2}, {side / 2}]}}
dynamics:
  repulsion: {{stiffness: 100.0, restitution: 1.0}}
  pair-damping: {{damping: 0.5, range: 2.0}}
  gravity: {{g: [0, 0, -9.81]}}
controllers:
  - {{type: walls, min: [0, 0, 0], max: [{side}, {side}, {side}]}}
"""


def fluid_box(n: int, threads: int = 0):
    from .simulation import from_text
    return from_text(fluid_box_yaml(n, threads=threads), f"<fluid-box n={n}>")


def mean_neighbours(pos, h=2.0) -> float:
    """Mean number of other particles within h (grid hash, exact)."""
    from fisxkit_plugins.kernels.binders import pairs_within
    a, _ = pairs_within(pos, h)
    return 2.0 * len(a) / len(pos)


def measure(n: int, steps: int = 200, threads: int = 0, repeat: int = 2, warmup: int = 10) -> dict:
    sim = fluid_box(n, threads)
    neighbours = mean_neighbours(sim.positions)
    for _ in range(warmup):
        sim.step()
    best = float("inf")
    for _ in range(repeat):
        sim.backend.timings.clear()
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step()
        best = min(best, time.perf_counter() - t0)
    N = sim.state.n
    return {"n": n, "particles": N, "steps": steps, "threads": sim.backend.threads, "seconds": best,
            "particle_steps_per_second": N * steps / best, "mean_neighbours": neighbours,
            "timings": dict(sim.backend.timings)}


# careful hand-written numba cell list, float64, 2 threads, measured on this machine kind
# (shared/bench/FLUID-BOX.md), by particle count
PEER_HAND_NUMBA = {8000: 2.16e6, 32768: 1.80e6, 125000: 1.84e6}


def main(args) -> int:
    print(f"{'N':>8} {'threads':>7} {'Mpart-steps/s':>14} {'neighbours':>10} {'vs hand numba':>13}")
    for n in args.n:
        r = measure(n, args.steps, args.threads, args.repeat)
        peer = PEER_HAND_NUMBA.get(r["particles"])
        ratio = f"{r['particle_steps_per_second'] / peer:>12.2f}x" if peer else f"{'-':>13}"
        print(f"{r['particles']:>8} {r['threads']:>7} {r['particle_steps_per_second'] / 1e6:>14.3f} "
              f"{r['mean_neighbours']:>10.1f} {ratio}")
        total = sum(r["timings"].values())
        print("         " + ", ".join(f"{k} {v / total:.0%}" for k, v in r["timings"].items()))
    return 0
