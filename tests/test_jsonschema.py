"""fisxkit schema: the JSON Schema accepts every scene the validator accepts, and refuses what
it can express at the offending key."""
import ast
import copy
import json
import re
import textwrap
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, find, given, settings, strategies as st
from jsonschema import Draft202012Validator

from conftest import BACKENDS, MIXED, crossing_rods
from fisxkit.cli import main
from fisxkit.errors import SceneError
from fisxkit.registry import registry
from fisxkit.scene.jsonschema import generate
from fisxkit.scene.schema import validate
from fisxkit.scene.yamlmarks import load_marked

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = generate()
CHECK = Draft202012Validator(SCHEMA)

# one of every section, generator (but mesh), controller, signal form and node component
EVERY_KEY = """
scene: {name: every, description: every kind of key, seed: 3, max_memory: 0.5, max_particles: 5000}
time: {frames: 4, frame_time: 0.01}
integrator: {method: velocity-verlet, step: cfl, dt: 1.0e-3, safety: 0.3, criteria: [speed, force], dt_min: 1.0e-8,
             max_move: 1.5}
backend: {type: multi-scope, tiles: [2, 2, 1], threads: 1, cache_bytes: 4096}
materials:
  w: {radius: 0.05, density: 1000, viscosity: 0.4, temperature: 300, heat_capacity: 2.0, conductance: 1.5,
     skin_friction: 0.01}
  s: {radius: 0.05, mass: 1.0}
nodes:
  - {name: bed, kind: bed, material: s, size: [1, 1, 0.1], packing: hex, jitter: 0.0, temperature: 280}
  - name: frame
    kind: group
    transform: {translate: [0, 0, 0.5], rotate: [0, 0, 10], scale: 1.0}
    children:
      - {name: jelly, kind: block, material: w, shape: sphere, size: [0.4, 0.4, 0.4], spacing: 0.1,
         velocity: [0, 0, -1], velocity_sigma: 0.01, fixed: false, viscosity: 0.2,
         binders: {connect: within, distance: 0.15, stiffness: 500, damping: 0.1, rest: 0.1}}
      - {name: rope, kind: chain, material: s, links: 3, binders: {connect: edges}}
      - {name: sheet, kind: blanket, material: s, size: [0.4, 0.4, 0], faces: true, cylinders: false,
         transform: {translate: [0, 0, 0.4]}, binders: ~}
  - {name: pts, kind: particles, material: w, points: [[2, 0, 0], [2.1, 0, 0], [2, 0.1, 0]],
     velocities: [[0, 0, 0], [0, 0, 0], [0, 0, 0]], radii: [0.05, 0.05, 0.05], masses: [1, 1, 1],
     faces: [[0, 1, 2]], cylinders: [[0, 1]]}
  - {name: t, kind: terrain, material: s, size: [1, 1, 0], height: 0.1, function: bowl,
     transform: {translate: [3, 0, 0]}}
  - {name: tray, kind: tray, material: s, size: [1, 1, 0.3], transform: {translate: [0, 3, 0]}}
  - {name: box, kind: box, material: s, size: [0.3, 0.3, 0.3], transform: {translate: [0, -3, 0]}}
  - {name: fun, kind: funnel, material: s, bottom_radius: 0.1, top_radius: 0.3, height: 0.3,
     transform: {translate: [-3, 0, 0]}}
  - {name: wing, kind: winged, material: s, length: 0.5, transform: {translate: [-3, 3, 0]}}
dynamics:
  repulsion: {stiffness: 2.0e4, restitution: 0.3, law: hertz}
  attraction: {range: 0.2, rest_density: 4.0}
  pair-damping: {damping: 0.2, range: 1.5}
  viscosity: ~
  thermal: {temperature: 290, hold_fixed: false}
  binders: {stiffness: 800}
  gravity: {g: [0, 0, -9.81]}
  face: {self_contact: true}
  cylinder: {}
  cylinder-cylinder: {}
  wall-friction: {skin_friction: 0.004}
controllers:
  - {type: walls, min: [-5, -5, -1], max: [5, 5, 5]}
  - {type: sink, min: [-5, -5, -5], max: [5, 5, 5], remove: outside, materials: [w]}
  - {type: emitter, material: w, name: jet, shape: circle, nozzle_radius: 0.1, rate: 20,
     speed: {keyframes: [[0, 1], [0.5, 2], [0.5, 1]]},
     temperature: {function: exponential, start: 350, end: 300, tau: 0.5},
     position: [0, 0, 2], direction: [0, 0, -1], spread: 5, start: 0.0, stop: 1.0, bursts: [[0, 0.5]],
     max_particles: 100}
  - {type: impulse, nodes: [/pts], direction: [1, 0, 0], force: {function: sine, amplitude: 1, period: 0.5},
     start: 0, stop: 0.1}
  - {type: hold-temperature, materials: [s], temperature: {function: sine, mean: 300, amplitude: 5, period: 1,
     phase: 90}}
  - {type: temperature-viscosity, curve: arrhenius, reference_viscosity: 0.4, reference_temperature: 300,
     activation: 100}
output: {dir: out/every, every: 2, vtp: true, checkpoint_every: 2}
render:
  every: 2
  field: temperature
  range: [280, 360]
  colormap: cool-warm
  camera: {preset: top, position: [0, 0, 5], focal_point: [0, 0, 0], view_up: [0, 1, 0], zoom: 1.2, orbit: 30}
  size: [320, 240]
  background: [0, 0, 0]
  movie: movie.GIF
  fps: 10
  shadows: true
  binders: true
  fixed_opacity: 0.5
"""

