"""Bad scenes: every problem is refused before anything runs, through the real CLI and through
``fisxkit.scene.schema.validate``, naming the file, the exact line, the node path or section, the
key and what was expected, with no traceback (exit code 2)."""
import subprocess
import sys
from pathlib import Path

import pytest

from fisxkit.errors import SceneError
from fisxkit.registry import registry
from fisxkit.scene.schema import validate

REPO = Path(__file__).resolve().parents[1]

# A tiny valid scene. Every bad variant below replaces whole lines, so line numbers stay put.
BASE = """\
scene:
  name: tiny
time:
  frames: 2
  frame_time: 0.01
integrator:
  step: fixed
  dt: 1.0e-3
materials:
  rubber: {radius: 0.05, density: 1000}
nodes:
  - name: pair
    kind: particles
    material: rubber
    points: [[0, 0, 0], [0.1, 0, 0]]
    velocity: [0.0, 0.0, 0.0]
    binders: {connect: pairs, pairs: [[0, 1]], stiffness: 100.0}
dynamics:
  repulsion: {stiffness: 1.0e4}
  binders: {}
  gravity: {g: [0, 0, -9.81]}
"""


# the installed plugins, as the messages list them (other plugins may be installed beside the built-ins)
DYNAMICS = ", ".join(registry().names("dynamic"))
GENERATORS = ", ".join(registry().names("generator"))
assert {"binders", "gravity", "repulsion"} <= set(registry().names("dynamic"))
assert {"bed", "block", "group", "particles"} <= set(registry().names("generator"))


def variant(*changes):
    """BASE with ``(line number, new line)`` replacements (1-based)."""
    lines = BASE.splitlines()
    for number, text in changes:
        lines[number - 1] = text
    return "\n".join(lines) + "\n"


# name -> (scene text, expected problems as (line, column or None, where, key, message fragments))
CASES = {
    "malformed-yaml": (
        variant((15, "    points: [[0, 0, 0], [0.1, 0, 0]]]")),
        [(15, 37, "", "", ["malformed YAML: expected <block end>, but found ']'"])]),
    "malformed-yaml-unclosed-quote": (  # reported where the quote opens, not at the end of the file
        variant((13, '    kind: "particles')),
        [(13, 11, "", "", ["malformed YAML: found unexpected end of stream",
                           "while scanning a quoted scalar that starts at line 13, column 11"])]),
    "unknown-dynamic": (
        variant((19, "  repulsoin: {stiffness: 1.0e4}")),
        [(19, 3, "dynamics", "repulsoin",
          [f"unknown dynamic plugin 'repulsoin'; installed: {DYNAMICS}",
           "did you mean 'repulsion'?"])]),
    "wrong-type": (
        variant((19, '  repulsion: {stiffness: "stiff"}')),
        [(19, 15, "dynamics/repulsion", "stiffness", ["expected a number > 0", "got a text 'stiff'"])]),
    "negative-mass-and-radius": (
        variant((10, "  rubber: {radius: -0.05, mass: -2.0}")),
        [(10, 12, "materials/rubber", "radius", ["expected a value > 0 m, got -0.05"]),
         (10, 27, "materials/rubber", "mass", ["expected a value > 0 kg, got -2.0"])]),
    "binder-to-missing-particle": (
        variant((17, "    binders: {connect: pairs, pairs: [[0, 5]]}")),
        [(17, 31, "/pair (binders)", "pairs",
          ["pairs name particle 5, but the node has 2 particles (indices 0 to 1)"])]),
    "unknown-node-key": (
        variant((16, "    velocty: [0.0, 0.0, 0.0]")),
        [(16, 5, "/pair", "velocty", ["unknown key; expected one of:", "did you mean 'velocity'?"])]),
    "unknown-material": (
        variant((14, "    material: rubbr")),
        [(14, 5, "/pair", "material", ["unknown material 'rubbr'; declared: rubber", "did you mean 'rubber'?"])]),
    "unknown-node-kind": (
        variant((13, "    kind: partcles")),
        [(13, 5, "/pair", "kind", [f"unknown node kind 'partcles'; installed generators: {GENERATORS}",
                                   "did you mean 'particles'?"])]),
    "unsafe-yaml-tag": (
        variant((2, '  name: !!python/object/apply:os.system ["echo fisxkit-unsafe-tag-ran"]')),
        [(2, 9, "", "", ["unsupported YAML: the tag !!python/object/apply:os.system is not allowed"])]),
    "several-problems": (
        variant((4, "  frames: many"),
                (8, "  dt: -1.0e-3"),
                (17, "    binders: {connect: pairs, pairs: [[0, 5]]}"),
                (19, "  repulsoin: {stiffness: 1.0e4}")),
        [(4, 3, "time", "frames", ["expected an integer >= 1, got a text 'many'"]),
         (8, 3, "integrator", "dt", ["expected a value > 0 s, got -0.001"]),
         (19, 3, "dynamics", "repulsoin", ["did you mean 'repulsion'?"]),
         (17, 31, "/pair (binders)", "pairs", ["pairs name particle 5"])]),
}


