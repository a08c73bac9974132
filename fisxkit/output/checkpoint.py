"""Checkpoints: the full state and topology in one .npz, written atomically (temp, rename).

The rows are sorted by particle id and the topology's particle columns (``a``, ``b``, ``c``)
are rows of that order, so nothing in the file depends on how the run held its particles
(how many processes, in what order): a run resumes from it whatever its decomposition.

Reading one is checked before anything is trusted (:func:`read_checkpoint`, :func:`restore`):
the archive's members and array headers (fisxkit/files.py), the meta's types, one row count
for every field, finite values, ids that are unique, index columns that name existing
particles, materials and nodes, and a time that is the frame's end. A file that fails any of
these is refused with an :class:`~fisxkit.files.InputError` naming the file and the fault.
"""
from __future__ import annotations

import json
import math
import os
from numbers import Integral, Real
from pathlib import Path

import numpy as np

from .. import memory
from ..errors import SceneError
from ..files import InputError, open_npz

FORMAT = 1
INDEX_COLUMNS = ("a", "b", "c")  # topology columns that hold particle indices


def sorted_by_id(state):
    """(arrays, tables) of ``state`` with rows in increasing id and the tables' particle
    columns as rows of that order."""
    order = np.argsort(state.id, kind="stable")
    arrays = {k: v[order] for k, v in state.arrays.items()} if np.any(np.diff(order) != 1) else dict(state.arrays)
    ids = arrays["id"]
    tables = {t: {c: np.searchsorted(ids, v) if c in INDEX_COLUMNS else v for c, v in cols.items()}
              for t, cols in state.tables.items()}
    return arrays, tables


def write_checkpoint(path, sim, extra=None, state=None):
    """Write ``state`` (default the simulation's; under MPI, the gathered whole) to ``path``."""
    path = Path(path)
    s = state if state is not None else sim.state
    rows, tables = sorted_by_id(s)
    meta = {"format": FORMAT, "time": s.time, "step": s.step, "frame": s.frame, "next_id": s.next_id,
            "scene_hash": sim.config.text_hash, "scene": sim.config.scene["name"], "ledger": sim.ctx.ledger,
            "controllers": [c.state() if hasattr(c, "state") else None for c in sim.controller_list],
            "params": sim.param_changes, "backend": sim.backend.run_state(), **(extra or {})}
    arrays = {f"state/{k}": v for k, v in rows.items()}
    for table, cols in tables.items():
        arrays.update({f"table/{table}/{c}": v for c, v in cols.items()})
    tmp = path.with_name(path.name + f".tmp{os.getpid()}.npz")
    try:
        np.savez(tmp, meta=np.array(json.dumps(meta)), **arrays)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def read_checkpoint(path):
    """(meta, state arrays, tables) from a checkpoint file, its structure checked: a JSON
    object as meta, ``state/FIELD`` arrays of one row count, ``table/TABLE/COLUMN`` arrays of
    one length per table with index columns naming existing particles."""
    members = open_npz(path, "fisxkit checkpoint", limit=memory.available())
    if "meta" not in members:
        raise InputError(f"{path}: not a fisxkit checkpoint (no 'meta' entry)")
    try:
        meta = json.loads(str(members.pop("meta")))
    except (ValueError, RecursionError):
        meta = None
    if not isinstance(meta, dict):
        raise InputError(f"{path}: not a fisxkit checkpoint (its meta is not a JSON object)")
    arrays, tables = {}, {}
    for key, value in members.items():
        parts = key.split("/")
        if parts[0] == "state" and len(parts) == 2 and parts[1]:
            arrays[parts[1]] = value
        elif parts[0] == "table" and len(parts) == 3 and parts[1] and parts[2]:
            tables.setdefault(parts[1], {})[parts[2]] = value
        else:
            raise InputError(f"{path}: not a fisxkit checkpoint (unexpected entry {key[:60]!r})")
    rows = {len(v) if v.ndim else -1 for v in arrays.values()}
    if len(rows) > 1 or -1 in rows:
        raise InputError(f"{path}: its fields do not have one row per particle")
    n = rows.pop() if rows else 0
    for table, cols in tables.items():
        if len({v.shape for v in cols.values()}) > 1 or any(v.ndim != 1 for v in cols.values()):
            raise InputError(f"{path}: table {table!r:.40} has columns of different lengths")
        for c in INDEX_COLUMNS:
            v = cols.get(c)
            if v is not None and (v.dtype.kind not in "iu" or (len(v) and (v.min() < 0 or v.max() >= n))):
                raise InputError(f"{path}: table {table!r:.40} column {c!r} names particles outside 0 to {n - 1}")
    return meta, arrays, tables


