"""Property-based fuzzing of validation: shipped scenes, mutated (hostile values put anywhere,
keys dropped or misspelt, text cut or corrupted), through ``fisxkit validate`` in-process.
Every case must exit 0 or 2 with a message, never raise, and finish in bounded time.

CI runs a fixed set of examples (``derandomize``); set ``FISXKIT_FUZZ_EXAMPLES`` to fuzz
longer with fresh random examples."""
import contextlib
import io
import os
import time
from pathlib import Path

import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from fisxkit.cli import main  # noqa: E402

SCENES = sorted((Path(__file__).resolve().parents[1] / "scenes").glob("*.yaml"))
EXAMPLES = int(os.environ.get("FISXKIT_FUZZ_EXAMPLES", "0"))
SECONDS = 15.0  # per case, on a loaded 2-core machine

SCALARS = st.sampled_from([
    0, 1, -1, 2, 7, 2 ** 31, 2 ** 63 - 1, -2 ** 63, 0.0, -0.0, 0.5, -0.5, 1e-300, 5e-324, 1e-9, 1e9, 1e300, -1e300,
    True, False, None, "", "x", "..", "../../escape", "/tmp/abs", "a" * 500, "é", "null", "1e3", "fixed", "cfl",
    "box", "sphere", "hex", "l-membrane", "pairs", "edges", "lattice", "within", "emitter", "sink", "water",
])
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.sampled_from(["a", "size", "keyframes", "function", "x"]),
                                                 inner, max_size=3)), max_leaves=12)
TEXT_VALUES = st.sampled_from(["1" * 400, ".inf", ".nan", "1e999", "[" * 80 + "]" * 80, "*nowhere", "!!python/object:os.system",
                               "\"\\x07\"", "&a [*a]", "{<<: []}", "[1, 2", "'unterminated"])


def _paths(data, path=()):
    yield path
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _paths(v, path + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _paths(v, path + (i,))


def _set(data, path, value):
    if not path:
        return value
    parent = data
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = value
    return data


def _drop(data, path):
    if path:
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        del parent[path[-1]]
    return data


@st.composite
def mutated(draw):
    """(file name, bytes) of a shipped scene after a few mutations."""
    path = draw(st.sampled_from(SCENES))
    text = path.read_text()
    kind = draw(st.sampled_from(["data", "data", "data", "text"]))
    if kind == "text":
        data = text.encode()
        for _ in range(draw(st.integers(1, 3))):
            at = draw(st.integers(0, len(data)))
            op = draw(st.sampled_from(["cut", "byte", "insert"]))
            if op == "cut":
                data = data[:at]
            elif op == "byte":
                data = data[:at] + bytes([draw(st.integers(0, 255))]) + data[at + 1:]
            else:
                data = data[:at] + draw(TEXT_VALUES).encode() + data[at:]
        return path.name, data
    doc = yaml.safe_load(text)
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from(list(_paths(doc))))
        op = draw(st.sampled_from(["value", "value", "value", "drop", "misspell", "add"]))
        if op == "value":
            doc = _set(doc, where, draw(VALUES))
        elif op == "drop" and where:
            doc = _drop(doc, where)
        elif op == "misspell" and where and isinstance(where[-1], str):
            parent = doc
            for key in where[:-1]:
                parent = parent[key]
            parent[where[-1] + "s"] = parent.pop(where[-1])
        elif op == "add" and isinstance(_get(doc, where), dict):
            _get(doc, where)[draw(st.sampled_from(["extra", "size", "spacing", "binders", "children"]))] = draw(VALUES)
    text = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)
    if draw(st.booleans()):  # sometimes a raw YAML value, which safe_dump would have quoted
        lines = text.splitlines()
        k = draw(st.integers(0, len(lines) - 1))
        if ": " in lines[k]:
            head = lines[k].split(": ", 1)[0]
            lines[k] = f"{head}: {draw(TEXT_VALUES)}"
        text = "\n".join(lines) + "\n"
    return path.name, text.encode()


def _get(data, path):
    for key in path:
        data = data[key]
    return data


@settings(max_examples=EXAMPLES or 250, deadline=None, derandomize=not EXAMPLES, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])
@given(case=mutated())
def test_mutated_scenes_validate_or_refuse(case, tmp_path_factory):
    name, data = case
    folder = tmp_path_factory.mktemp("fuzz")
    path = folder / name
    path.write_bytes(data)
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["validate", str(path)])
    seconds = time.perf_counter() - t0
    assert code in (0, 2), err.getvalue()
    assert seconds < SECONDS, f"{seconds:.1f} s"
    message = err.getvalue() if code else out.getvalue()
    assert message.strip() and "Traceback" not in message
    assert all(len(line) < 800 for line in message.splitlines())
