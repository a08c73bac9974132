"""Shared helpers: scenes from YAML text, built through the public API."""
import textwrap

import pytest

from fisxkit.simulation import from_text


def scene(text, file="<test scene>"):
    """A Simulation from an (indented) YAML scene text."""
    return from_text(textwrap.dedent(text), file)


@pytest.fixture
def make_scene():
    return scene
