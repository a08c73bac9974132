"""Actors for one frame and an off-screen window to draw them in.

Free particles are spheres of their radius coloured by the chosen field (or the fluid is one
extracted surface); fixed particles are coloured by it too when it is theirs (temperature,
material: a heated wall shows its heating), grey for a field of motion, which they do not
have (speed, velocity); faces are shaded triangles with
normals, cylinders tubes of their particles' radius, binders (optionally) thin lines;
particles that are vertices of faces or cylinders are drawn as that geometry, not as spheres.
Shadow particles on faces and cylinders are optional (see :mod:`fisxkit.render.shadows`).
"""
from __future__ import annotations

import numpy as np

from . import camera as cam
from .colors import FIXED, FREE_GEOMETRY, SHADOW, WATER, categorical_table, lookup_table
from .frame import CATEGORICAL, MOTION, unit
from .probe import prefer_egl, require


def _vtk():
    prefer_egl()
    import vtkmodules.vtkRenderingFreeType  # noqa: F401  (text of the colour bar)
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the render window factory)


def _points(xyz, arrays=None):
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkPolyData

    poly = vtkPolyData()
    p = vtkPoints()
    p.SetData(numpy_to_vtk(np.ascontiguousarray(xyz, np.float64), deep=True))
    poly.SetPoints(p)
    for name, values in (arrays or {}).items():
        a = numpy_to_vtk(np.ascontiguousarray(values, np.float64), deep=True)
        a.SetName(name)
        poly.GetPointData().AddArray(a)
    return poly


def _cells(ids):
    from vtkmodules.util.numpy_support import numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonDataModel import vtkCellArray

    ids = np.ascontiguousarray(ids, np.int64)
    cells = vtkCellArray()
    offsets = np.arange(0, ids.size + 1, ids.shape[1], dtype=np.int64)
    cells.SetData(numpy_to_vtkIdTypeArray(offsets, deep=True), numpy_to_vtkIdTypeArray(ids.ravel(), deep=True))
    return cells


def _faces_mapper(frame, faces):
    """Shaded triangles with computed normals (edges sharper than 45 degrees stay sharp)."""
    from vtkmodules.vtkFiltersCore import vtkPolyDataNormals
    from vtkmodules.vtkRenderingCore import vtkPolyDataMapper
    poly = _points(frame.points)
    poly.SetPolys(_cells(faces))
    normals = vtkPolyDataNormals()
    normals.SetInputData(poly)
    normals.SetFeatureAngle(45.0)
    m = vtkPolyDataMapper()
    m.SetInputConnection(normals.GetOutputPort())
    m.ScalarVisibilityOff()
    return m


def _tubes_mapper(frame, cylinders):
    """Tubes whose radius follows their particles' radii."""
    from vtkmodules.vtkFiltersCore import vtkTubeFilter
    from vtkmodules.vtkRenderingCore import vtkPolyDataMapper
    poly = _points(frame.points, {"radius": frame.arrays["radius"]})
    poly.GetPointData().SetActiveScalars("radius")
    poly.SetLines(_cells(cylinders))
    tube = vtkTubeFilter()
    tube.SetInputData(poly)
    tube.SetVaryRadiusToVaryRadiusByAbsoluteScalar()
    tube.SetNumberOfSides(12)
    tube.CappingOn()
    m = vtkPolyDataMapper()
    m.SetInputConnection(tube.GetOutputPort())
    m.ScalarVisibilityOff()
    return m


def _actor(mapper, color=None, opacity=1.0, specular=0.0, ambient=0.0):
    """An actor; geometry gets some ambient light so faces seen edge-on by the headlight are
    not black (particles get none: a sphere's centre then shows its colour map colour exactly)."""
    from vtkmodules.vtkRenderingCore import vtkActor
    a = vtkActor()
    a.SetMapper(mapper)
    prop = a.GetProperty()
    if color is not None:
        prop.SetColor(*color)
    prop.SetOpacity(opacity)
    prop.SetSpecular(specular)
    prop.SetSpecularPower(30)
    prop.SetAmbient(ambient)
    return a


