"""The Python API: scenes from a path, a mapping or YAML text; parameters changed during a run
(checked as the scene file is, effective from the next force pass, saved in checkpoints);
run(out=...) writing what the CLI writes; callbacks; the setup record."""
import csv
import json
import types

import numpy as np
import pytest

import fisxkit
from fisxkit.cli import main
from fisxkit.errors import SceneError
from fisxkit.output.checkpoint import read_checkpoint
from fisxkit.progress import Progress

G = -9.81
FT, DT = 0.01, 0.001  # frames of 10 steps
TEXT = f"""\
scene: {{name: api}}
time: {{frames: 4, frame_time: {FT}}}
integrator: {{dt: {DT}}}
materials: {{w: {{radius: 0.05, mass: 2.0}}}}
nodes:
  - {{name: p, kind: particles, material: w, points: [[0, 0, 0], [0.5, 0, 0]]}}
dynamics:
  gravity: {{g: [0, 0, {G}]}}
"""
MAPPING = {
    "scene": {"name": "api"}, "time": {"frames": 4, "frame_time": FT}, "integrator": {"dt": DT},
    "materials": {"w": {"radius": 0.05, "mass": 2.0}},
    "nodes": [{"name": "p", "kind": "particles", "material": "w", "points": np.array([[0.0, 0, 0], [0.5, 0, 0]])}],
    "dynamics": {"gravity": {"g": np.array([0, 0, G])}},
}


def test_path_mapping_and_text_build_the_same_scene(tmp_path):
    path = tmp_path / "api.yaml"
    path.write_text(TEXT)
    sims = [fisxkit.load_scene(path), fisxkit.load_scene(str(path)), fisxkit.load_scene(MAPPING),
            fisxkit.load_scene(TEXT)]
    for sim in sims:
        sim.run(2)
    for sim in sims[1:]:
        assert np.array_equal(sim.positions, sims[0].positions)
        assert np.array_equal(sim.velocities, sims[0].velocities)
    # velocities under constant gravity are exact for semi-implicit Euler: v = g t
    assert sims[0].velocities[:, 2] == pytest.approx(G * 2 * FT, rel=1e-12)


def test_a_mapping_is_checked_like_a_file_without_line_numbers():
    bad = dict(MAPPING, dynamics={"gravity": {"g": "down"}})
    with pytest.raises(SceneError) as e:
        fisxkit.load_scene(bad)
    assert str(e.value) == ("<mapping>: dynamics/gravity: key 'g': expected a list of three numbers [x, y, z] "
                            "(m/s^2), got a text 'down'")
    with pytest.raises(TypeError, match="expected a path, a mapping or YAML text, got int"):
        fisxkit.load_scene(3)


def test_a_parameter_changed_between_frames_acts_from_the_next_step():
    sim = fisxkit.load_scene(TEXT)
    sim.run(2)
    sim.params["gravity"].update(g=[0, 0, -1.0])
    assert sim.params["gravity"]["g"] == (0.0, 0.0, -1.0)
    sim.run(2)
    assert sim.state.frame == 4
    assert sim.velocities[:, 2] == pytest.approx(G * 2 * FT - 1.0 * 2 * FT, rel=1e-12)
    sim.set_params("gravity", g=np.zeros(3))  # numpy values read as plain ones
    sim.run(1)
    assert sim.velocities[:, 2] == pytest.approx(G * 2 * FT - 1.0 * 2 * FT, rel=1e-12)


