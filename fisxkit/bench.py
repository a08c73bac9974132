"""``fisxkit bench``: throughput workloads on the fluid-box lattice (docs/performance.md).

N = n³ particles (radius 0.5, mass 1) on a cubic lattice of spacing 0.9 with jitter
U(-0.05, 0.05), velocities Normal(0, 0.1), ``default_rng(12345)``, gravity, walls at the box,
semi-implicit Euler with dt = 1e-3. Workloads:

* ``fluid-box``: the yardstick itself: repulsion k (2r - d) for d < 2r, k = 100 (restitution 1:
  no dashpot) and pair damping c = 0.5 within h = 2.0: one phase;
* ``fluid``: repulsion, attraction (h = 2.0) and viscosity: two phases (density, then forces);
* ``fluid-thermal``: ``fluid`` plus thermal coupling in the same traversals;
* ``fluid-container``: ``fluid`` held by a closed box of about 2,000 fixed faces (the face
  contacts run inside the force traversal) instead of the walls controller;
* ``binders``: the lattice as one soft solid: repulsion, binders to the lattice neighbours and
  diagonals (bond loops), gravity, walls;
* ``cylinders``: fluid-box with a rack of fixed rods through it: rods of radius 0.25 along x
  at y, z = 3.6 k inside the box (every fourth lattice plane, midway between two layers; n >= 5),
  each a chain of about n / 4 segments (fluid-box's dynamics meet them through the ``cylinder``
  shadows; 144 rods of 12 segments at n = 50);
* ``flood``: the bundled ``flood`` scene (9,072 fluid particles, a terrain and a tray of 5,120
  faces, two phases), timed after 1,000 steps (0.5 s: the water has reached the terrain; the
  timed passes run on from there, so the figure depends on ``steps`` and ``repeat``); its N is
  the scene's whatever ``n`` says, and its hand-written loop runs the fluid-box of the nearest n³.

Every figure is measured beside the hand-written loop of ``fisxkit/yardstick.py`` on the
fluid-box lattice of the same n, passes alternated, best of each: the ratio is what the
regression gate compares (absolute times on a shared machine are not stable; a ratio measured in
one run is). Reported: particle-steps per second over the timed steps (compilation and the
warm-up steps excluded: 10, flood 1,000 with its hand loop 10 at most), the ratio, the mean number
of free neighbours within four radii at the start (``mean_neighbours``), the bytes of the arrays
per particle, and where the time went; ``--start`` adds the time to the first step from a cold
kernel cache (compilation) and from a warm one.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from datetime import date

import numpy as np

from . import yardstick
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
    "binders": ("{radius: 0.5, mass: 1.0}",
                "  repulsion: {stiffness: 100.0, restitution: 0.5}\n"
                "  binders: {}"),
}
WORKLOADS["cylinders"] = (WORKLOADS["fluid-box"][0] + "\n  rod: {radius: 0.25, mass: 1.0}",
                          WORKLOADS["fluid-box"][1] + "\n  cylinder: {}")
BINDERS = "    binders: {connect: lattice, stiffness: 50.0, damping: 0.2}\n"
FLOOD_WARMUP = 1000  # steps before flood's timed passes: 0.5 s, the water on the terrain
GATE = 0.85  # --compare fails below this fraction of the baseline's ratio


def box_yaml(n: int, workload: str = "fluid-box", threads: int = 0, backend: str = "single-scope",
             precision: str = "float64") -> str:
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
        bounds = rack(n) if workload == "cylinders" else ""
        wall_material = ""
        walls = f"controllers:\n  - {{type: walls, min: [0, 0, 0], max: [{side}, {side}, {side}]}}"
    return f"""
