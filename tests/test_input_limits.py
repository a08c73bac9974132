"""Hostile and careless scene files: every bound of validation (fisxkit/scene/yamlmarks.py,
fisxkit/scene/bounds.py) refuses with file, line and key, quickly, without a traceback and
without quoting a huge value."""
import textwrap
import time

import pytest

from fisxkit.errors import SceneError
from fisxkit.scene import bounds, yamlmarks
from fisxkit.scene.schema import load, validate

BASE = textwrap.dedent("""\
    scene: {name: base, seed: 1}
    time: {frames: 2, frame_time: 0.01}
    integrator: {step: fixed, dt: 1.0e-3}
    materials:
      w: {radius: 0.05, density: 1000}
    nodes:
      - {name: box, kind: block, material: w, size: [0.3, 0.3, 0.3]}
    dynamics:
      repulsion: {}
      gravity: {}
    """)


def problems(text, file="<t>"):
    """The scene's problems as text (and the seconds validation took)."""
    t0 = time.perf_counter()
    with pytest.raises(SceneError) as err:
        validate(text, file)
    return str(err.value), time.perf_counter() - t0


def test_base_is_valid():
    assert validate(BASE).scene["name"] == "base"


@pytest.mark.parametrize("old, new, line", [
    ("seed: 1", "seed: " + "9" * 400, 1),
    ("density: 1000", "density: " + "9" * 30, 5),  # fits a float, not 64 bits: refused, not an object array
    ("density: 1000", "density: -" + "9" * 19, 5),
    ("[0.3, 0.3, 0.3]", "[0.3, 0.3, " + "1" * 25 + "]", 7),
])
def test_integers_beyond_64_bits(old, new, line):
    text, _ = problems(BASE.replace(old, new))
    assert f"<t>:{line}:" in text and "does not fit 64 bits" in text
    assert "9" * 30 not in text and "1" * 25 not in text  # the value is not echoed


@pytest.mark.parametrize("value", [".inf", "-.inf", ".nan", "1e999", "-1.0e400"])
def test_non_finite_numbers_anywhere(value):
    text, _ = problems(BASE.replace("[0.3, 0.3, 0.3]", f"[0.3, {value}, 0.3]"))
    assert "<t>:7:" in text and "is not a finite number" in text


@pytest.mark.parametrize("nest", [
    lambda k: "[" * k + "]" * k,                                      # flow lists
    lambda k: "{a: " * k + "1" + "}" * k,                             # flow mappings
    lambda k: "".join("\n" + "  " * (i + 1) + "a:" for i in range(k)) + " 1",  # block mappings
])
def test_nesting_depth(nest):
    k = yamlmarks.LIMITS["depth"] + 10
    text, seconds = problems(BASE + "reference: " + nest(k) + "\n")
    assert f"nest more than {yamlmarks.LIMITS['depth']} levels" in text and seconds < 2


def test_nesting_within_the_limit_is_ordinary_data():
    with pytest.raises(SceneError, match="reference.*expected a mapping"):
        validate(BASE + "reference: " + "[" * 30 + "]" * 30 + "\n")


def test_exponential_alias_bomb_is_refused_fast():
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, 10):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    text, seconds = problems("\n".join(lines) + "\n")
    assert len("\n".join(lines)) < 1000
    assert "values once its aliases are expanded" in text and seconds < 2


def test_quadratic_alias_use_is_refused():
    big = "[" + ", ".join(["0.5"] * 2000) + "]"
    body = "base: &b " + big + "\n" + "".join(f"k{i}: *b\n" for i in range(1100))
    text, seconds = problems(BASE + "reference: {" + "}\n" + body)
    assert "values once its aliases are expanded" in text and seconds < 5


def test_a_huge_shared_value_is_never_quoted_whole():
    # 40 aliases of a 10,000-item list under an unknown key: under the budget, but quoting it
    # in the message would print 400,000 numbers
    big = "[" + ", ".join(["1"] * 10000) + "]"
    text, _ = problems(BASE.replace("gravity: {}", "gravity: {g: &g " + big + "}") +
                       "render: {range: [" + ", ".join(["*g"] * 40) + "]}\n")
    assert all(len(line) < 700 for line in text.splitlines())
    assert "key 'g'" in text


def test_a_long_value_is_refused():
    text, _ = problems(BASE.replace("name: base", "name: " + "x" * (yamlmarks.LIMITS["value_chars"] + 1)))
    assert "<t>:1:" in text and "characters; at most" in text


def test_not_utf8_names_line_column_and_offset(tmp_path):
    path = tmp_path / "latin.yaml"
    data = BASE.replace("name: base", "name: base, description: caf\xe9").encode("latin-1")
    path.write_bytes(data)
    with pytest.raises(SceneError) as err:
        load(path)
    offset = data.index(b"\xe9")
    assert f"{path}:1:{offset + 1}: not UTF-8 text: byte 0xe9 at byte offset {offset}" in str(err.value)


