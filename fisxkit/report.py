"""``fisxkit report accuracy``: error against run time (a work-precision report) for a scene.

The scene runs over a ladder of settings for each integrator and step controller: ``fixed``
with dt halved from the scene's step, ``cfl`` with the safety factor halved from 0.4. Each
run is compared with a reference: the same scene with velocity Verlet at a fixed step 16
times finer than the finest rung. Errors, per run:

* ``position_end``: RMS over the free (not fixed) particles, matched by id, of the position error at the last frame (m);
* ``position_frames``: the same, averaged over every frame;
* ``energy``: |E_end - E_ref,end| / |E_ref,0| (kinetic plus the dynamics' potentials);
* ``momentum``: |P_end - P_ref,end| / (sum m |v|)_end, the error in the final momentum (external
  forces such as gravity or impulses move P in both runs alike).

Cost, on the plot's x axis and in the summary (``cost``): ``seconds``, the minimum over
``repeats`` runs of the stepping alone (compilation happens in a warm-up run and is excluded),
or ``evaluations``, the force passes the run made (machine-independent: what a step of each
integrator costs, Forest-Ruth three passes, the others one). Both are in the CSV. Outputs:
``accuracy.csv``, ``accuracy.png`` (log-log error against cost) and ``accuracy.md`` (the
cheapest setting for each decade of error). A line on stderr reports each setting as it ends.
"""
from __future__ import annotations

import copy
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

from .errors import SimulationFailure
from .scene.schema import load
from .reference import SOLUTIONS
from .simulation import Simulation

SETTINGS = [("semi-implicit-euler", "fixed"), ("velocity-verlet", "fixed"),
            ("semi-implicit-euler", "cfl"), ("velocity-verlet", "cfl"), ("forest-ruth", "fixed")]
MEASURES = ("position_end", "position_frames", "energy", "momentum")
COSTS = {"seconds": "run time (s, compile excluded)", "evaluations": "force evaluations"}


def _variant(config, method, step, value, frames):
    c = copy.deepcopy(config)
    c.integrator.update(method=method, step=step)
    if step == "fixed":
        c.integrator["dt"] = value
    else:
        c.integrator.update(safety=value, dt=c.time["frame_time"])  # the limits alone set the step
    c.time["frames"] = frames
    return c


def _energy(sim):
    return sim.kinetic_energy() + sum(sim.potential_energies().values())


def _trajectory(config):
    """Positions after every frame, final energy and momentum, and the stepping time."""
    sim = Simulation(config)
    e0 = _energy(sim)
    frames = []
    t0 = time.perf_counter()
    for _ in range(config.time["frames"]):
        sim.advance_frame()
        s = sim.state
        frames.append((s.id[~s.fixed].copy(), s.position[~s.fixed].copy()))
    seconds = time.perf_counter() - t0
    s = sim.state
    scale = float(np.sum(s.mass[~s.fixed, None] * np.abs(s.velocity[~s.fixed]))) or 1.0
    return {"frames": frames, "e0": e0, "energy": _energy(sim), "momentum": sim.momentum(), "scale": scale,
            "seconds": seconds, "steps": sim.state.step, "evaluations": sim.force_evaluations}


def _analytic(config, frames):
    """The declared analytic solution at every frame end, in the shape of :func:`_trajectory`."""
    sim = Simulation(config)
    exact = SOLUTIONS[config.reference["solution"]](sim)
    e0 = _energy(sim)
    dt = config.time["frame_time"]
    free = ~sim.state.fixed
    g = np.asarray(config.dynamics.get("gravity", {}).get("g", (0.0, 0.0, 0.0)), float)
    momentum = sim.momentum() + sim.state.mass[free].sum() * g * dt * frames  # gravity: the only external force
    return {"frames": [(sim.state.id[free], exact(dt * (k + 1))[free]) for k in range(frames)], "e0": e0, "energy": e0,
            "momentum": momentum}


def _rms(run, ref) -> float:
    """RMS position error over the free particles both frames hold (matched by id: emitters and
    sinks may leave runs at different steps with different particles)."""
    (ids, pos), (ref_ids, ref_pos) = run, ref
    common, i, j = np.intersect1d(ids, ref_ids, assume_unique=True, return_indices=True)
    return float(np.sqrt(np.mean(np.sum((pos[i] - ref_pos[j]) ** 2, axis=1)))) if len(common) else 0.0


