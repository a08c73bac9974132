"""Colour maps (as control points, built into a vtkLookupTable) and the categorical palette."""
from __future__ import annotations

import numpy as np

# control points sampled from matplotlib's maps (viridis, inferno) and Moreland's cool-to-warm
COLORMAPS = {
    "viridis": ((0.267, 0.005, 0.329), (0.283, 0.141, 0.458), (0.254, 0.265, 0.530), (0.207, 0.372, 0.553),
                (0.164, 0.471, 0.558), (0.128, 0.567, 0.551), (0.135, 0.659, 0.518), (0.267, 0.749, 0.441),
                (0.478, 0.821, 0.318), (0.741, 0.873, 0.150), (0.993, 0.906, 0.144)),
    "inferno": ((0.001, 0.000, 0.014), (0.087, 0.045, 0.225), (0.258, 0.039, 0.406), (0.416, 0.090, 0.433),
                (0.578, 0.148, 0.404), (0.735, 0.216, 0.330), (0.865, 0.317, 0.226), (0.954, 0.469, 0.099),
                (0.988, 0.645, 0.040), (0.964, 0.844, 0.273), (0.988, 0.998, 0.645)),
    "cool-warm": ((0.230, 0.299, 0.754), (0.865, 0.865, 0.865), (0.706, 0.016, 0.150)),
}
# categorical colours (material and node indices), after matplotlib's tab10
PALETTE = ((0.122, 0.467, 0.706), (1.000, 0.498, 0.055), (0.173, 0.627, 0.173), (0.839, 0.153, 0.157),
           (0.580, 0.404, 0.741), (0.549, 0.337, 0.294), (0.890, 0.467, 0.761), (0.498, 0.498, 0.498),
           (0.737, 0.741, 0.133), (0.090, 0.745, 0.812))
FIXED = (0.62, 0.62, 0.64)  # fixed particles and fixed geometry
FREE_GEOMETRY = (0.86, 0.58, 0.36)  # faces and cylinders that move (cloth, chains)
SHADOW = (0.15, 0.35, 1.0)  # shadow particles (the paper's blue ones)
WATER = (0.35, 0.6, 0.9)  # a fluid surface with nothing to colour it by


def lookup_table(name, low, high, n=256):
    """A vtkLookupTable of ``n`` colours over [low, high]."""
    from vtkmodules.vtkCommonCore import vtkLookupTable
    from vtkmodules.vtkRenderingCore import vtkColorTransferFunction

    points = COLORMAPS[name]
    ctf = vtkColorTransferFunction()
    ctf.SetColorSpaceToDiverging() if name == "cool-warm" else ctf.SetColorSpaceToRGB()
    for x, rgb in zip(np.linspace(0.0, 1.0, len(points)), points):
        ctf.AddRGBPoint(x, *rgb)
    lut = vtkLookupTable()
    lut.SetNumberOfTableValues(n)
    for i in range(n):
        lut.SetTableValue(i, *ctf.GetColor(i / (n - 1)), 1.0)
    lut.SetTableRange(low, high)
    lut.Build()
    return lut


def categorical_table(values):
    """An indexed vtkLookupTable: one palette colour per distinct integer of ``values``, annotated."""
    from vtkmodules.vtkCommonCore import vtkLookupTable, vtkVariant

    lut = vtkLookupTable()
    lut.IndexedLookupOn()
    values = sorted({int(v) for v in values})
    lut.SetNumberOfTableValues(max(len(values), 1))
    for i, v in enumerate(values):
        lut.SetTableValue(i, *PALETTE[v % len(PALETTE)], 1.0)
        lut.SetAnnotation(vtkVariant(float(v)), str(v))
    return lut
