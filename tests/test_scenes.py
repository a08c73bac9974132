"""Every shipped scene validates and builds; the gallery scenes do what they say."""
from pathlib import Path

import numpy as np
import pytest

import fisxkit
from fisxkit.scene.schema import load

SCENES = sorted((Path(__file__).resolve().parents[1] / "scenes").glob("*.yaml"))


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_shipped_scene_validates(path):
    config = load(path)
    assert config.scene["description"], "every shipped scene describes itself"


def test_hot_jet_heats_the_wall_and_cools():
    sim = fisxkit.load_scene(SCENES[[p.stem for p in SCENES].index("hot-jet")])
    s = sim.state
    wall, jet = s.node == 0, s.node == 2
    heat0 = np.sum(s.heat_capacity * s.temperature)
    sim.run(25)  # 0.5 s: the jet has struck the wall
    assert s.temperature[wall].max() > 285.0  # heat spread into the fixed wall
    assert s.temperature[jet].mean() < 400.0
    assert abs(np.sum(s.heat_capacity * s.temperature) / heat0 - 1) < 1e-12  # no reservoir: conserved
    cold = s.temperature[jet] < 330
    assert cold.any() and np.all(s.viscosity[jet][cold] > 1.0)  # cooled fluid thickened
