"""Decomposition invariance: one scene with every kind of dynamic (fluid with attraction and
viscosity, heat, faces, cylinders and cylinder pairs, binders, an emitter and a sink) gives the
same run on single-scope and on multi-scope with 1, 8 and 27 tiles, and the same run whatever
the thread count; every particle is owned by exactly one scope after every step."""
import numba
import numpy as np
import pytest

from conftest import MIXED, crossing_rods, scene
from fisxkit.backends import single_scope

BACKENDS = {"single": "{type: single-scope}", "tiles-1": "{type: multi-scope, tiles: [1, 1, 1]}",
            "tiles-8": "{type: multi-scope, tiles: [2, 2, 2]}", "tiles-27": "{type: multi-scope, tiles: [3, 3, 3]}"}
FRAMES = 10


def run(backend, threads=0, frames=FRAMES, each_step=None):
    sim = scene(MIXED.replace("BACKEND", f"backend: {backend[:-1]}, threads: {threads}}}"))
    for _ in range(frames):
        if each_step is None:
            sim.advance_frame()
        else:
            sim.advance_frame(each_step)
    return sim


@pytest.fixture(scope="module")
def reference():
    return run(BACKENDS["single"])


@pytest.mark.parametrize("name", ["tiles-1", "tiles-8", "tiles-27"])
def test_multi_scope_matches_single_scope(reference, name):
    a, b = reference, run(BACKENDS[name])
    sa, sb = a.state, b.state
    assert a.ctx.ledger == b.ctx.ledger and a.ctx.ledger["emitted"] > 0 and a.ctx.ledger["removed"] > 0
    assert np.array_equal(sa.id, sb.id)
    assert np.sum(sa.mass) == np.sum(sb.mass)
    for field in ("position", "velocity", "temperature"):
        scale = np.abs(sa.arrays[field]).max()
        assert np.abs(sa.arrays[field] - sb.arrays[field]).max() <= 1e-9 * scale, field
    assert np.ptp(sa.temperature[sa.material == 0]) > 1.0  # heat flowed: the check covers it
    p = a.momentum()
    assert np.abs(p - b.momentum()).max() <= 1e-12 * np.abs(sa.mass[:, None] * sa.velocity).sum()
    if name == "tiles-27":
        assert b.backend.describe()["tiles"] > 8


@pytest.mark.parametrize("name", ["single", "tiles-27"])
def test_results_do_not_depend_on_the_thread_count(name, monkeypatch):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one core")
    monkeypatch.setattr(single_scope, "SERIAL_BELOW", 0)  # the scene is small: run it on the threads anyway
    a, b = run(BACKENDS[name], threads=1, frames=3), run(BACKENDS[name], threads=2, frames=3)
    assert a.backend.threads == 1 and b.backend.threads == 2
    for field in a.state.arrays:
        assert np.array_equal(a.state.arrays[field], b.state.arrays[field]), field


def test_every_particle_is_owned_by_exactly_one_scope_after_every_step():
    seen = []

    def check(sim):  # after the step, emitters and sinks included: the scopes of the next force pass
        sim.backend.forces(sim.state)
        owners = sim.backend.tiling.owners()  # raises if two tiles own one particle
        assert len(owners) == sim.state.n and np.all(owners >= 0)  # and every particle has one
        seen.append((sim.state.n, int(np.count_nonzero(sim.backend.tiling.tile_owned))))
    sim = run(BACKENDS["tiles-27"], frames=FRAMES, each_step=check)
    counts = {n for n, _ in seen}
    assert len(counts) > 3 and max(t for _, t in seen) > 8  # the count changed; many tiles owned particles
    owned = np.concatenate(sim.backend.scopes())
    assert np.array_equal(np.sort(owned), np.arange(sim.state.n))


@pytest.mark.parametrize("backend, message", [
    ("{type: multi-scope, tiles: [2, 0, 2]}", "key 'tiles': tiles must be three whole numbers from 1 to 4096"),
    ("{type: multi-scope, tiles: [2, 2]}", "key 'tiles': tiles must be three whole numbers"),
    ("{type: multi-scope, tiles: [2, 2, 2], tile_size: 1.0}", "key 'tile_size': give tiles or tile_size, not both"),
    ("{type: multi-scope, tile_size: -1}", "key 'tile_size': expected a value > 0"),
    ("{type: multi-scope, tilesize: 1}", "key 'tilesize': unknown key"),
])
def test_bad_backend_parameters_are_scene_problems(backend, message):
    from fisxkit.errors import SceneError
    with pytest.raises(SceneError, match=message):
        scene(MIXED.replace("BACKEND", f"backend: {backend}"))


def test_a_tile_smaller_than_the_cutoff_is_refused():
    from fisxkit.errors import PluginError
    with pytest.raises(PluginError, match=r"backend.tile_size \(0.01 m\) is smaller than the interaction cutoff "
                                          r"\(0.2 m"):
        scene(MIXED.replace("BACKEND", "backend: {type: multi-scope, tile_size: 0.01}"))


def test_over_50_frames_the_books_and_diagnostics_agree():
    """Round-off grows with the flow's chaos (measured here: 1e-16 of the largest position after
    1 frame, 3e-13 after 10, 6e-10 after 20, 3e-7 after 50: about 2.3x a frame of 0.02 s), so
    over 50 frames the runs are compared by what they count and sum."""
    a, b = run(BACKENDS["single"], frames=50), run(BACKENDS["tiles-27"], frames=50)
    assert a.ctx.ledger == b.ctx.ledger and a.ctx.ledger["removed"] > 0
    assert a.state.n == b.state.n and np.array_equal(a.state.id, b.state.id)
    assert b.kinetic_energy() == pytest.approx(a.kinetic_energy(), rel=1e-5)
    scale = np.abs(a.state.mass[:, None] * a.state.velocity).sum()
    assert np.abs(a.momentum() - b.momentum()).max() <= 1e-5 * scale
    assert np.abs(a.state.position - b.state.position).max() <= 1e-4 * np.abs(a.state.position).max()


def test_cylinder_pairs_meet_in_a_tile_with_no_particles_of_its_own():
    """Two rods crossing in mid-air, the grid cut into single-cell tiles: the cell where their
    contact is counted belongs to a tile that owns no particle; the contact still happens."""
    sims = [scene(crossing_rods(4.0e-4, f"backend: {b}")) for b in
            ("{type: single-scope}", "{type: multi-scope, tile_size: 0.1}")]
    for sim in sims:
        for _ in range(1000):
            sim.step()
    a, b = (s.state.velocity for s in sims)
    assert a[:2, 2].mean() < 0 < a[2:, 2].mean()  # they bounced
    assert np.abs(a - b).max() <= 1e-9 * np.abs(a).max()
    assert sims[1].backend.describe()["tiles"] < len(sims[1].backend.tiling.tile_row) / 4  # most tiles empty
