"""Compiling a first run's kernels in forked processes (fisxkit/aside.py): a child's compilation
reaches this process through numba's cache, and a pass whose kernels were handed aside leaves
no trace in the run."""
import importlib.util
import os
import subprocess
import sys

import numpy as np
import pytest
from numba import typeof, types

from fisxkit import aside, cache
from fisxkit.backends import chunk_sums
from fisxkit.simulation import from_text

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is used on Linux only")

SCENE = """
scene: {name: basin}
time: {frames: 1, frame_time: 0.01}
integrator: {step: fixed, dt: 1.0e-4}
materials:
  water: {radius: 0.05, mass: 1.0}
  wall: {radius: 0.02, mass: 1.0}
nodes:
  - {name: floor, kind: particles, material: wall, fixed: true, faces: [[0, 1, 2], [0, 2, 3]],
     points: [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]}
  - {name: drops, kind: particles, material: water, velocities: [[0, 0, -2], [0.5, 0, -3], [0, 0, -1]],
     points: [[0, 0, 0.08], [0.3, 0.2, 0.1], [0.05, 0.02, 0.2]]}
  - {name: rail, kind: particles, material: wall, fixed: true, points: [[-0.5, 0.6, 0.05], [0.5, 0.6, 0.05]],
     cylinders: [[0, 1]]}
dynamics:
  repulsion: {stiffness: 1.0e4}
  viscosity: {}
  face: {}
  cylinder: {}
  gravity: {}
"""


def probe(tmp_path, monkeypatch, name):
    """A fresh module of one cached numba function, ``twice``, in a file of its own."""
    source = tmp_path / f"{name}.py"
    source.write_text("from numba import njit\n\n@njit(cache=True)\ndef twice(a):\n    return 2.0 * a.sum()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    spec = importlib.util.spec_from_file_location(name, source)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, name, module)
    spec.loader.exec_module(module)
    return module


def test_a_kernel_compiled_aside_is_loaded_from_the_cache(tmp_path, monkeypatch):
    module = probe(tmp_path, monkeypatch, "aside_probe")
    a = np.arange(4.0)
    helper = aside.Aside()
    assert helper.take(module.twice, [a])
    assert helper.finish() == 1 and cache.compiled_since(module, 0) == 0  # compiled in the child only
    assert module.twice(a) == 12.0
    assert sum(module.twice.stats.cache_hits.values()) == 1  # loaded, not compiled here
    assert not helper.take(module.twice, [a])  # compiled already: nothing to hand aside


def test_compilations_called_aside_are_counted_and_loaded(tmp_path, monkeypatch):
    module = probe(tmp_path, monkeypatch, "aside_called")
    helper = aside.Aside()
    helper.call(lambda: module.twice.compile((types.float64[::1],)), module)
    assert helper.finish() == 1 and cache.compiled_since(module, 0) == 0
    assert module.twice(np.arange(4.0)) == 12.0 and sum(module.twice.stats.cache_hits.values()) == 1


def flat(a):
    return typeof(a.reshape((a.shape[0], -1)))  # as the drivers reshape their sums


def test_a_light_child_compiles_at_a_lower_priority(tmp_path):
    out = tmp_path / "nice"
    helper = aside.Aside()
    helper.call(lambda: out.write_text(str(os.nice(0))), sys.modules[__name__], aside.LIGHT)
    helper.finish()
    assert int(out.read_text()) == min(os.nice(0) + aside.LIGHT, 19)


def test_the_shared_sums_are_compiled_aside_for_the_types_the_drivers_pass():
    """``chunk_sums.compile_all`` (run aside before the first pass) must give the drivers' own
    signatures, or each driver's child compiles the sums again."""
    sim = from_text(SCENE, "basin.yaml")
    sim.step()
    b = sim.backend
    sums = {name: sig for name, (_, sig) in chunk_sums.SIGNATURES.items()}
    bufs = next(iter(b._chunk_bufs.values()))
    vbuf = next(v for k, v in b._vertices.items() if k.startswith("chunk_vbuf_"))
    so = next(iter(b._buffers.values()))
    assert sums["add_chunks"] == (flat(bufs), typeof(so.reshape(-1)))
    assert sums["add_vertex_chunks"] == (typeof(b._vertices["vrows"]), typeof(vbuf.reshape(vbuf.shape[:2] + (-1,))), flat(so))
    assert sums["set_sorted"] == sums["scatter_sorted"] == (typeof(sim.state.n), typeof(b.cells.order), flat(so),
                                                            flat(sim.state.arrays["force"]))


def test_the_fixed_kernels_compiled_first_are_the_ones_the_drivers_call(tmp_path):
    """In a fresh cache (another process), ``compile_fixed`` then the drivers compiled in that
    process: each shared function keeps the one signature compiled first, the one the drivers
    call (a driver calling another would have compiled a second)."""
    (tmp_path / "basin.yaml").write_text(SCENE)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), FISXKIT_CACHE_DIR=str(tmp_path / "kernels"))
    code = ("import fisxkit\nfrom fisxkit import aside\naside.Aside.possible = staticmethod(lambda comm: False)\n"
            "sim = fisxkit.load_scene('basin.yaml')\nsim.backend.compile_fixed()\nsim.prepare_kernels()\nk = sim.backend.kernels\n"
            "print({n: len(getattr(k, n).signatures) for n in ('_tri', '_feature', '_normal', '_seg', '_add_chunks', "
            "'_add_vertex_chunks', '_scatter_sorted', '_set_sorted')})")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == str({n: 1 for n in ("_tri", "_feature", "_normal", "_seg", "_add_chunks",
                                                      "_add_vertex_chunks", "_scatter_sorted", "_set_sorted")})