# a small scene to change one thing at a time (bounded memory: a changed size cannot build much)
BASE = """
scene: {name: base, seed: 1, max_memory: 0.05}
time: {frames: 2, frame_time: 0.01}
integrator: {method: semi-implicit-euler, step: fixed, dt: 1.0e-3}
backend: {type: single-scope, skin: 0.2}
materials:
  w: {radius: 0.05, density: 1000, temperature: 300}
  s: {radius: 0.05, mass: 1.0}
nodes:
  - {name: bed, kind: bed, material: s, size: [0.6, 0.6, 0.1]}
  - name: g
    kind: group
    transform: {translate: [0, 0, 0.3]}
    children:
      - {name: jelly, kind: block, material: w, size: [0.3, 0.3, 0.3], binders: {connect: lattice, stiffness: 100}}
  - {name: rod, kind: chain, material: s, links: 2, transform: {translate: [1, 0, 0]}}
dynamics:
  repulsion: {stiffness: 1.0e4}
  binders: {}
  thermal: {}
  gravity: {}
controllers:
  - {type: walls, min: [-2, -2, -1], max: [2, 2, 2]}
  - {type: hold-temperature, nodes: [/bed], temperature: 280}
  - {type: emitter, material: w, rate: 20, speed: 2, position: [0, 0, 1]}
output: {every: 1}
render: {field: temperature, camera: {preset: front}}
"""


# every section written with nothing under it reads as its defaults
EMPTY_SECTIONS = "".join(f"{name}:\n" for name in SCHEMA["properties"])


def accepted(text):
    try:
        validate(text)
        return True
    except SceneError:
        return False


def where(text):
    """(path of the offending key, schema keyword) of each refusal; an unknown key's path ends
    with the key, a missing one's with the key that is missing."""
    data = load_marked(textwrap.dedent(text), "<scene>").data
    out = set()
    for e in CHECK.iter_errors(data):
        path = tuple(e.absolute_path)
        if e.validator == "additionalProperties":
            out |= {(path + (k,), e.validator) for k in set(e.instance) - set(e.schema.get("properties", {}))}
        elif e.validator == "required":
            out |= {(path + (k,), e.validator) for k in e.validator_value if k not in e.instance}
        else:
            out.add((path, e.validator))
    return out


def scenes_in_tests():
    """The scene texts written as plain strings in the test suite and the YAML blocks of docs/."""
    for file in sorted((ROOT / "tests").glob("*.py")):
        for node in ast.walk(ast.parse(file.read_text())):
            if (isinstance(node, ast.Constant) and isinstance(node.value, str) and "\n" in node.value
                    and re.search(r"^\s*(nodes|dynamics|materials):", node.value, re.M)):
                yield textwrap.dedent(node.value)
    for file in sorted((ROOT / "docs").glob("*.md")):
        yield from re.findall(r"```yaml\n(.*?)```", file.read_text(), re.S)
    yield MIXED.replace("BACKEND", "")
    yield crossing_rods(1e-4)


def test_schema_is_a_valid_draft_2020_12_schema_with_id_and_title():
    Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert SCHEMA["$id"] == "urn:fisxkit:scene:0.1.0"
    assert SCHEMA["title"] == "fisxkit scene"
    assert "repulsion (dynamic, fisxkit)" in SCHEMA["description"]


