"""A run with output: frames, series, diagnostics, checkpoints, run record, progress.

Layout of the output folder::

    frames/frame_00000.vtp ...   particles (and binders as lines) at each written frame
    series.pvd                   ParaView time series of the frames
    diagnostics.csv              one row per frame
    checkpoint.npz               full state at the last checkpointed frame (atomic)
    run.json                     scene hash, versions, plugins, totals, status
    failure.npz, failure.vtp     only after a failure: the last good state
    render/frame_NNNNN.png       with a render section: pictures (fisxkit/render), and its movie
    surface/frame_NNNNN.vtp      with render surface: the extracted fluid surfaces, surface/series.pvd

Under MPI every rank runs the scene; at each frame the whole state is gathered on the first
rank, which alone writes the folder (it alone holds the lock). An error there stops every
rank with the same message.
"""
from __future__ import annotations

import csv
import io
import json
import math
import platform
import sys
import time
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

import numpy as np

from .errors import FisxError, SimulationFailure
from .output.checkpoint import restore, write_checkpoint
from .output.folder import claim
from .output.times import frame_time
from .output.vtp import atomic_write_text, write_pvd, write_vtp
from .timing import table as timing_table


def default_out(config) -> Path:
    return Path(config.output["dir"] or Path("out") / config.scene["name"])


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _version(dist):
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


