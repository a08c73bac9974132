"""The kernel cache: generated kernel modules, and numba's machine code for them, kept in
folders only the user running fisxkit can write.

A generated module is executed from the source held in memory, never from the file: the file
of the same content (``<cache>/kernels/fused_<hash>.py``) exists only because numba's
``cache=True`` keys its machine code on a real file. Numba loads that machine code (and
unpickles its index) from ``kernels/__pycache__`` or ``$NUMBA_CACHE_DIR``, so every such folder
must belong to the user and be writable by nobody else: a folder another user can write is
refused (:class:`CacheError`, exit 2), as is a cached file another user owns. A cached file
whose content differs from the source it should hold (truncated, edited, planted) is
rewritten before numba looks at it.
"""
from __future__ import annotations

import os
import stat
import sys
import types
from pathlib import Path

from .errors import FisxError


class CacheError(FisxError):
    """A cache folder or file that other users could have written: refused, never read."""

    exit_code = 2


def cache_dir() -> Path:
    root = os.environ.get("FISXKIT_CACHE_DIR")
    if root:
        return Path(root)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "fisxkit"


def _owner(uid) -> str:
    try:
        import pwd
        return f"user {pwd.getpwuid(uid).pw_name!r} (uid {uid})"
    except (ImportError, KeyError):
        return f"uid {uid}"


def private_folder(path: Path, what: str, variable: str) -> Path:
    """``path`` as a folder that only this user can write, created with mode 0700 if missing;
    a :class:`CacheError` naming ``variable`` (the setting that chooses it) otherwise."""
    path = Path(path)
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = path.stat()
    except OSError as exc:
        raise CacheError(f"the {what} {path} cannot be created ({exc.strerror or exc}); set {variable} "
                         f"to a writable folder of your own") from None
    if not stat.S_ISDIR(st.st_mode):
        raise CacheError(f"the {what} {path} is not a folder; set {variable} to a folder of your own")
    if hasattr(os, "geteuid") and st.st_uid != os.geteuid():
        raise CacheError(f"the {what} {path} belongs to {_owner(st.st_uid)}, not to you: code cached there "
                         f"would run as you. Set {variable} to a folder of your own")
    if st.st_mode & 0o022:
        raise CacheError(f"the {what} {path} is writable by other users (mode {stat.S_IMODE(st.st_mode):04o}): "
                         f"code cached there would run as you. Run `chmod go-w {path}` or set {variable} to a "
                         f"folder of your own")
    return path


def kernel_folder() -> Path:
    """``<cache>/kernels`` and the folders numba will read machine code from, all checked."""
    root = private_folder(cache_dir(), "kernel cache folder", "FISXKIT_CACHE_DIR")
    folder = private_folder(root / "kernels", "kernel cache folder", "FISXKIT_CACHE_DIR")
    numba_dir = os.environ.get("NUMBA_CACHE_DIR")
    if numba_dir:
        private_folder(Path(numba_dir), "numba cache folder", "NUMBA_CACHE_DIR")
    else:  # numba caches beside the source file
        private_folder(folder / "__pycache__", "numba cache folder", "FISXKIT_CACHE_DIR")
    return folder


def write_verified(path: Path, source: str) -> None:
    """Make the file at ``path`` hold exactly ``source``: kept if it does (so numba's cached
    machine code stays valid), rewritten atomically (mode 0600) if it is missing or differs."""
    data = source.encode()
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    if st is not None and stat.S_ISREG(st.st_mode):
        if hasattr(os, "geteuid") and st.st_uid != os.geteuid():
            raise CacheError(f"the cached kernel {path} belongs to {_owner(st.st_uid)}, not to you; it was "
                             f"not read. Remove it, or set FISXKIT_CACHE_DIR to a folder of your own")
        with open(path, "rb") as fh:
            if fh.read(len(data) + 1) == data:
                return
    if st is not None:
        print(f"warning: the cached kernel {path} did not hold the source it should (damaged or replaced); "
              f"it was written anew", file=sys.stderr)
    tmp = path.with_name(f"{path.name}.tmp{os.getpid()}")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except OSError as exc:
        raise CacheError(f"the cached kernel {path} cannot be written ({exc.strerror or exc}); set "
                         f"FISXKIT_CACHE_DIR to a writable folder of your own") from None
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)


def import_source(name: str, source: str, path: Path):
    """Run ``source`` as module ``name`` (registered in ``sys.modules``) whose functions report
    ``path`` as their file; the file's content is never read here."""
    if name in sys.modules:
        return sys.modules[name]
    module = types.ModuleType(name)
    module.__file__ = str(path)
    sys.modules[name] = module
    try:
        exec(compile(source, str(path), "exec"), module.__dict__)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def cached_on_disk(fn) -> bool:
    """Whether ``fn`` is a numba function whose machine code numba's cache keeps (``cache=True``)."""
    return getattr(getattr(fn, "_cache", None), "_cache_file", None) is not None


def _cached_functions(module) -> list:
    """The cached numba functions ``module`` names, each once (a name may alias another)."""
    return list({id(fn): fn for fn in vars(module).values() if cached_on_disk(fn)}.values())


def machine_code_known(module) -> bool | None:
    """Whether numba's cache holds machine code of any function of a generated kernel module:
    False on the first run of a composition (everything compiles), None if numba's cache
    layout could not be read."""
    try:
        return any(os.path.exists(fn._cache._cache_file._index_path) for fn in _cached_functions(module))
    except AttributeError:
        return None


def compiled_since(module, before: int) -> int:
    """Functions of ``module`` numba compiled (did not find in its cache) beyond ``before``."""
    return sum(sum(fn.stats.cache_misses.values()) for fn in _cached_functions(module)) - before
