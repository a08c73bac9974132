"""The ``render:`` scene section (and the defaults of ``fisxkit render``), as Param descriptors.

Imports nothing from VTK: validating a scene never loads the rendering modules.
"""
from __future__ import annotations

import math
from numbers import Integral, Real

from ..errors import excerpt
from ..spec import Param
from .camera import PRESETS
from .colors import COLORMAPS

RENDER = (
    Param("every", "int", 1, min=1, doc="render the written frames whose number is a multiple of this"),
    Param("field", "str", "speed", doc="colour particles by this field: speed (|velocity|), any particle field "
          "of the frames (temperature, radius, mass, ...; vectors by magnitude), material or node (categorical)"),
    Param("range", "list", None, doc="[low, high] of the colour map, fixed; default: over all rendered frames "
          "(fisxkit render), or from the first frame, widened when a later one exceeds it (during a run)"),
    Param("colormap", "choice", "viridis", choices=tuple(COLORMAPS), doc="colour map of the field"),
    Param("surface", "bool", False, doc="draw the free particles as their extracted fluid surface (and write "
          "surface/frame_NNNNN.vtp) instead of spheres"),
    Param("camera", "mapping", None, doc="preset (iso, front, side, top) or position, focal_point, view_up; "
          "zoom; orbit (degrees over the movie); default: iso, framed on the bounds"),
    Param("size", "list", [960, 540], "pixels", "[width, height] of the pictures"),
    Param("background", "vec3", (1.0, 1.0, 1.0), doc="background colour, RGB in 0..1"),
    Param("movie", "path", None, doc="write a movie of the rendered frames at the end: a file name ending in "
          ".mp4 or .gif, relative to the output folder; default: no movie"),
    Param("fps", "int", 25, "1/s", "frames per second of the movie", min=1),
    Param("shadows", "bool", False, doc="show shadow particles where free particles touch faces (blue)"),
    Param("binders", "bool", False, doc="draw binders as thin lines"),
    Param("fixed_opacity", "float", 1.0, doc="opacity of fixed particles (grey); below 1 they are translucent",
          min=0, max=1),
)
CAMERA = (
    Param("preset", "choice", "iso", choices=tuple(PRESETS), doc="viewing direction, framed automatically"),
    Param("position", "vec3", None, "m", "camera position (with focal_point; overrides the preset)"),
    Param("focal_point", "vec3", None, "m", "point looked at (default: the centre of the bounds)"),
    Param("view_up", "vec3", None, doc="up in the picture (default: +z; +y for top)"),
    Param("zoom", "float", 1.0, doc="above 1 closer than the automatic framing", min=0, open_min=True),
    Param("orbit", "float", 0.0, "deg", "turn the camera this far about view up over the movie"),
)


def defaults() -> dict:
    out = {p.name: p.default for p in RENDER}
    out["camera"] = {p.name: p.default for p in CAMERA}
    return out


def check(c, data, fields):
    """The ``render`` section of the scene mapping ``data`` checked with the Checker ``c``
    (problems added to it), defaults filled in; ``{}`` when the scene has none (``render:`` with
    nothing under it renders with the defaults). ``fields``: the names a frame will have."""
    if "render" not in data:
        return {}
    path = ("render",)
    body = c.mapping(data["render"], path, "render", "")
    if body is None:
        return {}
    out = c.params(body, RENDER, path, "render")
    cam = c.mapping(out.get("camera"), path + ("camera",), "render", "camera")
    out["camera"] = c.params(cam, CAMERA, path + ("camera",), "render/camera") if cam is not None else {}
    if out["camera"].get("position") is not None and out["camera"].get("focal_point") is None:
        c.add(path + ("camera", "position"), "render/camera", "position",
              "a camera position needs a focal_point too")
    if "size" in body and not _numbers(body["size"], integer=True, low=16):
        c.add(path + ("size",), "render", "size", f"expected [width, height], two integers >= 16, got {excerpt(body['size'])}")
    if body.get("range") is not None and not (_numbers(body["range"]) and body["range"][0] < body["range"][1]):
        c.add(path + ("range",), "render", "range", f"expected [low, high], two numbers with low < high, "
              f"got {excerpt(body['range'])}")
    if isinstance(out.get("field"), str) and out["field"] not in fields:
        from ..scene.params import did_you_mean
        c.add(path + ("field",), "render", "field", f"unknown field {excerpt(out['field'])}; the frames will have: "
              f"{', '.join(sorted(fields))}" + did_you_mean(out["field"], fields))
    if isinstance(out.get("movie"), str) and not out["movie"].lower().endswith((".mp4", ".gif")):
        c.add(path + ("movie",), "render", "movie", f"expected a file name ending in .mp4 or .gif, got {excerpt(out['movie'])}")
    return out


def _numbers(v, integer=False, low=None):
    kind = Integral if integer else Real
    return (isinstance(v, list) and len(v) == 2 and all(isinstance(x, kind) and not isinstance(x, bool)
            and math.isfinite(x) and (low is None or x >= low) for x in v))
