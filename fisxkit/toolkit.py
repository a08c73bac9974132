"""The simplex toolkit: load, save, fuse, optimise and edit saved states (checkpoints).

After the Fisx toolkit's load/save simplex, fuse, optimise and particle-attribute scripts.
Everything here works on plain data (numpy arrays in dicts); nothing builds a scene or
compiles a kernel.

A :class:`Simplex` is one checkpoint file held in memory:

- ``arrays``: particle field -> array, one row per particle (``position`` ``(n, 3)`` float64,
  ``velocity``, ``force``, ``mass``, ``inv_mass`` (0 for fixed particles), ``radius``,
  ``id`` int64, ``fixed`` bool, ``material`` int32, ``node`` int32, plus plugin fields such
  as ``temperature``);
- ``tables``: topology table -> column -> array (``binders`` ``{a, b, rest, stiffness,
  damping}``, ``faces`` ``{a, b, c, node}``, ``cylinders`` ``{a, b, node}``). The columns
  ``a``, ``b`` and ``c`` (:data:`INDEX_COLUMNS`) are particle indices (rows of ``arrays``);
  every other column is data;
- ``meta``: the checkpoint's JSON header (``format``, ``time``, ``step``, ``frame``,
  ``scene_hash``, ``scene``, ...).

Functions::

    s = Simplex.load("a.npz")                  # or toolkit.load(path)
    s.save("b.npz")                            # atomic: temporary file, then os.replace
    ab = fuse(a, b, fill={"temperature": 293.15})
    report = optimise(ab, tolerance=1e-9)      # in place; counts of what was removed
    mask = select(s, node=1, box=(0, 0, 0, 1, 1, 1))
    set_field(s, mask, "velocity", [0, 0, -1])  # in place

Checkpoint format and resuming. :meth:`Simplex.save` writes exactly the format of
:func:`fisxkit.output.checkpoint.write_checkpoint` (one ``.npz``: ``meta`` a JSON string,
``state/<field>`` and ``table/<table>/<column>`` arrays), and a save followed by a load gives
back every array bit for bit, with its dtype and shape. So ``fisxkit.load_state(path)``
(which returns ``(meta, arrays, tables)``) reads a toolkit-made file, and
``fisxkit run SCENE --resume`` continues from one placed at ``<out>/checkpoint.npz``, but
only when it matches what the scene builds: the same fields, particle count and tables
with the same columns and row counts (the resume check refuses anything else, exit 2).
Resuming restores arrays, tables, time, step and frame; node and material *names*, dynamics
and parameters still come from the scene. For example, fusing the checkpoints of two scenes
gives a file the scene declaring both nodes (same materials, in the same order) can resume;
``set_field`` on a scene's own checkpoint keeps it resumable. No other way of starting a run
from a saved state exists.

Errors in the input (a missing or foreign file, an unknown field, a value of the wrong shape)
raise :class:`ToolkitError`, a ``ValueError`` whose message says what is wrong; the
``fisxkit state`` commands print it and exit 2.
"""
from __future__ import annotations

import copy
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: table columns that hold particle indices; fuse offsets them, optimise remaps them
INDEX_COLUMNS = ("a", "b", "c")
#: tables whose rows are unordered particle pairs: self-loops and duplicates are redundant
PAIR_TABLES = ("binders", "cylinders")
#: tables whose rows are triangles: duplicates (same vertex set) are redundant
TRIANGLE_TABLES = ("faces",)
#: fields ``set_field`` refuses: ``inv_mass`` follows ``mass`` and ``fixed``; ``id`` is identity
DERIVED_FIELDS = ("inv_mass", "id")


class ToolkitError(ValueError):
    """Bad input to the toolkit: the message names the file, field or table at fault."""


