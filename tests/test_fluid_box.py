"""The fluid-box benchmark workload reproduces the reference physics (docs/performance.md),
in fisxkit and in the hand-written loop every throughput ratio divides by."""
import json

import numpy as np
import pytest

from fisxkit import yardstick
from fisxkit.bench import fluid_box, mean_neighbours
from fisxkit.simulation import from_text


def test_fluid_box_matches_reference_after_50_steps():
    sim = fluid_box(20)
    assert sim.state.n == 8000
    assert abs(mean_neighbours(sim) - 35.8) < 1.0
    for _ in range(50):
        sim.step()
    assert abs(sim.kinetic_energy() / sim.state.n - 0.256735) < 5e-6
    np.testing.assert_allclose(sim.positions.mean(axis=0), [8.999583, 8.999639, 8.987557], atol=5e-6)


def test_the_hand_written_loop_computes_the_same_workload():
    hand, sim = yardstick.Yardstick(20), fluid_box(20)
    np.testing.assert_allclose(np.sort(hand.pos, axis=0), np.sort(sim.positions, axis=0), atol=1e-12)  # one start
    for _ in range(50):
        hand.step()
        sim.step()
    assert abs(hand.kinetic_energy() / hand.n - 0.256735) < 5e-6
    np.testing.assert_allclose(hand.pos.mean(axis=0), [8.999583, 8.999639, 8.987557], atol=5e-6)
    assert abs(hand.kinetic_energy() / sim.kinetic_energy() - 1) < 1e-12  # the same physics to round-off


def test_the_cylinders_workload_holds_the_fluid_off_its_rods():
    """The rack: rods along x at every fourth lattice plane in y and z (midway between two layers
    of the lattice), segments of about 3.6. The lattice starts 0.58 from a rod's axis, inside the
    contact distance 0.5 + 0.25: the cylinder shadows push it back, and it stays off; without
    them it flows in."""
    from fisxkit.bench import SPACING, box_yaml, rack
    assert rack(20).count("[") - 2 == 16 * 6 + 16 * 5  # 16 rods of 6 points and 5 segments
    # rods only inside the box, by integer counts (84: side / pitch is 21 + round-off)
    assert rack(84).count("[") - 2 == 400 * 22 + 400 * 21 and rack(5).count("[") - 2 == 1 * 2 + 1 * 1
    with pytest.raises(ValueError, match="needs n >= 5"):
        rack(4)
    closest = {}
    for rods in (True, False):
        text = box_yaml(8, "cylinders")
        sim = from_text(text if rods else text.replace("\n  cylinder: {}", ""), "<cylinders>")
        fixed = sim.state.fixed
        assert fixed.sum() == 3 and np.allclose(sim.positions[fixed], [[0, 3.6, 3.6], [3.6, 3.6, 3.6], [7.2, 3.6, 3.6]])
        assert np.allclose(sim.positions[~fixed][:, 1:] % SPACING, SPACING / 2, atol=0.051)  # the lattice between them
        gap = []
        for _ in range(300):
            sim.step()
            p = sim.positions[~fixed]
            gap.append(np.hypot(p[:, 1] - 3.6, p[:, 2] - 3.6).min())
        closest[rods] = min(gap)
        if rods:
            assert np.array_equal(sim.positions[fixed][:, 0], [0, 3.6, 7.2])  # the rack stays put
    assert closest[True] > 0.5 and closest[False] < 0.45, closest


def test_the_flood_workload_is_the_bundled_scene_on_the_backend_asked_for():
    import yaml

    from fisxkit.bench import flood_yaml
    from fisxkit.bundled import scenes
    shipped = yaml.safe_load(scenes()["flood"].read_text())
    ours = yaml.safe_load(flood_yaml(threads=1, backend="multi-scope", precision="float32"))
    assert ours.pop("backend") == {"type": "multi-scope", "threads": 1, "precision": "float32"}
    assert ours == shipped


def test_the_flood_workload_runs_the_scene_once_after_its_warm_up(tmp_path, monkeypatch):
    from fisxkit import bench
    from fisxkit.cli import main
    made = []
    monkeypatch.setattr(bench, "FLOOD_WARMUP", 3)
    monkeypatch.setattr(bench, "fluid_box", lambda *a, _make=bench.fluid_box, **k: made.append(_make(*a, **k)) or made[-1])
    figures = tmp_path / "r.json"
    assert main(["bench", "--n", "5", "6", "--steps", "2", "--repeat", "1", "--workload", "flood",
                 "--json", str(figures)]) == 0
    (r,) = json.loads(figures.read_text())  # one run whatever --n says
    assert (r["workload"], r["particles"], r["n"]) == ("flood", 11754, 23)  # the hand loop on 23^3
    assert len(made) == 1 and abs(made[0].state.time - (3 + 2 * 1) * 5e-4) < 1e-12  # warm-up, then the pass


def test_bench_refuses_a_box_too_small_for_a_rod_and_float32_off_single_scope_before_any_run(capsys):
    from fisxkit.cli import main
    assert main(["bench", "--n", "20", "4", "--workload", "fluid-box", "cylinders"]) == 2
    assert "--workload cylinders needs --n >= 5 (a rod every fourth lattice plane); got 4" in capsys.readouterr().err
    assert main(["bench", "--n", "5", "--backend", "multi-scope", "--precision", "float32"]) == 2
    assert "--precision float32 is single-scope's (its backend key precision); multi-scope reads float64" in \
        capsys.readouterr().err