class FrameRenderer:
    """Draws frames off-screen with fixed options, colour range and framing bounds."""

    def __init__(self, options, value_range, bounds, categories=()):
        require()
        _vtk()
        from vtkmodules.vtkRenderingCore import vtkRenderer, vtkRenderWindow

        self.options = options
        self.field = options["field"]
        w, h = options["size"]
        self.window = vtkRenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetSize(int(w), int(h))
        self.window.SetMultiSamples(0)
        self.renderer = vtkRenderer()
        self.renderer.SetBackground(*options["background"])
        self.window.AddRenderer(self.renderer)
        self.timings = {"draw": 0.0}
        self.update(value_range, bounds, categories)

    def update(self, value_range, bounds, categories=()):
        """A new colour range (or set of categories) and framing bounds."""
        self.range = value_range
        self.bounds = np.asarray(bounds, float)
        if self.field in CATEGORICAL:
            self.lut = categorical_table(categories)
        else:
            self.lut = lookup_table(self.options["colormap"], *value_range)
        self.bar = self._scalar_bar()

    def _scalar_bar(self):
        from vtkmodules.vtkRenderingAnnotation import vtkScalarBarActor
        bar = vtkScalarBarActor()
        bar.SetLookupTable(self.lut)
        u = unit(self.field)
        bar.SetTitle(f"{self.field}\n({u})" if u else self.field)
        bar.SetNumberOfLabels(5)
        bar.SetPosition(0.9, 0.1)
        bar.SetWidth(0.08)
        bar.SetHeight(0.8)
        bar.SetBarRatio(0.3)
        bar.UnconstrainedFontSizeOn()
        text = (0.0, 0.0, 0.0) if sum(self.options["background"]) > 1.5 else (1.0, 1.0, 1.0)
        size = max(6, round(self.options["size"][1] / 36))  # text scales with the picture
        for p in (bar.GetTitleTextProperty(), bar.GetLabelTextProperty(), bar.GetAnnotationTextProperty()):
            p.SetColor(*text)
            p.SetFontSize(size)
            p.ShadowOff()
            p.ItalicOff()
        bar.GetTitleTextProperty().SetFontSize(round(size * 1.15))
        bar.SetLabelFormat("%-6.4g")
        return bar

    # -- actors ---------------------------------------------------------------------
    def _spheres(self, xyz, radius, values=None, color=None, opacity=1.0):
        from vtkmodules.vtkFiltersSources import vtkSphereSource
        from vtkmodules.vtkRenderingCore import vtkGlyph3DMapper

        arrays = {"radius": radius}
        if values is not None:
            arrays["value"] = values
        poly = _points(xyz, arrays)
        res = 12 if len(xyz) < 2000 else 8  # llvmpipe draws about 20 M triangles/s: fewer for many
        sphere = vtkSphereSource()
        sphere.SetRadius(1.0)
        sphere.SetThetaResolution(res)
        sphere.SetPhiResolution(max(res * 3 // 4, 6))
        m = vtkGlyph3DMapper()
        m.SetInputData(poly)
        m.SetSourceConnection(sphere.GetOutputPort())
        m.SetScaleArray("radius")
        m.SetScaleModeToScaleByMagnitude()
        m.ScalingOn()
        if values is not None:
            self._colour_by(m, "value")
        else:
            m.ScalarVisibilityOff()
        return _actor(m, color, opacity)

    def _colour_by(self, mapper, name):
        mapper.SetScalarModeToUsePointFieldData()
        mapper.SelectColorArray(name)
        mapper.SetLookupTable(self.lut)
        mapper.SetUseLookupTableScalarRange(True)
        mapper.ScalarVisibilityOn()

    def _surface_actor(self, poly, frame, fluid):
        """The extracted surface, coloured by the field of the fluid particles near each vertex."""
        from vtkmodules.vtkFiltersPoints import vtkGaussianKernel, vtkPointInterpolator
        from vtkmodules.vtkRenderingCore import vtkPolyDataMapper

        m = vtkPolyDataMapper()
        if poly.GetNumberOfPoints():
            interp = vtkPointInterpolator()
            interp.SetInputData(poly)
            interp.SetSourceData(_points(frame.points[fluid], {"value": frame.values(self.field)[fluid]}))
            kernel = vtkGaussianKernel()  # a smooth blend of the particles within 3 radii
            kernel.SetKernelFootprintToRadius()
            kernel.SetRadius(3.0 * float(np.median(frame.arrays["radius"][fluid])))
            interp.SetKernel(kernel)
            interp.SetNullPointsStrategyToClosestPoint()
            interp.Update()
            m.SetInputData(interp.GetOutput())
            self._colour_by(m, "value")
        else:
            m.SetInputData(poly)
        return _actor(m, WATER, specular=0.3)

    def actors(self, frame, surface=None):
        """Every actor of ``frame``; ``surface``: its extracted fluid surface, drawn instead of the
        free particles' spheres."""
        from vtkmodules.vtkRenderingCore import vtkPolyDataMapper

        o = self.options
        out = []
        fixed = frame.fixed
        geometry = frame.geometry_vertices()
        radius = frame.arrays["radius"]
        free = ~fixed & ~geometry
        values = frame.values(self.field)
        if surface is not None:
            out.append(self._surface_actor(surface, frame, free))
        elif free.any():
            out.append(self._spheres(frame.points[free], radius[free], values[free]))
        still = fixed & ~geometry
        if still.any():
            out.append(self._spheres(frame.points[still], radius[still], None if self.field in MOTION else values[still],
                                     color=FIXED, opacity=o["fixed_opacity"]))
        # faces and cylinders: fixed ones grey, moving ones (a model, a blanket) tan
        for colour, still in ((FIXED, True), (FREE_GEOMETRY, False)):
            for cells, make in ((frame.faces, _faces_mapper), (frame.cylinders, _tubes_mapper)):
                part = cells[fixed[cells].all(axis=1) == still] if len(cells) else cells
                if len(part):
                    out.append(_actor(make(frame, part), colour, specular=0.15, ambient=0.25))
        if o["binders"] and len(frame.binders):
            poly = _points(frame.points)
            poly.SetLines(_cells(frame.binders))
            m = vtkPolyDataMapper()
            m.SetInputData(poly)
            m.ScalarVisibilityOff()
            a = _actor(m, (0.25, 0.25, 0.25))
            a.GetProperty().SetLineWidth(1.0)
            a.GetProperty().LightingOff()
            out.append(a)
        if o["shadows"] and (len(frame.faces) or len(frame.cylinders)):
            from .shadows import shadows
            where, r = shadows(frame)
            if len(where):
                out.append(self._spheres(where, r, color=SHADOW))
        return out

    # -- drawing --------------------------------------------------------------------
    def place_camera(self, angle=0.0):
        w, h = self.options["size"]
        # framed in the left 80 % of the width: the colour bar takes the right edge
        position, focal, up = cam.placement(self.options["camera"], self.bounds, 0.8 * w / h)
        if angle:
            position = cam.orbit(position, focal, up, angle)
        cam.apply(self.renderer.GetActiveCamera(), position, focal, up)

    def draw(self, frame, surface=None, angle=0.0):
        """Draw ``frame`` and return the picture as an (h, w, 3) uint8 array, top row first."""
        import time
        t0 = time.perf_counter()
        self.renderer.RemoveAllViewProps()
        for a in self.actors(frame, surface):
            self.renderer.AddActor(a)
        self.renderer.AddViewProp(self.bar)
        self.place_camera(angle)
        self.renderer.ResetCameraClippingRange()
        self.window.Render()
        image = self.grab()
        self.timings["draw"] += time.perf_counter() - t0
        return image

    def grab(self):
        from vtkmodules.util.numpy_support import vtk_to_numpy
        from vtkmodules.vtkRenderingCore import vtkWindowToImageFilter

        grab = vtkWindowToImageFilter()
        grab.SetInput(self.window)
        grab.ShouldRerenderOff()  # draw() has just rendered
        grab.SetInputBufferTypeToRGB()
        grab.ReadFrontBufferOff()
        grab.Update()
        img = grab.GetOutput()
        w, h, _ = img.GetDimensions()
        return vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, 3)[::-1].copy()

    def project(self, xyz):
        """Pixel (column, row from the top) of world points, with the current camera."""
        h = self.window.GetSize()[1]
        out = []
        for p in np.atleast_2d(xyz):
            self.renderer.SetWorldPoint(*p, 1.0)
            self.renderer.WorldToDisplay()
            x, y, _ = self.renderer.GetDisplayPoint()
            out.append((x, h - 1 - y))
        return np.array(out)

    def colour(self, value):
        """The colour map's 8-bit RGB for ``value``."""
        rgb = [0.0, 0.0, 0.0]
        self.lut.GetColor(value, rgb)
        return np.round(np.array(rgb) * 255)


def write_png(path, image):
    """Write an (h, w, 3) uint8 array, top row first."""
    from vtkmodules.util.numpy_support import numpy_to_vtk
    from vtkmodules.vtkCommonDataModel import vtkImageData
    from vtkmodules.vtkIOImage import vtkPNGWriter

    h, w, _ = image.shape
    data = vtkImageData()
    data.SetDimensions(w, h, 1)
    arr = numpy_to_vtk(np.ascontiguousarray(image[::-1]).reshape(-1, 3), deep=True)
    data.GetPointData().SetScalars(arr)
    writer = vtkPNGWriter()
    writer.SetFileName(str(path))
    writer.SetInputData(data)
    writer.Write()
