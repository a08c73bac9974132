"""Step controllers end every frame exactly; the fisx rule follows the paper's formula."""
import subprocess
import sys

import numpy as np
import pytest

from conftest import scene

FALL = """
scene: {name: fall}
time: {frames: 3, frame_time: 0.01}
integrator: %s
materials: {m: {radius: 0.1, mass: 2.0}}
nodes:
  - name: two
    kind: particles
    material: m
    points: [[0, 0, 1], [1, 0, 1]]
    velocities: [[0.5, 0, 0], [-0.25, 0, 2.0]]
dynamics:
  gravity: {g: [0, 0, -9.81]}
"""


def test_fixed_step_rounds_down_to_fill_each_frame():
    sim = scene(FALL % "{step: fixed, dt: 3.0e-3}")  # 0.01 / 3e-3 -> 4 steps of 2.5e-3
    assert sim.stepper.dt == pytest.approx(2.5e-3, rel=1e-15)
    for frame in range(1, 4):
        sim.advance_frame()
        assert sim.state.time == frame * 0.01 and sim.steps_in_frame == 4
    # semi-implicit Euler on a uniform field: v exact, x lags by dt/2 * g t
    t, dt = 0.03, 2.5e-3
    np.testing.assert_allclose(sim.velocities[:, 2], [-9.81 * t, 2.0 - 9.81 * t], rtol=1e-13)
    np.testing.assert_allclose(sim.positions[0, 2], 1.0 - 9.81 * t * (t + dt) / 2, rtol=1e-13)


def test_fisx_step_is_the_papers_reciprocal_spread():
    sim = scene(FALL % "{step: fisx, scale: 1.0e-3, dt: 1.0}")
    v = sim.velocities.copy()
    sim.step()
    spread_v = np.linalg.norm(v.max(axis=0) - v.min(axis=0))  # forces are equal: spread 0
    assert sim.last_dt == pytest.approx(1e-3 / spread_v, rel=1e-12)
    sim.advance_frame()
    assert sim.state.time == 0.01  # the frame's last step was cut to end exactly


def test_scene_pays_only_for_what_it_declares(tmp_path):
    """Only the declared kernels load; no unused field is allocated; VTK is not imported."""
    code = f"""
import sys, fisxkit
from fisxkit.runner import Runner
sim = fisxkit.load_scene({str(tmp_path / 'fall.yaml')!r})
r = Runner(sim, {str(tmp_path / 'out')!r}); r.prepare(); r.run(1)
loaded = sorted(m for m in sys.modules if m.startswith("fisxkit_plugins.kernels."))
print(loaded, sorted(sim.state.arrays), any(m.startswith(("vtk", "trimesh")) for m in sys.modules))
"""
    (tmp_path / "fall.yaml").write_text(FALL % "{dt: 1.0e-3}")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == ("['fisxkit_plugins.kernels.geometry', 'fisxkit_plugins.kernels.gravity'] "
                                "['fixed', 'force', 'id', 'inv_mass', 'mass', 'material', 'node', 'position', "
                                "'radius', 'velocity'] False")
