"""Attraction: pseudo-density relaxation for fluids (cohesion, droplets, surface tension)."""
from fisxkit import hookimpl
from fisxkit.spec import FORCE, DynamicSpec, FieldSpec, Output, Param, Stage


@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(
        name="attraction", form="pair", kernel="fisxkit_plugins.kernels.attraction",
        doc="Two phases: the pseudo-density D_A = sum (1 - d/h)^2 over neighbours within h, then "
            "F_A = k ((D_A - D0) + (D_B - D0)) / 2 (1 - d/h) u: above the rest density D0 pairs push "
            "apart, below it they pull together (cohesion).",
        params=(
            Param("range", "float", unit="m", doc="sampling radius h", min=0, open_min=True),
            Param("stiffness", "float", 10.0, "N", "k: force per unit of density difference", min=0),
            Param("rest_density", "float", doc="D0, in the units of D (a count weighted by (1 - d/h)^2)",
                  min=0)),
        stages=(Stage(0, "density", "reach", (Output("pseudo_density", (), "equal"),)),
                Stage(1, "pair", "reach", (FORCE,))),
        fields=(FieldSpec("pseudo_density", (), 0.0, "", "sum over neighbours of (1 - d/h)^2"),),
        reads=("position", "pseudo_density"), writes=("pseudo_density", "force"))]
