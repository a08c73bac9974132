"""Vectored impulses: a force or impulse on selected particles along a direction fixed in the
world or turning with the body (the paper's propulsion of the winged model)."""
from fisxkit import hookimpl
from fisxkit.selection import PARAMS as SELECT
from fisxkit.spec import ControllerSpec, Param


@hookimpl
def fisxkit_plugins():
    return [ControllerSpec(
        name="impulse", kernel="fisxkit_plugins.kernels.impulse:Impulse", at=("before-drift", "end-of-step"),
        doc="Each step adds to the selected free particles' velocities the exact integral of the force over the "
            "part of the step inside the active window, shared by `distribute`, so the selection's momentum "
            "changes by exactly the declared impulse. It enters the integrator like any force: all of it before "
            "the drift (semi-implicit Euler), or half before and half after (Verlet, Forest-Ruth). With frame: "
            "body, the direction turns with the frame of three of the selection's particles (frame_ids).",
        params=SELECT + (
            Param("direction", "vec3", doc="direction of the force (in the world at t = 0, for frame: body)"),
            Param("frame", "choice", "world", choices=("world", "body"),
                  doc="world: a fixed direction; body: it turns with the body"),
            Param("frame_ids", "list", None, doc="body: ids of three particles spanning the body's frame "
                  "(default three far-apart particles of the selection)"),
            Param("force", "signal", None, "N", "total force on the selection (a number or a time function)"),
            Param("impulse", "float", None, "N s", "total impulse, spread evenly over `duration`"),
            Param("duration", "float", None, "s", "impulse: how long it acts", min=0, open_min=True),
            Param("start", "float", 0.0, "s", "when it starts acting", min=0),
            Param("stop", "float", None, "s", "force: when it stops (default never)"),
            Param("distribute", "str", "mass", doc="share of each particle: mass (the same acceleration for "
                  "all: a rigid push), equal, or the name of a particle field (e.g. a thrust map)"),
        ),
        reads=("velocity",), writes=("velocity",))]