def test_parameter_changes_are_refused_with_the_scene_files_messages(tmp_path):
    path = tmp_path / "api.yaml"
    path.write_text(TEXT)
    sim = fisxkit.load_scene(path)
    with pytest.raises(SceneError) as e:
        sim.set_params("gravity", g=[0, 0, "x"])
    assert str(e.value) == (f"{path}:8:13: dynamics/gravity: key 'g': expected a list of three numbers [x, y, z] "
                            f"(m/s^2), got a list [0, 0, 'x']")
    with pytest.raises(SceneError) as e:
        sim.set_params("gravty", g=[0, 0, 1])
    assert str(e.value) == (f"{path}:7:1: dynamics: key 'gravty': the scene declares no dynamic 'gravty'; "
                            f"declared: gravity; did you mean 'gravity'?")
    with pytest.raises(SceneError) as e:
        sim.params["gravity"].update(G=1)
    assert str(e.value) == f"{path}:8:3: dynamics/gravity: key 'G': unknown key; expected one of: g"
    assert sim.params["gravity"]["g"] == (0.0, 0.0, G)  # a refused change changes nothing
    assert sim.param_changes == {}


def test_fields_columns_and_build_time_parameters_are_refused():
    sim = fisxkit.load_scene("""\
scene: {name: heat}
materials: {w: {radius: 0.05}}
nodes:
  - {name: p, kind: particles, material: w, points: [[0, 0, 0], [0.08, 0, 0]], binders: {connect: pairs, pairs: [[0, 1]]}}
dynamics: {thermal: {}, binders: {}}
""")
    with pytest.raises(SceneError) as e:
        sim.set_params("thermal", conductance=2.0)
    assert str(e.value) == ("<scene>:5:12: dynamics/thermal: key 'conductance': 'conductance' is a particle field: "
                            "the dynamic's value is only each particle's initial value; change "
                            "state.conductance[rows] instead")
    with pytest.raises(SceneError) as e:
        sim.set_params("binders", stiffness=5.0)
    assert "'stiffness' is a column of the binders table: the dynamic's value is only each row's" in str(e.value)
    assert "change state.tables['binders']['stiffness'] instead" in str(e.value)
    gravity = fisxkit.load_scene(TEXT)
    bound = gravity.model.dynamic("gravity")  # a kernel whose constants ignore the parameter
    bound.module = types.SimpleNamespace(constants=lambda params: {"g": (0.0, 0.0, G)})
    with pytest.raises(SceneError, match="'g' is read only when the scene is built; changing it during a run "
                                         "would change nothing"):
        gravity.set_params("gravity", g=[0, 0, -1])


def test_a_change_made_during_a_run_is_restored_on_resume(tmp_path):
    def weaker(sim):
        if sim.state.frame == 2:
            sim.set_params("gravity", g=[0, 0, -1.0])

    whole = fisxkit.load_scene(TEXT)
    whole.add_callback(weaker)
    whole.run(out=tmp_path / "whole")
    cut = fisxkit.load_scene(TEXT)
    cut.add_callback(weaker)
    cut.run(until=3, out=tmp_path / "cut")
    meta, _, _ = read_checkpoint(tmp_path / "cut" / "checkpoint.npz")
    assert meta["params"] == {"gravity": {"g": [0, 0, -1.0]}}
    resumed = fisxkit.load_scene(TEXT)  # no callback: the checkpoint alone carries the change
    resumed.run(out=tmp_path / "cut", resume=True)
    assert resumed.params["gravity"]["g"] == (0.0, 0.0, -1.0)
    assert np.array_equal(resumed.velocities, whole.velocities)
    assert np.array_equal(resumed.positions, whole.positions)


