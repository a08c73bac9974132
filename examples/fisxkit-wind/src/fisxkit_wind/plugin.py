"""Entry module: descriptors only. Nothing here imports numba or a kernel module."""
from fisxkit import hookimpl
from fisxkit.spec import ControllerSpec, DynamicSpec, Param


@hookimpl
def fisxkit_plugins():
    return [
        DynamicSpec(
            name="wind-drag", form="body", kernel="fisxkit_wind.kernels.wind_drag",
            doc="F = c (w - v) on every particle: a linear drag towards the wind velocity w; a free "
                "particle of mass m relaxes to the wind at the rate c/m.",
            params=(Param("wind", "vec3", (0.0, 0.0, 0.0), "m/s", "wind velocity w"),
                    Param("drag", "float", 0.1, "N s/m", "drag coefficient c", min=0)),
            reads=("velocity",), writes=("force",)),
        DynamicSpec(
            name="lennard-jones", form="pair", phase=1, kernel="fisxkit_wind.kernels.lennard_jones",
            doc="F = 24 epsilon / d (2 (sigma/d)^12 - (sigma/d)^6) u for d < cutoff: the Lennard-Jones "
                "force, truncated (not shifted) at the cutoff.",
            params=(Param("epsilon", "float", unit="J", doc="depth of the potential well", min=0, open_min=True),
                    Param("sigma", "float", unit="m", doc="distance at which the potential is zero",
                          min=0, open_min=True),
                    Param("cutoff", "float", unit="m", doc="no force at or beyond this distance (2.5 sigma is usual)",
                          min=0, open_min=True)),
            reads=("position",), writes=("force",)),
        ControllerSpec(
            name="gust", kernel="fisxkit_wind.kernels.gust:Gust", at=("start-of-step",),
            doc="wind-drag's wind is `gust` for the steps that start at a time in [start, end), the "
                "scene's wind before and after.",
            params=(Param("gust", "vec3", unit="m/s", doc="wind velocity during the gust"),
                    Param("start", "float", 0.0, "s", "when the gust begins", min=0),
                    Param("end", "float", unit="s", doc="when it ends (after start)", min=0))),
    ]