@dataclass
class Simplex:
    """One saved state: particle ``arrays``, topology ``tables`` and the ``meta`` header."""

    arrays: dict = field(default_factory=dict)  # field -> (n, ...) array
    tables: dict = field(default_factory=dict)  # table -> {column: (rows,) array}
    meta: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of particles."""
        return len(self.arrays["id"]) if "id" in self.arrays else len(next(iter(self.arrays.values()), ()))

    def copy(self) -> "Simplex":
        return Simplex({k: v.copy() for k, v in self.arrays.items()},
                       {t: {c: v.copy() for c, v in cols.items()} for t, cols in self.tables.items()},
                       copy.deepcopy(self.meta))

    def check(self, where="the state"):
        """Raise :class:`ToolkitError` unless every field has one row per particle, every
        table's columns have equal lengths and every index column names existing particles."""
        if "position" not in self.arrays or "id" not in self.arrays:
            missing = [f for f in ("position", "id") if f not in self.arrays]
            raise ToolkitError(f"{where} has no {' or '.join(missing)} field")
        n = self.n
        for name, arr in self.arrays.items():
            if not isinstance(arr, np.ndarray) or arr.ndim == 0 or len(arr) != n:
                shape = getattr(arr, "shape", None)
                raise ToolkitError(f"{where}: field '{name}' has shape {shape}, but there are {n} particles")
        if self.arrays["position"].shape != (n, 3):
            raise ToolkitError(f"{where}: field 'position' has shape {self.arrays['position'].shape}, "
                               f"expected ({n}, 3)")
        for table, cols in self.tables.items():
            lengths = {c: len(v) for c, v in cols.items()}
            if len(set(lengths.values())) > 1:
                raise ToolkitError(f"{where}: table '{table}' has columns of different lengths {lengths}")
            for c in INDEX_COLUMNS:
                if c not in cols:
                    continue
                v = cols[c]
                if v.dtype.kind not in "iu":
                    raise ToolkitError(f"{where}: table '{table}' column '{c}' holds particle indices "
                                       f"but has dtype {v.dtype}")
                if len(v) and (v.min() < 0 or v.max() >= n):
                    bad = v[(v < 0) | (v >= n)][0]
                    raise ToolkitError(f"{where}: table '{table}' column '{c}' names particle {bad}, "
                                       f"but there are {n} particles (indices 0 to {n - 1})")
        return self

    @classmethod
    def load(cls, path) -> "Simplex":
        """Read a checkpoint file (as written by a run, ``Simulation.save`` or :meth:`save`),
        checked as ``fisxkit/output/checkpoint.py`` reads one."""
        from .files import InputError
        from .output.checkpoint import read_checkpoint
        try:
            meta, arrays, tables = read_checkpoint(path)
        except InputError as exc:
            raise ToolkitError(str(exc)) from None
        return cls(arrays, tables, meta).check(str(path))

    def save(self, path):
        """Write the checkpoint atomically (temporary file in the same folder, then
        ``os.replace``); :meth:`load` gives back every array exactly."""
        path = Path(path)
        self.check("the state to save")
        entries = {}
        for name, arr in self.arrays.items():
            entries[f"state/{_key(name, 'field')}"] = _storable(arr, f"field '{name}'")
        for table, cols in self.tables.items():
            for c, arr in cols.items():
                entries[f"table/{_key(table, 'table')}/{_key(c, 'column')}"] = _storable(arr, f"table '{table}' "
                                                                                          f"column '{c}'")
        try:
            text = json.dumps(self.meta)
        except (TypeError, ValueError) as exc:
            raise ToolkitError(f"meta is not JSON: {exc}") from None
        tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
        try:
            with open(tmp, "wb") as fh:
                np.savez(fh, meta=np.array(text), **entries)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except OSError as exc:
            raise ToolkitError(f"{path}: cannot be written ({exc.strerror or exc})") from None
        finally:
            if tmp.exists():
                tmp.unlink()
        return path


def _key(name, what):
    if not isinstance(name, str) or not name or "/" in name:
        raise ToolkitError(f"{what} name {name!r} cannot be stored (empty, or contains '/')")
    return name


def _storable(arr, what):
    if not isinstance(arr, np.ndarray):
        raise ToolkitError(f"{what} is a {type(arr).__name__}, not a numpy array")
    if arr.dtype.hasobject:
        raise ToolkitError(f"{what} has dtype object, which a checkpoint cannot hold")
    return arr


def load(path) -> Simplex:
    """``Simplex.load(path)``."""
    return Simplex.load(path)