def _rows(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    wall = rows[0].index("wall_s")
    return [[v for i, v in enumerate(r) if i != wall] for r in rows]


def test_run_with_out_writes_what_the_cli_writes(tmp_path):
    path = tmp_path / "api.yaml"
    path.write_text(TEXT)
    assert main(["run", str(path), "--out", str(tmp_path / "cli")]) == 0
    summary = fisxkit.load_scene(path).run(out=tmp_path / "api")
    assert summary.startswith(f"api: 4 frames, t = 0.04 s, 40 steps, 2 particles -> {tmp_path / 'api'}")
    cli, api = tmp_path / "cli", tmp_path / "api"
    assert sorted(p.name for p in (cli / "frames").iterdir()) == sorted(p.name for p in (api / "frames").iterdir())
    for frame in (cli / "frames").iterdir():
        assert frame.read_bytes() == (api / "frames" / frame.name).read_bytes()
    assert (cli / "series.pvd").read_text() == (api / "series.pvd").read_text()
    assert _rows(cli / "diagnostics.csv") == _rows(api / "diagnostics.csv")
    a, b = read_checkpoint(cli / "checkpoint.npz"), read_checkpoint(api / "checkpoint.npz")
    assert a[0] == b[0] and all(np.array_equal(a[1][k], b[1][k]) for k in a[1])
    rc, ra = json.loads((cli / "run.json").read_text()), json.loads((api / "run.json").read_text())
    assert rc["totals"]["steps"] == ra["totals"]["steps"] == 40 and rc["status"] == ra["status"] == "completed"
    assert rc["command"] == ["fisxkit", "run", str(path), "--out", str(cli)]
    for record in (rc, ra):
        assert set(record["setup"]) == {"check_s", "build_s", "kernels_s", "compiled"}
        assert record["setup"]["compiled"] >= 0 and record["started"] <= record["updated"]
    assert "zero accumulators" in ra["timings"]  # the step's parts, and no compilation among them
    assert all(v["ms_per_step"] < 50 for v in ra["timings"].values())


def test_callbacks_run_on_their_triggers():
    sim = fisxkit.load_scene(TEXT)
    frames, steps = [], []
    sim.add_callback(lambda s: frames.append(s.state.frame), every=2)
    sim.add_callback(lambda s: steps.append(s.state.step), every=15, on="step")
    sim.run()
    assert frames == [2, 4] and steps == [15, 30]
    with pytest.raises(ValueError, match="on must be 'frame' or 'step', got 'frames'"):
        sim.add_callback(print, on="frames")
    with pytest.raises(ValueError, match="every must be an integer >= 1, got 0"):
        sim.add_callback(print, every=0)


def test_progress_reports_the_recent_rate():
    p = Progress(10, stream=open("/dev/null", "w"))
    assert p.rate(1.0, 100) == 100.0  # compilation would have been here; now it is in the setup
    assert p.rate(12.0, 1200) == 1200 / 12.0
    assert p.rate(13.0, 1300) == (1300 - 100) / (13.0 - 1.0)  # frames older than 10 s drop out
    assert p.rate(40.0, 1400) == (1400 - 1300) / (40.0 - 13.0)  # at least the last frame


FLUID = """\
scene: {{name: slab, seed: 3}}
time: {{frames: 2, frame_time: 0.01}}
integrator: {{dt: 1.0e-3}}
materials: {{water: {{radius: 0.05, density: 1000}}}}
nodes: [{{name: slab, kind: block, material: water, size: [0.8, 0.4, 0.4], jitter: 0.002}}]
dynamics:
  repulsion: {{stiffness: 2.0e3}}
  attraction: {{range: {range}, stiffness: 8.0, rest_density: 4.2}}
"""


def test_a_longer_reach_set_during_a_run_is_taken_by_the_neighbour_lists():
    sim = fisxkit.load_scene(FLUID.format(range=0.12))
    sim.run(1)  # lists built for the short reach
    sim.set_params("attraction", range=0.3)
    sim.forces()
    fresh = fisxkit.load_scene(FLUID.format(range=0.3))
    for name, values in sim.state.arrays.items():
        fresh.state.arrays[name][...] = values
    fresh.forces()
    assert np.abs(sim.state.force).max() > 0
    assert np.allclose(sim.state.force, fresh.state.force, rtol=1e-12, atol=1e-12 * np.abs(fresh.state.force).max())
    short = fisxkit.load_scene(FLUID.format(range=0.12))
    for name, values in sim.state.arrays.items():
        short.state.arrays[name][...] = values
    short.forces()
    assert not np.allclose(short.state.force, fresh.state.force)  # the reach matters here
