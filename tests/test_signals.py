"""Signals and kills (fisxkit/interrupts.py): SIGTERM ends a run like Ctrl-C, a second signal
does not change the exit status or lose the record, and a run killed with SIGKILL at random
moments resumes to exactly the state of an uninterrupted run."""
import json
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from fisxkit.output.checkpoint import read_checkpoint

# two particles on a binder with a small step: thousands of steps, a frame every few ms
SCENE = """\
scene: {name: pair}
time: {frames: FRAMES, frame_time: 0.01}
integrator: {step: fixed, dt: 2.0e-5}
materials: {w: {radius: 0.05, density: 1000}}
nodes:
  - {name: pair, kind: particles, material: w, points: [[0, 0, 0], [0.1, 0, 0]],
     velocities: [[0, 0, 0], [0.3, 0.1, 0]], binders: {connect: pairs, pairs: [[0, 1]], stiffness: 100.0}}
dynamics:
  repulsion: {stiffness: 1.0e4}
  binders: {}
  gravity: {g: [0, 0, -9.81]}
"""


def start(cwd, *args):
    return subprocess.Popen([sys.executable, "-m", "fisxkit", "run", "pair.yaml", "--out", "out", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_frames(proc, count=1):
    """Read the run's progress lines until ``count`` frames are done."""
    seen = 0
    for line in proc.stderr:
        if line.startswith("frame "):
            seen += 1
            if seen >= count:
                return
    raise AssertionError("the run ended before its first frame")


@pytest.fixture
def scene(tmp_path):
    (tmp_path / "pair.yaml").write_text(SCENE.replace("FRAMES", "400"))
    return tmp_path


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_ends_the_run_with_its_record(scene, signum, code):
    proc = start(scene)
    wait_for_frames(proc, 2)
    proc.send_signal(signum)
    assert proc.wait(60) == code
    record = json.loads((scene / "out" / "run.json").read_text())
    assert record["status"] == "interrupted"
    assert ("SIGTERM" if signum == signal.SIGTERM else "Ctrl-C") in record["message"]
    meta, _, _ = read_checkpoint(scene / "out" / "checkpoint.npz")
    assert meta["frame"] >= 2 and record["totals"]["frames"] >= meta["frame"]


@pytest.mark.parametrize("second", [signal.SIGINT, signal.SIGTERM])
def test_a_second_signal_during_cleanup_keeps_the_first_status(scene, second):
    proc = start(scene)
    wait_for_frames(proc, 2)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.01)  # within 20 ms: the first one's cleanup is under way
    proc.send_signal(second)
    assert proc.wait(60) == 130
    assert json.loads((scene / "out" / "run.json").read_text())["status"] == "interrupted"


def test_sigkill_at_random_moments_resumes_bit_identical(tmp_path):
    frames = 60
    whole = tmp_path / "whole"
    killed = tmp_path / "killed"
    for folder in (whole, killed):
        folder.mkdir()
        (folder / "pair.yaml").write_text(SCENE.replace("FRAMES", str(frames)))
    t0 = time.perf_counter()
    assert start(whole).wait(300) == 0
    duration = time.perf_counter() - t0
    rng = random.Random(20261216)
    kills, args = 0, ()
    for attempt in range(12):
        proc = start(killed, *args)
        try:
            proc.wait(rng.uniform(0.3, 0.9) * duration)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGKILL)
            proc.wait(60)
            kills += 1
        if proc.returncode == 0:
            break
        args = ("--resume",) if (killed / "out" / "checkpoint.npz").exists() else ()
    assert kills >= 2 and proc.returncode == 0
    ma, a, ta = read_checkpoint(whole / "out" / "checkpoint.npz")
    mb, b, tb = read_checkpoint(killed / "out" / "checkpoint.npz")
    assert (mb["frame"], mb["step"], mb["time"]) == (ma["frame"], ma["step"], ma["time"]) == (frames, mb["step"], mb["time"])
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    assert not [p.name for p in (killed / "out").rglob("*.tmp*")]  # nothing half-written is left
    assert len(list((killed / "out" / "frames").glob("frame_*.vtp"))) == frames + 1
