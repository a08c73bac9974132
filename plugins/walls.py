"""Walls: an axis-aligned box that keeps particles in."""
from fisxkit import hookimpl
from fisxkit.spec import ControllerSpec, Param


@hookimpl
def fisxkit_plugins():
    return [ControllerSpec(
        name="walls", kernel="fisxkit_plugins.kernels.walls:Walls", at=("end-of-step",),
        doc="After each step, a particle centre outside the box is clamped to the wall and its "
            "velocity component into the wall reflected (elastic walls).",
        params=(Param("min", "vec3", unit="m", doc="lower corner of the box"),
                Param("max", "vec3", unit="m", doc="upper corner of the box")),
        reads=("position", "velocity"), writes=("position", "velocity"))]
