"""Shared helpers: scenes from YAML text, built through the public API, on every backend.

A test module that declares ``pytestmark = pytest.mark.usefixtures("backend")`` runs each of
its tests once per backend: ``scene()`` then gives every scene without a ``backend:`` section
that backend (``multi-scope`` cut into 2 x 2 x 2 tiles, so even small scenes have halos)."""
import re
import textwrap

import pytest

from fisxkit.simulation import from_text

BACKENDS = {"single-scope": "{type: single-scope}", "multi-scope": "{type: multi-scope, tiles: [2, 2, 2]}"}
_current = {"backend": None}

# one falling particle under gravity: one small body kernel, quick to compile in a fresh cache
FALLING = """\
scene: {name: falling}
time: {frames: 2, frame_time: 0.01}
integrator: {dt: 0.005}
materials: {w: {radius: 0.05}}
nodes: [{name: p, kind: particles, material: w, points: [[0, 0, 0]]}]
dynamics: {gravity: {}}
"""


@pytest.fixture(params=list(BACKENDS))
def backend(request):
    """The backend the module's scenes run on (one test per backend)."""
    _current["backend"] = BACKENDS[request.param]
    yield request.param
    _current["backend"] = None


def scene(text, file="<test scene>"):
    """A Simulation from an (indented) YAML scene text, on the current backend fixture's
    backend unless the text names one."""
    text = textwrap.dedent(text)
    if _current["backend"] and not re.search(r"^backend:", text, flags=re.M):
        text = f"backend: {_current['backend']}\n{text}"
    return from_text(text, file)


@pytest.fixture
def make_scene():
    return scene
