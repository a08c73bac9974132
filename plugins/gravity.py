"""A uniform gravitational field."""
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, Param


@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(
        name="gravity", form="body", kernel="fisxkit_plugins.kernels.gravity",
        doc="F = m g on every particle (fixed particles do not move, whatever their force).",
        params=(Param("g", "vec3", (0.0, 0.0, -9.81), "m/s^2", "gravitational acceleration"),),
        reads=("mass",), writes=("force",))]
