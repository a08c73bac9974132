"""The vectored impulse: exact impulse per step, world or body frame."""
import math

import numpy as np

from fisxkit.errors import ParamError, excerpt
from fisxkit.selection import Selection, check as check_selection
from fisxkit.signal import Signal


def body_frame(p):
    """Orthonormal frame (columns) of three points: e1 along p1 - p0, e2 in their plane."""
    e1 = p[1] - p[0]
    e1 = e1 / np.linalg.norm(e1)
    e2 = p[2] - p[0] - np.dot(p[2] - p[0], e1) * e1
    e2 = e2 / np.linalg.norm(e2)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=1)


class Impulse:
    @staticmethod
    def check(params, scene):
        check_selection(params, scene)
        if not any(params["direction"]):
            raise ParamError("direction", "direction must not be zero")
        if (params["force"] is None) == (params["impulse"] is None):
            raise ParamError("force", "give either force (N, a number or a time function) or impulse (N s) "
                                      "with duration")
        if params["impulse"] is not None and params["duration"] is None:
            raise ParamError("impulse", "an impulse needs its duration (s)")
        if params["stop"] is not None and params["stop"] <= params["start"]:
            raise ParamError("stop", f"stop ({params['stop']:g} s) must be later than start ({params['start']:g} s)")
        d = params["distribute"]
        scalars = sorted(scene.fields - {"id", "fixed", "material", "node", "inv_mass", "position", "velocity", "force"})
        if d not in ("mass", "equal") and d not in scalars:
            raise ParamError("distribute", f"expected mass, equal or a scalar particle field ({', '.join(scalars)}), "
                                           f"got {excerpt(d)}")
        ids = params["frame_ids"]
        if ids is not None and (len(ids) != 3 or not all(isinstance(i, int) and not isinstance(i, bool) for i in ids)):
            raise ParamError("frame_ids", f"expected the ids of three particles, got {excerpt(ids)}")
        if params["frame"] == "world" and ids is not None:
            raise ParamError("frame_ids", "frame_ids applies to frame: body")

    def __init__(self, params, ctx):
        self.p = params
        self.select = Selection(params)
        d = np.asarray(params["direction"], float)
        self.direction = d / np.linalg.norm(d)
        if params["impulse"] is not None:
            self.force = Signal("constant", (params["impulse"] / params["duration"],))
            self.stop = params["start"] + params["duration"]
        else:
            self.force, self.stop = params["force"], params["stop"] if params["stop"] is not None else math.inf
        idx = self.select(ctx)
        idx = idx[~ctx.state.fixed[idx]]
        self.frame_ids = None
        if params["frame"] == "body":
            if len(idx) < 3 and not params["frame_ids"]:
                raise ValueError(f"impulse: frame: body needs three free particles at the start to define the "
                                 f"body's frame; nodes {params['nodes']}, materials {params['materials']}, ids "
                                 f"{params['ids']} select {len(idx)}")
            self.frame_ids = np.asarray(params["frame_ids"] or self._spanning(ctx.state.position[idx], ctx.state.id[idx]))
            missing = np.setdiff1d(self.frame_ids, ctx.state.id)
            if len(missing):
                raise ValueError(f"impulse: frame_ids {missing.tolist()} are not particles of the scene")
            self.local = body_frame(self._frame_points(ctx)).T @ self.direction
        self.delivered = np.zeros(3)  # total impulse given so far (N s)
        # the share given before the drift: a force enters semi-implicit Euler whole there, and
        # a Verlet step half in its opening kick and half in its closing one
        self.opening = 1.0 if ctx.config.integrator["method"] == "semi-implicit-euler" else 0.5
        self._pending = 0.0  # the impulse of the step being taken (N s)

    @staticmethod
    def _spanning(pos, ids):
        """Ids of three far-apart, non-collinear particles."""
        a = int(np.argmin(pos[:, 0] + pos[:, 1] + pos[:, 2]))
        b = int(np.argmax(np.linalg.norm(pos - pos[a], axis=1)))
        line = (pos[b] - pos[a]) / np.linalg.norm(pos[b] - pos[a])
        off = pos - pos[a] - np.outer((pos - pos[a]) @ line, line)
        c = int(np.argmax(np.linalg.norm(off, axis=1)))
        if np.linalg.norm(off[c]) < 1e-12:
            raise ValueError("impulse: frame: body needs a selection that is not on one line")
        return [int(ids[a]), int(ids[b]), int(ids[c])]

    def _frame_points(self, ctx):
        """The frame particles' positions, wherever (on whichever process) they are."""
        s = ctx.state
        rows = s.rows(self.frame_ids)
        here = np.where((rows >= 0)[:, None], s.position[np.maximum(rows, 0)], 0.0) if s.n else np.zeros((3, 3))
        return ctx.reduce(here)

    def current_direction(self, ctx):
        if self.frame_ids is None:
            return self.direction
        return body_frame(self._frame_points(ctx)) @ self.local

    def __call__(self, ctx):
        """Before the drift (time: the step's start) the opening share; at the step's end the rest."""
        if ctx.point == "before-drift":
            lo, hi = max(ctx.time, self.p["start"]), min(ctx.time + ctx.dt, self.stop)
            self._pending = self.force.integral(lo, hi) if hi > lo else 0.0
            self._give(ctx, self.opening * self._pending)
        else:
            self._give(ctx, (1.0 - self.opening) * self._pending)
            self._pending = 0.0

    def _give(self, ctx, j):
        if j == 0.0:
            return
        s = ctx.state
        idx = self.select(ctx)
        idx = idx[~s.fixed[idx]]
        d = self.p["distribute"]
        w = s.mass[idx] if d == "mass" else np.ones(len(idx)) if d == "equal" else s.arrays[d][idx]
        total = ctx.reduce(float(w.sum()))  # the weights of every process's selected particles
        if total == 0:
            return
        kick = j * self.current_direction(ctx)
        s.velocity[idx] += (w / total / s.mass[idx])[:, None] * kick
        self.delivered += kick

    def state(self) -> dict:
        return {"delivered": self.delivered.tolist()}

    def restore(self, saved: dict):
        self.delivered = np.asarray(saved["delivered"], float)
