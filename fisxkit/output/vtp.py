"""VTK XML PolyData (.vtp) and ParaView collection (.pvd) files, written without VTK.

Points carry every state field as point data (binary, base64, little endian); each particle
is a vertex cell, binders and cylinders are line cells, faces are polygon cells. The cell
array ``cell_kind`` tells them apart (0 particle, 1 binder, 2 cylinder, 3 face), so ParaView's
Threshold filter can show each on its own.
"""
from __future__ import annotations

import base64
import os
from pathlib import Path

import numpy as np

_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.float32): "Float32", np.dtype(np.int64): "Int64",
          np.dtype(np.int32): "Int32", np.dtype(np.uint8): "UInt8"}
SKIP_FIELDS = ("inv_mass",)


def _array(name, values, ncomp=None):
    values = np.ascontiguousarray(values)
    if values.dtype == np.bool_:
        values = values.astype(np.uint8)
    ncomp = ncomp or (values.shape[1] if values.ndim == 2 else 1)
    raw = values.astype(values.dtype.newbyteorder("<"), copy=False).tobytes()
    payload = base64.b64encode(np.uint64(len(raw)).tobytes() + raw).decode("ascii")
    return (f'<DataArray type="{_TYPES[values.dtype]}" Name="{name}" NumberOfComponents="{ncomp}" '
            f'format="binary">{payload}</DataArray>')


CELL_KINDS = {"particle": 0, "binder": 1, "cylinder": 2, "face": 3}


def write_vtp(path, state, binders=None, cylinders=None, faces=None, time=None):
    """Write the particles of ``state`` with binder and cylinder lines ((m, 2) index arrays) and
    face triangles ((m, 3)) to ``path``."""
    n = state.n
    empty2 = np.zeros((0, 2), np.int64)
    binders = empty2 if binders is None else np.asarray(binders, np.int64)
    cylinders = empty2 if cylinders is None else np.asarray(cylinders, np.int64)
    lines = np.concatenate([binders, cylinders])
    faces = np.zeros((0, 3), np.int64) if faces is None else np.asarray(faces, np.int64)
    kinds = np.concatenate([np.zeros(n), np.full(len(binders), 1), np.full(len(cylinders), 2),
                            np.full(len(faces), 3)]).astype(np.uint8)
    point_data = "".join(_array(name, arr) for name, arr in state.arrays.items() if name not in SKIP_FIELDS)
    field_data = f"<FieldData>{_array('TimeValue', np.array([time or state.time]))}</FieldData>"
    verts = (_array("connectivity", np.arange(n, dtype=np.int64)) + _array("offsets", np.arange(1, n + 1, dtype=np.int64)))
    line_cells = (_array("connectivity", lines.ravel()) + _array("offsets", np.arange(2, 2 * len(lines) + 1, 2, dtype=np.int64)))
    poly_cells = (_array("connectivity", faces.ravel()) + _array("offsets", np.arange(3, 3 * len(faces) + 1, 3, dtype=np.int64)))
    xml = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n'
        f"<PolyData>{field_data}\n"
        f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="{len(lines)}" NumberOfStrips="0" '
        f'NumberOfPolys="{len(faces)}">\n'
        f"<Points>{_array('Points', state.position)}</Points>\n"
        f'<PointData Scalars="radius" Vectors="velocity">{point_data}</PointData>\n'
        f"<CellData Scalars=\"cell_kind\">{_array('cell_kind', kinds)}</CellData>\n"
        f"<Verts>{verts}</Verts>\n<Lines>{line_cells}</Lines>\n<Polys>{poly_cells}</Polys>\n"
        "</Piece>\n</PolyData>\n</VTKFile>\n")
    atomic_write_text(path, xml)


def write_pvd(path, entries):
    """ParaView time series: ``entries`` are (time, relative file name)."""
    rows = "\n".join(f'    <DataSet timestep="{t!r}" group="" part="0" file="{f}"/>' for t, f in entries)
    atomic_write_text(path, '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" '
                            f'byte_order="LittleEndian">\n  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n')


def atomic_write_text(path, text):
    path = Path(path)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)
