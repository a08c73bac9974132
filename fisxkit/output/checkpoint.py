"""Checkpoints: the full state and topology in one .npz, written atomically (temp, rename)."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

FORMAT = 1


def write_checkpoint(path, sim, extra=None):
    path = Path(path)
    s = sim.state
    meta = {"format": FORMAT, "time": s.time, "step": s.step, "frame": s.frame,
            "scene_hash": sim.config.text_hash, "scene": sim.config.scene["name"], **(extra or {})}
    arrays = {f"state/{k}": v for k, v in s.arrays.items()}
    for table, cols in sim.model.tables.items():
        arrays.update({f"table/{table}/{c}": v for c, v in cols.items()})
    tmp = path.with_name(path.name + f".tmp{os.getpid()}.npz")
    try:
        np.savez(tmp, meta=np.array(json.dumps(meta)), **arrays)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def read_checkpoint(path):
    """(meta, state arrays, tables) from a checkpoint file."""
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        arrays, tables = {}, {}
        for key in z.files:
            if key.startswith("state/"):
                arrays[key[6:]] = z[key]
            elif key.startswith("table/"):
                _, table, col = key.split("/", 2)
                tables.setdefault(table, {})[col] = z[key]
    return meta, arrays, tables


def restore(sim, path):
    """Load a checkpoint into ``sim`` (same scene): state arrays, time and counters."""
    meta, arrays, tables = read_checkpoint(path)
    s = sim.state
    def same(mine, theirs):
        return set(mine) == set(theirs) and all(
            mine[k].shape == theirs[k].shape and mine[k].dtype == theirs[k].dtype for k in mine)
    if (not same(s.arrays, arrays) or set(tables) != set(sim.model.tables)
            or not all(same(sim.model.tables[t], cols) for t, cols in tables.items())
            or not {"time", "step", "frame"} <= set(meta)):
        raise ValueError(f"{path} holds other particles, fields or topology than the scene builds; "
                         f"run without --resume to start afresh")
    for k, v in arrays.items():
        s.arrays[k][...] = v
    for table, cols in tables.items():
        for c, v in cols.items():
            sim.model.tables[table][c][...] = v
    s.time, s.step, s.frame = meta["time"], meta["step"], meta["frame"]
    return meta