def check_problem_text(text, file, expected):
    """Each expected problem appears as one ``file:line:col: where: key 'k': message`` line."""
    for line, col, where, key, fragments in expected:
        prefix = f"{file}:{line}:{col}: " + (f"{where}: " if where else "") + (f"key '{key}': " if key else "")
        hits = [row for row in text.splitlines() if prefix in row]
        assert hits, f"no problem line starts with {prefix!r} in:\n{text}"
        assert any(all(f in row for f in fragments) for row in hits), (fragments, hits)


def run_cli(*args, cwd=REPO):
    return subprocess.run([sys.executable, "-m", "fisxkit", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def test_base_scene_is_valid():
    config = validate(BASE, "tiny.yaml")
    assert [n.path for n in config.nodes] == ["/pair"]
    assert list(config.dynamics) == ["repulsion", "binders", "gravity"]


@pytest.mark.parametrize("name", list(CASES))
def test_validate_raises_scene_error(name):
    text, expected = CASES[name]
    with pytest.raises(SceneError) as info:
        validate(text, "bad.yaml")
    problems = info.value.problems
    assert len(problems) == len(expected), [str(p) for p in problems]
    for line, col, where, key, fragments in expected:
        matches = [p for p in problems if (p.line, p.col, p.where, p.key) == (line, col, where, key)]
        assert matches, (line, col, where, key, [str(p) for p in problems])
        assert all(f in matches[0].message for f in fragments), (fragments, str(matches[0]))
        assert matches[0].file == "bad.yaml"
    check_problem_text(str(info.value), "bad.yaml", expected)


@pytest.mark.parametrize("name", list(CASES))
def test_cli_validate_reports_every_problem(name, tmp_path):
    text, expected = CASES[name]
    scene = tmp_path / f"{name}.yaml"
    scene.write_text(text)
    result = run_cli("validate", str(scene), cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert "fisxkit-unsafe-tag-ran" not in result.stdout + result.stderr
    assert result.stdout == ""
    n = len(expected)
    assert result.stderr.startswith(f"error: {n} problem{'s' * (n != 1)} in the scene:\n")
    check_problem_text(result.stderr, str(scene), expected)
    assert len([row for row in result.stderr.splitlines() if row.startswith(f"  {scene}:")]) == n


@pytest.mark.parametrize("name", ["binder-to-missing-particle", "unknown-dynamic", "several-problems"])
def test_cli_run_refuses_a_bad_scene_before_running(name, tmp_path):
    text, expected = CASES[name]
    scene = tmp_path / "bad.yaml"
    scene.write_text(text)
    out = tmp_path / "out"
    result = run_cli("run", str(scene), "--out", str(out), "--frames", "1", cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    check_problem_text(result.stderr, str(scene), expected)
    assert not out.exists()  # nothing was built or written


def test_unsafe_tag_is_never_executed(tmp_path):
    marker = tmp_path / "ran"
    text = variant((2, f'  name: !!python/object/apply:os.system ["touch {marker}"]'))
    with pytest.raises(SceneError):
        validate(text, "bad.yaml")
    scene = tmp_path / "bad.yaml"
    scene.write_text(text)
    result = run_cli("validate", str(scene), cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert not marker.exists()


@pytest.mark.parametrize("line, tag", [
    ("  name: !!python/name:os.system", "!!python/name:os.system"),
    ("  name: !!python/object:os.system {}", "!!python/object:os.system"),
    ("  name: !!set {a, b}", "!!set"),
])
def test_other_tags_are_refused(line, tag):
    with pytest.raises(SceneError) as info:
        validate(variant((2, line)), "bad.yaml")
    assert str(info.value) == (f"bad.yaml:2:9: unsupported YAML: the tag {tag} is not allowed in a scene "
                               f"(plain mappings, lists and scalars only)")


@pytest.mark.parametrize("line, message", [
    ("  name: !!int abc", "'abc' is not a valid !!int value"),
    ("  name: !!bool maybe", "'maybe' is not a valid !!bool value"),
    ("  name: !!str [a]", "the tag !!str cannot mark a list"),
])
def test_explicit_tags_on_wrong_values_are_refused(line, message):
    with pytest.raises(SceneError) as info:
        validate(variant((2, line)), "bad.yaml")
    assert str(info.value) == f"bad.yaml:2:9: unsupported YAML: {message}"


def test_recursive_alias_is_refused_without_traceback():
    with pytest.raises(SceneError) as info:
        validate("scene:\n  description: &loop [*loop]\n", "bad.yaml")
    assert str(info.value).startswith("bad.yaml:2:16: unsupported YAML: an alias refers to the mapping or list")


def test_aliases_and_merge_keys_are_plain_data():
    text = BASE.replace("  rubber: {radius: 0.05, density: 1000}",
                        "  rubber: &soft {radius: 0.05, density: 1000}\n  gum: {<<: *soft, density: 900}")
    config = validate(text, "ok.yaml")
    assert config.materials["gum"]["radius"] == 0.05 and config.materials["gum"]["density"] == 900.0


def test_geometry_problems_point_at_their_key():
    # line 16 of the scene: velocities for 1 point on a 2-point node
    text = variant((16, "    velocities: [[0, 0, 0]]"))
    with pytest.raises(SceneError) as info:
        validate(text, "bad.yaml")
    assert str(info.value) == "bad.yaml:16:5: /pair: key 'velocities': velocities has 1 entries but points has 2"


@pytest.mark.parametrize("binders, key, fragment", [
    ("{connect: pairs, pairs: [[0, 1.5]]}", "pairs", "pairs must be a list of [a, b] pairs of integer"),
    ("{connect: pairs, pairs: [[0, 1, 1, 0]]}", "pairs", "pairs must be a list of [a, b] pairs of integer"),
    ("{connect: pairs, pairs: [[0, 1], [1, 0]]}", "pairs", "lists the binder between 0 and 1 more than once"),
    ("{connect: pairs, pairs: [[1, 1]]}", "pairs", "may not bind a particle to itself"),
    ("{connect: pairs, pairs: []}", "pairs", "pairs is empty"),
    ("{connect: lattice}", "connect", "connect: lattice needs a node on a cubic lattice"),
    ("{connect: within, distance: 0.01}", "distance", "no two particles are closer than 0.01 m"),
])
def test_bad_binder_tables(binders, key, fragment):
    with pytest.raises(SceneError) as info:
        validate(variant((17, f"    binders: {binders}")), "bad.yaml")
    (problem,) = info.value.problems
    assert (problem.line, problem.where, problem.key) == (17, "/pair (binders)", key)
    assert fragment in problem.message


def test_binders_dynamic_without_any_node_binders_is_refused():
    text = variant((17, "    fixed: false"))
    with pytest.raises(SceneError) as info:
        validate(text, "bad.yaml")
    assert str(info.value).startswith("bad.yaml:20:3: dynamics: key 'binders': no node declares 'binders'")


def test_missing_scene_file(tmp_path):
    result = run_cli("validate", str(tmp_path / "nope.yaml"), cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert f"{tmp_path / 'nope.yaml'}: no such file\n" in result.stderr


def test_thin_hex_bed_makes_one_layer():
    """A bed of depth 0 makes one layer (as with cubic packing), not an empty node or a numpy error."""
    import numpy as np

    from fisxkit.build import make_particles
    from fisxkit.registry import registry

    text = ("materials: {stone: {radius: 0.05}}\n"
            "nodes:\n  - {name: bed, kind: bed, material: stone, packing: hex, size: [0.4, 0.4, 0.0]}\n")
    config = validate(text, "bed.yaml")
    chunks, _, problems = make_particles(config, registry(), np.random.default_rng(0))
    assert problems == []
    (bed,) = chunks
    assert len(bed["position"]) > 1 and np.all(bed["position"][:, 2] == 0.0) and bed["fixed"].all()
    with pytest.raises(SceneError) as info:
        validate(text.replace("0.4, 0.4, 0.0", "0.4, 0.0, 0.0"), "bed.yaml")
    assert str(info.value) == ("bed.yaml:3:59: /bed: key 'size': size must be positive along x and y and not "
                               "negative along z, got [0.4, 0.0, 0.0]")
