"""Binders: damped springs between particle pairs (the paper's particle binders)."""
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, Param

_K = Param("stiffness", "float", 1.0e3, "N/m", "spring constant k", min=0)
_C = Param("damping", "float", 1.0, "N s/m", "dashpot c on the rate of stretch", min=0)


@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(
        name="binders", form="bond", table="binders", kernel="fisxkit_plugins.kernels.binders",
        doc="F_A = -(k s + c ds/dt) u with s = d - R; R is the length at creation unless given.",
        params=(_K, _C),
        component=(
            Param("connect", "choice", "within", choices=("within", "lattice", "edges", "pairs"),
                  doc="within: every pair closer than distance; lattice: grid neighbours of a cubic "
                      "block; edges: the edges of the node's faces and cylinders; pairs: the listed index pairs"),
            Param("distance", "float", None, "m", "within: connect pairs closer than this "
                  "(default 3 x the mean particle radius)", min=0, open_min=True),
            Param("diagonals", "bool", True, doc="lattice: also connect face and body diagonals (shear stiffness)"),
            Param("pairs", "list", None, doc="pairs: [[a, b], ...] particle indices within the node"),
            Param("rest", "float", None, "m", "rest length of every binder; default the length at creation",
                  min=0),
            _K, _C),
        reads=("position", "velocity"), writes=("force",))]
