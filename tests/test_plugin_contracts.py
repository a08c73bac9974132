"""Plugin contracts: `fisxkit validate` refuses kernel code a run would refuse, with the run's
own message and without compiling; a kernel numba cannot compile is reported under the
plugin's name with numba's reason."""
import os
import subprocess
import sys
import textwrap
from dataclasses import replace

import pytest

from conftest import PULL
from fisxkit.contracts import check
from fisxkit.errors import PluginError
from fisxkit.registry import Registry, registry
from fisxkit.scene.schema import validate
from fisxkit.spec import ControllerSpec, DynamicSpec, FieldSpec, Output, Param

DIST = "fisxkit-contract-test"
ENTRY = '''
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, Param

@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(name="pull", form="pair", phase=1, kernel="{kernel}",
                        params=(Param("strength", "float", 1.0, "N"), Param("range", "float", 0.3, "m")))]
'''
SCENE = """\
scene: {name: two}
time: {frames: 1, frame_time: 0.001}
integrator: {step: fixed, dt: 1.0e-4}
materials: {m: {radius: 0.05, mass: 1.0}}
nodes:
  - {name: two, kind: particles, material: m, points: [[0, 0, 0], [0.2, 0, 0]]}
dynamics:
  %s
"""
FIELDS = "fixed, force, id, inv_mass, mass, material, node, position, radius, velocity"
GEOMETRY = "d, ux, uy, uz, dx, dy, dz, vn, dvx, dvy, dvz"


def installed(root, kernel_source, kernel="contract_pull_kernel"):
    """The distribution fisxkit-contract-test (plugin 'pull') as a .dist-info folder and modules in ``root``."""
    info = root / f"{DIST.replace('-', '_')}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {DIST}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[fisxkit.plugins]\npull = contract_pull_entry\n")
    (root / "contract_pull_entry.py").write_text(ENTRY.format(kernel=kernel))
    (root / f"{kernel}.py").write_text(kernel_source)
    (root / "scene.yaml").write_text(SCENE % "pull: {strength: 2.0}")
    return root


def fisxkit(root, *args, **env):
    return subprocess.run([sys.executable, "-m", "fisxkit", *args], capture_output=True, text=True, cwd=root,
                          env=dict(os.environ, PYTHONPATH=str(root), **env), timeout=300)


def test_validate_refuses_an_argument_that_matches_nothing_as_run_does(tmp_path):
    root = installed(tmp_path, PULL.replace("uz, strength, range", "uz, strenght, range")
                     .replace("-strength", "-strenght"))
    expected = (f"error: plugin 'pull' of distribution '{DIST}': pair() in contract_pull_kernel takes 'strenght', "
                f"which matches no name fisxkit passes; it may take geometry: {GEOMETRY}; particle fields (as NAME_i "
                f"or NAME_j): {FIELDS}; constants of the plugin: strength, range; did you mean 'strength'?\n")
    checked = fisxkit(root, "validate", "scene.yaml")
    assert (checked.returncode, checked.stdout, checked.stderr) == (2, "", expected)
    ran = fisxkit(root, "run", "scene.yaml", "--out", str(tmp_path / "out"))
    assert (ran.returncode, ran.stderr) == (2, expected)


def test_validate_imports_the_kernel_and_compiles_nothing(tmp_path):
    root = installed(tmp_path, PULL)
    numba_cache, kernel_cache = tmp_path / "numba", tmp_path / "kernels"
    numba_cache.mkdir(mode=0o700)
    kernel_cache.mkdir(mode=0o700)
    checked = fisxkit(root, "validate", "scene.yaml", NUMBA_CACHE_DIR=str(numba_cache),
                      FISXKIT_CACHE_DIR=str(kernel_cache))
    assert checked.returncode == 0, checked.stderr
    assert checked.stdout == "scene.yaml: valid (1 node, dynamics: pull, controllers: none)\n"
    # numba makes its cache folders when a module with cached functions is imported, and files only on compiling
    assert [p for p in numba_cache.rglob("*") if p.is_file()] == [] and list(kernel_cache.iterdir()) == []
    # the same check reads the kernel module: one that fails to import is refused
    (root / "contract_pull_kernel.py").write_text("import no_such_module\n" + PULL)
    broken = fisxkit(root, "validate", "scene.yaml")
    assert broken.returncode == 2
    assert broken.stderr == (f"error: plugin 'pull' of distribution '{DIST}': cannot load contract_pull_kernel: "
                             f"ModuleNotFoundError: No module named 'no_such_module'\n")


