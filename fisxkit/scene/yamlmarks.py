"""YAML with line numbers: compose PyYAML's node tree (safe tags only), then construct plain
data and a map from each value's path to the line and column where it was written.

Anchors, aliases and merge keys (``<<: *name``) read as plain data; any tag other than the
standard scalar ones (``!!str``, ``!!int``, ``!!float`` ...) is refused, never constructed.

Before anything is built, one pass over the parser's events bounds what a small file can make
a reader do (:data:`LIMITS`): nesting depth, the length of one value, and the number of values
the scene holds once every alias is expanded (an alias bomb of a few hundred bytes would
otherwise expand to billions). Integers must fit 64 bits and numbers must be finite."""
from __future__ import annotations

import math
import re

import yaml

from ..errors import Problem, SceneError, excerpt


class SceneLoader(yaml.SafeLoader):
    """Safe tags only; numbers like ``2.0e4`` and ``1e-3`` read as floats (YAML 1.2 style,
    where PyYAML's YAML 1.1 resolver would read them as text)."""


SceneLoader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)(?:[eE][-+]?[0-9]+)$"),
    list("-+0123456789."))


class Marked:
    """Plain data plus ``marks[path] = (line, col)`` (1-based) for every key and list item."""

    def __init__(self, data, marks, file):
        self.data, self.marks, self.file = data, marks, file

    def mark(self, path):
        """Line and column of ``path``, or of its nearest written ancestor."""
        path = tuple(path)
        while path:
            if path in self.marks:
                return self.marks[path]
            path = path[:-1]
        return self.marks.get((), (1, 1))


_MAP_TAG, _SEQ_TAG = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"
_MERGE_TAG = "tag:yaml.org,2002:merge"
_COLLECTION_TAGS = {_MAP_TAG, _SEQ_TAG} | {f"tag:yaml.org,2002:{t}" for t in ("omap", "pairs", "set")}


class _Refused(Exception):
    """A node the scene format does not accept (an unsafe or unknown tag, a recursive alias)."""

    def __init__(self, node, message, kind="unsupported YAML"):
        self.node, self.message, self.kind = node, message, kind


LIMITS = {"depth": 64, "value_chars": 1 << 16, "values": 2_000_000}
INT_LIMIT = 2 ** 63 - 1


def _bounded(text, file):
    """Check the event stream of ``text`` against :data:`LIMITS`; a SceneError at the first
    excess. The parser is iterative, so this pass is safe on any input."""
    sizes, stack = {}, []  # anchor -> expanded count; open collections: [anchor, count]
    total = 0

    def refuse(event, message):
        mark = event.start_mark
        raise SceneError([Problem(file, mark.line + 1, mark.column + 1, "", "", message)])

    for event in yaml.parse(text, Loader=SceneLoader):
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            stack.append([event.anchor, 1])
            if len(stack) > LIMITS["depth"]:
                refuse(event, f"mappings and lists nest more than {LIMITS['depth']} levels deep")
            continue
        if isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            anchor, count = stack.pop()
        elif isinstance(event, yaml.ScalarEvent):
            if len(event.value) > LIMITS["value_chars"]:
                refuse(event, f"a value of {len(event.value):,} characters; at most {LIMITS['value_chars']:,} "
                              f"are allowed (give large data as a file)")
            anchor, count = event.anchor, 1
        elif isinstance(event, yaml.AliasEvent):
            anchor, count = None, sizes.get(event.anchor, 1)
        else:
            continue
        if anchor is not None:
            sizes[anchor] = count
        if stack:
            stack[-1][1] += count
        else:
            total += count
        if total + sum(c for _, c in stack) > LIMITS["values"]:
            refuse(event, f"the scene holds more than {LIMITS['values']:,} values once its aliases are expanded; "
                          f"use fewer aliases (or give large data as a file)")


def _construct(node, path, marks, problems, file):
    constructor = SceneLoader("")
    return _build(node, path, marks, problems, file, constructor, {}, set())