def test_the_heavy_child_is_the_driver_of_the_longest_pair_loop_in_either_backend():
    fluid = SCENE.replace("  gravity: {}", "  gravity: {}\n  attraction: {range: 0.2, stiffness: 1.0, rest_density: 4.0}")
    for backend in ("single-scope", "multi-scope"):  # their drivers: phase<P>, tiles_phase<P>
        b = from_text(fluid + f"backend: {{type: {backend}}}\n", "basin.yaml").backend
        assert set(b.plan.phases) == {0, 1}  # the density phase's loop is the shorter
        assert [name for name in ("phase0", "phase1", "tiles_phase0", "tiles_phase1", "gather_phase1") if b._heavy(name)] == [
            "phase1", "tiles_phase1"]


def test_a_pass_handed_aside_leaves_the_run_as_it_was(monkeypatch):
    """Every kernel handed aside (none run in the first pass, nothing forked): the second pass
    rebuilds the lists of faces and of segments the first left empty, and the run is the same
    to the bit, its rebuilds counted as without."""
    def run(handed):
        sim = from_text(SCENE, "basin.yaml")
        if handed:
            monkeypatch.setattr(aside.Aside, "possible", staticmethod(lambda comm: True))
            monkeypatch.setattr(aside.Aside, "take", lambda self, kernel, args, heavy=False:
                                heavies.setdefault(kernel.py_func.__name__, heavy) in (True, False))
            monkeypatch.setattr(aside.Aside, "call", lambda self, compile_some, module, nice=aside.LIGHT: None)
            monkeypatch.setattr(cache, "machine_code_known", lambda module: False)
        sim.prepare_kernels()
        monkeypatch.undo()
        for _ in range(300):
            sim.step()
        return sim.state.position.copy(), sim.backend.verlet.rebuilds
    heavies = {}
    (plain, rebuilt), (handed, rebuilt_handed) = run(False), run(True)
    assert [name for name, heavy in heavies.items() if heavy] == ["phase1"]  # the one phase driver holds a core
    assert {"gather_phase1", "bodies", "shadow_list_faces", "shadow_list_cylinders"} <= set(heavies)
    assert np.array_equal(plain, handed) and rebuilt == rebuilt_handed
    assert 0.0 < plain[4:7, 2].min() < 0.07  # the drops met the floor's faces and stayed above them


def test_a_first_run_where_no_child_can_be_forked_compiles_here(tmp_path):
    """fork failing (a process limit): a first run in a fresh cache compiles everything in this
    process instead, forks once only, and steps as a run that loaded its kernels."""
    (tmp_path / "basin.yaml").write_text(SCENE)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"), FISXKIT_CACHE_DIR=str(tmp_path / "kernels"))
    code = ("import errno, os\nimport numpy as np\nimport fisxkit\nfrom fisxkit import aside\n"
            "tries = []\n"
            "def fork():\n    tries.append(1)\n    raise OSError(errno.EAGAIN, 'Resource temporarily unavailable')\n"
            "os.fork = fork\naside.Aside.possible = staticmethod(lambda comm: True)\n"
            "sim = fisxkit.load_scene('basin.yaml')\ndone = sim.prepare_kernels()\n"
            "for _ in range(300):\n    sim.step()\n"
            "np.save('pos.npy', sim.state.position)\nprint(len(tries), done['compiled'] > 0)")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["1", "True"]  # one failed fork, then none tried; the kernels compiled here
    sim = from_text(SCENE, "basin.yaml")
    for _ in range(300):
        sim.step()
    np.testing.assert_allclose(np.load(tmp_path / "pos.npy"), sim.state.position, rtol=0, atol=1e-12)
