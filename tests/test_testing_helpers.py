"""fisxkit.testing: scenes from YAML text, fused pair forces against a naive O(N²) sum, and the
fixtures pytest gets through fisxkit's pytest11 entry point."""
import math
import os
import subprocess
import sys
import textwrap
from dataclasses import replace

import numpy as np
import pytest

from fisxkit.registry import Registry, registry
from fisxkit.spec import DynamicSpec, Param
from fisxkit.testing import assert_pair_forces, pair_forces, run_scene

FALLING = """
    scene: {name: falling}
    time: {frames: 3, frame_time: 0.01}
    integrator: {method: semi-implicit-euler, step: fixed, dt: 0.005}
    materials: {w: {radius: 0.05, mass: 2.0}}
    nodes: [{name: p, kind: particles, material: w, points: [[0, 0, 0]]}]
    dynamics: {gravity: {g: [0, 0, -9.81]}}
"""
# 64 particles of two sizes, jittered off their lattice and moving: every term of the laws varies
CLOUD = """
    scene: {name: cloud, seed: 4}
    time: {frames: 1, frame_time: 0.001}
    integrator: {step: fixed, dt: 1.0e-4}
    materials:
      small: {radius: 0.05, mass: 0.5}
      large: {radius: 0.07, mass: 1.5}
    nodes:
      - {name: a, kind: block, material: small, size: [0.3, 0.3, 0.15], spacing: 0.09, jitter: 0.03,
         velocity_sigma: 0.5}
      - {name: b, kind: block, material: large, size: [0.3, 0.3, 0.15], spacing: 0.09, jitter: 0.03,
         velocity_sigma: 0.5, transform: {translate: [0, 0, 0.13]}}
    dynamics:
      %s
"""
PULL = """
def reach(range):
    return range


def pair(d, ux, uy, uz, radius_i, radius_j, strength, range):
    f = -strength * (radius_i + radius_j) * (1.0 - d / range)
    return f * ux, f * uy, f * uz
"""


def pull_law(dx, dy, dz, radius_i, radius_j, strength, range):
    """The pull written independently of the plugin: from the separation vector."""
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    scale = -strength * (radius_i + radius_j) * (range - d) / (range * d)
    return scale * dx, scale * dy, scale * dz


@pytest.fixture
def pull(tmp_path, monkeypatch):
    """A registry with the installed plugins and 'pull' (kernel ``source``, default PULL) from a temporary path."""
    monkeypatch.syspath_prepend(str(tmp_path))

    def make(name, source=PULL):
        (tmp_path / f"{name}.py").write_text(source)
        spec = DynamicSpec(name="pull", form="pair", phase=1, kernel=name,
                           params=(Param("strength", "float", 30.0, "N/m"), Param("range", "float", 0.2, "m")))
        return Registry(list(registry().all()) + [replace(spec, dist="helper-tests")])
    return make


def test_run_scene_runs_the_frames_asked_for():
    built = run_scene(FALLING, frames=0)
    assert (built.state.frame, built.state.time) == (0, 0.0)
    sim = run_scene(FALLING, frames=2)
    assert sim.state.frame == 2 and sim.state.time == pytest.approx(0.02, abs=1e-15)
    assert sim.state.velocity[0, 2] == pytest.approx(-9.81 * 0.02, rel=1e-12)  # a constant force: v = g t


def test_fused_pair_forces_equal_the_naive_sum(pull):
    sim = run_scene(CLOUD % "pull: {}", frames=0, registry=pull("helper_pull"))
    fused, naive = pair_forces(sim, "pull")
    assert np.abs(naive).max() > 1.0  # many pairs within reach
    assert np.abs(fused - naive).max() <= 1e-12 * np.abs(naive).max()
    assert assert_pair_forces(sim, "pull", law=pull_law) <= 1e-12  # an independent statement of the law


def test_a_law_that_differs_from_the_reference_is_caught(pull):
    wrong = PULL.replace("1.0 - d", "1.1 - d")
    sim = run_scene(CLOUD % "pull: {}", frames=0, registry=pull("helper_pull_wrong", wrong))
    with pytest.raises(AssertionError, match=r"pull: the fused force differs from the naive sum by 0\.\d+ of the "
                                             r"largest force \(allowed 1e-12\); worst particle id \d+"):
        assert_pair_forces(sim, "pull", law=pull_law)


def test_a_law_that_breaks_its_reaction_rule_is_caught(pull):
    # declared 'opposite' (the default), but i's pull depends on i's radius alone: j does not get -F
    one_sided = PULL.replace("(radius_i + radius_j)", "2.0 * radius_i")
    sim = run_scene(CLOUD % "pull: {}", frames=0, registry=pull("helper_pull_one_sided", one_sided))
    with pytest.raises(AssertionError, match="pull: the fused force differs from the naive sum"):
        assert_pair_forces(sim, "pull")


def test_a_force_stage_reads_the_earlier_stages_fused_sums():
    sim = run_scene(CLOUD % "attraction: {range: 0.2, stiffness: 6.0, rest_density: 2.0}", frames=1)
    assert assert_pair_forces(sim, "attraction") <= 1e-12


def test_no_pair_within_reach_proves_nothing(pull):
    apart = FALLING.replace("[[0, 0, 0]]", "[[0, 0, 0], [1, 0, 0]]").replace("gravity: {g: [0, 0, -9.81]}", "pull: {}")
    sim = run_scene(apart, frames=0, registry=pull("helper_pull_apart"))
    with pytest.raises(AssertionError, match="pull: no pair of the 2 particles is within reach"):
        assert_pair_forces(sim, "pull")
    with pytest.raises(ValueError, match="pair_forces compares pair dynamics; 'gravity' is a body dynamic"):
        pair_forces(run_scene(FALLING, frames=0), "gravity")


def test_importing_the_helpers_loads_neither_numpy_nor_numba():
    code = "import sys, fisxkit.testing; print('numpy' in sys.modules, 'numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout == "False False\n", out.stderr


def test_every_pytest_session_has_the_fixtures(tmp_path):
    (tmp_path / "test_author.py").write_text(f"SCENE = {FALLING!r}\n" + textwrap.dedent("""
        def test_falls(fisxkit_scene, fisxkit_pair_forces):
            sim = fisxkit_scene(SCENE, frames=1)
            assert abs(sim.state.velocity[0, 2] + 9.81 * 0.01) < 1e-12
            assert fisxkit_pair_forces.__module__ == "fisxkit.testing"
    """))
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "test_author.py"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=300, env=dict(os.environ))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "1 passed" in out.stdout
