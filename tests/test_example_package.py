"""The example third-party package examples/fisxkit-wind, installed (the README's test command
installs it): discovered through its entry points, its scene validated, fused and run."""
import math
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import fisxkit

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "examples" / "fisxkit-wind"
BREEZE = PACKAGE / "scenes" / "breeze.yaml"


def fisxkit_cli(*args):
    return subprocess.run([sys.executable, "-m", "fisxkit", *args], capture_output=True, text=True, cwd=REPO,
                          timeout=300)


def test_discovered_through_its_entry_points():
    try:
        dist = metadata.distribution("fisxkit-wind")
    except metadata.PackageNotFoundError:
        pytest.fail("fisxkit-wind is not installed: pip install -e examples/fisxkit-wind (the README's test command)")
    assert [(ep.group, ep.name, ep.value) for ep in dist.entry_points] == [
        ("fisxkit.plugins", "wind", "fisxkit_wind.plugin")]
    listed = fisxkit_cli("plugins")
    assert listed.returncode == 0, listed.stderr
    lines = listed.stdout.splitlines()
    for header in ("wind-drag  [dynamic, body]  from fisxkit-wind", "lennard-jones  [dynamic, pair]  from fisxkit-wind",
                   "gust  [controller]  from fisxkit-wind"):
        assert header in lines, header
    assert "    drag: float [N s/m], default 0.1 - drag coefficient c" in lines


def test_the_readme_and_ci_install_it_beside_fisxkit():
    install = "pip install -e '.[test]' -e examples/fisxkit-wind"
    assert f"\n{install} && pytest\n" in (REPO / "README.md").read_text()
    assert f"\n{install.replace('pip install', 'pip install --quiet')}\npytest\n" in (REPO / ".ci" / "run").read_text()


def test_the_breeze_validates():
    checked = fisxkit_cli("validate", str(BREEZE.relative_to(REPO)))
    assert (checked.returncode, checked.stderr) == (0, "")
    assert checked.stdout == ("examples/fisxkit-wind/scenes/breeze.yaml: valid (1 node, dynamics: lennard-jones, "
                              "wind-drag, controllers: gust)\n")


def test_the_breeze_fuses_runs_and_the_gust_changes_the_drift_as_the_drag_law_predicts():
    sim = fisxkit.load_scene(str(BREEZE))
    source = sim.kernel_source()
    assert "from fisxkit_wind.kernels.lennard_jones import pair as _py_f0_0" in source
    assert "= _f0_0(d, ux, uy, uz, c0_epsilon, c0_sigma)" in source  # the LJ term inside the phase-1 traversal
    assert "from fisxkit_wind.kernels.wind_drag import body as _py_f1_0" in source
    params = sim.config.dynamics
    calm, k = np.array(params["wind-drag"]["wind"]), params["wind-drag"]["drag"] / 0.01  # beads of 0.01 kg
    gust = sim.config.controllers[0][1]
    drift = np.zeros(3)  # the beads start at rest; the LJ forces between them sum to zero
    at = {}
    while sim.state.time < 0.5:
        t = sim.state.time
        wind = np.array(gust["gust"]) if gust["start"] <= t < gust["end"] else calm
        sim.step()
        drift += sim.last_dt * k * (wind - drift)  # the drag law on the mean velocity, semi-implicit Euler
        measured = sim.state.velocity.mean(axis=0)
        assert np.abs(measured - drift).max() <= 1e-12, (t, measured, drift)
        for name, when in (("start", gust["start"]), ("end", gust["end"])):
            if name not in at and sim.state.time >= when - 1e-12:
                at[name] = measured
    before, after = at["start"], at["end"]
    assert before == pytest.approx(calm * (1 - math.exp(-k * gust["start"])), rel=3e-3)
    assert before[2] == pytest.approx(0.0, abs=1e-12) and after[2] > 0.5  # the gust blows upwards too
    gained = (np.array(gust["gust"]) - before) * (1 - math.exp(-k * (gust["end"] - gust["start"])))
    assert after - before == pytest.approx(gained, rel=3e-3)  # the exponential at the rate c/m, to first order in dt


def test_the_walk_through_in_plugins_md_shows_the_files_as_they_are():
    text = (REPO / "docs" / "plugins.md").read_text()
    quoted = dict(re.findall(r"^`([\w/.]+)`:\n\n```\w+\n(.*?)```$", text, flags=re.S | re.M))
    assert sorted(quoted) == ["pyproject.toml", "scenes/breeze.yaml", "src/fisxkit_wind/kernels/gust.py",
                              "src/fisxkit_wind/kernels/lennard_jones.py", "src/fisxkit_wind/kernels/wind_drag.py",
                              "src/fisxkit_wind/plugin.py"]
    for path, body in quoted.items():
        assert body == (PACKAGE / path).read_text(), path
    test = re.search(r"From `examples/fisxkit-wind/(tests/\w+\.py)`:\n\n```python\n(.*?)```", text, flags=re.S)
    assert test.group(2) in (PACKAGE / test.group(1)).read_text()
