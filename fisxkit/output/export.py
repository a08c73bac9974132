"""``fisxkit export OUTDIR --format gsd``: a run's .vtp frames (read with VTK) as a GSD
trajectory, HOOMD-blue's format, which OVITO, freud and HOOMD read.

Each frame becomes one GSD frame: ``particles/`` position, velocity, mass, diameter (2 x
radius), typeid (the material index) with ``types`` the material names; ``bonds/`` the binders
(one type, ``binder``); ``configuration/step`` the frame's simulation step; and
``configuration/box`` centred on the origin (HOOMD's convention) with each edge twice the
farthest reach (|coordinate| + radius) of a particle along it in that frame, so positions are
written as they are (1 m edges for a frame without particles). GSD stores float32.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

EXTRA = "pip install 'fisxkit[export]'"


def frame_files(outdir) -> list:
    """The run's frames/frame_NNNNN.vtp in frame order; a clear error when there are none."""
    from ..render.frame import frame_number
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise ValueError(f"no such output folder: {outdir}")
    files = sorted((outdir / "frames").glob("frame_*.vtp"), key=frame_number)
    if not files:
        raise ValueError(f"{outdir} has no frames (frames/frame_NNNNN.vtp); run a scene into it first")
    return files


def gsd_frame(frame):
    """One fisxkit frame (fisxkit.render.frame.Frame) as a gsd.hoomd.Frame."""
    import gsd.hoomd
    for key in ("material_names", "step"):
        if key not in frame.field_data:
            raise ValueError(f"{frame.path}: no '{key}' field data (written by an older fisxkit); run the scene again")
    g = gsd.hoomd.Frame()
    g.configuration.step = int(frame.field_data["step"][0])
    g.configuration.dimensions = 3
    radius = frame.arrays["radius"]
    reach = (np.abs(frame.points) + radius[:, None]).max(axis=0) if frame.n else np.full(3, 0.5)
    g.configuration.box = [*(2 * reach), 0.0, 0.0, 0.0]
    p = g.particles
    p.N = frame.n
    p.types = list(frame.field_data["material_names"])
    p.typeid = frame.arrays["material"].astype(np.uint32)
    p.position = frame.points.astype(np.float32)
    p.velocity = frame.arrays["velocity"].astype(np.float32)
    p.mass = frame.arrays["mass"].astype(np.float32)
    p.diameter = (2 * radius).astype(np.float32)
    g.bonds.N = len(frame.binders)
    g.bonds.types = ["binder"]
    g.bonds.typeid = np.zeros(len(frame.binders), np.uint32)
    g.bonds.group = frame.binders.astype(np.uint32).reshape(-1, 2)
    return g


def export_gsd(outdir, target=None) -> str:
    """Write the run in ``outdir`` to ``target`` (default OUTDIR/trajectory.gsd); returns the
    line to print."""
    try:
        import gsd.hoomd
    except ImportError:
        raise ValueError(f"fisxkit export --format gsd needs the gsd package: {EXTRA}") from None
    from ..render.frame import read
    files = frame_files(outdir)
    target = Path(target) if target else Path(outdir) / "trajectory.gsd"
    if not target.parent.is_dir():
        raise ValueError(f"-o {target}: no such folder: {target.parent}")
    tmp = target.with_name(target.name + f".tmp{os.getpid()}")
    counts = []
    try:
        with gsd.hoomd.open(str(tmp), "w") as trajectory:
            for path in files:
                g = gsd_frame(read(path))
                trajectory.append(g)
                counts.append((g.particles.N, g.bonds.N))
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
    n, bonds = zip(*counts)
    return (f"wrote {target}: {len(files)} frame{'s' * (len(files) != 1)} of {_span(n)} particles and "
            f"{_span(bonds)} bonds; types {', '.join(g.particles.types)}")


def _span(values) -> str:
    lo, hi = min(values), max(values)
    return f"{lo}" if lo == hi else f"{lo} to {hi}"
