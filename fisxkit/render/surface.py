"""Fluid surface: particles splatted to a density grid, then an isosurface (flying edges).

Each particle adds ``exp(-5 d^2 / R^2)`` (zero beyond ``R``) to a regular grid
(``vtkGaussianSplatter``, summed), with the support ``R = support * r`` (r the particles'
median radius). The isovalue is the density a packed lattice of spacing ``s = 2 r`` has one
radius outside its flat outer layer, the boundary of the particles' cells:

    iso = pi R^2 / (5 s^2) * sum_k (exp(-5 z_k^2 / R^2) - exp(-5)),  z_k = r + k s < R

(each lattice layer at distance ``z_k`` seen as a uniform sheet of ``1/s^2`` particles per
unit area). So the surface encloses about the particles' own volume, ``N s^3``. Flying edges
extracts it; a windowed-sinc filter smooths the grid's facets without shrinking it.
"""
from __future__ import annotations

import math

import numpy as np

SUPPORT = 4.0  # splat support R, in particle radii
CELL = 1.0  # grid spacing, in particle radii
MAX_CELLS = 160  # most grid points along any axis (the spacing grows past it)
SMOOTHING = 15  # windowed-sinc iterations (0: none)


def isovalue(r, support=SUPPORT):
    s, R = 2 * r, support * r
    z = r + s * np.arange(int(math.ceil(R / s)) + 1)
    z = z[z < R]
    return float(math.pi * R * R / (5 * s * s) * np.sum(np.exp(-5 * z * z / (R * R)) - math.exp(-5)))


def extract(points, radii, support=SUPPORT, cell=CELL, max_cells=MAX_CELLS, smoothing=SMOOTHING):
    """The fluid surface of particles at ``points`` ((n, 3)) with ``radii``: a vtkPolyData of
    triangles with normals (empty for no particles)."""
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkPolyData
    from vtkmodules.vtkFiltersCore import vtkFlyingEdges3D, vtkPolyDataNormals, vtkWindowedSincPolyDataFilter
    from vtkmodules.vtkImagingHybrid import vtkGaussianSplatter

    points = np.ascontiguousarray(points, np.float64)
    if len(points) == 0:
        return vtkPolyData()
    r = float(np.median(radii))
    R = support * r
    lo, hi = points.min(axis=0) - R - cell * r, points.max(axis=0) + R + cell * r
    h = max(cell * r, float((hi - lo).max()) / (max_cells - 1))
    dims = np.maximum(np.ceil((hi - lo) / h).astype(int) + 1, 2)
    hi = lo + (dims - 1) * h
    cloud = vtkPolyData()
    vp = vtkPoints()
    vp.SetData(numpy_to_vtk(points, deep=True))
    cloud.SetPoints(vp)
    splat = vtkGaussianSplatter()
    splat.SetInputData(cloud)
    splat.SetModelBounds(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2])
    splat.SetSampleDimensions(*(int(d) for d in dims))
    splat.SetRadius(R / float((hi - lo).max()))  # a fraction of the longest side
    splat.SetExponentFactor(-5.0)
    splat.ScalarWarpingOff()
    splat.NormalWarpingOff()
    splat.SetAccumulationModeToSum()
    splat.CappingOn()
    splat.SetCapValue(0.0)
    contour = vtkFlyingEdges3D()
    contour.SetInputConnection(splat.GetOutputPort())
    contour.SetValue(0, isovalue(r, support))
    contour.ComputeNormalsOff()
    contour.ComputeGradientsOff()
    contour.ComputeScalarsOff()
    contour.Update()
    if contour.GetOutput().GetNumberOfPoints() == 0:
        return vtkPolyData()  # particles too sparse for a surface (the smoother would warn)
    last = contour
    if smoothing:
        smooth = vtkWindowedSincPolyDataFilter()
        smooth.SetInputConnection(contour.GetOutputPort())
        smooth.SetNumberOfIterations(smoothing)
        smooth.SetPassBand(0.1)
        smooth.NormalizeCoordinatesOn()
        smooth.BoundarySmoothingOff()
        smooth.FeatureEdgeSmoothingOff()
        last = smooth
    normals = vtkPolyDataNormals()
    normals.SetInputConnection(last.GetOutputPort())
    normals.SplittingOff()
    normals.ConsistencyOn()
    normals.Update()
    out = vtkPolyData()
    out.ShallowCopy(normals.GetOutput())
    return out


def write(path, poly, time=None):
    """Write a surface as a .vtp (binary, compressed), with its time as field data."""
    from vtkmodules.vtkCommonCore import vtkDoubleArray
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    if time is not None:
        t = vtkDoubleArray()
        t.SetName("TimeValue")
        t.InsertNextValue(time)
        poly.GetFieldData().AddArray(t)
    w = vtkXMLPolyDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(poly)
    w.SetDataModeToBinary()
    w.SetCompressorTypeToLZ4()  # several times faster than zlib to write; ParaView reads it
    if not w.Write():
        raise OSError(f"cannot write {path}")
