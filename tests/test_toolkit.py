"""The simplex toolkit: exact save/load, fuse, optimise, select and set, and ``fisxkit state``."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fisxkit
from conftest import scene
from fisxkit import toolkit as tk
from fisxkit.output.checkpoint import restore

REPO = Path(__file__).resolve().parents[1]

HEAD = """
scene: {{name: {name}}}
integrator: {{step: fixed, dt: 1.0e-4}}
materials:
  rubber: {{radius: 0.05, density: 1000}}
  rod: {{radius: 0.03, mass: 1.0}}
nodes:
"""
JELLY = "  - {name: jelly, kind: block, material: rubber, size: [0.3, 0.3, 0.2], binders: {connect: lattice}}\n"
ROD = ("  - {name: rod, kind: particles, material: rod, points: [[-1, 0, 1], [0, 0, 1], [1, 0, 1]],\n"
       "     cylinders: [[0, 1], [1, 2]], binders: {connect: edges}}\n")
DYNAMICS = "dynamics:\n  repulsion: {stiffness: 1.0e4}\n  binders: {}\n"
CYLINDER = "  cylinder: {}\n"


def _scene(name, nodes, cylinder):
    return scene(HEAD.format(name=name) + nodes + DYNAMICS + (CYLINDER if cylinder else ""))


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """Checkpoints of the jelly alone, the rod alone, and the scene declaring both (in that order)."""
    folder = tmp_path_factory.mktemp("states")
    sims = {"a": _scene("a", JELLY, False), "b": _scene("b", ROD, True), "ab": _scene("ab", JELLY + ROD, True)}
    for name, sim in sims.items():
        sim.save(folder / f"{name}.npz")
    return folder, sims


def fisxkit_cli(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "fisxkit", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def counts(s):
    return s.n, {t: len(cols["a"]) for t, cols in s.tables.items()}


def assert_same(x, y):
    assert x.meta == y.meta
    assert list(x.arrays) == list(y.arrays) and list(x.tables) == list(y.tables)
    for k, v in x.arrays.items():
        assert v.dtype == y.arrays[k].dtype and v.shape == y.arrays[k].shape, k
        assert v.tobytes() == y.arrays[k].tobytes(), k
    for t, cols in x.tables.items():
        assert list(cols) == list(y.tables[t]), t
        for c, v in cols.items():
            w = y.tables[t][c]
            assert v.dtype == w.dtype and v.shape == w.shape and v.tobytes() == w.tobytes(), (t, c)


# -- save / load ------------------------------------------------------------------------

def test_save_load_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(7)
    n = 5
    arrays = {
        "position": rng.normal(size=(n, 3)), "velocity": np.full((n, 3), -0.0),
        "mass": np.array([1e-300, 5e-324, np.pi, 1e300, 1.0]), "inv_mass": np.array([np.inf, 0, 1, 2, 3.0]),
        "radius": rng.random(n).astype(np.float32), "id": np.arange(n, dtype=np.int64) * 2 ** 40,
        "fixed": np.array([True, False, True, False, False]), "material": np.arange(n, dtype=np.int32),
        "node": np.array([0, 0, 1, 1, 2], dtype=np.int32), "temperature": np.array([np.nan, 1, 2, 3, 4.0]),
        "tag": np.arange(n, dtype=np.uint8), "half": np.ones(n, dtype=np.float16),
        "stress": rng.normal(size=(n, 3, 3)), "flag": np.zeros(n, dtype=np.int16),
    }
    tables = {"binders": {"a": np.array([0, 1]), "b": np.array([1, 2]), "rest": np.array([0.1, 1 / 3]),
                          "stiffness": np.array([1e3, 2e3]), "damping": np.array([0.0, 1.0])},
              "faces": {"a": np.array([0]), "b": np.array([1]), "c": np.array([2]), "node": np.array([1])},
              "cylinders": {"a": np.zeros(0, dtype=np.int64), "b": np.zeros(0, dtype=np.int64),
                            "node": np.zeros(0, dtype=np.int32)}}
    meta = {"format": 1, "time": 0.1 + 0.2, "step": 3, "frame": 1, "scene_hash": "x", "scene": "é", "list": [1.5, None]}
    s = tk.Simplex(arrays, tables, meta)
    path = tmp_path / "s.npz"
    s.save(path)
    back = tk.Simplex.load(path)
    assert_same(s, back)
    back.save(tmp_path / "again.npz")  # and once more from what was read
    assert_same(s, tk.load(tmp_path / "again.npz"))
    assert [p.name for p in tmp_path.iterdir()] and not [p for p in tmp_path.iterdir() if ".tmp" in p.name]
    meta2, arrays2, tables2 = fisxkit.load_state(path)  # the checkpoint reader reads it too
    assert meta2 == meta and arrays2["id"].tobytes() == arrays["id"].tobytes() and set(tables2) == set(tables)


def test_round_trip_of_a_simulation_checkpoint(saved, tmp_path):
    folder, sims = saved
    s = tk.load(folder / "ab.npz")
    sim = sims["ab"]
    assert set(s.arrays) == set(sim.state.arrays) and set(s.tables) == {"binders", "cylinders"}
    for k, v in sim.state.arrays.items():
        assert s.arrays[k].dtype == v.dtype and np.array_equal(s.arrays[k], v), k
    s.save(tmp_path / "copy.npz")
    assert_same(s, tk.load(tmp_path / "copy.npz"))


def test_save_refuses_what_a_checkpoint_cannot_hold(tmp_path):
    s = tk.Simplex({"position": np.zeros((2, 3)), "id": np.arange(2)}, {}, {})
    s.arrays["bad/name"] = np.zeros(2)
    with pytest.raises(tk.ToolkitError, match="contains '/'"):
        s.save(tmp_path / "x.npz")
    del s.arrays["bad/name"]
    s.arrays["radius"] = np.zeros(3)
    with pytest.raises(tk.ToolkitError, match="field 'radius' has shape"):
        s.save(tmp_path / "x.npz")
    s.arrays["radius"] = np.zeros(2)
    s.tables["binders"] = {"a": np.array([0]), "b": np.array([2])}
    with pytest.raises(tk.ToolkitError, match="names particle 2"):
        s.save(tmp_path / "x.npz")
    assert not list(tmp_path.iterdir())


# -- fuse and optimise ------------------------------------------------------------------

def test_fuse_then_optimise_matches_the_combined_scene(saved):
    folder, sims = saved
    a, b, ab = (tk.load(folder / f"{k}.npz") for k in ("a", "b", "ab"))
    fused = tk.fuse(a, b)
    assert counts(fused) == counts(ab)
    report = tk.optimise(fused)
    assert report == {"particles": 0, "binders_self_loops": 0, "binders_duplicates": 0,
                      "cylinders_self_loops": 0, "cylinders_duplicates": 0}
    assert counts(fused) == counts(ab) == (21, {"binders": len(ab.tables["binders"]["a"]), "cylinders": 2})
    # more than the counts: the same particles and topology (materials are declared alike in
    # all three scenes); only node indices are each scene's own
    for k, v in ab.arrays.items():
        if k != "node":
            assert np.array_equal(fused.arrays[k], v), k
        assert fused.arrays[k].dtype == v.dtype, k
    assert list(fused.arrays["node"]) == [0] * 18 + [0] * 3 and list(ab.arrays["node"]) == [0] * 18 + [1] * 3
    for t, cols in ab.tables.items():
        for c, v in cols.items():
            if c != "node":
                assert np.array_equal(fused.tables[t][c], v), (t, c)
    assert list(fused.tables["cylinders"]["a"]) == [18, 19]
    assert fused.meta["fused_from"] == ["a", "b"] and fused.meta["time"] == a.meta["time"]


def test_fused_checkpoint_resumes_the_combined_scene(saved, tmp_path):
    folder, sims = saved
    fused = tk.fuse(tk.load(folder / "a.npz"), tk.load(folder / "b.npz"))
    mask = tk.select(fused, ids=[18, 19, 20])
    tk.set_field(fused, mask, "node", 1)  # the rod is node 1 of the combined scene
    tk.set_field(fused, mask, "velocity", [0.0, 0.0, -2.0])
    fused.save(tmp_path / "checkpoint.npz")
    sim = _scene("ab", JELLY + ROD, True)
    restore(sim, tmp_path / "checkpoint.npz")
    assert np.array_equal(sim.state.node, sims["ab"].state.node)
    assert np.array_equal(sim.velocities[18:], np.tile([0.0, 0.0, -2.0], (3, 1)))
    # a state of other particles is refused
    tk.fuse(tk.load(folder / "a.npz"), tk.load(folder / "a.npz")).save(tmp_path / "other.npz")
    with pytest.raises(ValueError, match="other particles"):
        restore(_scene("ab", JELLY + ROD, True), tmp_path / "other.npz")


@pytest.mark.parametrize("name", ["a", "b", "ab"])
def test_fuse_with_itself_then_optimise_gives_the_original_back(saved, name):
    folder, _ = saved
    s = tk.load(folder / f"{name}.npz")
    twice = tk.fuse(s, s)
    assert twice.n == 2 * s.n and list(twice.arrays["id"]) == list(range(2 * s.n))
    report = tk.optimise(twice, tolerance=0.0)
    n, tables = counts(s)
    assert counts(twice) == (n, tables)
    assert report["particles"] == n
    assert all(report[f"{t}_duplicates"] == rows for t, rows in tables.items())
    s2 = tk.load(folder / f"{name}.npz")
    for k, v in s2.arrays.items():
        assert np.array_equal(twice.arrays[k], v), k
    for t, cols in s2.tables.items():
        for c, v in cols.items():
            assert np.array_equal(twice.tables[t][c], v), (t, c)


def _plain(n, **fields):
    arrays = {"position": np.zeros((n, 3)), "velocity": np.zeros((n, 3)), "mass": np.ones(n),
              "inv_mass": np.ones(n), "id": np.arange(n, dtype=np.int64), "fixed": np.zeros(n, dtype=bool),
              "material": np.zeros(n, dtype=np.int32), "node": np.zeros(n, dtype=np.int32)}
    arrays.update(fields)
    return tk.Simplex(arrays, {}, {"format": 1, "time": 0.0, "step": 0, "frame": 0, "scene": "plain"})


def test_optimise_merges_within_tolerance_and_drops_redundant_rows():
    pos = np.array([[0, 0, 0], [1e-7, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0], [0, 1, 0]], dtype=float)
    fixed = np.array([False, False, False, False, True, False])
    s = _plain(6, position=pos, fixed=fixed, mass=np.arange(1.0, 7.0))
    s.tables = {
        "binders": {"a": np.array([0, 0, 1, 2, 4]), "b": np.array([1, 2, 2, 1, 0]),
                    "rest": np.arange(5.0), "stiffness": np.ones(5), "damping": np.ones(5)},
        "cylinders": {"a": np.array([1, 0]), "b": np.array([0, 3]), "node": np.array([0, 0])},
        "faces": {"a": np.array([0, 2, 1, 0]), "b": np.array([2, 3, 3, 1]), "c": np.array([3, 4, 2, 5]),
                  "node": np.array([0, 0, 0, 0])},
    }
    report = tk.optimise(s, tolerance=1e-6)
    # 1 merges into 0; 4 sits on 0 too but is fixed, so it stays
    assert report == {"particles": 1, "binders_self_loops": 1, "binders_duplicates": 2,
                      "cylinders_self_loops": 1, "cylinders_duplicates": 0,
                      "faces_duplicates": 1, "faces_collapsed": 1}
    assert s.n == 5 and list(s.arrays["id"]) == [0, 2, 3, 4, 5] and list(s.arrays["mass"]) == [1, 3, 4, 5, 6]
    b = s.tables["binders"]
    assert list(zip(b["a"], b["b"])) == [(0, 1), (3, 0)] and list(b["rest"]) == [1.0, 4.0]  # the first kept
    assert list(zip(s.tables["cylinders"]["a"], s.tables["cylinders"]["b"])) == [(0, 2)]
    f = s.tables["faces"]
    assert list(zip(f["a"], f["b"], f["c"])) == [(0, 1, 2), (1, 2, 3), (0, 0, 4)]  # (1, 3, 2) was (0, 2, 1)
    # a tighter tolerance merges nothing
    s = _plain(6, position=pos, fixed=fixed)
    assert tk.optimise(s, tolerance=1e-8)["particles"] == 0 and s.n == 6
    with pytest.raises(tk.ToolkitError, match="tolerance"):
        tk.optimise(s, tolerance=-1)


def test_optimise_chains_merges_and_handles_a_large_state():
    s = _plain(3, position=np.array([[0, 0, 0], [0.6, 0, 0], [1.2, 0, 0.0]]))
    assert tk.optimise(s, tolerance=0.7)["particles"] == 2 and s.n == 1  # 0-1 and 1-2: one group
    rng = np.random.default_rng(3)
    pos = rng.uniform(0, 10, size=(20000, 3))
    big = _plain(20000, position=pos)
    twice = tk.fuse(big, big)
    assert tk.optimise(twice)["particles"] == 20000
    assert np.array_equal(twice.arrays["position"], pos)


def test_fuse_fields_present_in_one_state_need_a_fill():
    a = _plain(2)
    b = _plain(3, temperature=np.array([300.0, 310.0, 320.0]), id=np.array([5, 7, 9]))
    with pytest.raises(tk.ToolkitError, match="field 'temperature' is only in the second state"):
        tk.fuse(a, b)
    s = tk.fuse(a, b, fill={"temperature": 293.15})
    assert list(s.arrays["temperature"]) == [293.15, 293.15, 300.0, 310.0, 320.0]
    assert list(s.arrays["id"]) == [0, 1, 2, 4, 6]  # b's ids follow a's max, spacing kept
    with pytest.raises(tk.ToolkitError, match="fill value for field 'temperature' has shape"):
        tk.fuse(a, b, fill={"temperature": [1.0, 2.0]})
    with pytest.raises(tk.ToolkitError, match="neither state has"):
        tk.fuse(a, b, fill={"temperature": 1.0, "colour": 1.0})
    b.tables = {"binders": {"a": np.array([0]), "b": np.array([2]), "rest": np.ones(1)}}
    a.tables = {"binders": {"a": np.array([0]), "b": np.array([1])}}
    with pytest.raises(tk.ToolkitError, match="table 'binders' has columns"):
        tk.fuse(a, b, fill={"temperature": 1.0})


# -- select and set ---------------------------------------------------------------------

def test_set_field_on_a_box_selection(saved):
    folder, _ = saved
    s = tk.load(folder / "ab.npz")
    z = s.arrays["position"][:, 2]
    box = (-2, -2, -2, 2, 2, z[:18].min() + 1e-9)  # the jelly's bottom layer
    mask = tk.select(s, box=box)
    assert mask.sum() == 9 and np.all(z[mask] == z[:18].min())
    before = s.copy()
    tk.set_field(s, mask, "velocity", [1.0, 2.0, 3.0])
    assert np.array_equal(s.arrays["velocity"][mask], np.tile([1.0, 2.0, 3.0], (9, 1)))
    assert np.array_equal(s.arrays["velocity"][~mask], before.arrays["velocity"][~mask])
    tk.set_field(s, mask, "mass", np.arange(1.0, 10.0))  # one value each
    assert np.array_equal(s.arrays["inv_mass"][mask], 1 / np.arange(1.0, 10.0))
    assert tk.set_field(s, mask, "fixed", True) == 9
    assert np.all(s.arrays["inv_mass"][mask] == 0) and np.all(s.arrays["velocity"][mask] == 0)
    assert np.array_equal(s.arrays["inv_mass"][~mask], before.arrays["inv_mass"][~mask])
    tk.set_field(s, mask, "fixed", 0)
    assert np.array_equal(s.arrays["inv_mass"][mask], 1 / np.arange(1.0, 10.0))
    # and the selections combine: the rod by node index and material, particles by id
    assert list(np.nonzero(tk.select(s, node=1))[0]) == [18, 19, 20]
    assert list(np.nonzero(tk.select(s, material=[1], box=(-0.5, -1, 0, 2, 1, 2)))[0]) == [19, 20]
    assert list(np.nonzero(tk.select(s, ids=[3, 20]))[0]) == [3, 20]
    assert tk.select(s).all()


def test_set_field_validates_field_shape_and_value():
    s = _plain(4)
    mask = np.array([True, True, False, False])
    with pytest.raises(tk.ToolkitError, match="unknown field 'temp'"):
        tk.set_field(s, mask, "temp", 1.0)
    with pytest.raises(tk.ToolkitError, match="field 'velocity' takes 3 values"):
        tk.set_field(s, mask, "velocity", 1.0)
    with pytest.raises(tk.ToolkitError, match="takes one value per particle"):
        tk.set_field(s, mask, "mass", [1.0, 2.0, 3.0])
    with pytest.raises(tk.ToolkitError, match="holds integers"):
        tk.set_field(s, mask, "material", 1.5)
    with pytest.raises(tk.ToolkitError, match="must be > 0"):
        tk.set_field(s, mask, "mass", 0.0)
    with pytest.raises(tk.ToolkitError, match="cannot be set"):
        tk.set_field(s, mask, "inv_mass", 1.0)
    with pytest.raises(tk.ToolkitError, match="boolean mask of 4"):
        tk.set_field(s, np.ones(3, dtype=bool), "mass", 1.0)
    with pytest.raises(tk.ToolkitError, match="no particle with id 9"):
        tk.select(s, ids=[1, 9])
    with pytest.raises(tk.ToolkitError, match="box must be 6"):
        tk.select(s, box=(0, 0, 0))
    assert np.array_equal(s.arrays["mass"], np.ones(4))  # nothing changed


def test_load_reports_missing_and_foreign_files(tmp_path):
    with pytest.raises(tk.ToolkitError, match="no such file"):
        tk.load(tmp_path / "missing.npz")
    (tmp_path / "text.npz").write_text("not a checkpoint")
    with pytest.raises(tk.ToolkitError, match="not a fisxkit checkpoint"):
        tk.load(tmp_path / "text.npz")
    np.savez(tmp_path / "plain.npz", x=np.zeros(3))
    with pytest.raises(tk.ToolkitError, match="no 'meta' entry"):
        tk.load(tmp_path / "plain.npz")


# -- the command line -------------------------------------------------------------------

def test_cli_state_commands(saved, tmp_path):
    folder, _ = saved
    a, b = str(folder / "a.npz"), str(folder / "b.npz")
    r = fisxkit_cli("state", "info", a)
    assert r.returncode == 0, r.stderr
    assert "particles: 18 (0 fixed), ids 0 to 17" in r.stdout and "table binders:" in r.stdout
    r = fisxkit_cli("state", "fuse", a, a, "-o", str(tmp_path / "aa.npz"))
    assert r.returncode == 0, r.stderr
    assert f"wrote {tmp_path / 'aa.npz'}: 36 particles" in r.stdout
    r = fisxkit_cli("state", "optimise", str(tmp_path / "aa.npz"), "-o", str(tmp_path / "opt.npz"), "--tolerance", "0")
    assert r.returncode == 0, r.stderr
    assert "merged 18 of 36 particles" in r.stdout
    assert counts(tk.load(tmp_path / "opt.npz")) == counts(tk.load(a))
    out = str(tmp_path / "set.npz")
    r = fisxkit_cli("state", "set", str(tmp_path / "opt.npz"), "-o", out, "--field", "fixed", "--value", "true",
                    "--box", "-1", "-1", "-1", "1", "1", "0")
    assert r.returncode == 0, r.stderr
    s = tk.load(out)
    low = s.arrays["position"][:, 2] <= 0
    assert 0 < low.sum() < 18 and np.array_equal(s.arrays["fixed"], low)
    assert np.all(s.arrays["inv_mass"][low] == 0) and np.all(s.arrays["inv_mass"][~low] > 0)
    r = fisxkit_cli("state", "set", out, "-o", out, "--field", "velocity", "--value", "0", "0", "-1", "--node", "0",
                    "--material", "0")
    assert r.returncode == 0, r.stderr
    assert np.all(tk.load(out).arrays["velocity"] == [0, 0, -1])
    r = fisxkit_cli("state", "fuse", a, b, "-o", str(tmp_path / "ab.npz"))
    assert r.returncode == 0 and "ids of the second from 18" in r.stdout


@pytest.mark.parametrize("args, message", [
    (("info", "missing.npz"), "error: missing.npz: no such file"),
    (("info", "text.npz"), "error: text.npz: not a fisxkit checkpoint"),
    (("set", "{a}", "-o", "x.npz", "--field", "temp", "--value", "1"), "error: unknown field 'temp'"),
    (("set", "{a}", "-o", "x.npz", "--field", "velocity", "--value", "1"), "error: field 'velocity' takes 3 values"),
    (("set", "{a}", "-o", "x.npz", "--field", "fixed", "--value", "maybe"), "error: --value: 'maybe' is not true"),
    (("set", "{a}", "-o", "x.npz", "--field", "mass", "--value", "2", "--node", "7"), "matches none of the 18"),
    (("optimise", "{a}", "-o", "x.npz", "--tolerance", "-1"), "error: tolerance must be"),
    (("optimise", "{a}", "-o", "nowhere/x.npz"), "error: nowhere/x.npz: cannot be written"),
    (("fuse", "{a}", "{s}", "-o", "x.npz"), "error: field 'temperature' is only in the second state"),
    (("fuse", "{a}", "-o", "x.npz"), "the following arguments are required"),
    (("set", "{a}", "-o", "x.npz", "--field", "mass", "--value", "1", "--box", "0", "0"), "expected 6 arguments"),
])
def test_cli_bad_input_exits_2(saved, tmp_path, args, message):
    folder, _ = saved
    (tmp_path / "text.npz").write_text("hello")
    s = tk.load(folder / "a.npz")
    s.arrays["temperature"] = np.full(s.n, 300.0)
    s.save(tmp_path / "s.npz")
    args = [x.format(a=folder / "a.npz", s=tmp_path / "s.npz") for x in args]
    r = fisxkit_cli("state", *args, cwd=tmp_path)
    assert r.returncode == 2
    assert message in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.npz").exists()