scene: {{name: {workload}-{n}, seed: 12345}}
time: {{frames: 1, frame_time: 1.0}}
integrator: {{step: fixed, dt: 1.0e-3, max_move: 10.0}}
backend: {{type: {backend}, threads: {threads}{", precision: float32" if precision == "float32" else ""}}}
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
{BINDERS if workload == "binders" else ""}dynamics:
{dynamics}
  gravity: {{g: [0, 0, -9.81]}}
{walls}
"""


CYLINDERS_FROM = 5  # the smallest n with a rod inside the box


def rack(n: int) -> str:
    """The ``cylinders`` workload's node: fixed rods along x at y, z = 3.6 k (k = 1, 2, ...
    while 4 k < n: inside the box), each cut into round(n / 4) segments (about 3.6 long)."""
    if n < CYLINDERS_FROM:
        raise ValueError(f"the cylinders workload needs n >= {CYLINDERS_FROM} (a rod every fourth lattice plane)")
    side, pitch = n * SPACING, 4 * SPACING
    across = pitch * np.arange(1, (n - 1) // 4 + 1)  # integers: no rods on the walls by round-off
    along = np.linspace(0.0, side, max(1, round(n / 4)) + 1)
    points, segments = [], []
    for y in across:
        for z in across:
            first = len(points)
            points += [[round(float(x), 6), round(float(y), 6), round(float(z), 6)] for x in along]
            segments += [[first + i, first + i + 1] for i in range(len(along) - 1)]
    return f"""  - name: rack
    kind: particles
    material: rod
    fixed: true
    points: {points}
    cylinders: {segments}
"""


def fluid_box(n: int, threads: int = 0, workload: str = "fluid-box", backend: str = "single-scope",
              precision: str = "float64"):
    """The workload's simulation (``flood``: the bundled scene on this backend; n unused)."""
    from .simulation import from_text
    if workload == "flood":
        return from_text(flood_yaml(threads, backend, precision), "<flood>")
    return from_text(box_yaml(n, workload, threads, backend, precision), f"<{workload} n={n}>")


def flood_yaml(threads: int = 0, backend: str = "single-scope", precision: str = "float64") -> str:
    import yaml

    from .bundled import scenes
    data = yaml.safe_load(scenes()["flood"].read_text(encoding="utf-8"))
    data["backend"] = {"type": backend, "threads": threads, **({"precision": precision} if precision == "float32" else {})}
    return yaml.safe_dump(data, sort_keys=False)


def mean_neighbours(sim) -> float:
    """Mean number of other free particles within four radii of a free particle (fluid-box's
    h = 2.0; grid hash, exact)."""
    from fisxkit_plugins.kernels.binders import pairs_within
    free = ~sim.state.fixed
    if not free.any():
        return 0.0
    a, _ = pairs_within(sim.positions[free], 4.0 * float(np.median(sim.state.radius[free])))
    return 2.0 * len(a) / free.sum()


def footprint(sim) -> int:
    """Bytes of the distinct arrays the state, the backend and the stepper hold (a view counts
    as its base), found through their attributes, dicts and lists."""
    seen, bases, todo = set(), {}, [sim.state, sim.backend, getattr(sim, "stepper", None)]
    while todo:
        obj = todo.pop()
        if obj is None or id(obj) in seen or isinstance(obj, (str, bytes, int, float, type)):
            continue
        seen.add(id(obj))
        if isinstance(obj, np.ndarray):
            base = obj
            while isinstance(base.base, np.ndarray):
                base = base.base
            bases[id(base)] = base.nbytes
        elif isinstance(obj, dict):
            todo.extend(obj.values())
        elif isinstance(obj, (list, tuple, set)):
            todo.extend(obj)
        elif hasattr(obj, "__dict__") and type(obj).__module__.startswith("fisxkit"):
            todo.extend(vars(obj).values())
    return sum(bases.values())


def _timed(step, steps):
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
    return time.perf_counter() - t0


