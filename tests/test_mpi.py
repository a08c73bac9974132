"""The multi-scope decomposition across MPI ranks (``mpiexec -n K fisxkit run``): the mixed
scene on 2 and 3 ranks gives the single-scope run to round-off, with every particle owned by
exactly one rank after every migration; a checkpoint written on 2 ranks resumes on 1 and 3;
bad input stops every rank with exit 2, never a hang."""
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import MIXED, scene
from fisxkit.output.checkpoint import read_checkpoint

MPIEXEC = shutil.which("mpiexec", path=str(Path(sys.executable).parent)) or shutil.which("mpiexec")
pytestmark = pytest.mark.skipif(MPIEXEC is None, reason="no mpiexec (pip install mpi4py mpich)")
TILED = MIXED.replace("BACKEND", "backend: {type: multi-scope, tiles: [3, 3, 3]}")


def mpirun(ranks, *args, cwd, timeout=600):
    env = {**os.environ, "FISXKIT_CHECK_SCOPES": "1"}
    cmd = [MPIEXEC, "-n", str(ranks), sys.executable, "-m", "fisxkit", "run", *args] if ranks > 1 else \
        [sys.executable, "-m", "fisxkit", "run", *args]
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def reference():
    sim = scene(MIXED.replace("BACKEND", "backend: {type: single-scope}"))
    sim.run(10)
    return sim


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("mpi")
    (path / "mixed.yaml").write_text(TILED)
    return path


def final(path):
    meta, arrays, _ = read_checkpoint(path / "checkpoint.npz")
    return meta, arrays


def assert_matches(reference, meta, arrays, tol=1e-9):
    s = reference.state
    assert meta["frame"] == 10 and meta["ledger"] == reference.ctx.ledger
    assert np.array_equal(arrays["id"], s.id)
    assert np.sum(arrays["mass"]) == np.sum(s.mass)
    for field in ("position", "velocity", "temperature"):
        scale = np.abs(s.arrays[field]).max()
        assert np.abs(arrays[field] - s.arrays[field]).max() <= tol * scale, field


@pytest.mark.parametrize("ranks", [2, 3])
def test_ranks_match_single_scope(reference, folder, ranks):
    r = mpirun(ranks, "mixed.yaml", "--out", f"out{ranks}", cwd=folder)
    assert r.returncode == 0, r.stderr[-3000:]
    meta, arrays = final(folder / f"out{ranks}")
    assert_matches(reference, meta, arrays)
    record = json.loads((folder / f"out{ranks}" / "run.json").read_text())
    assert record["processes"] == ranks and record["decomposition"]["ranks"] == ranks
    assert 1.0 <= record["decomposition"]["imbalance_mean"] < 2.0
    assert r.stdout.count("mixed: 10 frames") == 1  # one process speaks


def test_a_checkpoint_of_two_ranks_resumes_on_one_and_three(reference, folder):
    r = mpirun(2, "mixed.yaml", "--out", "half", "--frames", "5", cwd=folder)
    assert r.returncode == 0, r.stderr[-3000:]
    shutil.copytree(folder / "half", folder / "half3")
    for ranks, out in ((1, "half"), (3, "half3")):
        r = mpirun(ranks, "mixed.yaml", "--out", out, "--resume", cwd=folder)
        assert r.returncode == 0, r.stderr[-3000:]
        meta, arrays = final(folder / out)
        assert_matches(reference, meta, arrays)
        assert len(list((folder / out / "frames").glob("frame_*.vtp"))) == 11


@pytest.mark.parametrize("backend, message", [
    ("{type: single-scope}", "backend single-scope runs in one process, and this run has 2"),
    ("{type: multi-scope, tiles: [1, 1, 1]}", "backend.tiles [1, 1, 1] makes 1 tiles for 2 ranks"),
])
def test_bad_input_stops_every_rank_with_exit_2(folder, backend, message):
    (folder / "bad.yaml").write_text(MIXED.replace("BACKEND", f"backend: {backend}"))
    r = mpirun(2, "bad.yaml", "--out", "bad", cwd=folder, timeout=300)
    assert r.returncode == 2, r.stderr[-3000:]
    assert r.stderr.count(message) == 1 and "Traceback" not in r.stderr


