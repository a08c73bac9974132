"""VTK XML PolyData (.vtp) and ParaView collection (.pvd) files, written without VTK.

Points carry every state field as point data; each particle is a vertex cell, binders and
cylinders are line cells, faces are polygon cells. The cell array ``cell_kind`` tells them
apart (0 particle, 1 binder, 2 cylinder, 3 face), so ParaView's Threshold filter can show each
on its own. Field data holds ``TimeValue``, ``step`` and string arrays of names (the material
names and node paths that the ``material`` and ``node`` integers index).

Every array lives in one raw ``<AppendedData>`` block (little endian, UInt64 headers). With
``compress`` each array is VTK's zlib layout: the number of blocks, the block size, the last
block's size (0 when full), each block's compressed size, then the blocks; without, the byte
count then the bytes. A string array's bytes are its strings, each ended by a NUL.
"""
from __future__ import annotations

import os
import zlib
from pathlib import Path

import numpy as np

_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.float32): "Float32", np.dtype(np.int64): "Int64",
          np.dtype(np.int32): "Int32", np.dtype(np.uint8): "UInt8"}
SKIP_FIELDS = ("inv_mass",)
CELL_KINDS = {"particle": 0, "binder": 1, "cylinder": 2, "face": 3}
BLOCK = 32768  # uncompressed bytes per zlib block, VTK's own
ZLIB_LEVEL = 1  # fastest: higher levels cost several times the time for a few per cent (docs/scene-format.md)


class _Appended:
    """The appended data: each array's encoded bytes, and where each starts."""

    def __init__(self, compress):
        self.compress = compress
        self.parts = []
        self.size = 0

    def add(self, raw: bytes) -> int:
        if self.compress:
            blocks = [zlib.compress(raw[i:i + BLOCK], ZLIB_LEVEL) for i in range(0, len(raw), BLOCK)]
            header = np.array([len(blocks), BLOCK, len(raw) % BLOCK, *map(len, blocks)], "<u8").tobytes()
        else:
            blocks, header = [raw], np.uint64(len(raw)).astype("<u8").tobytes()
        offset = self.size
        self.parts += [header, *blocks]
        self.size += len(header) + sum(map(len, blocks))
        return offset

    def array(self, name, values, tuples=False) -> str:
        """A DataArray of ``values`` (``tuples``: with NumberOfTuples, as field data needs)."""
        values = np.ascontiguousarray(values)
        if values.dtype == np.bool_:
            values = values.astype(np.uint8)
        ncomp = values.shape[1] if values.ndim == 2 else 1
        offset = self.add(values.astype(values.dtype.newbyteorder("<"), copy=False).tobytes())
        count = f' NumberOfTuples="{len(values)}"' if tuples else ""
        return (f'<DataArray type="{_TYPES[values.dtype]}" Name="{name}" NumberOfComponents="{ncomp}"{count} '
                f'format="appended" offset="{offset}"/>')

    def strings(self, name, texts) -> str:
        offset = self.add(b"".join(t.encode() + b"\0" for t in texts))
        return f'<Array type="String" Name="{name}" NumberOfTuples="{len(texts)}" format="appended" offset="{offset}"/>'


def write_vtp(path, state, binders=None, cylinders=None, faces=None, time=None, names=None, compress=True):
    """Write the particles of ``state`` with binder and cylinder lines ((m, 2) index arrays),
    face triangles ((m, 3)) and ``names`` (field data name -> list of strings) to ``path``;
    ``time`` defaults to ``state.time``."""
    n = state.n
    empty2 = np.zeros((0, 2), np.int64)
    binders = empty2 if binders is None else np.asarray(binders, np.int64)
    cylinders = empty2 if cylinders is None else np.asarray(cylinders, np.int64)
    lines = np.concatenate([binders, cylinders])
    faces = np.zeros((0, 3), np.int64) if faces is None else np.asarray(faces, np.int64)
    kinds = np.concatenate([np.zeros(n), np.full(len(binders), 1), np.full(len(cylinders), 2),
                            np.full(len(faces), 3)]).astype(np.uint8)
    data = _Appended(compress)
    field_data = (data.array("TimeValue", np.array([state.time if time is None else time]), tuples=True) +
                  data.array("step", np.array([state.step], np.int64), tuples=True) +
                  "".join(data.strings(key, texts) for key, texts in (names or {}).items()))
    points = data.array("Points", state.position)
    point_data = "".join(data.array(name, arr) for name, arr in state.arrays.items() if name not in SKIP_FIELDS)
    cell_data = data.array("cell_kind", kinds)

    def cells(connectivity, size):
        return (data.array("connectivity", connectivity.ravel()) +
                data.array("offsets", np.arange(size, size * (len(connectivity) + 1), size, dtype=np.int64)))
    verts, line_cells, poly_cells = cells(np.arange(n, dtype=np.int64), 1), cells(lines, 2), cells(faces, 3)
    compressor = ' compressor="vtkZLibDataCompressor"' if compress else ""
    xml = (
        '<?xml version="1.0"?>\n'
        f'<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64"{compressor}>\n'
        f"<PolyData><FieldData>{field_data}</FieldData>\n"
        f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="{len(lines)}" NumberOfStrips="0" '
        f'NumberOfPolys="{len(faces)}">\n'
        f"<Points>{points}</Points>\n"
        f'<PointData Scalars="radius" Vectors="velocity">{point_data}</PointData>\n'
        f'<CellData Scalars="cell_kind">{cell_data}</CellData>\n'
        f"<Verts>{verts}</Verts>\n<Lines>{line_cells}</Lines>\n<Polys>{poly_cells}</Polys>\n"
        '</Piece>\n</PolyData>\n<AppendedData encoding="raw">\n_')
    atomic_write_bytes(path, [xml.encode(), *data.parts, b"\n</AppendedData>\n</VTKFile>\n"])


def write_pvd(path, entries):
    """ParaView time series: ``entries`` are (time, relative file name)."""
    rows = "\n".join(f'    <DataSet timestep="{t!r}" group="" part="0" file="{f}"/>' for t, f in entries)
    atomic_write_text(path, '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" '
                            f'byte_order="LittleEndian">\n  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n')


def atomic_write_bytes(path, chunks):
    """Write ``chunks`` (bytes) to a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    with open(tmp, "wb") as fh:
        fh.writelines(chunks)
    os.replace(tmp, path)


def atomic_write_text(path, text):
    atomic_write_bytes(path, [text.encode()])