def measure(n: int, steps: int = 200, threads: int = 0, repeat: int = 2, warmup: int | None = None,
            workload: str = "fluid-box", backend: str = "single-scope", reference: bool = True,
            precision: str = "float64") -> dict:
    """fisxkit on a workload of n³ particles (flood: the scene's) and (``reference``) the
    hand-written loop on the fluid-box lattice of the same n, passes alternated; the best pass of
    each counts. ``warmup``: steps before the timed passes (default 10, flood ``FLOOD_WARMUP``;
    flood's hand loop takes 10 at most: its box left to settle would be another workload)."""
    sim = fluid_box(n, threads, workload, backend, precision)
    neighbours = mean_neighbours(sim)  # before the first step: every process holds the whole box
    flood = workload == "flood"
    warmup = (FLOOD_WARMUP if flood else 10) if warmup is None else warmup
    hand_warmup = min(warmup, 10) if flood else warmup
    if flood:  # the scene's N (before the first step every rank holds all of it)
        n = round(sim.state.n ** (1 / 3))
    hand = yardstick.Yardstick(n) if reference else None
    for k in range(warmup):
        sim.step()
        if hand is not None and k < hand_warmup:
            hand.step()
    sim.timings.clear()
    best, best_hand = float("inf"), float("inf")
    for _ in range(repeat):
        best = min(best, _timed(sim.step, steps))
        if hand is not None:
            best_hand = min(best_hand, _timed(hand.step, steps))
    N = sim.comm.sum(sim.state.n)  # under mpiexec: over every rank
    best = sim.comm.max(best)  # the slowest rank sets the pace
    out = {"workload": workload, "n": n, "particles": N, "steps": steps, "threads": sim.backend.threads,
           "backend": backend, "precision": precision, "seconds": best, "particle_steps_per_second": N * steps / best,
           "mean_neighbours": neighbours, "bytes_per_particle": footprint(sim) / max(sim.state.n, 1),
           "timings": dict(sim.timings), "decomposition": sim.backend.describe()}
    if hand is not None:
        out["reference_per_second"] = hand.n * steps / best_hand
        out["ratio"] = out["particle_steps_per_second"] / out["reference_per_second"]
    return out


def startup(workload: str, n: int) -> dict:
    """Seconds from a fresh process to the end of its first step: with empty kernel caches
    (compilation) and then with the caches that run left (a second start)."""
    code = ("import time; t0 = time.perf_counter(); from fisxkit.bench import fluid_box; "
            f"s = fluid_box({n}, workload={workload!r}); s.step(); print(time.perf_counter() - t0)")
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "numba"), FISXKIT_CACHE_DIR=os.path.join(tmp, "kernels"))
        run = [float(subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True,
                                    text=True).stdout.split()[-1]) for _ in range(2)]
    return {"cold_start_seconds": run[0], "cached_start_seconds": run[1]}


def key(r) -> str:
    """A result's name in a baseline: workload/N, and /float32 for that precision."""
    return f"{r['workload']}/{r['particles']}" + ("/float32" if r.get("precision") == "float32" else "")


def compare(results, baseline: dict, say=print) -> bool:
    """Each ratio against the baseline's; False if any is below ``GATE`` of it."""
    ok = True
    say(f"{'workload/N':>22} {'ratio':>7} {'baseline':>9} {'change':>8}")
    for r in results:
        base = baseline["ratios"].get(key(r))
        if base is None:
            say(f"{key(r):>22} {r['ratio']:>7.2f} {'-':>9} {'(new)':>8}")
            continue
        change = r["ratio"] / base
        ok &= change >= GATE
        say(f"{key(r):>22} {r['ratio']:>7.2f} {base:>9.2f} {change:>7.0%}{'  REGRESSION' if change < GATE else ''}")
    return ok


def baseline_of(results) -> dict:
    return {"about": "fisxkit throughput over the hand-written loop of fisxkit/yardstick.py, measured in the "
                     "same run (fisxkit bench --save); fisxkit bench --compare fails below "
                     f"{GATE} of these", "date": date.today().isoformat(), "cores": os.cpu_count(),
            "ratios": {key(r): round(r["ratio"], 3) for r in results}}


def read_baseline(path) -> dict:
    from .files import InputError, decode_utf8, read_bytes
    try:
        data = json.loads(decode_utf8(read_bytes(path, "baseline")))
    except ValueError as exc:
        raise InputError(f"{path}: not a baseline (JSON from fisxkit bench --save): {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("ratios"), dict) or not all(
            isinstance(v, (int, float)) and v > 0 for v in data["ratios"].values()):
        raise InputError(f"{path}: not a baseline: expected {{\"ratios\": {{\"workload/N\": ratio > 0, ...}}}} "
                         "as fisxkit bench --save writes")
    return data


def markdown(results) -> str:
    """The results as the rows of docs/performance.md's table (its header first)."""
    rows = ["| workload | N | fisxkit M particle-steps/s | hand-written loop | ratio | neighbours | bytes a particle |",
            "|---|---|---|---|---|---|---|"]
    for r in results:
        hand = (f"{r['reference_per_second'] / 1e6:.2f} | {r['ratio']:.2f}x" if "ratio" in r else "- | -")
        name = r["workload"] + (" (float32)" if r.get("precision") == "float32" else "")
        rows.append(f"| {name} | {r['particles']:,} | {r['particle_steps_per_second'] / 1e6:.2f} | {hand} | "
                    f"{r['mean_neighbours']:.1f} | {r['bytes_per_particle']:,.0f} |")
    return "\n".join(rows) + "\n"