def test_a_checkpoint_of_another_scene_stops_every_rank(folder):
    other = folder / "other"
    other.mkdir(exist_ok=True)
    (other / "s.yaml").write_text(TILED)
    r = mpirun(2, "s.yaml", "--out", "o", "--frames", "1", cwd=other)
    assert r.returncode == 0, r.stderr[-3000:]
    cold = re.sub(r", temperature: \d+", "", TILED).replace("  thermal: {}\n", "")  # no temperature field
    (other / "s.yaml").write_text(cold)
    r = mpirun(2, "s.yaml", "--out", "o", "--resume", cwd=other, timeout=300)
    assert r.returncode == 2 and "holds other particles" in r.stderr, r.stderr[-3000:]


@pytest.mark.parametrize("step", ["cfl", "fisx"])
def test_adaptive_steps_are_taken_together(folder, step):
    """The step controllers reduce over the ranks: 2 ranks take the steps one process takes."""
    text = TILED.replace("integrator: {step: fixed, dt: 2.5e-4}",
                         f"integrator: {{step: {step}, dt: 1.0e-3, scale: 1.0e-2}}").replace("frames: 10", "frames: 3")
    (folder / f"{step}.yaml").write_text(text)
    one = mpirun(1, f"{step}.yaml", "--out", f"{step}1", cwd=folder)
    two = mpirun(2, f"{step}.yaml", "--out", f"{step}2", cwd=folder)
    assert one.returncode == 0 and two.returncode == 0, (one.stderr + two.stderr)[-3000:]
    a, b = (json.loads((folder / f"{step}{k}" / "run.json").read_text()) for k in (1, 2))
    assert a["totals"]["steps"] == b["totals"]["steps"] > 3 * 20
    _, x = final(folder / f"{step}1")
    _, y = final(folder / f"{step}2")
    assert np.array_equal(x["id"], y["id"])
    assert np.abs(x["position"] - y["position"]).max() <= 1e-9 * np.abs(x["position"]).max()


def test_ranks_without_particles_take_part(folder):
    """Two particles on a binder, 3 ranks: at least one rank holds nothing, and the binder's
    ends may sit on different ranks; the cfl limits and the bond still match one process."""
    text = """\
scene: {name: pair}
time: {frames: 4, frame_time: 0.01}
integrator: {step: cfl, dt: 1.0e-3}
backend: {type: multi-scope, tiles: [6, 1, 1]}
materials: {w: {radius: 0.05, density: 1000}}
nodes:
  - {name: pair, kind: particles, material: w, points: [[0, 0, 0], [0.35, 0, 0]],
     velocities: [[0.2, 0, 0], [-0.1, 0.05, 0]], binders: {connect: pairs, pairs: [[0, 1]], stiffness: 50.0}}
dynamics:
  repulsion: {stiffness: 1.0e4}
  binders: {}
  gravity: {}
"""
    (folder / "pair.yaml").write_text(text)
    one = mpirun(1, "pair.yaml", "--out", "pair1", cwd=folder)
    three = mpirun(3, "pair.yaml", "--out", "pair3", cwd=folder, timeout=300)
    assert one.returncode == 0 and three.returncode == 0, (one.stderr + three.stderr)[-3000:]
    a, b = (json.loads((folder / f"pair{k}" / "run.json").read_text()) for k in (1, 3))
    assert a["totals"]["steps"] == b["totals"]["steps"] and a["steps_limited_by"] == b["steps_limited_by"]
    _, x = final(folder / "pair1")
    _, y = final(folder / "pair3")
    assert np.abs(x["position"] - y["position"]).max() <= 1e-12