def test_control_character_is_located():
    text, _ = problems(BASE.replace("seed: 1", "seed: 1\x07"))
    assert "<t>:1:" in text and "U+0007" in text


@pytest.mark.parametrize("name", ["..", ".", "../escaped", "/tmp/abs", "a/b", ".hidden", "-flag", "x" * 101,
                                  "name with space", "tab\tname", "nul\x00"])
def test_scene_and_node_names_name_a_folder_under_the_root(name):
    quoted = '"' + name.replace("\t", "\\t").replace("\x00", "\\0") + '"'
    text, _ = problems(BASE.replace("name: base", f"name: {quoted}"))
    assert "scene: key 'name'" in text and "is not a plain name" in text
    text, _ = problems(BASE.replace("name: box", f"name: {quoted}"))
    assert "key 'name'" in text and "plain name" in text


def test_default_name_from_an_odd_file_stem():
    assert bounds.default_name("my scene (2)") == "my_scene__2_"
    assert bounds.default_name("..") == "scene" and bounds.default_name("-x") == "x"
    config = validate(BASE.replace("scene: {name: base, seed: 1}", "scene: {seed: 1}"), "/tmp/.. odd.yaml")
    assert config.scene["name"] == "_odd"


@pytest.mark.parametrize("dt", ["5.0e-324", "1.0e-300", "1.0e-10"])
def test_fixed_steps_per_frame_are_bounded(dt):
    text, _ = problems(BASE.replace("dt: 1.0e-3", f"dt: {dt}"))
    assert "integrator: key 'dt'" in text and f"at most {bounds.MAX_STEPS_PER_FRAME:,} are allowed" in text


@pytest.mark.parametrize("material, key", [
    ("{radius: 1.0e300, density: 1000}", "radius"),   # mass overflows to inf
    ("{radius: 1.0e-200, density: 1000}", "radius"),  # mass underflows to 0
    ("{radius: 1.0e-120, density: 1.0e-300}", "radius"),
    ("{radius: 0.05, mass: 1.0e-320}", "mass"),       # a subnormal mass: 1 / mass is inf
])
def test_derived_mass_must_be_finite_with_a_finite_inverse(material, key):
    text, _ = problems(BASE.replace("{radius: 0.05, density: 1000}", material))
    assert f"materials/w: key '{key}'" in text


def test_derived_values_per_node_are_checked():
    scene = BASE.replace("- {name: box, kind: block, material: w, size: [0.3, 0.3, 0.3]}",
                         "- {name: p, kind: particles, material: w, points: [[0, 0, 0], [1, 0, 0]], "
                         "radii: [0.05, 1.0e300]}")
    text, _ = problems(scene)
    assert "/p:" in text and "non-finite or non-positive" in text


@pytest.mark.parametrize("node", [
    "{name: box, kind: block, material: w, size: [100, 100, 100]}",            # 1e9 particles
    "{name: box, kind: block, material: w, size: [1.0e8, 1.0e8, 1.0e8]}",      # 1e27: beyond int64
    "{name: box, kind: block, material: w, size: [1.0e300, 1.0e300, 1.0e300]}",
    "{name: box, kind: block, material: w, size: [1, 1, 1], spacing: 1.0e-300}",
    "{name: box, kind: block, material: w, size: [40, 40, 40], packing: hex}",
    "{name: box, kind: bed, material: w, size: [1000, 1000, 1]}",
    "{name: box, kind: terrain, material: w, size: [1000, 1000, 0], spacing: 0.01}",
    "{name: box, kind: tray, material: w, size: [1.0e5, 1.0e5, 1.0e5], spacing: 0.01}",
    "{name: box, kind: blanket, material: w, size: [1.0e6, 1.0e6, 0]}",
    "{name: box, kind: funnel, material: w, bottom_radius: 1.0e5, top_radius: 1.0e6, height: 1.0e5}",
    "{name: box, kind: winged, material: w, length: 1.0e7}",
    "{name: box, kind: chain, material: w, links: 9000000000000000000}",
])
def test_nodes_too_large_for_memory_are_refused_before_allocating(node):
    text, seconds = problems(BASE.replace("{name: box, kind: block, material: w, size: [0.3, 0.3, 0.3]}", node))
    assert "<t>:7:" in text and "/box" in text and "available on this machine" in text
    assert seconds < 5


def test_an_emitter_too_large_for_memory_is_refused():
    scene = BASE + textwrap.dedent("""\
        controllers:
          - {type: emitter, material: w, shape: rectangle, nx: 1000, ny: 1000, rate: 1.0e12, speed: 1.0e6}
        """).replace("frames: 2", "frames: 2")
    text, _ = problems(scene.replace("frames: 2, frame_time: 0.01", "frames: 100000, frame_time: 0.01"))
    assert "controllers[0] (emitter)" in text and "scene.max_particles" in text