def plot(results, path):
    """Throughput against N (log x) for each workload and the hand-written loop."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for workload in dict.fromkeys(r["workload"] for r in results):
        rows = sorted((r for r in results if r["workload"] == workload), key=lambda r: r["particles"])
        label = workload + (" (float32)" if rows[0].get("precision") == "float32" else "")
        ax.plot([r["particles"] for r in rows], [r["particle_steps_per_second"] / 1e6 for r in rows], "o-", label=label)
    hand = sorted({(r["particles"], r["reference_per_second"]) for r in results if r["workload"] == "fluid-box"})
    if hand:
        ax.plot([n for n, _ in hand], [v / 1e6 for _, v in hand], "k--", label="hand-written loop (fluid-box)")
    ax.set_xscale("log")
    ax.set_xlabel("particles")
    ax.set_ylabel("million particle-steps per second")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(args) -> int:
    """Under mpiexec every rank runs the workloads (multi-scope) and the first prints."""
    from .comm import world
    rank0 = world().rank == 0
    say = print if rank0 else _silent
    baseline = read_baseline(args.compare) if args.compare else None  # a bad file fails before the runs
    from .files import InputError
    if "cylinders" in args.workload and min(args.n) < CYLINDERS_FROM:  # and a bad size or combination
        raise InputError(f"--workload cylinders needs --n >= {CYLINDERS_FROM} (a rod every fourth lattice plane); "
                         f"got {min(args.n)}")
    if args.precision == "float32" and args.backend != "single-scope":
        raise InputError(f"--precision float32 is single-scope's (its backend key precision); {args.backend} "
                         "reads float64")
    results = []
    for workload in args.workload:
        say(f"workload {workload}, backend {args.backend}, {args.precision}")
        say(f"{'N':>8} {'threads':>7} {'Mpart-steps/s':>14} {'hand loop':>10} {'ratio':>6} {'neighbours':>10} "
            f"{'B/particle':>10}")
        for n in args.n[:1] if workload == "flood" else args.n:  # flood: the scene's N
            r = measure(n, args.steps, args.threads, args.repeat, workload=workload, backend=args.backend,
                        precision=args.precision,
                        reference=world().size == 1)  # under mpiexec the ranks share the cores: no hand loop beside
            if args.start:
                r.update(startup(workload, n))
            results.append(r)
            _report(r, args, say)
    for other, what in (("fluid-thermal", "thermal"), ("fluid-container", "a container of faces")):
        a = next((r for r in results if r["workload"] == "fluid" and r["n"] == args.n[-1]), None)
        b = next((r for r in results if r["workload"] == other and r["n"] == args.n[-1]), None)
        if a and b:
            extra = (b["seconds"] / b["particles"]) / (a["seconds"] / a["particles"]) - 1
            say(f"{what} adds {extra:.1%} to the time per particle-step of fluid at N = {a['particles']}")
    if not rank0:
        return 0
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    if args.plot:
        plot(results, args.plot)
    if args.table:
        with open(args.table, "w") as f:
            f.write(markdown(results))
    if args.save:
        with open(args.save, "w") as f:
            json.dump(baseline_of(results), f, indent=1)
            f.write("\n")
    if args.compare:
        if not compare(results, baseline, say):
            say(f"a ratio fell below {GATE:.0%} of {args.compare}'s")
            return 1
    return 0


def _silent(*args, **kwargs):
    pass


def _report(r, args, say=print):
    hand = f"{r['reference_per_second'] / 1e6:>10.3f} {r['ratio']:>5.2f}x" if "ratio" in r else f"{'-':>10} {'-':>6}"
    say(f"{r['particles']:>8} {r['threads']:>7} {r['particle_steps_per_second'] / 1e6:>14.3f} {hand} "
        f"{r['mean_neighbours']:>10.1f} {r['bytes_per_particle']:>10.0f}")
    if "cold_start_seconds" in r:
        say(f"first step from a cold kernel cache {r['cold_start_seconds']:.1f} s (compilation), "
            f"from a warm one {r['cached_start_seconds']:.1f} s")
    say(timing_table(r["timings"], r["steps"] * args.repeat, r["particles"]), end="\n\n")
