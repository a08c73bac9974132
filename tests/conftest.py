"""Shared helpers: scenes from YAML text, built through the public API."""
import textwrap

import pytest

from fisxkit.simulation import from_text


# one falling particle under gravity: one small body kernel, quick to compile in a fresh cache
FALLING = """\
scene: {name: falling}
time: {frames: 2, frame_time: 0.01}
integrator: {dt: 0.005}
materials: {w: {radius: 0.05}}
nodes: [{name: p, kind: particles, material: w, points: [[0, 0, 0]]}]
dynamics: {gravity: {}}
"""


def scene(text, file="<test scene>"):
    """A Simulation from an (indented) YAML scene text."""
    return from_text(textwrap.dedent(text), file)


@pytest.fixture
def make_scene():
    return scene