def accuracy(path, out, rungs=4, repeats=2, frames=None, cost="seconds", quiet=False):
    """Run the ladder and write the report into ``out`` (unless ``quiet``, a line on stderr per
    setting); ``cost``: ``seconds`` or ``evaluations``. Returns the rows."""
    if cost not in COSTS:
        raise ValueError(f"report accuracy: cost must be one of {', '.join(COSTS)}, got {cost!r}")
    config = load(path)
    frames = frames or config.time["frames"]
    dt0 = config.integrator["dt"]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    finest = dt0 / 2 ** (rungs - 1)
    solution = config.reference.get("solution")
    ref = _analytic(config, frames) if solution else \
        _trajectory(_variant(config, "velocity-verlet", "fixed", finest / 16, frames))
    reference = f"the analytic solution {solution}" if solution else \
        f"velocity Verlet, fixed dt = {finest / 16:.3g} s"
    rows = []
    total, t_start = len(SETTINGS) * rungs, time.perf_counter()
    stream = None if quiet else sys.stderr
    for method, step in SETTINGS:
        for k in range(rungs):
            value = dt0 / 2 ** k if step == "fixed" else 0.4 / 2 ** k
            variant = _variant(config, method, step, value, frames)
            try:
                _trajectory(variant)  # warm-up: compiles
                runs = [_trajectory(variant) for _ in range(repeats)]
            except SimulationFailure as exc:
                rows.append({"integrator": method, "step": step, "setting": value, "status": "failed",
                             "message": str(exc).split(";")[0]})
                _say(stream, rows, total, t_start)
                continue
            best = min(runs, key=lambda r: r["seconds"])
            errors = [_rms(a, b) for a, b in zip(best["frames"], ref["frames"])]
            rows.append({"integrator": method, "step": step, "setting": value, "status": "ok",
                         "seconds": best["seconds"], "steps": best["steps"], "evaluations": best["evaluations"],
                         "position_end": errors[-1], "position_frames": float(np.mean(errors)),
                         "energy": abs(best["energy"] - ref["energy"]) / (abs(ref["e0"]) or 1.0),
                         "momentum": float(np.linalg.norm(best["momentum"] - ref["momentum"])) / best["scale"]})
            _say(stream, rows, total, t_start)
    _write_csv(out / "accuracy.csv", rows)
    _plot(out / "accuracy.png", rows, config.scene["name"], cost)
    (out / "accuracy.md").write_text(_summary(rows, config, reference, frames, cost))
    return rows


def _say(stream, rows, total, t_start):
    """One progress line for the setting just finished."""
    if stream is None:
        return
    r = rows[-1]
    what = "dt" if r["step"] == "fixed" else "safety"
    result = (f"error {r['position_end']:.3g} m in {r['seconds']:.3g} s, {r['evaluations']} force evaluations"
              if r["status"] == "ok" else f"failed: {r['message']}")
    print(f"accuracy [{len(rows)}/{total}] {r['integrator']}, {r['step']} {what} = {r['setting']:.3g}: {result} "
          f"({time.perf_counter() - t_start:.0f} s so far)", file=stream, flush=True)


def _write_csv(path, rows):
    cols = ["integrator", "step", "setting", "status", "seconds", "evaluations", "steps", *MEASURES, "message"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)


def _plot(path, rows, name, cost):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, measure in zip(axes, ("position_end", "energy")):
        for method, step in SETTINGS:
            pts = [(r[cost], r[measure]) for r in rows if r["status"] == "ok" and r["integrator"] == method
                   and r["step"] == step and r[measure] > 0]
            if pts:
                x, y = zip(*sorted(pts))
                ax.loglog(x, y, "o-", label=f"{method}, {step}")
        ax.set_xlabel(COSTS[cost])
        ax.set_ylabel({"position_end": "RMS position error at the end (m)", "energy": "relative energy error"}[measure])
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"work-precision: {name}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _summary(rows, config, reference, frames, cost):
    ok = [r for r in rows if r["status"] == "ok" and r["position_end"] > 0]
    lines = [f"# Work-precision report: {config.scene['name']}", "",
             f"Reference: {reference}; {frames} frames of "
             f"{config.time['frame_time']:g} s. Error: RMS position error at the last frame.", "",
             f"| error at most | cheapest setting | {COSTS[cost]} | error |", "|---|---|---|---|"]
    if ok:
        top = math.ceil(math.log10(max(r["position_end"] for r in ok)))
        low = math.floor(math.log10(min(r["position_end"] for r in ok)))
        for e in range(top, low - 1, -1):
            level = 10.0 ** e
            fit = [r for r in ok if r["position_end"] <= level]
            if fit:
                best = min(fit, key=lambda r: r[cost])
                what = (f"{best['integrator']}, {best['step']} "
                        f"{'dt' if best['step'] == 'fixed' else 'safety'} = {best['setting']:.3g}")
                lines.append(f"| 1e{e} m | {what} | {best[cost]:.3g} | {best['position_end']:.2g} |")
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["", "Failed settings (reported, not crashed):", ""]
        lines += [f"- {r['integrator']}, {r['step']} {r['setting']:.3g}: {r['message']}" for r in failed]
    return "\n".join(lines) + "\n"
