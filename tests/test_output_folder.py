"""Output folders (fisxkit/output/folder.py): one run at a time, a fresh run replaces only a
run of the same scene, bad arguments touch nothing, and killed writes leave nothing behind."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import FALLING

from fisxkit.output.folder import OutputError, claim
from fisxkit.scene.schema import validate

SCENE = FALLING
OTHER = SCENE.replace("[[0, 0, 0]]", "[[0, 0, 0], [1, 0, 0]]")


def fisxkit(cwd, *args):
    return subprocess.run([sys.executable, "-m", "fisxkit", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def snapshot(folder: Path) -> dict:
    """Every file under ``folder`` with its content (the lock file aside)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != ".fisxkit.lock"}


@pytest.fixture
def ran(tmp_path):
    """A finished run of SCENE in tmp_path/out; OTHER written beside it."""
    (tmp_path / "falling.yaml").write_text(SCENE)
    (tmp_path / "other.yaml").write_text(OTHER)
    r = fisxkit(tmp_path, "run", "falling.yaml", "--out", "out")
    assert r.returncode == 0, r.stderr
    return tmp_path


@pytest.mark.parametrize("frames", ["0", "-1", "x"])
def test_bad_frame_counts_touch_nothing(ran, frames):
    before = snapshot(ran / "out")
    r = fisxkit(ran, "run", "falling.yaml", "--out", "out", "--frames", frames)
    assert r.returncode == 2 and "expected an integer >= 1" in r.stderr
    assert snapshot(ran / "out") == before


@pytest.mark.parametrize("args", [(), ("--frames", "1")])
def test_another_scenes_run_is_not_replaced(ran, args):
    before = snapshot(ran / "out")
    r = fisxkit(ran, "run", "other.yaml", "--out", "out", *args)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "holds the run of another scene (falling.yaml), 2 frames" in r.stderr and "--overwrite" in r.stderr
    assert snapshot(ran / "out") == before
    r = fisxkit(ran, "run", "other.yaml", "--out", "out", "--overwrite")
    assert r.returncode == 0, r.stderr
    assert json.loads((ran / "out" / "run.json").read_text())["scene_file"] == "other.yaml"


def test_an_edited_scene_is_another_version(ran):
    (ran / "falling.yaml").write_text(SCENE.replace("frames: 2", "frames: 3"))
    r = fisxkit(ran, "run", "falling.yaml", "--out", "out")
    assert r.returncode == 2 and "holds the run of an earlier version of this scene" in r.stderr


def test_the_same_scene_runs_again(ran):
    r = fisxkit(ran, "run", "falling.yaml", "--out", "out")
    assert r.returncode == 0, r.stderr


def test_a_killed_run_is_recognised_by_its_checkpoint(ran):
    """A run killed before its record was rewritten still names its scene (run.json is written
    when the run starts; without it, the checkpoint's scene hash)."""
    (ran / "out" / "run.json").unlink()
    r = fisxkit(ran, "run", "other.yaml", "--out", "out")
    assert r.returncode == 2 and "holds the run of another scene (scene falling)" in r.stderr


def test_a_folder_of_other_files_is_refused(tmp_path):
    (tmp_path / "falling.yaml").write_text(SCENE)
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "thesis.tex").write_text("years of work")
    r = fisxkit(tmp_path, "run", "falling.yaml", "--out", "docs")
    assert r.returncode == 2 and "holds files that are no fisxkit run (thesis.tex)" in r.stderr
    assert sorted(p.name for p in (tmp_path / "docs").iterdir()) == [".fisxkit.lock", "thesis.tex"]


def test_a_file_in_the_way_is_refused(tmp_path):
    (tmp_path / "falling.yaml").write_text(SCENE)
    (tmp_path / "out").write_text("not a folder")
    r = fisxkit(tmp_path, "run", "falling.yaml", "--out", "out")
    assert r.returncode == 2 and "exists and is not a folder" in r.stderr


def test_a_second_run_into_a_held_folder_exits_2_naming_the_holder(ran):
    config = validate(SCENE, str(ran / "falling.yaml"))
    held = claim(ran / "out", config, resume=True)
    try:
        before = snapshot(ran / "out")
        for args in ((), ("--resume",), ("--overwrite",)):
            r = fisxkit(ran, "run", "falling.yaml", "--out", "out", *args)
            assert r.returncode == 2 and "Traceback" not in r.stderr
            assert f"is in use by another fisxkit run (pid {os.getpid()} on" in r.stderr
        assert snapshot(ran / "out") == before
    finally:
        held.release()
    with pytest.raises(OutputError, match="is in use"):
        a = claim(ran / "out", config, resume=True)
        claim(ran / "out", config, resume=True)
    a.release()


def test_two_runs_at_once_one_refused(ran):
    """Two processes started together: one runs, the other exits 2; the folder holds one
    consistent run."""
    cmd = [sys.executable, "-m", "fisxkit", "run", "falling.yaml", "--out", "out", "--frames", "40"]
    procs = [subprocess.Popen(cmd, cwd=ran, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = sorted((p.wait(300), p.stderr.read()) for p in procs)
    assert [rc for rc, _ in results] in ([0, 2], [0, 0])  # the second may start after the first ended
    if results[1][0] == 2:
        assert "is in use by another fisxkit run" in results[1][1]
    series = (ran / "out" / "series.pvd").read_text()
    assert series.count("<DataSet") == 41 and json.loads((ran / "out" / "run.json").read_text())["status"] == "completed"


def test_stale_temporaries_are_removed_on_the_next_run(ran):
    out = ran / "out"
    stale = [out / "checkpoint.npz.tmp99999.npz", out / "diagnostics.csv.tmp12", out / "frames" / "frame_00001.vtp.tmp7",
             out / ".checkpoint.npz.tmp5"]
    for p in stale:
        p.write_bytes(b"")
    keep = out / "frames" / "notes.tmp"  # not the shape of a temporary file
    keep.write_text("mine")
    r = fisxkit(ran, "run", "falling.yaml", "--out", "out", "--resume", "--frames", "3")
    assert r.returncode == 0, r.stderr
    assert not any(p.exists() for p in stale) and keep.exists()


def test_running_out_of_memory_is_a_failure_with_its_record(tmp_path):
    from fisxkit.errors import SimulationFailure
    from fisxkit.runner import Runner
    from fisxkit.simulation import from_text
    sim = from_text(SCENE, str(tmp_path / "falling.yaml"))
    runner = Runner(sim, tmp_path / "out")
    runner.prepare()

    def exhausted(during=None):
        raise MemoryError
    sim.advance_frame = exhausted
    with pytest.raises(SimulationFailure, match="out of memory at step 0 with 1 particles"):
        runner.run(2)
    record = json.loads((tmp_path / "out" / "run.json").read_text())
    assert record["status"] == "failed" and "out of memory" in record["message"]
    claim(tmp_path / "out", sim.config, resume=True).release()  # the lock was given back
