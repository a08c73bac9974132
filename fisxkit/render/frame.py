"""One written frame (``frames/frame_NNNNN.vtp``) as NumPy arrays, and the fields it can be
coloured by. Each frame is read on its own: the particle count may change between frames."""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

DERIVED = {"speed": ("velocity", "m/s")}  # name: (the vector it is the magnitude of, unit)
CATEGORICAL = ("material", "node")
MOTION = ("speed", "velocity")  # fields fixed particles do not have (they never move): drawn grey


@dataclass
class Frame:
    path: Path
    number: int
    time: float
    points: np.ndarray  # (n, 3)
    arrays: dict = field(default_factory=dict)  # point data by name
    field_data: dict = field(default_factory=dict)  # TimeValue, step; material_names, node_paths (strings)
    binders: np.ndarray = None  # (m, 2) particle indices
    cylinders: np.ndarray = None  # (m, 2)
    faces: np.ndarray = None  # (m, 3)

    @property
    def n(self):
        return len(self.points)

    def fields(self) -> list:
        """Every name :meth:`values` accepts."""
        return sorted(set(self.arrays) | {d for d, (src, _) in DERIVED.items() if src in self.arrays})

    def values(self, name) -> np.ndarray:
        """One value per particle: the point array, the magnitude of a vector, or ``speed``."""
        if name in DERIVED and DERIVED[name][0] in self.arrays:
            return np.linalg.norm(self.arrays[DERIVED[name][0]], axis=1)
        if name not in self.arrays:
            raise ValueError(f"unknown field '{name}'; {self.path} has: {', '.join(self.fields())}")
        a = self.arrays[name]
        return np.linalg.norm(a, axis=1) if a.ndim == 2 else a.astype(np.float64)

    @property
    def fixed(self) -> np.ndarray:
        return self.arrays["fixed"].astype(bool) if "fixed" in self.arrays else np.zeros(self.n, bool)

    def geometry_vertices(self) -> np.ndarray:
        """Particles that are vertices of faces or ends of cylinders: drawn as the surface or tube."""
        mask = np.zeros(self.n, bool)
        mask[self.faces.ravel()] = True
        mask[self.cylinders.ravel()] = True
        return mask


FRAME_NAME = re.compile(r"frame_(\d+)\.vtp$")


def frame_number(path) -> int:
    m = FRAME_NAME.search(Path(path).name)
    return int(m.group(1)) if m else 0


def read(path) -> Frame:
    """Read a fisxkit .vtp frame (cells told apart by ``cell_kind``)."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    path = Path(path)
    reader = vtkXMLPolyDataReader()
    if not reader.CanReadFile(str(path)):
        raise ValueError(f"{path}: not a readable .vtp file")
    reader.SetFileName(str(path))
    reader.Update()
    poly = reader.GetOutput()
    points = vtk_to_numpy(poly.GetPoints().GetData()).astype(np.float64) if poly.GetPoints() else np.zeros((0, 3))
    pd = poly.GetPointData()
    arrays = {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)) for i in range(pd.GetNumberOfArrays())}
    kinds = poly.GetCellData().GetArray("cell_kind")
    kinds = vtk_to_numpy(kinds) if kinds is not None else np.zeros(0, np.uint8)
    lines = _cells(poly.GetLines(), 2)
    line_kinds = kinds[poly.GetNumberOfVerts():poly.GetNumberOfVerts() + len(lines)]
    field_data = _field_data(poly)
    time = field_data.get("TimeValue", ())
    return Frame(path, frame_number(path), float(time[0]) if len(time) else 0.0, points, arrays, field_data,
                 binders=lines[line_kinds == 1], cylinders=lines[line_kinds == 2], faces=_cells(poly.GetPolys(), 3))


def _field_data(poly) -> dict:
    """The frame's field data: TimeValue and step as arrays, the names (material_names,
    node_paths) as tuples of strings."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    fd, out = poly.GetFieldData(), {}
    for i in range(fd.GetNumberOfArrays()):
        a = fd.GetAbstractArray(i)
        out[a.GetName()] = (tuple(a.GetValue(k) for k in range(a.GetNumberOfValues()))
                            if a.GetDataTypeAsString() == "string" else vtk_to_numpy(a))
    return out


def _cells(cells, k) -> np.ndarray:
    from vtkmodules.util.numpy_support import vtk_to_numpy
    if cells is None or cells.GetNumberOfCells() == 0:
        return np.zeros((0, k), np.int64)
    return vtk_to_numpy(cells.GetConnectivityArray()).astype(np.int64).reshape(-1, k)


def unit(name) -> str:
    """The unit of a field, from the core fields and the installed plugins' field specs."""
    if name in DERIVED:
        return DERIVED[name][1]
    from ..state import CORE_FIELDS
    for f in CORE_FIELDS:
        if f.name == name:
            return f.unit
    from ..registry import registry
    for spec in registry().all():
        for f in getattr(spec, "fields", ()) or ():
            if f.name == name:
                return f.unit
    return ""
