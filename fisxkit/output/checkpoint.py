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
    meta = {"format": FORMAT, "time": s.time, "step": s.step, "frame": s.frame, "next_id": s.next_id,
            "scene_hash": sim.config.text_hash, "scene": sim.config.scene["name"], "ledger": sim.ctx.ledger,
            "controllers": [c.state() if hasattr(c, "state") else None for c in sim.controller_list],
            **(extra or {})}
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
    """Load a checkpoint into ``sim`` (same scene): state arrays (whatever the particle count
    now), tables, time, counters and the controllers' own state."""
    meta, arrays, tables = read_checkpoint(path)
    s = sim.state
    def same(mine, theirs, first_axis=0):
        """The same arrays by name, dtype and shape from axis ``first_axis`` on."""
        return set(mine) == set(theirs) and all(
            mine[k].shape[first_axis:] == theirs[k].shape[first_axis:] and mine[k].dtype == theirs[k].dtype
            for k in mine)
    ns = {len(v) for v in arrays.values()}
    if (not same(s.arrays, arrays, first_axis=1) or len(ns) > 1 or set(tables) != set(sim.model.tables)  # any count
            or not all(same(sim.model.tables[t], cols) for t, cols in tables.items())
            or not {"time", "step", "frame"} <= set(meta)
            or len(meta.get("controllers", sim.controller_list)) != len(sim.controller_list)):
        raise ValueError(f"{path} holds other particles, fields, topology or controllers than the scene builds; "
                         f"run without --resume to start afresh")
    s.resize(ns.pop() if ns else 0)
    for k, v in arrays.items():
        s.arrays[k][...] = v
    for table, cols in tables.items():
        for c, v in cols.items():
            sim.model.tables[table][c][...] = v
    s.time, s.step, s.frame = meta["time"], meta["step"], meta["frame"]
    s.next_id = meta.get("next_id", int(s.id.max()) + 1 if s.n else 0)
    sim.ctx.ledger.update(meta.get("ledger", {}))
    for ctl, saved in zip(sim.controller_list, meta.get("controllers", [])):
        if saved is not None:
            ctl.restore(saved)
    sim.particles_changed(np.arange(s.n))
    return meta
