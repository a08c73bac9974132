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


def test_substrate_melt_cools_and_thickens_on_the_cold_dish():
    sim = fisxkit.load_scene(SCENES[[p.stem for p in SCENES].index("substrate")])
    sim.run(20)  # 1 s: 285 particles/s in shots of 19, one every 1/15 s from t = 0
    s = sim.state
    melt = s.material == sim.model.material_names.index("melt")
    assert sim.ctx.ledger["emitted"] == 19 * 16 and melt.sum() + sim.ctx.ledger["removed"] == 19 * 16
    landed = melt & (s.position[:, 2] < 0.1)
    assert landed.sum() > 150
    assert np.all(s.temperature[s.node == 0] == 300.0)  # the held substrate
    t = s.temperature[landed]
    assert t.max() < 700.0 and t.min() < 450.0  # heat went into the dish
    assert s.viscosity[landed][np.argmin(t)] > 5 * s.viscosity[landed][np.argmax(t)]  # cold melt is thicker
