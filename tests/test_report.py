"""The accuracy report: a work-precision table, plot and summary from a scene."""
import csv
from pathlib import Path

import numpy as np
import pytest

from conftest import scene
from fisxkit.errors import SceneError
from fisxkit.reference import harmonic_pair
from fisxkit.report import accuracy

ROOT = Path(__file__).resolve().parents[1]


def test_accuracy_report_on_the_oscillator(tmp_path):
    rows = accuracy(ROOT / "scenes" / "oscillator.yaml", tmp_path, rungs=3, repeats=1, frames=3)
    assert len(rows) == 5 * 3 and all(r["status"] == "ok" for r in rows)
    for name in ("accuracy.csv", "accuracy.png", "accuracy.md"):
        assert (tmp_path / name).stat().st_size > 0
    verlet = [r for r in rows if r["integrator"] == "velocity-verlet" and r["step"] == "fixed"]
    euler = [r for r in rows if r["integrator"] == "semi-implicit-euler" and r["step"] == "fixed"]
    # halving dt divides the error by about 4 (second order) and 2 (first order)
    for a, b in zip(verlet, verlet[1:]):
        assert 3.0 < a["position_end"] / b["position_end"] < 5.0
    for a, b in zip(euler, euler[1:]):
        assert 1.6 < a["position_end"] / b["position_end"] < 2.5
    ruth = [r for r in rows if r["integrator"] == "forest-ruth"]
    for a, b in zip(ruth, ruth[1:]):
        assert 12.0 < a["position_end"] / b["position_end"] < 20.0  # fourth order: 16
    assert all(r["momentum"] < 1e-12 for r in rows)  # no external force: momentum is kept, as in the solution
    table = list(csv.DictReader(open(tmp_path / "accuracy.csv")))
    assert len(table) == 15 and table[0]["integrator"] == "semi-implicit-euler"
    assert "| error at most | cheapest setting | run time (s, compile excluded) |" in (tmp_path / "accuracy.md").read_text()
    # force evaluations: one a step, Forest-Ruth three; velocity Verlet one more per frame (its frames
    # end synchronized): the oscillator at its own dt = 2 ms
    steps = {r["integrator"]: r["steps"] for r in rows if r["setting"] == 0.002}
    evals = {r["integrator"]: r["evaluations"] for r in rows if r["setting"] == 0.002 and r["step"] == "fixed"}
    assert evals == {"semi-implicit-euler": steps["semi-implicit-euler"],
                     "velocity-verlet": steps["velocity-verlet"] + 3, "forest-ruth": 3 * steps["forest-ruth"] + 3}


def test_accuracy_cost_axis_and_progress_lines(tmp_path, capsys):
    rows = accuracy(ROOT / "scenes" / "oscillator.yaml", tmp_path, rungs=2, repeats=1, frames=2, cost="evaluations")
    md = (tmp_path / "accuracy.md").read_text()
    assert "| error at most | cheapest setting | force evaluations | error |" in md
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == len(rows) == 10
    assert lines[0].startswith("accuracy [1/10] semi-implicit-euler, fixed dt = ")
    assert f"{rows[0]['evaluations']} force evaluations" in lines[0]
    with pytest.raises(ValueError, match="cost must be one of seconds, evaluations, got 'steps'"):
        accuracy(ROOT / "scenes" / "oscillator.yaml", tmp_path, cost="steps")


def pair(extra="", damping=0.0, velocities="[[0, 0, 1.0], [0.5, 0, 1.0]]"):
    return scene(f"""
        scene: {{name: pair}}
        time: {{frames: 3, frame_time: 0.1}}
        integrator: {{method: velocity-verlet, step: fixed, dt: 1.0e-5}}
        materials: {{m: {{radius: 0.1, mass: 1.0}}}}
        nodes:
          - {{name: pair, kind: particles, material: m, points: [[0, 0, 0], [1.0, 0, 0]], masses: [1.0, 2.0],
             velocities: {velocities},
             binders: {{connect: pairs, pairs: [[0, 1]], rest: 0.8, stiffness: 100.0, damping: {damping}}}}}
        dynamics:
          binders: {{}}
          gravity: {{g: [0, 0, -9.81]}}{extra}
        reference: {{solution: harmonic-pair}}
        """, file="pair.yaml")


def test_harmonic_pair_is_exact_in_gravity_with_a_moving_centre():
    sim = pair()
    exact = harmonic_pair(sim)
    for k in range(1, 4):
        sim.advance_frame()
        # velocity Verlet at dt = 1e-5: error ~ (omega dt)^2 * amplitude, far below 1e-8 m
        assert np.abs(sim.positions - exact(0.1 * k)).max() < 1e-8
    assert sim.positions[0, 2] < 0  # it did fall: gravity is in the solution


@pytest.mark.parametrize("kwargs,message", [
    ({"damping": 0.5}, "harmonic-pair needs an undamped binder (damping: 0) between two free particles"),
    ({"extra": "\n          repulsion: {}"}, "harmonic-pair allows only the binders and gravity dynamics; remove repulsion"),
    ({"velocities": "[[0, 0, 0], [0, 1.0, 0]]"},
     "harmonic-pair needs the initial relative velocity along the binder (the motion stays on a line)"),
])
def test_harmonic_pair_refuses_a_scene_it_does_not_solve(kwargs, message):
    with pytest.raises(SceneError) as err:
        harmonic_pair(pair(**kwargs))
    assert str(err.value).endswith(f"reference: key 'solution': {message}")
    assert str(err.value).startswith("pair.yaml:")


def test_report_uses_the_declared_analytic_reference(tmp_path):
    accuracy(ROOT / "scenes" / "oscillator.yaml", tmp_path, rungs=2, repeats=1, frames=2)
    assert "Reference: the analytic solution harmonic-pair; 2 frames" in (tmp_path / "accuracy.md").read_text()
