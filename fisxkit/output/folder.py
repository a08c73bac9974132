"""An output folder belongs to one run at a time, and a fresh run replaces only a run of the
same scene.

:func:`claim` takes the folder's lock (``.fisxkit.lock``, an advisory ``flock`` held until the
run ends or the process dies, so a killed run never leaves it taken): a second run into the
same folder is refused, naming the holder. Under the lock, temporary files a killed write
left behind are removed. A fresh run (not ``--resume``) is refused, unless ``overwrite``, when
the folder holds a run of another scene (by the scene hash in ``run.json`` or in the
checkpoint) or files that are no fisxkit run at all.
"""
from __future__ import annotations

import json
import os
import re
import socket
import sys
import time
from pathlib import Path

from ..errors import FisxError
from ..files import SMALL_BYTES, InputError, open_npz, read_bytes

LOCK = ".fisxkit.lock"
TEMPORARY = re.compile(r"^\.?.+\.tmp\d+(\.npz)?$")  # what atomic writes leave when killed mid-write
SUBFOLDERS = ("frames", "render", "surface")


class OutputError(FisxError):
    exit_code = 2


class Claim:
    """The held lock of one output folder; released by :meth:`release` or at exit."""

    def __init__(self, fd):
        self.fd = fd

    def release(self):
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor drops the flock
            self.fd = None

    def __del__(self):
        self.release()


def claim(out, config, resume=False, overwrite=False) -> Claim:
    """Lock ``out`` for the run of scene ``config`` (a SceneConfig) and check it may write there."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out} exists and is not a folder; choose another --out")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise OutputError(f"the output folder {out} cannot be written ({exc.strerror or exc}); choose another "
                          f"--out") from None
    lock = Claim(fd)
    try:
        import fcntl
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 4096, 0).decode(errors="replace").strip() or "holder unknown"
        lock.release()
        raise OutputError(f"{out} is in use by another fisxkit run ({holder}); wait for it to end or choose "
                          f"another --out") from None
    except ImportError:  # no flock (Windows): the folder is not protected from a second run
        pass
    os.ftruncate(fd, 0)
    os.pwrite(fd, (f"pid {os.getpid()} on {socket.gethostname()}, since "
                   f"{time.strftime('%Y-%m-%d %H:%M:%S')}: {' '.join(sys.argv)[:300]}\n").encode(), 0)
    remove_temporaries(out)
    if not resume and not overwrite:
        _check_replaceable(out, config)
    return lock


def remove_temporaries(out: Path):
    """Delete what an atomic write killed half way left (only ever called under the lock)."""
    for folder in (out, *(out / s for s in SUBFOLDERS)):
        if folder.is_dir():
            for entry in folder.iterdir():
                if TEMPORARY.match(entry.name) and entry.is_file():
                    entry.unlink(missing_ok=True)


def recorded_run(out: Path):
    """(scene hash, scene file, frames) of the run the folder holds, from run.json or else the
    checkpoint; None if it holds neither (or they cannot be read)."""
    try:
        record = json.loads(read_bytes(out / "run.json", "run record"))
        if isinstance(record, dict) and isinstance(record.get("scene_hash"), str):
            totals = record.get("totals") if isinstance(record.get("totals"), dict) else {}
            return record["scene_hash"], str(record.get("scene_file", "?")), totals.get("frames", "?")
    except (InputError, ValueError):
        pass
    try:
        meta = json.loads(str(open_npz(out / "checkpoint.npz", "checkpoint", SMALL_BYTES, only=("meta",))["meta"]))
        if isinstance(meta, dict) and isinstance(meta.get("scene_hash"), str):
            return meta["scene_hash"], f"scene {meta.get('scene', '?')!s:.60}", meta.get("frame", "?")
    except (InputError, ValueError, KeyError):
        pass
    return None


def _check_replaceable(out: Path, config):
    entries = sorted(e.name for e in out.iterdir() if e.name != LOCK)
    if not entries:
        return
    recorded = recorded_run(out)
    if recorded is None:
        shown = ", ".join(entries[:3]) + (" ..." if len(entries) > 3 else "")
        raise OutputError(f"{out} holds files that are no fisxkit run ({shown}); a run would write over them. "
                          f"Choose another --out, or pass --overwrite to write into it anyway")
    scene_hash, file, frames = recorded
    if scene_hash != config.text_hash:
        which = "an earlier version of this scene" if file == str(config.file) else f"another scene ({file})"
        raise OutputError(f"{out} holds the run of {which}, {frames} frames; a fresh run would delete it. Pass "
                          f"--overwrite to replace it, --resume to continue it, or choose another --out")