def test_a_kernel_numba_cannot_type_is_reported_under_the_plugin_with_numbas_reason(tmp_path):
    root = installed(tmp_path, 'TABLE = {"a": 1.0}\n' + PULL.replace("f = -strength", 'f = -TABLE["a"] * strength'),
                     kernel="contract_dict_kernel")
    ran = fisxkit(root, "run", "scene.yaml", "--out", str(tmp_path / "out"))
    assert ran.returncode == 2
    assert "Traceback" not in ran.stderr
    lines = [line.strip() for line in ran.stderr.splitlines()]
    error = next(line for line in lines if line.startswith("error: "))
    assert error.startswith(f"error: plugin 'pull' of distribution '{DIST}': pair() in contract_dict_kernel does "
                            f"not compile in the fused kernel phase1 (line ")
    assert "Untyped global name 'TABLE': Cannot determine Numba type of <class 'dict'>" in lines
    assert "f = -TABLE[\"a\"] * strength * (1.0 - d / range)" in lines  # numba's pointer into the plugin
    assert not any(line.startswith("Failed in nopython mode pipeline") for line in lines)


# In one process: descriptors in an in-memory registry, kernel modules on a temporary path.

@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """``add(spec, name=source)``: kernel modules written to a temporary path, the spec
    registered (distribution 'contract-tests') beside the installed plugins; returns the registry."""
    monkeypatch.syspath_prepend(str(tmp_path))
    specs = list(registry().all())

    def add(spec, **modules):
        for name, source in modules.items():
            (tmp_path / f"{name}.py").write_text(textwrap.dedent(source))
        specs.append(replace(spec, dist="contract-tests"))
        return Registry(specs)
    return add


def refused(reg, dynamics, controllers=""):
    config = validate(SCENE % dynamics + controllers, "s.yaml", reg)
    with pytest.raises(PluginError) as info:
        check(config, reg)
    return str(info.value)


def test_a_missing_reach_is_named_with_the_closest_function(plugins):
    reg = plugins(DynamicSpec(name="no-reach", kernel="contract_no_reach",
                              params=(Param("strength", "float", 1.0), Param("range", "float", 0.3))),
                  contract_no_reach=PULL.replace("def reach(", "def raech("))
    assert refused(reg, "no-reach: {}") == ("plugin 'no-reach' of distribution 'contract-tests': kernel module "
                                            "contract_no_reach defines no reach() function; did you mean 'raech'?")


def test_a_reach_may_read_only_scalar_fields_and_constants(plugins):
    reg = plugins(DynamicSpec(name="fast-reach", kernel="contract_fast_reach", params=(Param("range", "float", 0.3),)),
                  contract_fast_reach="""
                      def reach(velocity_i, range):
                          return range

                      def pair(d, ux, uy, uz):
                          return ux, uy, uz
                  """)
    assert refused(reg, "fast-reach: {}") == (
        "plugin 'fast-reach' of distribution 'contract-tests': reach() in contract_fast_reach takes 'velocity_i', "
        "which matches no name fisxkit passes; it may take scalar particle fields (as NAME_i or NAME_j): fixed, id, "
        "inv_mass, mass, material, node, radius; constants of the plugin: range")


def test_a_body_reads_bare_fields_and_the_plugins_constants(plugins):
    reg = plugins(DynamicSpec(name="push", form="body", kernel="contract_push",
                              params=(Param("g", "vec3", (0.0, 0.0, -1.0)),)),
                  contract_push="""
                      def body(mass_i, g):
                          return mass_i * g[0], mass_i * g[1], mass_i * g[2]
                  """)
    assert refused(reg, "push: {}") == (
        "plugin 'push' of distribution 'contract-tests': body() in contract_push takes 'mass_i', which matches no "
        f"name fisxkit passes; it may take particle fields: {FIELDS}; constants of the plugin: g; "
        "did you mean 'mass'?")


def test_a_bond_may_read_its_tables_columns(plugins):
    spec = DynamicSpec(name="springs", form="bond", table="springs", kernel="contract_springs",
                       params=(Param("stiffness", "float", 10.0),), component=(Param("pairs", "list"),))
    reg = plugins(spec, contract_springs="""
        import numpy as np

        def build_table(positions, lattice, radius, params, edges=None):
            a, b = np.asarray(params["pairs"], dtype=np.int64).T
            return {"a": a, "b": b, "rest": np.linalg.norm(positions[a] - positions[b], axis=1)}

        def bond(d, ux, uy, uz, rst, stiffness):
            f = -stiffness * (d - rst)
            return f * ux, f * uy, f * uz
    """)
    text = SCENE.replace("[0.2, 0, 0]]}", "[0.2, 0, 0]], springs: {pairs: [[0, 1]]}}")
    config = validate(text % "springs: {}", "s.yaml", reg)
    with pytest.raises(PluginError) as info:
        check(config, reg)
    assert str(info.value) == (
        "plugin 'springs' of distribution 'contract-tests': bond() in contract_springs takes 'rst', which matches "
        f"no name fisxkit passes; it may take geometry: {GEOMETRY}; particle fields (as NAME_i or NAME_j): {FIELDS}; "
        "table columns: a, b, rest; constants of the plugin: stiffness; did you mean 'rest'?")


