"""Faces, cylinders and cylinder pairs: geometry that acts through projected shadow particles."""
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, Param

_SELF = Param("self_contact", "bool", False,
              doc="also act on particles (and cylinders) of the node the geometry belongs to "
                  "(self-collision of a folding blanket); off: a node never touches its own geometry")
_KERNEL = "fisxkit_plugins.kernels.shadows"


@hookimpl
def fisxkit_plugins():
    return [
        DynamicSpec(
            name="face", form="shadow", table="faces", kernel=_KERNEL, params=(_SELF,),
            doc="Triangles coupled to three particles. A nearby particle meets a shadow particle at the "
                "closest point of the triangle (interior, edge or vertex), with the barycentrically "
                "interpolated radius, velocity and fields; the phase's shadow dynamics (repulsion, "
                "viscosity, thermal, ...) act between them and the shadow's share returns to the three "
                "vertices by the same weights. A contact shared by faces of one mesh counts once.",
            reads=("position", "velocity", "radius"), writes=("force",)),
        DynamicSpec(
            name="cylinder", form="shadow", table="cylinders", kernel=_KERNEL, params=(_SELF,),
            doc="Segments coupled to two particles (radius interpolated along the axis): the shadow sits "
                "at the closest point of the segment, its share returns as (1 - t, t).",
            reads=("position", "velocity", "radius"), writes=("force",)),
        DynamicSpec(
            name="cylinder-cylinder", form="shadow", table="cylinders", kernel=_KERNEL, params=(_SELF,),
            doc="Pairs of segments: the closed-form closest points of two segments (parallel ones "
                "handled) carry two shadows; the shadow dynamics act between them and feed back to all "
                "four particles.",
            reads=("position", "velocity", "radius"), writes=("force",)),
    ]