def test_properties_carry_type_description_default_bounds_and_choices():
    time = SCHEMA["properties"]["time"]["properties"]
    assert time["frame_time"] == {"description": "simulated time per frame; every frame ends exactly on it [s]",
                                  "type": "number", "exclusiveMinimum": 0, "default": 0.01}
    assert time["frames"]["minimum"] == 1 and time["frames"]["type"] == "integer"
    repulsion = SCHEMA["properties"]["dynamics"]["properties"]["repulsion"]["properties"]
    assert repulsion["restitution"]["minimum"] == 0 and repulsion["restitution"]["maximum"] == 1
    assert repulsion["law"]["enum"] == ["linear", "hertz"] and repulsion["law"]["default"] == "linear"
    kinds = SCHEMA["$defs"]["node"]["properties"]["kind"]["enum"]
    assert kinds == registry().names("generator")
    assert SCHEMA["$defs"]["node"]["properties"]["velocity"]["default"] == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("path", sorted((ROOT / "scenes").glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_scene_passes(path):
    text = path.read_text()
    assert accepted(text)
    assert where(text) == set()


def test_every_scene_the_validator_accepts_in_the_test_suite_and_docs_passes():
    texts = list(scenes_in_tests()) + [EVERY_KEY, BASE, EMPTY_SECTIONS]
    good = [t for t in texts if accepted(t)]
    assert len(good) >= 30  # a sample, not an accident: the suite and docs hold this many valid scenes
    with_backends = good + [f"backend: {b}\n{t}" for t in good if not re.search(r"^backend:", t, re.M)
                            for b in BACKENDS.values()]
    refused = {t: where(t) for t in with_backends if accepted(t) and where(t)}
    assert refused == {}


def test_the_written_scenes_are_valid():
    assert accepted(EVERY_KEY) and accepted(BASE) and accepted(EMPTY_SECTIONS)


def test_every_key_scene_exercises_every_built_in_plugin_but_mesh():
    data = load_marked(EVERY_KEY, "<scene>").data
    kinds = set()
    stack = list(data["nodes"])
    while stack:
        node = stack.pop()
        kinds.add(node["kind"])
        stack += node.get("children", [])
    built_in = lambda kind: {s.name for s in registry().all() if s.kind == kind and s.dist == "fisxkit"}
    assert kinds == built_in("generator") - {"mesh"}
    assert set(data["dynamics"]) == built_in("dynamic")
    assert {c["type"] for c in data["controllers"]} == built_in("controller")


REFUSED = [
    ("unknown section", "outptu: {}", ("outptu",), "additionalProperties"),
    ("unknown key in a dynamic", "dynamics: {repulsion: {stifness: 1}}",
     ("dynamics", "repulsion", "stifness"), "additionalProperties"),
    ("text for a number", "time: {frame_time: '0.01'}", ("time", "frame_time"), "type"),
    ("below an inclusive bound", "time: {frames: 0}", ("time", "frames"), "minimum"),
    ("at an exclusive bound", "time: {frame_time: 0}", ("time", "frame_time"), "exclusiveMinimum"),
    ("above a bound", "dynamics: {repulsion: {restitution: 1.5}}",
     ("dynamics", "repulsion", "restitution"), "maximum"),
    ("unknown dynamic", "dynamics: {gravty: {}}", ("dynamics", "gravty"), "additionalProperties"),
    ("bad choice", "integrator: {method: euler}", ("integrator", "method"), "enum"),
    ("null for a value", "integrator: {dt: ~}", ("integrator", "dt"), "type"),
    ("missing required material key", "materials: {w: {density: 1}}", ("materials", "w", "radius"), "required"),
    ("unknown node kind", "materials: {w: {radius: 0.05}}\nnodes: [{name: a, kind: blok, material: w}]",
     ("nodes", 0, "kind"), "enum"),
    ("a block's key on a tray", "materials: {w: {radius: 0.05}}\n"
     "nodes: [{name: a, kind: tray, material: w, size: [1, 1, 1], packing: hex}]",
     ("nodes", 0, "packing"), "additionalProperties"),
    ("a chain's key on a child block", "materials: {w: {radius: 0.05}}\n"
     "nodes: [{name: g, kind: group, children: [{name: a, kind: block, material: w, size: [1, 1, 1], links: 2}]}]",
     ("nodes", 0, "children", 0, "links"), "additionalProperties"),
    ("a generator's required key", "materials: {w: {radius: 0.05}}\nnodes: [{name: a, kind: block, material: w}]",
     ("nodes", 0, "size"), "required"),
    ("a material for a node that makes particles", "nodes: [{name: a, kind: bed, size: [1, 1, 0.1]}]",
     ("nodes", 0, "material"), "required"),
    ("binders on a group", "dynamics: {binders: {}}\nnodes: [{name: g, kind: group, binders: {}}]",
     ("nodes", 0, "binders"), "additionalProperties"),
    ("binders without the dynamic", "materials: {w: {radius: 0.05}}\n"
     "nodes: [{name: g, kind: group, children: [{name: a, kind: block, material: w, size: [1, 1, 1], binders: {}}]}]",
     ("nodes", 0, "children", 0, "binders"), "not"),
    ("a component's unknown key", "materials: {w: {radius: 0.05}}\ndynamics: {binders: {}}\n"
     "nodes: [{name: a, kind: block, material: w, size: [1, 1, 1], binders: {conect: lattice}}]",
     ("nodes", 0, "binders", "conect"), "additionalProperties"),
    ("a field without its dynamic on a material", "materials: {w: {radius: 0.05, viscosity: 0.4}}",
     ("materials", "w", "viscosity"), "not"),
    ("a field without its dynamic on a node", "materials: {w: {radius: 0.05}}\n"
     "nodes: [{name: a, kind: block, material: w, size: [1, 1, 1], temperature: 300}]",
     ("nodes", 0, "temperature"), "not"),
    ("a field below its bound", "dynamics: {thermal: {}}\nmaterials: {w: {radius: 0.05, heat_capacity: 0}}",
     ("materials", "w", "heat_capacity"), "exclusiveMinimum"),
    ("a node name that is not plain", "materials: {w: {radius: 0.05}}\n"
     "nodes: [{name: ../up, kind: block, material: w, size: [1, 1, 1]}]", ("nodes", 0, "name"), "pattern"),
    ("a backend's key on another backend", "backend: {type: single-scope, tiles: [2, 2, 2]}",
     ("backend", "tiles"), "additionalProperties"),
    ("the default backend's bound", "backend: {skin: 3}", ("backend", "skin"), "maximum"),
    ("unknown backend", "backend: {type: gpu}", ("backend", "type"), "enum"),
    ("unknown controller", "controllers: [{type: wall, min: [0, 0, 0], max: [1, 1, 1]}]",
     ("controllers", 0, "type"), "enum"),
    ("a controller without type", "controllers: [{min: [0, 0, 0], max: [1, 1, 1]}]",
     ("controllers", 0, "type"), "required"),
    ("another controller's key", "controllers: [{type: walls, min: [0, 0, 0], max: [1, 1, 1], rate: 2}]",
     ("controllers", 0, "rate"), "additionalProperties"),
    ("a vec3 of two", "controllers: [{type: walls, min: [0, 0], max: [1, 1, 1]}]", ("controllers", 0, "min"),
     "minItems"),
    ("a controller without the dynamic of its field", "controllers: [{type: hold-temperature, temperature: 300}]",
     ("dynamics",), "required"),
    ("a signal below its bound", "materials: {w: {radius: 0.05}}\n"
     "controllers: [{type: emitter, material: w, rate: 10, speed: -1}]", ("controllers", 0, "speed"), "anyOf"),
    ("an unknown signal function", "dynamics: {thermal: {}}\n"
     "controllers: [{type: hold-temperature, temperature: {function: cosine}}]",
     ("controllers", 0, "temperature"), "anyOf"),
    ("keyframes with another key", "dynamics: {thermal: {}}\n"
     "controllers: [{type: hold-temperature, temperature: {keyframes: [[0, 300]], at: 2}}]",
     ("controllers", 0, "temperature"), "anyOf"),
    ("render without the frames", "render: {}\noutput: {vtp: false}", ("output", "vtp"), "const"),
    ("a camera position without focal point", "render: {camera: {position: [1, 1, 1]}}",
     ("render", "camera"), "dependentRequired"),
    ("a picture too small", "render: {size: [8, 540]}", ("render", "size", 0), "minimum"),
    ("a movie of another format", "render: {movie: movie.avi}", ("render", "movie"), "pattern"),
    ("a field no frame has", "render: {field: colour}", ("render", "field"), "enum"),
]


@pytest.mark.parametrize("text, path, keyword", [c[1:] for c in REFUSED], ids=[c[0] for c in REFUSED])
def test_refused_at_the_offending_key_as_the_validator_refuses(text, path, keyword):
    assert not accepted(text)
    assert (path, keyword) in where(text)


def test_a_key_of_a_kind_passes_on_that_kind():
    text = "materials: {w: {radius: 0.05}}\nnodes: [{name: a, kind: block, material: w, size: [1, 1, 1], packing: hex}]"
    assert accepted(text) and where(text) == set()


def test_signal_lower_bounds_reach_keyframes_and_exponentials_not_the_low_point_of_a_sine():
    head = "materials: {w: {radius: 0.05}}\ncontrollers: [{type: emitter, material: w, rate: 10, speed: %s}]"
    speed = ("controllers", 0, "speed")
    assert (speed, "anyOf") in where(head % "{keyframes: [[0, 1], [1, -1]]}")
    assert (speed, "anyOf") in where(head % "{function: exponential, start: 1, end: -1, tau: 1}")
    sine = head % "{function: sine, mean: 1, amplitude: 2, period: 1}"
    assert where(sine) == set() and not accepted(sine)  # the validator alone knows it reaches -1


def test_the_cli_writes_the_schema_to_stdout_and_to_a_file(tmp_path, capsys):
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out) == SCHEMA
    out = tmp_path / "fisxkit-scene.schema.json"
    assert main(["schema", "-o", str(out)]) == 0
    assert json.loads(out.read_text()) == SCHEMA
    assert main(["schema", "-o", str(tmp_path / "missing" / "s.json")]) == 2


# --- the schema never refuses a scene the validator accepts -----------------------------------

def _paths(value, path=()):
    yield path
    items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
    for key, child in items:
        yield from _paths(child, path + (key,))


_BASE = load_marked(BASE, "<base>").data
_PATHS = list(_paths(_BASE))
_WORDS = sorted({p.name for s in registry().all() for p in s.params} | set(SCHEMA["properties"])
                | {c for s in registry().all() for p in s.params for c in p.choices}
                | set(registry().names("generator"))
                | {"name", "kind", "type", "radius", "binders", "viscosity", "temperature", "frames", "dt"})
_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-2, 30) | st.floats(-2, 50, allow_nan=False)
    | st.sampled_from([0, 0.0, 1e-9, 2.0, 16, 1024]) | st.sampled_from(_WORDS) | st.text(max_size=3),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.sampled_from(_WORDS), inner, max_size=3),
    max_leaves=6)


