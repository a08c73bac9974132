"""The plugin path: entry points only, cheap descriptors, kernels compiled only when declared."""
import os
import subprocess
import sys
import textwrap

import pytest

ENTRY = '''
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, Param

@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(name="{name}", form="pair", kernel="{kernel}",
                        params=(Param("strength", "float", 1.0, "N", "how hard"),))]
'''
BROKEN_KERNEL = '''
raise RuntimeError("the uncompilable kernel was imported")

def pair(d, ux, uy, uz):
    return this is not valid numba code
'''
SCENE = """
scene: {name: plain}
time: {frames: 2, frame_time: 0.001}
integrator: {dt: 1.0e-4}
materials: {m: {radius: 0.5, mass: 1.0}}
nodes:
  - {name: two, kind: particles, material: m, points: [[0, 0, 0], [0.9, 0, 0]]}
dynamics:
  %s
"""


def fake_dist(root, dist, module, name, kernel="fakeplug_kernel"):
    """A distribution installed only as a .dist-info folder plus modules on PYTHONPATH."""
    info = root / f"{dist}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[fisxkit.plugins]\n{name} = {module}\n")
    (root / f"{module}.py").write_text(ENTRY.format(name=name, kernel=kernel))
    (root / f"{kernel}.py").write_text(BROKEN_KERNEL)


def run(root, *args, code=None):
    env = dict(os.environ, PYTHONPATH=str(root))
    cmd = [sys.executable, "-c", code] if code else [sys.executable, "-m", "fisxkit", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=root, timeout=300)


@pytest.fixture
def fake(tmp_path):
    fake_dist(tmp_path, "fakeplug", "fakeplug_entry", "uncompilable")
    return tmp_path


def test_listed_with_its_distribution(fake):
    r = run(fake, "plugins")
    assert r.returncode == 0, r.stderr
    assert "uncompilable  [dynamic, pair]  from fakeplug" in r.stdout
    assert "strength: float [N], default 1.0 - how hard" in r.stdout
    assert "repulsion  [dynamic, pair]  from fisxkit" in r.stdout


def test_undeclared_plugin_is_never_imported_or_compiled(fake):
    (fake / "plain.yaml").write_text(SCENE % "repulsion: {}")
    code = textwrap.dedent("""
        import sys, fisxkit
        sim = fisxkit.load_scene("plain.yaml")
        sim.run()
        from fisxkit.registry import registry
        assert registry().get("dynamic", "uncompilable") is not None  # it is installed
        print("imported" if "fakeplug_kernel" in sys.modules else "never imported")
    """)
    r = run(fake, code=code)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "never imported"


def test_declared_broken_plugin_fails_cleanly(fake):
    (fake / "broken.yaml").write_text(SCENE % "uncompilable: {strength: 2.0}")
    r = run(fake, "run", "broken.yaml", "--out", str(fake / "out"))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert ("error: plugin 'uncompilable' of distribution 'fakeplug': cannot load fakeplug_kernel: "
            "SyntaxError: invalid syntax (fakeplug_kernel.py, line 5)") in r.stderr


def test_two_plugins_with_one_name_name_both_distributions(tmp_path):
    fake_dist(tmp_path, "alpha_forces", "alpha_entry", "repulsion", kernel="alpha_kernel")
    r = run(tmp_path, "plugins")
    assert r.returncode == 2
    assert ("two plugins are named 'repulsion' (dynamic): one from distribution 'fisxkit', "
            "one from distribution 'alpha_forces'") in r.stderr or \
           ("two plugins are named 'repulsion' (dynamic): one from distribution 'alpha_forces', "
            "one from distribution 'fisxkit'") in r.stderr