def save(s: Simplex, path):
    """``s.save(path)``."""
    return s.save(path)


# -- fuse -------------------------------------------------------------------------------

def fuse(a: Simplex, b: Simplex, fill=None) -> Simplex:
    """The particles of ``a`` followed by those of ``b``, and the rows of both tables.

    - b's index columns (``a``, ``b``, ``c``) are offset by a's particle count, so they still
      name b's particles; a table only one side has is kept (offset if it is b's).
    - b's ids are renumbered to follow a's: ``id - min(b.id) + max(a.id) + 1`` (order and gaps
      kept), so the fused ids stay unique.
    - ``material``, ``node`` and the ``node`` column of faces and cylinders are kept as they
      are: they index each scene's own material and node lists, which a checkpoint does not
      store. They agree with a scene declaring both only when its materials (and nodes) come in
      the same order; change them with :func:`set_field` where they do not.
    - A field only one side has is an error naming it, unless ``fill[name]`` gives the value
      (one row, broadcast) for the other side's particles. Tables in both must have the same
      columns.
    - A field's dtype and row shape are a's; b's values must cast safely to it.
    - ``meta`` is a's (time, step, frame), with ``scene`` ``"<a> + <b>"``, ``fused_from``, an
      empty ``scene_hash`` (the file no longer comes from one scene file) and a ``next_id``
      above every fused id.
    """
    fill = dict(fill or {})
    a.check("the first state")
    b.check("the second state")
    na, nb = a.n, b.n
    unknown = set(fill) - set(a.arrays) - set(b.arrays)
    if unknown:
        raise ToolkitError(f"fill names field{'s' * (len(unknown) > 1)} {', '.join(sorted(unknown))} "
                           f"that neither state has")
    arrays = {}
    for name in list(a.arrays) + [k for k in b.arrays if k not in a.arrays]:
        if name in a.arrays and name in b.arrays:
            ref = a.arrays[name]
            other = b.arrays[name]
            if other.shape[1:] != ref.shape[1:]:
                raise ToolkitError(f"field '{name}' has rows of shape {ref.shape[1:]} in the first state and "
                                   f"{other.shape[1:]} in the second")
            if not np.can_cast(other.dtype, ref.dtype, "safe"):
                raise ToolkitError(f"field '{name}' is {ref.dtype} in the first state and {other.dtype} in the "
                                   f"second, which does not cast safely")
            parts = (ref, other.astype(ref.dtype, copy=False))
        else:
            have, missing, n_missing = (a, "second", nb) if name in a.arrays else (b, "first", na)
            ref = have.arrays[name]
            if name not in fill:
                raise ToolkitError(f"field '{name}' is only in the {'first' if have is a else 'second'} state; "
                                   f"give a value for the {missing} state's particles (fill={{'{name}': ...}}, "
                                   f"--fill {name}=VALUE)")
            value = _cast(np.asarray(fill[name]), ref.dtype, name)
            if value.shape != ref.shape[1:]:
                raise ToolkitError(f"fill value for field '{name}' has shape {value.shape}; each particle "
                                   f"holds shape {ref.shape[1:]}")
            block = np.empty((n_missing,) + ref.shape[1:], dtype=ref.dtype)
            block[...] = value
            parts = (ref, block) if have is a else (block, ref)
        arrays[name] = np.concatenate(parts)
    if na and nb:
        ida, idb = a.arrays["id"], b.arrays["id"]
        arrays["id"][na:] = idb.astype(np.int64) - idb.min() + ida.max() + 1
    tables = {}
    for table in list(a.tables) + [t for t in b.tables if t not in a.tables]:
        ta, tb = a.tables.get(table), b.tables.get(table)
        if ta is not None and tb is not None and set(ta) != set(tb):
            raise ToolkitError(f"table '{table}' has columns {sorted(ta)} in the first state and {sorted(tb)} "
                               f"in the second")
        cols = {}
        for c in (ta if ta is not None else tb):
            va = ta[c] if ta is not None else None
            vb = tb[c] if tb is not None else None
            if vb is not None and c in INDEX_COLUMNS:
                vb = vb + np.asarray(na, dtype=vb.dtype)
            if va is None:
                cols[c] = vb.copy()
            elif vb is None:
                cols[c] = va.copy()
            else:
                if vb.shape[1:] != va.shape[1:] or not np.can_cast(vb.dtype, va.dtype, "safe"):
                    raise ToolkitError(f"table '{table}' column '{c}' is {va.dtype} {va.shape[1:]} in the first "
                                       f"state and {vb.dtype} {vb.shape[1:]} in the second")
                cols[c] = np.concatenate([va, vb.astype(va.dtype, copy=False)])
        tables[table] = cols
    meta = copy.deepcopy(a.meta)
    meta["scene"] = f"{a.meta.get('scene', '?')} + {b.meta.get('scene', '?')}"
    meta["scene_hash"] = ""
    meta["fused_from"] = [a.meta.get("scene"), b.meta.get("scene")]
    if len(arrays["id"]):  # ids are never reused: the next one follows every fused id
        meta["next_id"] = max(int(arrays["id"].max()) + 1, int(meta.get("next_id", 0) or 0))
    return Simplex(arrays, tables, meta).check("the fused state")


