"""YAML with line numbers: compose PyYAML's node tree (safe tags only), then construct plain
data and a map from each value's path to the line and column where it was written."""
from __future__ import annotations

import re

import yaml

from ..errors import Problem, SceneError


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


def _construct(node, path, marks, problems, file):
    constructor = SceneLoader("")
    return _build(node, path, marks, problems, file, constructor)


def _build(node, path, marks, problems, file, constructor):
    if isinstance(node, yaml.MappingNode):
        out = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                problems.append(Problem(file, key_node.start_mark.line + 1, key_node.start_mark.column + 1,
                                        "", "", "mapping keys must be plain names"))
                continue
            key = constructor.construct_object(key_node)
            if key in out:
                problems.append(Problem(file, key_node.start_mark.line + 1, key_node.start_mark.column + 1,
                                        "", str(key), "duplicate key (each key may appear once in a mapping)"))
            sub = path + (key,)
            marks[sub] = (key_node.start_mark.line + 1, key_node.start_mark.column + 1)
            out[key] = _build(value_node, sub, marks, problems, file, constructor)
        return out
    if isinstance(node, yaml.SequenceNode):
        out = []
        for i, item in enumerate(node.value):
            sub = path + (i,)
            marks[sub] = (item.start_mark.line + 1, item.start_mark.column + 1)
            out.append(_build(item, sub, marks, problems, file, constructor))
        return out
    return constructor.construct_object(node, deep=True)


def load_marked(text: str, file: str = "<scene>") -> Marked:
    """Parse ``text`` as YAML (safe tags only); raise :class:`SceneError` with the line on error."""
    try:
        node = yaml.compose(text, Loader=SceneLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        line, col = (mark.line + 1, mark.column + 1) if mark else (0, 0)
        what = getattr(exc, "problem", None) or str(exc)
        raise SceneError([Problem(file, line, col, "", "", f"malformed YAML: {what}")]) from None
    marks, problems = {(): (1, 1)}, []
    if node is None:
        return Marked({}, marks, file)
    try:
        data = _construct(node, (), marks, problems, file)
    except yaml.YAMLError as exc:  # e.g. an unsafe tag such as !!python/object
        mark = getattr(exc, "problem_mark", None)
        line, col = (mark.line + 1, mark.column + 1) if mark else (0, 0)
        raise SceneError([Problem(file, line, col, "", "", f"unsupported YAML: {getattr(exc, 'problem', exc)}")]) from None
    if problems:
        raise SceneError(problems)
    return Marked(data, marks, file)
