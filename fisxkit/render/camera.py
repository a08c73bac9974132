"""Camera: named presets, automatic framing from bounds, explicit placement, orbit.

Scenes are z-up (gravity along -z). A preset is a viewing direction (from the focal point
towards the camera) and a view-up vector; the camera then backs off along it until the
bounding sphere of the framed bounds fits the narrower of the two fields of view.
"""
from __future__ import annotations

import math

import numpy as np

PRESETS = {
    "iso": ((1.0, -1.3, 0.9), (0.0, 0.0, 1.0)),   # from the front right, above
    "front": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),  # looking along +y
    "side": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),    # looking along -x
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),     # looking down, +y up in the picture
}
VIEW_ANGLE = 30.0  # degrees, vertical


def placement(options, bounds, aspect):
    """``(position, focal_point, view_up)`` for the camera section ``options`` (keys preset,
    position, focal_point, view_up, zoom) and ``bounds`` ((2, 3): low and high corners) at
    ``aspect`` = width / height. Explicit position and focal point win over the preset."""
    lo, hi = np.asarray(bounds, float)
    centre = (lo + hi) / 2
    if options.get("position") is not None:
        focal = np.asarray(options["focal_point"] if options.get("focal_point") is not None else centre, float)
        return np.asarray(options["position"], float), focal, np.asarray(options.get("view_up") or (0, 0, 1), float)
    direction, up = PRESETS[options.get("preset") or "iso"]
    direction = np.asarray(direction, float) / np.linalg.norm(direction)
    if options.get("view_up") is not None and options.get("preset") != "top":
        up = options["view_up"]
    focal = np.asarray(options["focal_point"], float) if options.get("focal_point") is not None else centre
    distance = _fit(lo, hi, focal, direction, np.asarray(up, float), aspect) / (options.get("zoom") or 1.0)
    return focal + direction * distance, focal, np.asarray(up, float)


def _fit(lo, hi, focal, direction, up, aspect, margin=1.08):
    """The distance from ``focal`` along ``direction`` at which every corner of the bounds lies
    inside both fields of view (with a small margin)."""
    right = np.cross(-direction, up)
    if np.linalg.norm(right) < 1e-9:
        right = np.cross(-direction, (1.0, 0.0, 0.0))
    right /= np.linalg.norm(right)
    true_up = np.cross(right, -direction)
    tan_v = math.tan(math.radians(VIEW_ANGLE / 2))
    tan_h = tan_v * aspect
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - focal
    toward = corners @ direction  # how far each corner lies towards the camera
    need = np.maximum(np.abs(corners @ right) * margin / tan_h, np.abs(corners @ true_up) * margin / tan_v) + toward
    return max(float(need.max()), 1e-6)


def orbit(position, focal, up, degrees):
    """``position`` turned by ``degrees`` about the axis through ``focal`` along ``up``."""
    k = np.asarray(up, float) / np.linalg.norm(up)
    v = np.asarray(position, float) - focal
    a = math.radians(degrees)
    v = v * math.cos(a) + np.cross(k, v) * math.sin(a) + k * np.dot(k, v) * (1 - math.cos(a))
    return focal + v


def apply(camera, position, focal, up):
    camera.SetViewAngle(VIEW_ANGLE)
    camera.SetFocalPoint(*focal)
    camera.SetPosition(*position)
    camera.SetViewUp(*up)
    camera.OrthogonalizeViewUp()
