"""The scenes ship inside the installed package: listed by ``fisxkit scenes``, run by name from
any folder, every file of scenes/ covered by the package data."""
import fnmatch
import subprocess
import sys
import tomllib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def fisxkit(*args, cwd):
    return subprocess.run([sys.executable, "-m", "fisxkit", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def test_fisxkit_scenes_lists_every_bundled_scene_with_its_description(tmp_path):
    r = fisxkit("scenes", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    files = sorted((ROOT / "scenes").glob("*.yaml"))
    lines = r.stdout.splitlines()
    assert lines[0].startswith(f"{len(files)} bundled scenes in ")
    listed = {line.split()[0]: line.split(None, 1)[1] for line in lines[1:]}
    assert set(listed) == {f.stem for f in files}
    for f in files:
        description = yaml.safe_load(f.read_text())["scene"]["description"]
        assert description and listed[f.stem] == description, f.stem


def test_a_bundled_scene_runs_by_name_from_any_folder(tmp_path):
    r = fisxkit("run", "oscillator", "--frames", "2", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out" / "oscillator" / "frames" / "frame_00002.vtp").exists()
    r = fisxkit("validate", "osillator", cwd=tmp_path)
    assert r.returncode == 2
    names = ", ".join(sorted(p.stem for p in (ROOT / "scenes").glob("*.yaml")))
    assert f"osillator: no such scene file, and no bundled scene of that name; bundled: {names}" in r.stderr
    assert "did you mean 'oscillator'?" in r.stderr
    r = fisxkit("validate", "missing.yaml", cwd=tmp_path)  # a file name is a file name
    assert r.returncode == 2 and "missing.yaml" in r.stderr and "bundled" not in r.stderr


def test_the_package_data_covers_every_file_of_the_scenes_folder():
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert tool["package-dir"]["fisxkit_scenes"] == "scenes" and "fisxkit_scenes" in tool["packages"]
    patterns = tool["package-data"]["fisxkit_scenes"]
    for f in (ROOT / "scenes").iterdir():
        if f.is_file() and f.suffix != ".py":
            assert any(fnmatch.fnmatch(f.name, p) for p in patterns), f.name