class Runner:
    def __init__(self, sim, out=None, progress=None, verbose=False):
        self.sim = sim
        self.out = Path(out) if out else default_out(sim.config)
        self.progress = progress
        self.verbose = verbose  # say what the setup is doing (compiling kernels), on stderr
        self.started = _now()
        self.frames_written = []
        self.rows = []
        self.start_frame = 0
        self.start_step = 0
        self.render = None  # the scene's render section at work (fisxkit/render), if it has one
        self.claim = None  # the output folder's lock, from prepare() to the end of run()
        self.comm = sim.comm
        self.lead = self.comm.rank == 0  # the process that writes the folder
        self.whole = None  # the whole state at the last frame (on the lead process)

    # -- diagnostics ---------------------------------------------------------------
    def columns(self):
        pe = [f"pe_{d.spec.name}" for d in self.sim.model.dynamics if hasattr(d.module, "potential_energy")]
        return (["frame", "time", "wall_s", "steps", "dt_min", "dt_max", "particles", "kinetic_energy"] + pe +
                ["momentum_x", "momentum_y", "momentum_z", "max_speed"])

    def row(self, wall):
        """This frame's diagnostics, formatted (floats round-trip exactly; the time is the frame's
        decimal time, fisxkit/output/times.py)."""
        sim, s = self.sim, self.whole
        speed = np.linalg.norm(s.velocity, axis=1)
        lo, hi = sim.dt_range
        t = repr(frame_time(s.frame, sim.config.time["frame_time"]))
        values = ([s.frame, t, wall, sim.steps_in_frame, lo if math.isfinite(lo) else 0.0, hi, s.n,
                   sim.kinetic_energy(s)] + list(sim.potential_energies(s).values()) + list(sim.momentum(s)) +
                  [float(speed.max()) if s.n else 0.0])
        return [f"{float(v):.17g}" if isinstance(v, (float, np.floating)) else str(v) for v in values]

    def _write_diagnostics(self):
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns())
        w.writerows(self.rows)
        atomic_write_text(self.out / "diagnostics.csv", buf.getvalue())

    # -- frames ----------------------------------------------------------------------
    def _vtp_contents(self) -> dict:
        """Binders, cylinders and faces as index arrays, the material and node names, and the
        compression setting: the .vtp writer's keyword arguments."""
        tables = self.whole.local_tables()
        model = self.sim.model
        out = {"names": {"material_names": model.material_names, "node_paths": model.node_paths},
               "compress": self.sim.config.output["compress"]}
        for name, key, cols in (("binders", "binders", "ab"), ("cylinders", "cylinders", "ab"), ("faces", "faces", "abc")):
            if name in tables:
                out[key] = np.stack([tables[name][c] for c in cols], axis=1)
        return out

    def write_frame(self):
        s = self.whole
        cfg = self.sim.config.output
        if cfg["vtp"] and s.frame % cfg["every"] == 0:
            name = f"frames/frame_{s.frame:05d}.vtp"
            t = frame_time(s.frame, self.sim.config.time["frame_time"])
            write_vtp(self.out / name, s, time=t, **self._vtp_contents())
            self.frames_written = [(t0, f) for t0, f in self.frames_written if f != name] + [(t, name)]
            write_pvd(self.out / "series.pvd", self.frames_written)
            if self.render:
                self.render.frame(s.frame, self.out / name)

    # -- run -------------------------------------------------------------------------
    def prepare(self, resume=False, overwrite=False):
        """Claim the output folder (fisxkit/output/folder.py: a lock, and a fresh run replaces
        only a run of the same scene unless ``overwrite``), then restore its checkpoint
        (``resume``) or write frame 0."""
        try:
            self._agree(self._claim, resume, overwrite)
            self._prepare(resume)
            self._kernels()
        except BaseException:
            self.release()
            raise

    def _kernels(self):
        """Compile (or load) the kernels before the first step, saying so: a first run of a
        composition spends most of its start there."""
        say = (lambda text: print(text, file=sys.stderr, flush=True)) if self.verbose and self.lead else None
        done = self.sim.prepare_kernels(say)
        if say:
            say(f"kernels ready in {done['seconds']:.1f} s ({done['compiled']} compiled)")

    def _agree(self, fn, *args):
        """Run ``fn`` on the lead process; an error there is raised on every process."""
        error = None
        if self.lead:
            try:
                fn(*args)
            except (FisxError, OSError, ValueError) as exc:
                error = exc
        if self.comm.size > 1:
            shared = self.comm.bcast(None if error is None else (str(error), getattr(error, "exit_code", 2)))
            if shared is not None and error is None:
                error = FisxError(shared[0])
                error.exit_code = shared[1]
        if error is not None:
            error.collective = True  # every process raises it: none is left waiting
            raise error

    def _first_frame(self):
        self.rows = [self.row(0.0)]
        self.write_frame()
        self._write_diagnostics()
        write_checkpoint(self.out / "checkpoint.npz", self.sim, state=self.whole)

    def _outputs(self, wall, frames):
        """The lead process writes the frame, the diagnostics and the checkpoint."""
        sim = self.sim
        self.rows.append(self.row(wall))
        self.write_frame()
        self._write_diagnostics()
        if sim.state.frame % sim.config.output["checkpoint_every"] == 0 or sim.state.frame == frames:
            write_checkpoint(self.out / "checkpoint.npz", sim, state=self.whole)

    def _claim(self, resume, overwrite):
        self.claim = claim(self.out, self.sim.config, resume, overwrite)
        ckpt = self.out / "checkpoint.npz"
        if resume and not ckpt.exists():
            raise FileNotFoundError(f"--resume: no checkpoint at {ckpt}")
        if self.sim.config.render:
            from .render import Live  # probes GL first: no GL, no run
            self.render = Live(self.out, self.sim.config.render, self.sim.config.time["frames"], resume)
        if not resume:
            self.record("starting", "", 0.0, 0)  # the folder names its scene before anything else is written
        (self.out / "frames").mkdir(parents=True, exist_ok=True)
        if not resume:
            for stale in [*(self.out / "frames").glob("frame_*.vtp"), self.out / "failure.npz", self.out / "failure.vtp"]:
                stale.unlink(missing_ok=True)  # a fresh run replaces an earlier run's files

    def _prepare(self, resume):
        if resume:  # every process reads the checkpoint (the same file: the same error, if any)
            try:
                meta = restore(self.sim, self.out / "checkpoint.npz")
            except FisxError as exc:
                exc.collective = True
                raise
            if self.lead:
                if meta.get("scene_hash") != self.sim.config.text_hash:
                    print(f"warning: {self.sim.config.file} changed since the checkpoint was written", file=sys.stderr)
                self._reload_history(meta["frame"])
        self.whole = self.sim.gathered()
        if not resume:
            self._agree(self._first_frame)
        self.start_frame = self.sim.state.frame
        self.start_step = self.sim.state.step
        if self.lead:
            self.record("running", "", 0.0, 0)

    def release(self):
        """Give up the output folder's lock (run() does at its end)."""
        if self.claim is not None:
            self.claim.release()
            self.claim = None

    def _reload_history(self, frame):
        path = self.out / "diagnostics.csv"
        self.rows = []
        if path.exists():
            with open(path) as fh:
                self.rows = [rec for rec in list(csv.reader(fh))[1:] if int(rec[0]) <= frame]
        for f in sorted((self.out / "frames").glob("frame_*.vtp")):
            k = int(f.stem.split("_")[1])
            if k <= frame:
                self.frames_written.append((frame_time(k, self.sim.config.time["frame_time"]), f"frames/{f.name}"))

    def run(self, frames):
        sim = self.sim
        status, message = "completed", ""
        t_start = time.perf_counter()
        steps0 = sim.state.step
        progress = self.progress if self.lead else None
        try:
            while sim.state.frame < frames:
                t0 = time.perf_counter()
                sim.advance_frame(progress.step if progress else None)
                t1 = time.perf_counter()
                self.whole = sim.gathered()
                self._agree(self._outputs, t1 - t0, frames)
                sim.timings.tick("output (frames, diagnostics, checkpoint)", t1)
                sim.frame_callbacks()
                if progress:
                    progress.update(sim, frames, time.perf_counter() - t_start, sim.state.step - steps0, self.whole.n)
        except SimulationFailure as exc:
            status, message = "failed", str(exc)
            self.whole = sim.gathered()  # every process failed here together: the last good state
            if self.lead:
                write_checkpoint(self.out / "failure.npz", sim, {"failure": message}, state=self.whole)
                write_vtp(self.out / "failure.vtp", self.whole, **self._vtp_contents())
            raise
        except KeyboardInterrupt as exc:
            status, message = "interrupted", f"{str(exc) or 'interrupted by the user'}; resume with --resume"
            raise
        except MemoryError:
            status, message = "failed", (f"out of memory at step {sim.state.step} with {sim.state.n} particles; "
                                         f"the last checkpoint resumes")
            if self.comm.size > 1:  # this process alone: the others are waiting in an exchange
                print(f"simulation failed on process {self.comm.rank}: {message}", file=sys.stderr)
                self.comm.abort(1)
            raise SimulationFailure(message) from None
        except Exception as exc:
            status, message = "failed", f"{type(exc).__name__}: {exc}"
            raise
        finally:
            if progress:
                progress.close()
            if self.lead:
                self.record(status, message, time.perf_counter() - t_start, sim.state.step - steps0)
            self.release()
        if not self.lead:
            return ""
        return self.summary() + (f"\n{self.render.finish()}" if self.render else "")

    def record(self, status, message, wall, steps):
        sim = self.sim
        deps = {d: _version(d) for d in ("numpy", "numba", "pyyaml", "pluggy", "vtk", "trimesh")}
        plugins = [{"name": d.spec.name, "kind": "dynamic", "distribution": d.spec.dist,
                    "version": _version(d.spec.dist) if d.spec.dist else None} for d in sim.model.dynamics]
        plugins += [{"name": n, "kind": "controller", "distribution": sim.registry.get("controller", n).dist,
                     **({"state": ctl.state()} if hasattr(ctl, "state") else {})}
                    for (n, _), ctl in zip(sim.config.controllers, sim.controller_list)]
        n = self.whole.n if self.whole is not None else sim.state.n
        pps = n * steps / wall if wall > 0 else 0.0
        record = {
            "scene": sim.config.scene["name"], "scene_file": str(sim.config.file),
            "scene_hash": sim.config.text_hash, "status": status, "message": message,
            "fisxkit": _version("fisxkit"), "python": platform.python_version(), "platform": platform.platform(),
            "dependencies": deps, "plugins": plugins, "backend": sim.config.backend["type"],
            "threads": sim.backend.threads, "processes": self.comm.size, "decomposition": sim.backend.describe(),
            "totals": {"frames": sim.state.frame, "frames_this_run": sim.state.frame - self.start_frame,
                       "steps": sim.state.step, "steps_this_run": steps, "time": sim.state.time,
                       "particles": n, "wall_seconds": wall, "particle_steps_per_second": pps},
            "particles": {"now": n, "next_id": int(sim.state.next_id), **sim.ctx.ledger},
            "integrator": sim.config.integrator["method"], "step_controller": sim.config.integrator["step"],
            "steps_limited_by": dict(sim.stepper.counts),
            "command": sim.command, "started": self.started, "updated": _now(), "setup": sim.setup,
            "timings": {k: {"seconds": v, "ms_per_step": 1e3 * v / steps if steps else None}
                        for k, v in sim.timings.items()},
        }
        atomic_write_text(self.out / "run.json", json.dumps(record, indent=2) + "\n")

    def summary(self) -> str:
        sim = self.sim
        s = self.whole
        lines = [f"{sim.config.scene['name']}: {s.frame} frames, t = {s.time:.6g} s, {s.step} steps, "
                 f"{s.n} particles -> {self.out}" + (f" ({self.comm.size} processes)" if self.comm.size > 1 else "")]
        lines.append(f"  kinetic energy {sim.kinetic_energy(s):.6g} J, momentum "
                     f"({', '.join(f'{p:.4g}' for p in sim.momentum(s))}) kg m/s")
        for index, path in enumerate(sim.model.node_paths):
            mine = s.node == index
            if not mine.any() or (s.fixed[mine].all() and "temperature" not in s.arrays):
                continue  # fixed geometry: nothing changed, unless it exchanges heat
            p = s.position[mine]
            com = (s.mass[mine, None] * p).sum(axis=0) / s.mass[mine].sum()
            lo, hi = p.min(axis=0), p.max(axis=0)
            text = (f"  {path}: {mine.sum()} particles, centre ({com[0]:.3g}, {com[1]:.3g}, {com[2]:.3g}) m, "
                    f"spanning x {lo[0]:.3g}..{hi[0]:.3g}, y {lo[1]:.3g}..{hi[1]:.3g}, z {lo[2]:.3g}..{hi[2]:.3g} m")
            if "temperature" in s.arrays:
                t = s.temperature[mine]
                text += f", temperature {t.mean():.5g} K ({t.min():.5g}..{t.max():.5g})"
            lines.append(text)
            if s.fixed.any() and not s.fixed[mine].any():
                lines.append("    " + _quadrants(p, s.position[s.fixed]))
        steps = s.step - self.start_step
        setup = sim.setup
        if "kernels_s" in setup:
            how = f"{setup['compiled']} compiled" if setup["compiled"] else "from the cache"
            lines.append(f"\nsetup: scene check {setup.get('check_s', 0.0):.2f} s, build {setup['build_s']:.2f} s, "
                         f"kernels {setup['kernels_s']:.2f} s ({how})")
        if sim.timings and steps:
            lines.append(f"\nwhere the time went ({steps} steps this run):")
            lines.append(timing_table(sim.timings, steps, s.n))
        return "\n".join(lines)


def _quadrants(p, fixed) -> str:
    """Where particles ``p`` lie over the fixed geometry: share per xy quadrant about its centre."""
    lo, hi = fixed.min(axis=0), fixed.max(axis=0)
    c = (lo + hi) / 2
    over = np.all((p[:, :2] >= lo[:2]) & (p[:, :2] <= hi[:2]), axis=1)
    east, north = p[:, 0] >= c[0], p[:, 1] >= c[1]
    shares = [(east & north), (~east & north), (~east & ~north), (east & ~north)]
    names = ["+x+y", "-x+y", "-x-y", "+x-y"]
    parts = ", ".join(f"{n} {m.mean():.0%}" for n, m in zip(names, shares))
    return (f"{over.mean():.0%} over the fixed geometry; by quadrant about its centre "
            f"({c[0]:.3g}, {c[1]:.3g}): {parts}")
