"""Files from outside, checked before they are read: regular files only (never a pipe or a
device, which would hang or stream forever), sizes within bounds, array headers checked
before anything is allocated, zip members' sizes checked before anything is decompressed.

Every refusal is an :class:`InputError` (a ``ValueError``, exit 2) whose message names the
file and says what is wrong.
"""
from __future__ import annotations

import ast
import os
import stat
import struct
import zipfile

import numpy as np

from .errors import FisxError

SCENE_BYTES = 16 << 20  # a scene file (YAML text)
SMALL_BYTES = 16 << 20  # a run record, an image header, a checkpoint's meta
MESH_BYTES = 512 << 20
IMAGE_PIXELS = 64 << 20


class InputError(FisxError, ValueError):
    """A file from outside that is refused before (or instead of) being read; ``line`` and
    ``col`` locate the fault inside a text file (0: the file as a whole)."""

    exit_code = 2

    def __init__(self, message, line=0, col=0):
        super().__init__(message)
        self.line, self.col = line, col


def regular_file(path, what="file", limit=None) -> int:
    """Size of ``path``, a regular file of at most ``limit`` bytes; an InputError otherwise."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: the {what} cannot be read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a folder" if stat.S_ISDIR(st.st_mode) else "a named pipe" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise InputError(f"{path}: the {what} is {kind}; expected a regular file")
    if limit is not None and st.st_size > limit:
        raise InputError(f"{path}: the {what} is {_size(st.st_size)}, more than the {_size(limit)} a {what} "
                         f"may have")
    return st.st_size


def read_bytes(path, what="file", limit=SMALL_BYTES) -> bytes:
    regular_file(path, what, limit)
    try:
        with open(path, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as exc:
        raise InputError(f"{path}: the {what} cannot be read ({exc.strerror or exc})") from None
    if len(data) > limit:  # grew while being read
        raise InputError(f"{path}: the {what} is more than the {_size(limit)} a {what} may have")
    return data


def decode_utf8(data: bytes) -> str:
    """``data`` as UTF-8 text; an InputError with the line, column and byte offset of the
    first byte that is not UTF-8."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[:exc.start]
        line = before.count(b"\n") + 1
        col = len(before) - (before.rfind(b"\n") + 1) + 1
        raise InputError(f"not UTF-8 text: byte 0x{data[exc.start]:02x} at byte offset {exc.start} "
                         f"({exc.reason}); save the file as UTF-8", line, col) from None


def _size(n) -> str:
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} bytes"


# -- .npy / .npz ---------------------------------------------------------------------

def npy_header(fh, where):
    """(shape, dtype, header bytes) of the .npy stream ``fh``, checked: a known format, no
    object dtype, a shape of non-negative integers."""
    magic = fh.read(8)
    if len(magic) < 8 or magic[:6] != b"\x93NUMPY":
        raise InputError(f"{where}: not a .npy array (no NUMPY header)")
    major = magic[6]
    width = {1: 2, 2: 4, 3: 4}.get(major)
    if width is None:
        raise InputError(f"{where}: .npy format version {major} is not known")
    raw = fh.read(width)
    if len(raw) < width:
        raise InputError(f"{where}: the .npy header is cut short")
    length = struct.unpack("<H" if width == 2 else "<I", raw)[0]
    if length > 10000:
        raise InputError(f"{where}: the .npy header claims {length} bytes; not an array written by numpy")
    text = fh.read(length)
    try:
        header = ast.literal_eval(text.decode("latin-1"))
        shape, fortran, descr = header["shape"], header["fortran_order"], header["descr"]
        dtype = np.dtype(descr) if isinstance(descr, str) else None
    except (ValueError, SyntaxError, KeyError, TypeError, MemoryError, RecursionError):
        raise InputError(f"{where}: the .npy header cannot be read") from None
    if (dtype is None or dtype.hasobject or not isinstance(fortran, bool) or not isinstance(shape, tuple)
            or not all(isinstance(k, int) and not isinstance(k, bool) and k >= 0 for k in shape)):
        raise InputError(f"{where}: the .npy header describes no plain numeric array "
                         f"(dtype {descr!r:.40}, shape {shape!r:.60})")
    return shape, dtype, 8 + width + length


def _nbytes(shape, dtype) -> int:
    count = 1
    for k in shape:
        count *= k
    return count * dtype.itemsize


def load_npy(path, what="array", limit=None):
    """A .npy file whose header's size matches the file (so a header that claims terabytes
    is refused before anything is allocated)."""
    size = regular_file(path, what)
    with open(path, "rb") as fh:
        shape, dtype, offset = npy_header(fh, path)
    need = _nbytes(shape, dtype)
    if need != size - offset:
        raise InputError(f"{path}: the {what}'s header claims shape {shape} of {dtype} ({_size(need)}), but the "
                         f"file holds {_size(max(size - offset, 0))} of data")
    if limit is not None and need > limit:
        raise InputError(f"{path}: the {what} is {_size(need)}, more than the {_size(limit)} allowed")
    return np.load(path, allow_pickle=False)


def open_npz(path, what="archive", limit=None, only=None) -> dict:
    """The members of a .npz archive (those named in ``only``, if given) as arrays, after
    checking each: stored or deflated, the declared sizes within ``limit`` in all (a zip bomb
    is refused from its directory), its .npy header consistent with its size."""
    regular_file(path, what)
    try:
        with zipfile.ZipFile(path) as z:
            infos = [i for i in z.infolist() if only is None or i.filename[:-4] in only]
            total = sum(i.file_size for i in infos)
            if limit is not None and total > limit:
                raise InputError(f"{path}: the {what} unpacks to {_size(total)}, more than the {_size(limit)} "
                                 f"allowed (the memory available)")
            out = {}
            for info in infos:
                name = info.filename
                if not name.endswith(".npy") or info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
                    raise InputError(f"{path}: not a {what} (it holds '{name[:60]}', which is no numpy array)")
                with z.open(info) as fh:
                    shape, dtype, offset = npy_header(fh, f"{path} ({name[:60]})")
                need = _nbytes(shape, dtype)
                if need != info.file_size - offset:
                    raise InputError(f"{path}: member '{name[:60]}' claims shape {shape} of {dtype} "
                                     f"({_size(need)}), but holds {_size(max(info.file_size - offset, 0))}")
                with z.open(info) as fh:
                    out[name[:-4]] = np.lib.format.read_array(fh, allow_pickle=False)
            return out
    except InputError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, ValueError, NotImplementedError) as exc:
        raise InputError(f"{path}: not a {what} (not a readable .npz archive: {str(exc)[:120]})") from None
    except OSError as exc:
        raise InputError(f"{path}: the {what} cannot be read ({exc.strerror or exc})") from None


# -- images ----------------------------------------------------------------------------

def png_size(path, what="image") -> tuple:
    """(width, height) from a PNG file's header, checked before decoding."""
    regular_file(path, what)
    with open(path, "rb") as fh:
        head = fh.read(24)
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise InputError(f"{path}: not a PNG image (give a grayscale PNG or a .npy array)")
    width, height = struct.unpack(">II", head[16:24])
    if width == 0 or height == 0 or width * height > IMAGE_PIXELS:
        raise InputError(f"{path}: a PNG of {width} x {height} pixels; at most {IMAGE_PIXELS:,} pixels are read")
    return width, height