# -- optimise ---------------------------------------------------------------------------

def close_pairs(position, tolerance):
    """Index pairs ``(i, j)``, ``i < j``, of particles at most ``tolerance`` apart (numpy grid
    search; particles with a non-finite position are never close). With ``tolerance`` 0, each
    particle of a group at exactly the same position is paired with the group's first only
    (enough to merge the group)."""
    pos = np.asarray(position, dtype=np.float64)
    ok = np.nonzero(np.isfinite(pos).all(axis=1))[0]
    empty = np.zeros(0, dtype=np.int64)
    if len(ok) < 2:
        return empty, empty
    p = pos[ok]
    if tolerance == 0:
        order = np.lexsort(p.T[::-1])
        same = np.all(p[order[1:]] == p[order[:-1]], axis=1)
        # runs of equal rows: pair every member with the run's first
        run_start = np.maximum.accumulate(np.where(np.concatenate([[True], ~same]), np.arange(len(p)), 0))
        members = np.nonzero(np.concatenate([[False], same]))[0]
        i, j = ok[order[run_start[members]]], ok[order[members]]
        return np.minimum(i, j), np.maximum(i, j)
    size = tolerance * (1 + 1e-9)  # a cell a little larger than the tolerance: close pairs are in adjacent cells
    cell = np.floor((p - p.min(axis=0)) / size)
    if cell.max() > 2 ** 53:
        raise ToolkitError(f"tolerance {tolerance:g} is too small for the extent of the positions")
    cell = cell.astype(np.int64)
    # per axis: the rank of each particle's cell coordinate + d (d = -1, 0, 1) among the
    # occupied coordinates, -1 where no particle has it
    shifted = []
    for k in range(3):
        axis = np.unique(cell[:, k])
        by_d = {}
        for d in (-1, 0, 1):
            r = np.searchsorted(axis, cell[:, k] + d)
            hit = r < len(axis)
            hit[hit] = axis[r[hit]] == cell[hit, k] + d
            by_d[d] = np.where(hit, r, -1)
        shifted.append((by_d, len(axis)))
    (rx, _), (ry, ny), (rz, nz) = shifted
    # cell keys in two levels, each below n^2: (x, y) ranked among occupied columns, then z
    xy = np.unique(rx[0] * ny + ry[0])
    column = np.searchsorted(xy, rx[0] * ny + ry[0])
    keys = column * nz + rz[0]
    order = np.argsort(keys, kind="stable")
    ukeys, first, counts = np.unique(keys[order], return_index=True, return_counts=True)
    out_i, out_j = [], []
    for dx, dy, dz in [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)
                       if (dx, dy, dz) >= (0, 0, 0)]:  # half the neighbours: each pair once
        ok_t = (rx[dx] >= 0) & (ry[dy] >= 0) & (rz[dz] >= 0)
        src = np.nonzero(ok_t)[0]
        kxy = rx[dx][src] * ny + ry[dy][src]
        c = np.searchsorted(xy, kxy)
        hit = c < len(xy)
        hit[hit] = xy[c[hit]] == kxy[hit]
        src, c = src[hit], c[hit]
        tk = c * nz + rz[dz][src]
        u = np.searchsorted(ukeys, tk)
        hit = u < len(ukeys)
        hit[hit] = ukeys[u[hit]] == tk[hit]
        src, u = src[hit], u[hit]
        count = counts[u]
        total = int(count.sum())
        if not total:
            continue
        i = np.repeat(src, count)
        starts = np.repeat(first[u] - np.concatenate([[0], np.cumsum(count)[:-1]]), count)
        j = order[starts + np.arange(total)]
        keep = (i < j) if (dx, dy, dz) == (0, 0, 0) else np.ones(len(i), dtype=bool)
        i, j = i[keep], j[keep]
        close = np.sum((p[i] - p[j]) ** 2, axis=1) <= tolerance * tolerance
        out_i.append(i[close])
        out_j.append(j[close])
    if not out_i:
        return empty, empty
    i, j = ok[np.concatenate(out_i)], ok[np.concatenate(out_j)]
    return np.minimum(i, j), np.maximum(i, j)


