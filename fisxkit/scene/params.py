"""Check a mapping of scene values against parameter descriptors, collecting every problem."""
from __future__ import annotations

import difflib
import math
from numbers import Integral, Real

from ..errors import Problem, excerpt
from ..signal import parse as parse_signal
from ..spec import REQUIRED, Param


def did_you_mean(word, options) -> str:
    close = difflib.get_close_matches(str(word), [str(o) for o in options], n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


class Checker:
    """Collects problems for one scene file; ``where`` is a scene-node path like ``/bed``."""

    def __init__(self, marked, field_owners=None):
        self.marked = marked
        self.problems: list[Problem] = []
        self.field_owners = field_owners or {}  # field name -> dynamics that bring it (undeclared ones)

    def add(self, path, where, key, message):
        line, col = self.marked.mark(path)
        self.problems.append(Problem(self.marked.file, line, col, where, key, message))

    def unknown_keys(self, mapping, allowed, path, where, what="key"):
        for key in mapping:
            if key in allowed:
                continue
            owners = self.field_owners.get(key)
            if owners and what == "key":
                self.add(path + (key,), where, key,
                         f"{key!r} is a particle field of the {' or '.join(map(repr, owners))} dynamic, which "
                         f"the scene does not declare; add it under dynamics or remove this key")
                continue
            self.add(path + (key,), where, key,
                     f"unknown {what}; expected one of: {', '.join(sorted(map(str, allowed)))}"
                     + did_you_mean(key, allowed))

    def mapping(self, value, path, where, key):
        """``value`` as a mapping (``None`` reads as empty), or a problem."""
        if value is None:
            return {}
        if not isinstance(value, dict):
            self.add(path, where, key, f"expected a mapping of keys to values, got {_kind(value)}")
            return None
        return value

    def params(self, mapping, params, path, where, extra=()):
        """Values for every descriptor in ``params`` (defaults filled in); unknown keys reported
        unless named in ``extra``."""
        known = {p.name: p for p in params}
        self.unknown_keys(mapping, set(known) | set(extra), path, where)
        out = {}
        for p in params:
            if p.name in mapping:
                out[p.name] = self.value(mapping[p.name], p, path + (p.name,), where)
            elif p.default is REQUIRED:
                self.add(path, where, p.name, f"required, but missing: expected {_describe(p)}")
            elif p.type == "signal" and p.default is not None:
                out[p.name] = parse_signal(p.default)
            else:
                out[p.name] = p.default
        return out

    def value(self, value, p: Param, path, where):
        """Coerce one value to ``p``'s type, or report what was expected."""
        bad = lambda: self.add(path, where, p.name, f"expected {_describe(p)}, got {_kind(value)} {excerpt(value)}")
        t = p.type
        if t == "float":
            if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
                return bad()
            value = float(value)
        elif t == "int":
            if isinstance(value, bool) or not isinstance(value, Integral):
                return bad()
            value = int(value)
        elif t == "bool":
            if not isinstance(value, bool):
                return bad()
            return value
        elif t == "vec3":
            if (not isinstance(value, (list, tuple)) or len(value) != 3
                    or any(isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v) for v in value)):
                return bad()
            return tuple(float(v) for v in value)
        elif t in ("str", "path"):
            if not isinstance(value, str) or not value:
                return bad()
            return value
        elif t == "choice":
            if value not in p.choices:
                self.add(path, where, p.name, f"expected one of: {', '.join(map(str, p.choices))}; got {excerpt(value)}"
                         + did_you_mean(value, p.choices))
                return None
            return value
        elif t == "list":
            if not isinstance(value, list):
                return bad()
            return value
        elif t == "mapping":
            if not isinstance(value, dict):
                return bad()
            return value
        elif t == "signal":
            try:
                sig = parse_signal(value)
            except ValueError as exc:
                self.add(path, where, p.name, f"{exc}{_unit(p) and f' (values in{_unit(p)})'}")
                return None
            lo, hi = sig.bounds
            if p.min is not None and (lo < p.min or (p.open_min and lo == p.min)):
                op = ">" if p.open_min else ">="
                self.add(path, where, p.name, f"expected values {op} {p.min:g}{_unit(p)}, but it reaches {lo:g}")
                return None
            return sig
        if p.min is not None and (value < p.min or (p.open_min and value == p.min)):
            op = ">" if p.open_min else ">="
            self.add(path, where, p.name, f"expected a value {op} {p.min:g}{_unit(p)}, got {excerpt(value)}")
            return None
        if p.max is not None and value > p.max:
            self.add(path, where, p.name, f"expected a value <= {p.max:g}{_unit(p)}, got {excerpt(value)}")
            return None
        return value


def _unit(p):
    return f" {p.unit}" if p.unit else ""


def _describe(p: Param) -> str:
    names = {"float": "a number", "int": "an integer", "bool": "true or false",
             "vec3": "a list of three numbers [x, y, z]", "str": "a text", "path": "a file path",
             "choice": "one of: " + ", ".join(map(str, p.choices)), "list": "a list",
             "mapping": "a mapping", "signal": "a number or a time function (keyframes, sine, exponential)"}
    text = names[p.type]
    if p.min is not None:
        text += f" {'>' if p.open_min else '>='} {p.min:g}"
    if p.max is not None:
        text += f" <= {p.max:g}"
    return text + (f" ({p.unit})" if p.unit else "")


def _kind(value) -> str:
    if value is None:
        return "nothing"
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a text",
            list: "a list", dict: "a mapping"}.get(type(value), type(value).__name__)
