"""Contact repulsion between overlapping particles (the paper's rigid body repulsion)."""
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, Param


@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(
        name="repulsion", form="pair", phase=1, shadows=True, kernel="fisxkit_plugins.kernels.repulsion",
        doc="Penalty on the overlap r_A + r_B - d (linear or Hertzian) plus a normal dashpot set by a "
            "restitution coefficient (exact for the linear law).",
        params=(
            Param("stiffness", "float", 1.0e4, "N/m (linear), N/m^1.5 (hertz)", "penalty stiffness k",
                  min=0, open_min=True),
            Param("restitution", "float", 0.5, "", "normal restitution e: 1 elastic, 0 no rebound", min=0, max=1),
            Param("law", "choice", "linear", choices=("linear", "hertz"),
                  doc="force k*overlap (linear) or k*overlap^1.5 (hertz)"),
        ),
        reads=("position", "velocity", "radius", "inv_mass"), writes=("force",))]