def _components(n, i, j):
    """Label of every particle: the lowest index of its connected group (pairs i-j join)."""
    lab = np.arange(n)
    if len(i) == 0:
        return lab
    while True:
        m = np.minimum(lab[i], lab[j])
        new = lab.copy()
        np.minimum.at(new, i, m)
        np.minimum.at(new, j, m)
        new = new[new]
        if np.array_equal(new, lab):
            return lab
        lab = new


def _first_unique_rows(keys):
    """Indices (ascending) of the first occurrence of each distinct row of ``keys``."""
    if len(keys) == 0:
        return np.zeros(0, dtype=np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)


def _filter_rows(cols, keep):
    for c in cols:
        cols[c] = cols[c][keep]


def optimise(s: Simplex, tolerance=1e-9) -> dict:
    """Merge coincident particles and remove redundant topology, in place.

    1. Particles at most ``tolerance`` apart (in the units of ``position``; 0 merges only
       exactly equal positions) that have the same ``fixed`` flag merge. Merging is
       transitive (a chain of close particles becomes one) and keeps the particle with the
       lowest index, with all its field values (masses are not added: the others are taken
       as duplicates). The remaining particles keep their order.
    2. Every table's index columns (``a``, ``b``, ``c``) are remapped to the kept particles.
    3. Binders and cylinders whose two ends became one particle are dropped; of binders (and
       of cylinders) joining the same unordered pair, the first row is kept. Of faces with
       the same vertex set, the first is kept. Faces that collapsed (two vertices merged) are
       kept and counted. Other tables are only remapped.

    Returns counts: ``particles`` (merged away), ``<table>_self_loops`` and
    ``<table>_duplicates`` (rows removed) for binders, cylinders and faces present, and
    ``faces_collapsed`` (kept).
    """
    s.check()
    tolerance = float(tolerance)
    if not np.isfinite(tolerance) or tolerance < 0:
        raise ToolkitError(f"tolerance must be a finite number >= 0, got {tolerance:g}")
    n = s.n
    i, j = close_pairs(s.arrays["position"], tolerance)
    if "fixed" in s.arrays:
        same = s.arrays["fixed"][i] == s.arrays["fixed"][j]
        i, j = i[same], j[same]
    lab = _components(n, i, j)
    keep = lab == np.arange(n)
    new_index = np.cumsum(keep) - 1
    remap = new_index[lab]
    report = {"particles": int(n - keep.sum())}
    for name in list(s.arrays):
        s.arrays[name] = s.arrays[name][keep]
    for table, cols in s.tables.items():
        for c in INDEX_COLUMNS:
            if c in cols:
                cols[c] = remap[cols[c]].astype(cols[c].dtype)
        if table in PAIR_TABLES and "a" in cols and "b" in cols:
            loop = cols["a"] == cols["b"]
            _filter_rows(cols, ~loop)
            first = _first_unique_rows(np.sort(np.stack([cols["a"], cols["b"]], axis=1), axis=1))
            report[f"{table}_self_loops"] = int(loop.sum())
            report[f"{table}_duplicates"] = int(len(cols["a"]) - len(first))
            _filter_rows(cols, first)
        elif table in TRIANGLE_TABLES and all(c in cols for c in ("a", "b", "c")):
            tri = np.sort(np.stack([cols["a"], cols["b"], cols["c"]], axis=1), axis=1)
            first = _first_unique_rows(tri)
            report[f"{table}_duplicates"] = int(len(tri) - len(first))
            _filter_rows(cols, first)
            tri = tri[first]
            report[f"{table}_collapsed"] = int(np.sum((tri[:, 0] == tri[:, 1]) | (tri[:, 1] == tri[:, 2])))
    s.check("the optimised state")
    return report