def test_one_shot_is_bounded():
    text, seconds = problems(BASE + "controllers:\n  - {type: emitter, material: w, nx: 1000000000, ny: 10}\n")
    assert "key 'nx'" in text and "one shot would hold about 1e+10 particles" in text and seconds < 2


def test_max_particles_bounds_what_emitters_add():
    scene = BASE.replace("frames: 2, frame_time: 0.01", "frames: 100000, frame_time: 0.01") + \
        "controllers:\n  - {type: emitter, material: w, nx: 100, ny: 100, rate: 1.0e9, speed: 1.0e6}\n"
    with pytest.raises(SceneError, match="controllers"):
        validate(scene)
    validate(scene.replace("scene: {name: base, seed: 1}", "scene: {name: base, seed: 1, max_particles: 20000}"))


def test_scene_max_memory():
    with pytest.raises(SceneError, match=r"more than the 1 MiB of scene.max_memory"):
        validate(BASE.replace("size: [0.3, 0.3, 0.3]", "size: [1, 1, 1]")
                 .replace("seed: 1}", "seed: 1, max_memory: 0.0009765625}"))
    validate(BASE.replace("seed: 1}", "seed: 1, max_memory: 1}"))


def test_the_estimate_bounds_what_generators_make():
    """The memory check's counts are upper bounds of what each generator really makes."""
    from fisxkit.build import make_particles
    from fisxkit.registry import load as load_plugin, registry
    import numpy as np
    nodes = ["{name: n, kind: block, material: w, size: [0.33, 0.5, 0.21], shape: sphere}",
             "{name: n, kind: block, material: w, size: [1.33, 1.5, 1.21], packing: hex}",
             "{name: n, kind: bed, material: w, size: [0.7, 0.4, 0.0]}",
             "{name: n, kind: bed, material: w, size: [0.7, 0.4, 0.3], packing: hex}",
             "{name: n, kind: box, material: w, size: [0.7, 0.4, 0.3]}",
             "{name: n, kind: tray, material: w, size: [0.7, 0.4, 0.3]}",
             "{name: n, kind: terrain, material: w, size: [0.7, 0.4, 0]}",
             "{name: n, kind: blanket, material: w, size: [0.7, 0.4, 0]}",
             "{name: n, kind: funnel, material: w, bottom_radius: 0.1, top_radius: 0.4, height: 0.3}",
             "{name: n, kind: chain, material: w, links: 7}",
             "{name: n, kind: winged, material: w, length: 1.3}"]
    reg = registry()
    for node in nodes:
        config = validate(BASE.replace("{name: box, kind: block, material: w, size: [0.3, 0.3, 0.3]}", node))
        n = config.nodes[0]
        gen = reg.get("generator", n.kind)
        bound = load_plugin(gen.count)(n.params, config.materials["w"])
        chunks, _, _ = make_particles(config, reg, np.random.default_rng(0))
        made = len(chunks[0]["position"])
        assert made <= bound <= 4 * made + 50, (node, made, bound)


def test_a_node_without_a_count_bound_is_counted_once_built(tmp_path):
    import trimesh
    trimesh.creation.box().export(tmp_path / "box.obj")
    scene = BASE.replace("{name: box, kind: block, material: w, size: [0.3, 0.3, 0.3]}",
                         f"{{name: m, kind: mesh, material: w, file: {tmp_path / 'box.obj'}}}")
    validate(scene)
    text, _ = problems(scene.replace("seed: 1}", "seed: 1, max_memory: 1.0e-6}"))
    assert "<t>:7:" in text and "/m:" in text and "(8 particles at about" in text


def test_a_frame_of_too_many_steps_stops_the_run(monkeypatch):
    from fisxkit import simulation
    from fisxkit.errors import SimulationFailure
    monkeypatch.setattr(simulation, "MAX_STEPS_PER_FRAME", 5)
    sim = simulation.from_text(BASE)  # 10 steps of 1 ms a frame
    with pytest.raises(SimulationFailure, match="5 steps did not finish the frame .* raise integrator.dt_min"):
        sim.advance_frame()


def test_progress_moves_within_a_long_frame():
    import io
    from fisxkit.progress import Progress
    from fisxkit.simulation import from_text
    sim = from_text(BASE)
    stream = io.StringIO()
    progress = Progress(2, stream=stream)
    progress.every = 0.0
    sim.advance_frame(progress.step)
    lines = stream.getvalue().splitlines()
    assert len(lines) == 9 and lines[-1].startswith("frame 1 in progress: 9 steps, t=0.009s")