def test_constants_must_be_numbers(plugins):
    reg = plugins(DynamicSpec(name="moody", kernel="contract_moody", params=(Param("mood", "str", "calm"),)),
                  contract_moody="""
                      def reach():
                          return 0.3

                      def pair(d, ux, uy, uz):
                          return ux, uy, uz
                  """)
    assert refused(reg, "moody: {}") == (
        "plugin 'moody' of distribution 'contract-tests': constant 'mood' = 'calm' is not a number; its kernel "
        "module contract_moody must define constants(params) that turns parameters into numbers")


def test_an_advanced_field_needs_an_advance_function(plugins):
    reg = plugins(DynamicSpec(name="ager", form="body", kernel="contract_ager", advances=("age",),
                              fields=(FieldSpec("age", (), 0.0, "s"),)),
                  contract_ager="""
                      def body(mass):
                          return 0.0, 0.0, 0.0
                  """)
    assert refused(reg, "ager: {}") == ("plugin 'ager' of distribution 'contract-tests': kernel module contract_ager "
                                        "defines no advance() function, which it needs to advance age")


def test_the_dynamics_of_one_loop_declare_an_output_alike(plugins):
    reg = plugins(DynamicSpec(name="odd-push", form="body", kernel="contract_odd_push",
                              outputs=(Output("force", (3,), None),)),
                  contract_odd_push="""
                      def body(mass):
                          return 0.0, 0.0, mass
                  """)
    assert refused(reg, "{gravity: {}, odd-push: {}}") == (
        "plugin 'odd-push' of distribution 'contract-tests' declares output 'force' as Output(name='force', "
        "shape=(3,), reaction=None), but another dynamic of its loop declares it as Output(name='force', "
        "shape=(3,), reaction='opposite')")


CONTROLLERS = "controllers:\n  - {type: nudge}\n"


@pytest.mark.parametrize("source, message", [
    ("class Nudge:\n    def __init__(self, params):\n        pass\n\n    def __call__(self, ctx):\n        pass\n",
     "fisxkit builds a controller as contract_nudge:Nudge(params, ctx), which its signature (params) does not accept"),
    ("class Nudge:\n    def __init__(self, params, ctx):\n        pass\n",
     "contract_nudge:Nudge defines no __call__(self, ctx); fisxkit calls a controller as instance(ctx) at each "
     "point of its 'at'"),
    ("class Nudge:\n    def __init__(self, params, ctx):\n        pass\n\n    def __call__(self):\n        pass\n",
     "fisxkit calls a controller as instance(ctx), which contract_nudge:Nudge.__call__(self) does not accept"),
], ids=["built-with-one-argument", "not-callable", "called-without-ctx"])
def test_a_controller_is_built_with_params_and_ctx_and_called_with_ctx(plugins, source, message):
    sys.modules.pop("contract_nudge", None)  # each case writes its own module of that name
    reg = plugins(ControllerSpec(name="nudge", kernel="contract_nudge:Nudge"), contract_nudge=source)
    assert refused(reg, "{}", CONTROLLERS) == f"plugin 'nudge' of distribution 'contract-tests': {message}"
    from fisxkit.simulation import Simulation
    with pytest.raises(PluginError) as run:  # a run refuses it alike, before building it
        Simulation(validate(SCENE % "{}" + CONTROLLERS, "s.yaml", reg), reg)
    assert str(run.value) == f"plugin 'nudge' of distribution 'contract-tests': {message}"


def test_a_constants_function_that_raises_is_named_not_a_traceback(monkeypatch):
    import types

    from fisxkit import build as build_module

    config = validate("""\
scene: {name: c}
materials: {w: {radius: 0.05}}
nodes: [{name: p, kind: particles, material: w, points: [[0, 0, 0]]}]
dynamics: {gravity: {}}
""")
    broken = types.SimpleNamespace(constants=lambda params: 1 / 0)
    monkeypatch.setattr(build_module, "load", lambda kernel, spec=None: broken)
    with pytest.raises(PluginError) as e:
        build_module.bind_dynamics(config, registry())
    assert str(e.value) == ("plugin 'gravity' of distribution 'fisxkit': its constants(params) raised "
                            "ZeroDivisionError: division by zero")