def _build(node, path, marks, problems, file, constructor, built, active):
    """Plain data for ``node``. ``built`` maps an already constructed collection node (an
    anchor written once, used again through an alias) to its value, so aliases never expand
    more than once; ``active`` holds the collection nodes being constructed (a recursive
    alias)."""
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        expected = _MAP_TAG if isinstance(node, yaml.MappingNode) else _SEQ_TAG
        if node.tag != expected:
            if node.tag in SceneLoader.yaml_constructors and node.tag not in _COLLECTION_TAGS:
                raise _Refused(node, f"the tag {_short(node.tag)} cannot mark a "
                                     f"{'mapping' if expected == _MAP_TAG else 'list'}")
            raise _Refused(node, f"the tag {_short(node.tag)} is not allowed in a scene (plain mappings, "
                                 f"lists and scalars only)")
        if id(node) in active:
            raise _Refused(node, "an alias refers to the mapping or list that contains it")
        if id(node) in built:
            return built[id(node)]
    if isinstance(node, yaml.MappingNode):
        out, merged = {}, []
        active.add(id(node))
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                problems.append(Problem(file, key_node.start_mark.line + 1, key_node.start_mark.column + 1,
                                        "", "", "mapping keys must be plain names"))
                continue
            if key_node.tag == _MERGE_TAG:  # "<<: *anchor" (or a list of them): keys written here win
                mark = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
                value = _build(value_node, path, {}, problems, file, constructor, built, active)
                for part in value if isinstance(value, list) else [value]:
                    if not isinstance(part, dict):
                        raise _Refused(value_node, "a merge key '<<' takes a mapping (an alias such as "
                                                   "*name) or a list of mappings")
                    merged.append((part, mark))
                continue
            key = _scalar(key_node, constructor)
            if key in out:
                problems.append(Problem(file, key_node.start_mark.line + 1, key_node.start_mark.column + 1,
                                        "", str(key), "duplicate key (each key may appear once in a mapping)"))
            sub = path + (key,)
            marks[sub] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            out[key] = _build(value_node, sub, marks, problems, file, constructor, built, active)
        for part, mark in merged:
            for key, value in part.items():
                if key not in out:
                    out[key] = value
                    marks[path + (key,)] = mark
        active.discard(id(node))
        built[id(node)] = out
        return out
    if isinstance(node, yaml.SequenceNode):
        out = []
        active.add(id(node))
        for i, item in enumerate(node.value):
            sub = path + (i,)
            marks[sub] = (item.start_mark.line + 1, item.start_mark.column + 1)
            out.append(_build(item, sub, marks, problems, file, constructor, built, active))
        active.discard(id(node))
        built[id(node)] = out
        return out
    return _scalar(node, constructor)


def _scalar(node, constructor):
    if node.tag not in SceneLoader.yaml_constructors or node.tag in _COLLECTION_TAGS:
        raise _Refused(node, f"the tag {_short(node.tag)} is not allowed in a scene (plain mappings, lists "
                             f"and scalars only)")
    try:
        value = constructor.construct_object(node, deep=True)
    except yaml.YAMLError:
        raise
    except Exception:  # an explicit tag on a value it cannot read, e.g. "!!int abc"
        raise _Refused(node, f"{excerpt(node.value)} is not a valid {_short(node.tag)} value") from None
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > INT_LIMIT:
        raise _Refused(node, f"an integer of {len(node.value.strip('+-'))} digits does not fit 64 bits (at most "
                             f"{INT_LIMIT:.2e}); write a large value as a number such as 1e30", "number out of range")
    if isinstance(value, float) and not math.isfinite(value):
        raise _Refused(node, f"{excerpt(node.value)} is not a finite number", "number out of range")
    return value


def _short(tag):
    """``!!python/object:os.system`` for ``tag:yaml.org,2002:python/object:os.system``."""
    return "!!" + tag[len("tag:yaml.org,2002:"):] if tag.startswith("tag:yaml.org,2002:") else tag


def _end_of_text(mark, text):
    """Whether ``mark`` lies at the end of the text (past its last written character)."""
    return mark is not None and not text[mark.index:].strip()


def load_marked(text: str, file: str = "<scene>") -> Marked:
    """Parse ``text`` as YAML (safe tags only); raise :class:`SceneError` with the line on error."""
    try:
        _bounded(text, file)
        node = yaml.compose(text, Loader=SceneLoader)
    except yaml.reader.ReaderError as exc:  # a control character, say
        before = text[:exc.position]
        line, col = before.count("\n") + 1, exc.position - (before.rfind("\n") + 1) + 1
        raise SceneError([Problem(file, line, col, "", "", f"character U+{exc.character:04X} is not allowed in "
                                                          f"YAML text (a control character)")]) from None
    except yaml.YAMLError as exc:
        problem_mark = getattr(exc, "problem_mark", None)
        context_mark = getattr(exc, "context_mark", None)
        context = getattr(exc, "context", None)
        what = getattr(exc, "problem", None) or str(exc)
        # an unclosed bracket or quote is reported at the end of the text: point at where it opened
        mark = problem_mark
        if mark is None or (context_mark is not None and _end_of_text(problem_mark, text)):
            mark = context_mark
        if context and context_mark is not None:
            what = f"{what} ({context} that starts at line {context_mark.line + 1}, column {context_mark.column + 1})"
        line, col = (mark.line + 1, mark.column + 1) if mark else (0, 0)
        raise SceneError([Problem(file, line, col, "", "", f"malformed YAML: {what}")]) from None
    marks, problems = {(): (1, 1)}, []
    if node is None:
        return Marked({}, marks, file)
    try:
        data = _construct(node, (), marks, problems, file)
    except _Refused as exc:
        mark = exc.node.start_mark
        raise SceneError([Problem(file, mark.line + 1, mark.column + 1, "", "", f"{exc.kind}: {exc.message}")]) from None
    except yaml.YAMLError as exc:  # e.g. a malformed !!binary value
        mark = getattr(exc, "problem_mark", None)
        line, col = (mark.line + 1, mark.column + 1) if mark else (0, 0)
        raise SceneError([Problem(file, line, col, "", "", f"unsupported YAML: {getattr(exc, 'problem', exc)}")]) from None
    if problems:
        raise SceneError(problems)
    return Marked(data, marks, file)
