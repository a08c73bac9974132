"""Pictures of runs: off-screen VTK rendering of the .vtp frames, fluid surfaces, movies.

``fisxkit render OUTDIR`` renders a finished run (:func:`render_outdir`); a scene's ``render:``
section renders during the run (:class:`Live`, called by the runner). Both write
``render/frame_NNNNN.png`` (and with ``surface``, ``surface/frame_NNNNN.vtp`` and
``surface/series.pvd``) in the output folder, then the movie.

Nothing here imports VTK's rendering modules until a frame is drawn, and drawing starts only
after a subprocess probe (:mod:`.probe`) showed that off-screen OpenGL works.
"""
from __future__ import annotations

import copy
import time
from pathlib import Path

import numpy as np

from .frame import CATEGORICAL, read
from .options import defaults


def _bounds(frame):
    """Low and high corners of the frame's particles, radii included."""
    if not frame.n:
        return np.zeros((2, 3))
    r = frame.arrays["radius"][:, None]
    return np.array([(frame.points - r).min(axis=0), (frame.points + r).max(axis=0)])


def _range(values, categorical):
    lo, hi = (float(values.min()), float(values.max())) if len(values) else (0.0, 1.0)
    if not categorical and hi - lo <= 1e-12 * max(abs(hi), 1.0):  # a constant field: a unit-wide range
        lo, hi = lo - 0.5, hi + 0.5
    return lo, hi


class Job:
    """Renders frames one by one into ``out`` with fixed ``options``; the colour range and the
    framing bounds are given or taken from the first frame (and widened with ``grow``)."""

    def __init__(self, out, options, value_range=None, bounds=None, categories=(), span=(0, 1), grow=False):
        self.out = Path(out)
        self.options = options
        self.range = tuple(options["range"]) if options.get("range") else value_range
        self.bounds = bounds
        self.categories = set(categories)
        self.span = span  # first and last frame numbers: the orbit runs over them
        self.grow = grow
        self.renderer = None
        self.pngs = []
        self.surfaces = []
        self.t_surface = 0.0
        self.t_total = 0.0
        self.movie_path = None

    def frame(self, path):
        from .scene import FrameRenderer, write_png
        from . import surface as surf

        t0 = time.perf_counter()
        frame = read(path)
        field = self.options["field"]
        values = frame.values(field)  # unknown field: a ValueError naming the available ones
        categorical = field in CATEGORICAL
        if self.renderer is None:
            if self.range is None:
                self.range = _range(values, categorical)
            if self.bounds is None:
                self.bounds = _bounds(frame)
            self.categories |= set(np.unique(values).astype(int)) if categorical else set()
            self.renderer = FrameRenderer(self.options, self.range, self.bounds, sorted(self.categories))
        elif self.grow and self._widen(frame, values, categorical):
            self.renderer.update(self.range, self.bounds, sorted(self.categories))
        surface = None
        if self.options["surface"]:
            t1 = time.perf_counter()
            fluid = ~frame.fixed & ~frame.geometry_vertices()
            surface = surf.extract(frame.points[fluid], frame.arrays["radius"][fluid])
            name = f"surface/frame_{frame.number:05d}.vtp"
            (self.out / "surface").mkdir(parents=True, exist_ok=True)
            surf.write(self.out / name, surface, frame.time)
            self.surfaces = [(t, f) for t, f in self.surfaces if f != name] + [(frame.time, name)]
            from ..output.vtp import write_pvd
            write_pvd(self.out / "surface" / "series.pvd", [(t, Path(f).name) for t, f in self.surfaces])
            self.t_surface += time.perf_counter() - t1
        first, last = self.span
        angle = self.options["camera"].get("orbit", 0.0) * ((frame.number - first) / (last - first) if last > first else 0.0)
        image = self.renderer.draw(frame, surface, angle)
        (self.out / "render").mkdir(parents=True, exist_ok=True)
        png = self.out / "render" / f"frame_{frame.number:05d}.png"
        write_png(png, image)
        self.pngs = [p for p in self.pngs if p != png] + [png]
        self.t_total += time.perf_counter() - t0
        return png

    def _widen(self, frame, values, categorical):
        """During a run: widen the range and bounds to cover ``frame``; True if they changed."""
        changed = False
        if categorical:
            new = set(np.unique(values).astype(int)) - self.categories
            changed = bool(new)
            self.categories |= new
        elif not self.options.get("range") and len(values):
            lo, hi = min(self.range[0], float(values.min())), max(self.range[1], float(values.max()))
            changed = (lo, hi) != tuple(self.range)
            self.range = (lo, hi)
        if frame.n and self.bounds is not None:
            b = _bounds(frame)
            grown = np.array([np.minimum(self.bounds[0], b[0]), np.maximum(self.bounds[1], b[1])])
            changed |= not np.array_equal(grown, self.bounds)
            self.bounds = grown
        return changed

    def report(self) -> str:
        n = len(self.pngs)
        if not n:
            return "rendered no frames"
        w, h = self.options["size"]
        lo, hi = self.range
        text = (f"rendered {n} frame{'s' * (n != 1)} ({w}x{h}, {self.options['field']} {lo:.4g}..{hi:.4g}) "
                f"to {self.out / 'render'} in {self.t_total:.2f} s ({1e3 * self.t_total / n:.0f} ms a frame")
        if self.options["surface"]:
            text += f", of which surface extraction {1e3 * self.t_surface / n:.0f} ms; surfaces in {self.out / 'surface'}"
        return text + ")" + (f"; movie {self.movie_path}" if self.movie_path else "")