# -- select and set ---------------------------------------------------------------------

def _as_index_list(value, what):
    vals = np.atleast_1d(np.asarray(value))
    if vals.ndim != 1 or (len(vals) and vals.dtype.kind not in "iu"):
        raise ToolkitError(f"{what} must be an integer or a list of integers, got {value!r}")
    return vals.astype(np.int64)


def select(s: Simplex, node=None, material=None, ids=None, box=None) -> np.ndarray:
    """Boolean mask of the particles matching every criterion given (all, if none is):

    - ``node``: a node index or list of them (the scene's node order, as in the ``node`` field);
    - ``material``: a material index or list of them;
    - ``ids``: particle ids (every one must exist);
    - ``box``: ``(x0, y0, z0, x1, y1, z1)``, an axis-aligned box, bounds included.
    """
    s.check()
    mask = np.ones(s.n, dtype=bool)
    for name, value in (("node", node), ("material", material)):
        if value is not None:
            if name not in s.arrays:
                raise ToolkitError(f"the state has no '{name}' field to select by")
            mask &= np.isin(s.arrays[name], _as_index_list(value, name))
    if ids is not None:
        want = _as_index_list(ids, "ids")
        missing = np.setdiff1d(want, s.arrays["id"])
        if len(missing):
            raise ToolkitError(f"no particle with id {', '.join(map(str, missing[:5]))}"
                               f"{' ...' if len(missing) > 5 else ''}")
        mask &= np.isin(s.arrays["id"], want)
    if box is not None:
        b = np.asarray(box, dtype=np.float64).ravel()
        if b.shape != (6,) or not np.isfinite(b).all():
            raise ToolkitError(f"box must be 6 finite numbers x0 y0 z0 x1 y1 z1, got {box!r}")
        lo, hi = b[:3], b[3:]
        if np.any(lo > hi):
            raise ToolkitError(f"box corner ({', '.join(f'{v:g}' for v in lo)}) is not below "
                               f"({', '.join(f'{v:g}' for v in hi)})")
        pos = s.arrays["position"]
        mask &= np.all((pos >= lo) & (pos <= hi), axis=1)
    return mask


def _cast(value, dtype, name):
    """``value`` as ``dtype``, refusing what would change it (1.5 as an int, 2 as a bool)."""
    kind = np.dtype(dtype).kind
    if value.dtype.kind not in "biuf":
        raise ToolkitError(f"field '{name}' takes numbers; got {value.dtype} values")
    if kind == "b":
        if value.dtype.kind != "b" and not np.all((value == 0) | (value == 1)):
            raise ToolkitError(f"field '{name}' is a flag: give true/false (or 1/0)")
        return value.astype(bool)
    if kind in "iu":
        info = np.iinfo(dtype)
        if value.dtype.kind == "f" and not np.all(np.isfinite(value) & (value == np.round(value))):
            raise ToolkitError(f"field '{name}' holds integers; got {value}")
        if np.any(value < info.min) or np.any(value > info.max):
            raise ToolkitError(f"field '{name}' ({np.dtype(dtype)}) cannot hold {value}")
        return value.astype(dtype)
    if not np.all(np.isfinite(value)):
        raise ToolkitError(f"field '{name}' takes finite numbers; got {value}")
    return value.astype(dtype)


