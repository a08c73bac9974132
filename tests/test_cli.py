"""The command line, run for real: ``python -m fisxkit run | validate | plugins | kernel``."""
import csv
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from fisxkit.output.checkpoint import read_checkpoint

REPO = Path(__file__).resolve().parents[1]
JELLY = REPO / "scenes" / "jelly.yaml"

# Two particles joined by one binder. Runs in a few seconds (most of it numba compiling the
# fused kernels of repulsion + binders + gravity, shared by both scenes below).
TINY = """\
scene:
  name: tiny
time:
  frames: 50
  frame_time: 0.01
integrator:
  step: fixed
  dt: 1.0e-3
materials:
  rubber: {radius: 0.05, density: 1000}
nodes:
  - name: pair
    kind: particles
    material: rubber
    points: [[0, 0, 0], [0.1, 0, 0]]
    velocities: [[0, 0, 0], [0.001, 0, 0]]
    binders: {connect: pairs, pairs: [[0, 1]], stiffness: 100.0}
dynamics:
  repulsion: {stiffness: 1.0e4}
  binders: {}
  gravity: {g: [0, 0, -9.81]}
"""

# The same pair with a far too stiff binder for a fixed step of 0.01 s (one step per frame):
# the first step stretches the binder, the second would throw the particles 37 radii apart.
FAILING = (TINY.replace("stiffness: 100.0", "stiffness: 1.0e9")
           .replace("dt: 1.0e-3", "dt: 0.01").replace("frames: 50", "frames: 4"))

COLUMNS = ["frame", "time", "wall_s", "steps", "dt_min", "dt_max", "particles", "kinetic_energy",
           "pe_binders", "pe_gravity", "momentum_x", "momentum_y", "momentum_z", "max_speed"]


