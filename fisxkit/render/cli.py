"""The arguments of ``fisxkit render`` (defaults: the render section's, fisxkit/render/options.py)."""
from __future__ import annotations

import argparse

from .camera import PRESETS
from .colors import COLORMAPS
from .options import defaults


def _frames(text):
    """``A:B`` (frame numbers, both included; either may be left out) or ``A``."""
    first, sep, last = text.partition(":")
    try:
        a = int(first) if first else None
        b = (int(last) if last else None) if sep else a
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A:B, frame numbers (either may be left out), got {text!r}") from None
    return a, b


def at_least(low):
    """An argparse type: an integer >= ``low``."""
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            v = low - 1
        if v < low:
            raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}")
        return v
    return parse


def add_arguments(p):
    d = defaults()
    p.add_argument("outdir", help="a run's output folder (with frames/frame_NNNNN.vtp)")
    p.add_argument("--field", default=d["field"], help=f"colour by this field (default {d['field']}): speed, any "
                   "point array of the frames (temperature, radius, ...), material or node")
    p.add_argument("--range", type=float, nargs=2, metavar=("LOW", "HIGH"), help="colour range (default: over "
                   "every rendered frame)")
    p.add_argument("--colormap", choices=list(COLORMAPS), default=d["colormap"])
    p.add_argument("--every", type=at_least(1), default=d["every"], help="render frames whose number is a "
                   "multiple of this")
    p.add_argument("--frames", type=_frames, metavar="A:B", help="only frames numbered A to B (both included)")
    p.add_argument("--surface", action="store_true", help="draw the fluid as its extracted surface and write "
                   "surface/frame_NNNNN.vtp")
    p.add_argument("--shadows", action="store_true", help="show shadow particles on faces (blue)")
    p.add_argument("--binders", action="store_true", help="draw binders as thin lines")
    p.add_argument("--camera", choices=list(PRESETS), default=d["camera"]["preset"], help="camera preset, "
                   "framed on the bounds of every rendered frame")
    p.add_argument("--zoom", type=float, default=d["camera"]["zoom"], help="above 1: closer than the framing")
    p.add_argument("--orbit", type=float, default=d["camera"]["orbit"], metavar="DEG",
                   help="turn the camera this far about the vertical over the frames")
    p.add_argument("--size", type=at_least(16), nargs=2, metavar=("W", "H"), default=d["size"])
    p.add_argument("--background", type=float, nargs=3, metavar=("R", "G", "B"), default=d["background"])
    p.add_argument("--movie", help="also write this movie (.mp4 or .gif)")
    p.add_argument("--fps", type=at_least(1), default=d["fps"])


def options(args) -> dict:
    """The render options from parsed arguments."""
    out = defaults()
    for key in ("field", "range", "colormap", "every", "surface", "shadows", "binders", "size", "background", "fps"):
        out[key] = getattr(args, key)
    out["camera"].update(preset=args.camera, zoom=args.zoom, orbit=args.orbit)
    if out["range"] and not out["range"][0] < out["range"][1]:
        raise ValueError(f"--range {out['range'][0]:g} {out['range'][1]:g}: expected LOW < HIGH")
    return out