def _meta_problem(meta, controllers):
    """What is wrong with a checkpoint's meta for a scene with ``controllers``, or None."""
    def count(v):
        return isinstance(v, Integral) and not isinstance(v, bool) and 0 <= v < 2 ** 63

    if meta.get("format") != FORMAT:
        return (f"its format is {str(meta.get('format'))[:20]}, and this fisxkit reads format {FORMAT}: it was "
                f"written by another version")
    t = meta.get("time")
    if not (isinstance(t, Real) and not isinstance(t, bool) and math.isfinite(t) and t >= 0):
        return "its time is not a number >= 0"
    for key in ("step", "frame", "next_id"):
        if not count(meta.get(key)):
            return f"its {key} is not a whole number >= 0"
    ledger = meta.get("ledger", {})
    if not isinstance(ledger, dict) or not all(isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v)
                                               and v >= 0 for v in ledger.values()):
        return "its ledger is not a mapping of counts"
    saved = meta.get("controllers", [None] * len(controllers))
    if not isinstance(saved, list) or len(saved) != len(controllers):
        return "it holds the state of other controllers than the scene declares"
    params = meta.get("params", {})
    if not isinstance(params, dict) or not all(isinstance(k, str) and isinstance(v, dict) for k, v in params.items()):
        return "its parameter changes are not a mapping of dynamics to parameters"
    backend = meta.get("backend", {})
    if not isinstance(backend, dict) or not all(isinstance(v, dict) for v in backend.values()):
        return "its backend state is not a mapping"
    return None


def restore(sim, path):
    """Load a checkpoint into ``sim`` (same scene): state arrays (whatever the particle count
    now), tables, time, counters and the controllers' own state; every value checked first."""
    meta, arrays, tables = read_checkpoint(path)
    s = sim.state
    def same(mine, theirs, first_axis=0):
        """The same arrays by name, dtype and shape from axis ``first_axis`` on."""
        return set(mine) == set(theirs) and all(
            mine[k].shape[first_axis:] == theirs[k].shape[first_axis:] and mine[k].dtype == theirs[k].dtype
            for k in mine)
    if (not same(s.arrays, arrays, first_axis=1) or set(tables) != set(s.tables)  # any count
            or not all(same(s.tables[t], cols) for t, cols in tables.items())):
        raise InputError(f"{path} holds other particles, fields, topology or controllers than the scene builds; "
                         f"run without --resume to start afresh")
    problem = _meta_problem(meta, sim.controller_list) or _values_problem(sim, meta, arrays)
    if problem:
        raise InputError(f"{path}: {problem}; it cannot be resumed (run without --resume to start afresh)")
    s.resize(len(arrays["id"]))
    for k, v in arrays.items():
        s.arrays[k][...] = v
    s.tables = {t: {c: arrays["id"][v] if c in INDEX_COLUMNS else v.copy() for c, v in cols.items()}
                for t, cols in tables.items()}
    s.changed()
    s.replicated = True  # every process read the whole file; a decomposition cuts it
    s.time, s.step, s.frame, s.next_id = float(meta["time"]), int(meta["step"]), int(meta["frame"]), int(meta["next_id"])
    sim.ctx.ledger.update(meta.get("ledger", {}))
    for i, (ctl, saved) in enumerate(zip(sim.controller_list, meta.get("controllers", []))):
        if saved is not None:
            try:
                ctl.restore(saved)
            except (KeyError, TypeError, ValueError, AttributeError, IndexError):
                raise InputError(f"{path}: the saved state of controller {i} cannot be read; it cannot be "
                                 f"resumed") from None
    try:
        sim.backend.restore_run_state(meta.get("backend", {}))
    except ValueError as exc:
        raise InputError(f"{path}: its backend state cannot be read ({exc}); it cannot be resumed") from None
    changes = meta.get("params", {})
    try:
        for dynamic, values in changes.items():
            sim.set_params(dynamic, **values)  # parameters changed during the run, as they were
    except SceneError as exc:
        raise InputError(f"{path}: its parameter changes cannot be applied to this scene ({exc}); it cannot "
                         f"be resumed") from None
    sim.particles_changed()
    return meta


def _values_problem(sim, meta, arrays):
    """What is wrong with a checkpoint's values for ``sim``'s scene, or None."""
    frame_time = sim.config.time["frame_time"]
    if abs(meta["time"] - meta["frame"] * frame_time) > 1e-9 * max(meta["time"], frame_time):
        return (f"its time {meta['time']:.9g} s is not the end of its frame {meta['frame']} (frames of "
                f"{frame_time:g} s)")
    for name, v in arrays.items():
        if v.dtype.kind == "f" and not np.isfinite(v).all():
            return f"field {name!r} holds non-finite values"
    ids = arrays["id"]
    if len(ids) and (ids.min() < 0 or ids.max() >= meta["next_id"] or len(np.unique(ids)) != len(ids)):
        return "its particle ids are not unique, or not below its next_id"
    if not (np.all(arrays["mass"] > 0) and np.all(arrays["radius"] > 0) and np.all(arrays["inv_mass"] >= 0)):
        return "it holds particles of zero or negative mass or radius"
    for name, names in (("material", sim.model.material_names), ("node", sim.model.node_paths)):
        v = arrays[name]
        if len(v) and (v.min() < 0 or v.max() >= len(names)):
            return f"its {name} indices name {name}s the scene does not have"
    return None