def fisxkit(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "fisxkit", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


def diagnostics(path):
    with open(path) as fh:
        return list(csv.reader(fh))


def test_help():
    result = fisxkit("--help")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("usage: fisxkit")
    for command in ("run", "validate", "plugins", "kernel", "bench"):
        assert command in result.stdout


def test_no_command_is_a_usage_error():
    result = fisxkit()
    assert result.returncode == 2
    assert "usage: fisxkit" in result.stderr and "Traceback" not in result.stderr


def test_validate_jelly():
    result = fisxkit("validate", "scenes/jelly.yaml")
    assert result.returncode == 0, result.stderr
    assert result.stdout == ("scenes/jelly.yaml: valid (2 nodes, dynamics: repulsion, binders, gravity, "
                             "controllers: none)\n")
    assert result.stderr == ""


def test_plugins_lists_the_built_ins():
    result = fisxkit("plugins")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    for header in ("repulsion  [dynamic, pair]  from fisxkit", "binders  [dynamic, bond]  from fisxkit",
                   "gravity  [dynamic, body]  from fisxkit", "walls  [controller]  from fisxkit",
                   "particles  [generator]  from fisxkit", "single-scope  [backend]  from fisxkit"):
        assert header in lines, header
    assert "    stiffness: float [N/m (linear), N/m^1.5 (hertz)], default 10000.0 - penalty stiffness k" in lines
    # binders: its own parameters once, then the node component's under its own heading
    start = lines.index("binders  [dynamic, bond]  from fisxkit")
    end = next((i for i in range(start + 1, len(lines)) if not lines[i].startswith(" ")), len(lines))
    block = lines[start + 1:end]
    assert sum(line.startswith("    stiffness:") for line in block) == 1
    assert any(line.startswith("    on a node, under 'binders:'") for line in block)
    assert "      pairs: list, default None - pairs: [[a, b], ...] particle indices within the node" in block


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tiny")
    scene = folder / "tiny.yaml"
    scene.write_text(TINY)
    out = folder / "out"
    result = fisxkit("run", str(scene), "--frames", "2", "--out", str(out), cwd=folder)
    return result, out


def test_run_writes_frames_series_diagnostics_checkpoint_and_record(tiny_run):
    result, out = tiny_run
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stdout.startswith(f"tiny: 2 frames, t = 0.02 s, 20 steps, 2 particles -> {out}\n")

    frames = sorted(p.name for p in (out / "frames").iterdir())
    assert frames == ["frame_00000.vtp", "frame_00001.vtp", "frame_00002.vtp"]
    assert all((out / "frames" / f).stat().st_size > 0 for f in frames)

    series = (out / "series.pvd").read_text()
    assert re.findall(r'file="([^"]+)"', series) == [f"frames/{f}" for f in frames]
    assert re.findall(r'timestep="([^"]+)"', series) == ["0.0", "0.01", "0.02"]

    rows = diagnostics(out / "diagnostics.csv")
    assert rows[0] == COLUMNS
    assert len(rows) == 4  # header + frames 0, 1, 2
    table = [dict(zip(rows[0], r)) for r in rows[1:]]
    assert [int(r["frame"]) for r in table] == [0, 1, 2]
    assert [float(r["time"]) for r in table] == pytest.approx([0.0, 0.01, 0.02])
    assert [int(r["steps"]) for r in table] == [0, 10, 10]
    assert all(int(r["particles"]) == 2 for r in table)
    # the pair falls freely: its momentum along z is -m g t (the binder and contact forces cancel)
    mass = 2 * 1000 * 4 / 3 * 3.141592653589793 * 0.05 ** 3
    assert float(table[2]["momentum_z"]) == pytest.approx(-mass * 9.81 * 0.02, rel=1e-9)

    meta, arrays, tables = read_checkpoint(out / "checkpoint.npz")
    assert (meta["frame"], meta["step"]) == (2, 20)
    assert meta["time"] == pytest.approx(0.02)
    assert arrays["position"].shape == (2, 3)
    assert list(tables["binders"]["a"]) == [0] and list(tables["binders"]["b"]) == [1]

    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "completed" and record["message"] == ""
    assert record["scene"] == "tiny"
    assert record["totals"]["frames"] == 2 and record["totals"]["steps"] == 20
    assert {p["name"] for p in record["plugins"]} == {"repulsion", "binders", "gravity"}
    assert not (out / "failure.npz").exists()


def test_simulation_failure_names_step_dynamic_and_particles(tmp_path):
    scene = tmp_path / "stiff.yaml"
    scene.write_text(FAILING)
    out = tmp_path / "out"
    result = fisxkit("run", str(scene), "--out", str(out), cwd=tmp_path)
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    message = next(line for line in result.stderr.splitlines() if line.startswith("simulation failed: "))
    assert message.startswith("simulation failed: step 1 (t = 0.01 s, frame 1): a step of 0.01 s would move "
                              "a particle ")
    assert "of its radii (limit integrator.max_move = 2)" in message
    assert "; particle ids 0, 1;" in message
    assert "; dynamic 'binders' (|F| = " in message
    assert message.endswith(". Reduce integrator.dt or use a smaller step controller scale.")

    # what was written before the failure is kept: frames 0 and 1, their diagnostics, the checkpoint
    rows = diagnostics(out / "diagnostics.csv")
    assert rows[0] == COLUMNS
    assert [int(r[0]) for r in rows[1:]] == [0, 1]
    assert all(value not in ("nan", "inf", "-inf") for r in rows[1:] for value in r)
    assert sorted(p.name for p in (out / "frames").iterdir()) == ["frame_00000.vtp", "frame_00001.vtp"]
    meta, arrays, _ = read_checkpoint(out / "checkpoint.npz")
    assert (meta["frame"], meta["step"]) == (1, 1)

    # failure.npz: the last good state (after step 1, before the step that failed), with the message
    fmeta, farrays, ftables = read_checkpoint(out / "failure.npz")
    assert fmeta["step"] == 1 and fmeta["failure"] in message
    assert all(abs(v) < 1.0 for v in farrays["position"].ravel())  # finite, and not yet thrown apart
    assert list(ftables["binders"]["a"]) == [0]

    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "failed"
    assert record["message"] in message and "dynamic 'binders'" in record["message"]


def test_run_resume_at_the_end_has_nothing_to_do(tiny_run):
    result, out = tiny_run
    assert result.returncode == 0
    scene = out.parent / "tiny.yaml"
    again = fisxkit("run", str(scene), "--frames", "2", "--out", str(out), "--resume", cwd=out.parent)
    assert again.returncode == 0, again.stderr
    assert again.stdout == f"{scene}: already at frame 2 of 2; nothing to do\n"


def test_resume_without_a_checkpoint_is_bad_input(tmp_path):
    scene = tmp_path / "tiny.yaml"
    scene.write_text(TINY)
    result = fisxkit("run", str(scene), "--out", str(tmp_path / "empty"), "--resume", cwd=tmp_path)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert f"error: --resume: no checkpoint at {tmp_path / 'empty' / 'checkpoint.npz'}" in result.stderr


PARTNERS = r"for (?:b_|e_) in range\("  # a traversal's loop over partners (in blocks of stack scratch when half)


def test_kernel_prints_one_neighbour_loop_per_phase():
    result = fisxkit("kernel", "scenes/jelly.yaml")
    assert result.returncode == 0, result.stderr
    source = result.stdout
    assert source.startswith("# ") and source.splitlines()[0].endswith(".py")
    assert "Generated by fisxkit" in source
    # split the generated module into its top-level functions
    functions = {m.group(1): m.group(0)
                 for m in re.finditer(r"^def (\w+)\(.*?(?=^\S|\Z)", source, flags=re.S | re.M)}
    phases = {name: body for name, body in functions.items() if re.fullmatch(r"_scope_phase\d+", name)}
    assert phases, sorted(functions)
    for name, body in phases.items():  # the traversal of one scope; the drivers (phase1, tiles_phase1) call it
        assert len(re.findall(PARTNERS, body)) == 1, name
    assert {"phase1", "tiles_phase1"} <= set(functions)
    # jelly: repulsion is the only pair dynamic, so one phase; binders a bond loop, gravity a body loop
    assert len(phases) == 1
    assert any(name.startswith("bond") for name in functions) and "bodies" in functions
    assert len(re.findall(PARTNERS, source)) == 2  # the stencil's traversal and the lists'