def _alike(value):
    """Values of the kind ``value`` is, most of which a scene accepts there."""
    if isinstance(value, bool):
        return st.booleans()
    if isinstance(value, (int, float)):
        return st.sampled_from([0, 1, 2, 0.5, -0.5, 1e-3, 1.0, 10, 300.0])
    if isinstance(value, str):
        return st.sampled_from(_WORDS)
    if isinstance(value, list) and value and all(isinstance(v, (int, float)) for v in value):
        return st.lists(st.sampled_from([-1, 0, 0.2, 0.5, 1, 2, 16]), min_size=len(value), max_size=len(value))
    return _VALUES


@st.composite
def changed_scenes(draw):
    """The base scene with one value replaced, one key added or one entry removed."""
    data = copy.deepcopy(_BASE)
    path = draw(st.sampled_from(_PATHS))
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    how = draw(st.sampled_from(["set", "add", "remove"]))
    target = parent[path[-1]] if path else data
    if how == "add" and isinstance(target, dict):
        target[draw(st.sampled_from(_WORDS))] = draw(_VALUES)
    elif how == "remove" and path:
        del parent[path[-1]]
    elif path:
        parent[path[-1]] = draw(_alike(target) | _VALUES)
    return yaml.safe_dump(data, sort_keys=False)


def _schema_refuses(text):
    try:
        data = load_marked(text, "<changed>").data
    except SceneError:
        return None  # not a scene file at all: the validator refuses it before any key
    return next(CHECK.iter_errors(data), None) is not None


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(changed_scenes())
def test_what_the_schema_refuses_the_validator_refuses(text):
    if _schema_refuses(text):
        assert not accepted(text)


def test_the_changes_reach_scenes_the_schema_refuses():
    once = settings(database=None, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    assert find(changed_scenes(), lambda t: _schema_refuses(t) and not accepted(t), settings=once)