def select_frames(outdir, every=1, frames=None):
    """The frame files of ``outdir`` whose number is a multiple of ``every`` and within
    ``frames`` = (first, last) (either None: open)."""
    outdir = Path(outdir)
    if not outdir.is_dir():
        raise ValueError(f"no such output folder: {outdir}")
    files = sorted((outdir / "frames").glob("frame_*.vtp"))
    if not files:
        raise ValueError(f"{outdir} has no frames (frames/frame_NNNNN.vtp); run a scene into it first")
    from .frame import frame_number
    first, last = frames or (None, None)
    chosen = [f for f in files if frame_number(f) % every == 0 and (first is None or frame_number(f) >= first)
              and (last is None or frame_number(f) <= last)]
    if not chosen:
        numbers = f"{frame_number(files[0])}..{frame_number(files[-1])}"
        raise ValueError(f"no frame of {outdir} (numbers {numbers}) is selected by --every {every}"
                         + (f" --frames {first if first is not None else ''}:{last if last is not None else ''}"
                            if frames else ""))
    return chosen


def render_outdir(outdir, options=None, frames=None, movie=None):
    """Render the frames of a finished run in ``outdir``; the colour range and framing cover
    every selected frame. Returns the :class:`Job` (its ``report()`` says what was done)."""
    opts = defaults()
    for k, v in (options or {}).items():
        if k == "camera":
            opts["camera"].update(v)
        elif v is not None:
            opts[k] = v
    if movie:
        from .movie import check_path
        check_path(movie)
    files = select_frames(outdir, opts["every"], frames)
    from .probe import require
    require()
    field, categorical = opts["field"], opts["field"] in CATEGORICAL
    lo, hi, cats, bounds = np.inf, -np.inf, set(), None
    for f in files:  # a first pass: range and bounds over every frame (each read on its own)
        fr = read(f)
        v = fr.values(field)
        if len(v):
            lo, hi = min(lo, float(v.min())), max(hi, float(v.max()))
            cats |= set(np.unique(v).astype(int)) if categorical else set()
        if fr.n:
            b = _bounds(fr)
            bounds = b if bounds is None else np.array([np.minimum(bounds[0], b[0]), np.maximum(bounds[1], b[1])])
    value_range = _range(np.array([lo, hi]) if np.isfinite(lo) else np.zeros(0), categorical)
    from .frame import frame_number
    job = Job(outdir, opts, value_range, bounds, cats, (frame_number(files[0]), frame_number(files[-1])))
    for f in files:
        job.frame(f)
    if movie or opts.get("movie"):
        from . import movie as mv
        job.movie_path = mv.write(movie or Path(outdir) / opts["movie"], job.pngs, opts["fps"])
    return job


class Live:
    """The scene's ``render:`` section during a run: the runner hands it each written frame."""

    def __init__(self, out, options, last_frame, resume=False):
        from .probe import require
        require()  # before the run starts: no GL, no run
        self.options = copy.deepcopy(options)
        self.job = Job(out, self.options, span=(0, last_frame), grow=True)
        if not resume:  # a fresh run replaces an earlier run's pictures and surfaces
            for stale in [*Path(out).glob("render/frame_*.png"), *Path(out).glob("surface/frame_*.vtp")]:
                stale.unlink()

    def frame(self, number, path):
        if number % self.options["every"] == 0:
            self.job.frame(path)

    def finish(self):
        """The movie (of every picture in render/, a resumed run's earlier ones too), if the
        section asks for one; a line saying what was rendered."""
        pngs = sorted((self.job.out / "render").glob("frame_*.png"))
        if self.options.get("movie") and pngs:
            from . import movie
            self.job.movie_path = movie.write(self.job.out / self.options["movie"], pngs, self.options["fps"])
        return self.job.report()
