"""Sinks: particles that enter a kill volume, or leave the domain, are removed."""
from fisxkit import hookimpl
from fisxkit.spec import ControllerSpec, Param


@hookimpl
def fisxkit_plugins():
    return [ControllerSpec(
        name="sink", kernel="fisxkit_plugins.kernels.sink:Sink", at=("end-of-step",),
        doc="After each step, removes the free particles whose centre is inside the box (remove: inside, a kill "
            "volume) or outside it (remove: outside, the domain bounds). Particles of structures (used by a "
            "binder, face or cylinder) and fixed ones are never removed.",
        params=(Param("min", "vec3", unit="m", doc="lower corner of the box"),
                Param("max", "vec3", unit="m", doc="upper corner of the box"),
                Param("remove", "choice", "inside", choices=("inside", "outside"),
                      doc="inside: a kill volume; outside: the domain bounds"),
                Param("materials", "list", None, doc="only particles of these materials (default all)")),
        reads=("position",))]
