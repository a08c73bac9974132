"""Time-dependent parameters without ``eval``: a number, piecewise-linear keyframes, or a named
function, checked when the scene loads.

In YAML::

    temperature: 350                                  # constant
    temperature: {keyframes: [[0, 350], [2, 300]]}    # [time s, value], held beyond the ends
    force: {function: sine, mean: 0, amplitude: 2, period: 0.5, phase: 0}
    temperature: {function: exponential, start: 400, end: 300, tau: 1.5}

Equal keyframe times make a step. ``integral(t0, t1)`` is exact for every form (impulses).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Real

import numpy as np

from .errors import excerpt

FUNCTIONS = {"sine": ("mean", "amplitude", "period", "phase"), "exponential": ("start", "end", "tau")}
FORMS = "a number, {keyframes: [[t, value], ...]}, {function: sine, mean, amplitude, period, phase} or " \
        "{function: exponential, start, end, tau}"


@dataclass(frozen=True)
class Signal:
    kind: str  # constant, keyframes, sine, exponential
    args: tuple  # constant: (value,); keyframes: (times, values); functions: their parameters in order

    def __call__(self, t: float) -> float:
        a = self.args
        if self.kind == "constant":
            return a[0]
        if self.kind == "keyframes":
            return _piecewise(*a, t, after=True)
        if self.kind == "sine":
            mean, amp, period, phase = a
            return mean + amp * math.sin(2 * math.pi * t / period + math.radians(phase))
        start, end, tau = a
        return end + (start - end) * math.exp(-t / tau)

    def integral(self, t0: float, t1: float) -> float:
        """The exact integral of the signal over [t0, t1]."""
        a = self.args
        if self.kind == "constant":
            return a[0] * (t1 - t0)
        if self.kind == "keyframes":
            times, values = a
            knots = [t0] + sorted({x for x in times if t0 < x < t1}) + [t1]
            return sum(0.5 * (_piecewise(times, values, lo, after=True) + _piecewise(times, values, hi, after=False))
                       * (hi - lo) for lo, hi in zip(knots, knots[1:]))
        if self.kind == "sine":
            mean, amp, period, phase = a
            w, p = 2 * math.pi / period, math.radians(phase)
            return mean * (t1 - t0) - amp / w * (math.cos(w * t1 + p) - math.cos(w * t0 + p))
        start, end, tau = a
        return end * (t1 - t0) + (start - end) * tau * (math.exp(-t0 / tau) - math.exp(-t1 / tau))

    @property
    def bounds(self) -> tuple:
        """Smallest and largest value the signal takes."""
        a = self.args
        if self.kind == "constant":
            return a[0], a[0]
        if self.kind == "keyframes":
            return min(a[1]), max(a[1])
        if self.kind == "sine":
            return a[0] - abs(a[1]), a[0] + abs(a[1])
        return min(a[0], a[1]), max(a[0], a[1])


def _piecewise(times, values, t, after):
    """Keyframes at ``t``; at a step (two keyframes at one time) the value just after it, or just
    before it when ``after`` is false. Held constant beyond the ends."""
    i = int(np.searchsorted(times, t, side="right"))  # first keyframe later than t
    if i == 0:
        return values[0]
    if not after and times[i - 1] == t and i >= 2 and times[i - 2] == t:
        return values[i - 2]
    if i == len(times):
        return values[-1]
    t0, t1 = times[i - 1], times[i]
    return values[i - 1] + (values[i] - values[i - 1]) * (t - t0) / (t1 - t0)


def _number(v):
    return isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v)


def parse(value) -> Signal:
    """A :class:`Signal` from a scene value; ``ValueError`` says what was expected."""
    if _number(value):
        return Signal("constant", (float(value),))
    if not isinstance(value, dict):
        raise ValueError(f"expected {FORMS}")
    if "keyframes" in value:
        extra = set(value) - {"keyframes"}
        frames = value["keyframes"]
        if extra:
            raise ValueError(f"keyframes take no other keys; remove {', '.join(sorted(map(str, extra)))}")
        if (not isinstance(frames, list) or not frames or
                not all(isinstance(f, list) and len(f) == 2 and all(map(_number, f)) for f in frames)):
            raise ValueError("keyframes: expected a list of [time, value] pairs of numbers")
        times = tuple(float(f[0]) for f in frames)
        if any(b < a for a, b in zip(times, times[1:])):
            raise ValueError(f"keyframes: times must not decrease, got {list(times)}")
        if any(a == b == c for a, b, c in zip(times, times[1:], times[2:])):
            raise ValueError("keyframes: at most two keyframes may share a time (a step)")
        return Signal("keyframes", (times, tuple(float(f[1]) for f in frames)))
    name = value.get("function")
    if not isinstance(name, str) or name not in FUNCTIONS:  # a list or mapping is no function's name
        raise ValueError(f"expected {FORMS}; got {excerpt(value)}")
    keys = FUNCTIONS[name]
    given = set(value) - {"function"}
    if given - set(keys):
        raise ValueError(f"function {name}: unknown key {sorted(map(str, given - set(keys)))[0]!r}; "
                         f"it takes {', '.join(keys)}")
    defaults = {"mean": 0.0, "phase": 0.0}
    args = []
    for k in keys:
        v = value.get(k, defaults.get(k))
        if not _number(v):
            raise ValueError(f"function {name}: {k!r} must be a number" + ("" if k in value else ", and is missing"))
        args.append(float(v))
    if name == "sine" and args[2] <= 0 or name == "exponential" and args[2] <= 0:
        raise ValueError(f"function {name}: {keys[2]!r} must be > 0")
    return Signal(name, tuple(args))