def set_field(s: Simplex, mask, name, value) -> int:
    """Set field ``name`` of the particles in ``mask`` to ``value``, in place; returns how
    many particles were set.

    ``value`` is one row (shape ``()`` for a scalar field, ``(3,)`` for ``position``,
    ``velocity`` or ``force``) given to every selected particle, or one row per selected
    particle. Values must fit the field's dtype exactly (no 1.5 for ``material``; ``fixed``
    takes true/false or 1/0). ``inv_mass`` follows: changing ``mass`` or ``fixed`` sets it to
    ``0`` for fixed particles and ``1 / mass`` for the others (``mass`` must be > 0), and
    particles that become fixed lose their velocity. ``inv_mass`` and ``id`` cannot be set.
    """
    s.check()
    if name not in s.arrays:
        raise ToolkitError(f"unknown field '{name}'; the state has {', '.join(s.arrays)}")
    if name in DERIVED_FIELDS:
        why = ("it follows mass and fixed: set those" if name == "inv_mass"
               else "ids identify particles (fuse renumbers them)")
        raise ToolkitError(f"field '{name}' cannot be set: {why}")
    mask = np.asarray(mask)
    if mask.dtype != bool or mask.shape != (s.n,):
        raise ToolkitError(f"the selection must be a boolean mask of {s.n} particles, got {mask.dtype} {mask.shape}")
    arr = s.arrays[name]
    row = arr.shape[1:]
    k = int(mask.sum())
    v = np.asarray(value)
    if v.shape != row and v.shape != (k,) + row:
        per = "one value" if row == () else f"{int(np.prod(row))} values (shape {row})"
        raise ToolkitError(f"field '{name}' takes {per} per particle; got {v.size} value{'s' * (v.size != 1)} "
                           f"(shape {v.shape}) "
                           f"(give one row for all {k} selected particles, or one row each)")
    v = _cast(v, arr.dtype, name)
    if name == "mass" and np.any(v <= 0):
        raise ToolkitError(f"field 'mass' must be > 0; got {v}")
    was_fixed = s.arrays["fixed"][mask].copy() if name == "fixed" else None
    arr[mask] = v
    if name in ("mass", "fixed") and "inv_mass" in s.arrays and "mass" in s.arrays:
        fixed = s.arrays["fixed"][mask] if "fixed" in s.arrays else np.zeros(k, dtype=bool)
        with np.errstate(divide="ignore"):
            s.arrays["inv_mass"][mask] = np.where(fixed, 0.0, 1.0 / s.arrays["mass"][mask])
    if name == "fixed" and "velocity" in s.arrays:
        now = np.nonzero(mask)[0][s.arrays["fixed"][mask] & ~was_fixed]
        s.arrays["velocity"][now] = 0.0
    return k


def summary(s: Simplex) -> str:
    """A few lines describing ``s`` (what ``fisxkit state info`` prints)."""
    m = s.meta
    lines = [f"scene {m.get('scene', '?')!r}, format {m.get('format', '?')}, frame {m.get('frame', '?')}, "
             f"step {m.get('step', '?')}, t = {m.get('time', '?')} s"]
    n = s.n
    ids = s.arrays["id"]
    fixed = int(s.arrays["fixed"].sum()) if "fixed" in s.arrays else 0
    lines.append(f"particles: {n} ({fixed} fixed)" + (f", ids {ids.min()} to {ids.max()}" if n else ""))
    lines.append("fields: " + ", ".join(f"{k} {v.dtype}{list(v.shape[1:]) if v.ndim > 1 else ''}"
                                        for k, v in s.arrays.items()))
    for name in ("node", "material"):
        if name in s.arrays and n:
            values, counts = np.unique(s.arrays[name], return_counts=True)
            lines.append(f"by {name} index: " + ", ".join(f"{v}: {c}" for v, c in zip(values, counts)))
    if s.tables:
        for table, cols in s.tables.items():
            rows = len(next(iter(cols.values()), ()))
            lines.append(f"table {table}: {rows} rows ({', '.join(cols)})")
    else:
        lines.append("tables: none")
    other = {k: v for k, v in m.items() if k not in ("scene", "format", "frame", "step", "time")}
    if other:
        lines.append("meta: " + json.dumps(other))
    return "\n".join(lines)
