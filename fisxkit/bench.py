"""``fisxkit bench``: throughput workloads on the fluid-box lattice (docs/performance.md).

N = n³ particles (radius 0.5, mass 1) on a cubic lattice of spacing 0.9 with jitter
U(-0.05, 0.05), velocities Normal(0, 0.1), ``default_rng(12345)``, gravity, walls at the box,
semi-implicit Euler with dt = 1e-3. Workloads:

* ``fluid-box``: the yardstick itself: repulsion k (2r - d) for d < 2r, k = 100 (restitution 1:
  no dashpot) and pair damping c = 0.5 within h = 2.0: one phase;
* ``fluid``: repulsion, attraction (h = 2.0) and viscosity: two phases (density, then forces);
* ``fluid-thermal``: ``fluid`` plus thermal coupling in the same traversals;
* ``fluid-container``: ``fluid`` held by a closed box of about 2,000 fixed faces (the face
  contacts run inside the force traversal) instead of the walls controller.

Reported: particle-steps per second over the timed steps (compilation and 10 warm-up steps
excluded), the mean number of neighbours within 2.0 at the start, and where the time went.
"""
from __future__ import annotations

import time

from .timing import table as timing_table

SPACING = 0.9
WORKLOADS = {
    "fluid-box": ("{radius: 0.5, mass: 1.0}",
                  "  repulsion: {stiffness: 100.0, restitution: 1.0}\n"
                  "  pair-damping: {damping: 0.5, range: 2.0}"),
    "fluid": ("{radius: 0.5, mass: 1.0, viscosity: 0.5}",
              "  repulsion: {stiffness: 100.0, restitution: 1.0}\n"
              "  attraction: {range: 2.0, stiffness: 2.0, rest_density: 3.8}\n"
              "  viscosity: {}"),
    "fluid-thermal": ("{radius: 0.5, mass: 1.0, viscosity: 0.5, heat_capacity: 1.0, conductance: 0.1}",
                      "  repulsion: {stiffness: 100.0, restitution: 1.0}\n"
                      "  attraction: {range: 2.0, stiffness: 2.0, rest_density: 3.8}\n"
                      "  viscosity: {}\n"
                      "  thermal: {}"),
}


def box_yaml(n: int, workload: str = "fluid-box", threads: int = 0, backend: str = "single-scope") -> str:
    side = n * SPACING
    container = workload == "fluid-container"
    material, dynamics = WORKLOADS["fluid" if container else workload]
    if container:  # a closed box of faces just outside the lattice: 12 k^2 faces, about 2,000
        k = 13
        bounds = f"""  - name: container
    kind: box
    material: wall
    size: [{side + 1.0}, {side + 1.0}, {side + 1.0}]
    spacing: {(side + 1.0) / k}
    transform: {{translate: [{side / 2}, {side / 2}, {side / 2}]}}
"""
        walls, wall_material, dynamics = "", "\n  wall: {radius: 0.5, mass: 1.0, viscosity: 0.5}", dynamics + "\n  face: {}"
    else:
        bounds, wall_material = "", ""
        walls = f"controllers:\n  - {{type: walls, min: [0, 0, 0], max: [{side}, {side}, {side}]}}"
    return f"""
scene: {{name: {workload}-{n}, seed: 12345}}
time: {{frames: 1, frame_time: 1.0}}
integrator: {{step: fixed, dt: 1.0e-3, max_move: 10.0}}
backend: {{type: {backend}, threads: {threads}}}
materials:
  fluid: {material}{wall_material}
nodes:
{bounds}
  - name: box
    kind: block
    material: fluid
    size: [{side}, {side}, {side}]
    spacing: {SPACING}
    jitter: 0.05
    velocity_sigma: 0.1
    transform: {{translate: [{side / 2}, {side / 2}, {side / 2}]}}
dynamics:
{dynamics}
  gravity: {{g: [0, 0, -9.81]}}
{walls}
"""


def fluid_box(n: int, threads: int = 0, workload: str = "fluid-box", backend: str = "single-scope"):
    from .simulation import from_text
    return from_text(box_yaml(n, workload, threads, backend), f"<{workload} n={n}>")


def mean_neighbours(pos, h=2.0) -> float:
    """Mean number of other particles within h (grid hash, exact)."""
    from fisxkit_plugins.kernels.binders import pairs_within
    a, _ = pairs_within(pos, h)
    return 2.0 * len(a) / len(pos)


def measure(n: int, steps: int = 200, threads: int = 0, repeat: int = 2, warmup: int = 10,
            workload: str = "fluid-box", backend: str = "single-scope") -> dict:
    sim = fluid_box(n, threads, workload, backend)
    neighbours = mean_neighbours(sim.positions)  # before the first step: every process holds the whole box
    for _ in range(warmup):
        sim.step()
    sim.timings.clear()
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step()
        best = min(best, time.perf_counter() - t0)
    N = sim.comm.sum(sim.state.n)  # under mpiexec: over every rank
    best = sim.comm.max(best)  # the slowest rank sets the pace
    return {"n": n, "particles": N, "steps": steps, "threads": sim.backend.threads, "backend": backend, "seconds": best,
            "particle_steps_per_second": N * steps / best, "mean_neighbours": neighbours,
            "timings": dict(sim.timings)}


# careful hand-written numba cell list, float64, 2 threads, measured on this machine kind
# (2026-12-13, docs/performance.md), by particle count
PEER_HAND_NUMBA = {8000: 2.16e6, 32768: 1.80e6, 125000: 1.84e6}


def main(args) -> int:
    """Under mpiexec every rank runs the workloads (multi-scope) and the first prints."""
    from .comm import world
    say = print if world().rank == 0 else _silent
    results = {}
    for workload in args.workload:
        say(f"workload {workload}, backend {args.backend}")
        say(f"{'N':>8} {'threads':>7} {'Mpart-steps/s':>14} {'neighbours':>10} {'vs hand numba':>13}")
        for n in args.n:
            r = results[workload, n] = measure(n, args.steps, args.threads, args.repeat, workload=workload,
                                               backend=args.backend)
            _report(r, workload, args, say)
    for other, what in (("fluid-thermal", "thermal"), ("fluid-container", "a container of faces")):
        if ("fluid", args.n[-1]) in results and (other, args.n[-1]) in results:
            a, b = results["fluid", args.n[-1]], results[other, args.n[-1]]
            extra = (b["seconds"] / b["particles"]) / (a["seconds"] / a["particles"]) - 1
            say(f"{what} adds {extra:.1%} to the time per particle-step of fluid at N = {a['particles']}")
    return 0


def _silent(*args, **kwargs):
    pass


def _report(r, workload, args, say=print):
    peer = PEER_HAND_NUMBA.get(r["particles"]) if workload == "fluid-box" else None
    ratio = f"{r['particle_steps_per_second'] / peer:>12.2f}x" if peer else f"{'-':>13}"
    say(f"{r['particles']:>8} {r['threads']:>7} {r['particle_steps_per_second'] / 1e6:>14.3f} "
          f"{r['mean_neighbours']:>10.1f} {ratio}")
    say(timing_table(r["timings"], r["steps"] * args.repeat, r["particles"]), end="\n\n")
