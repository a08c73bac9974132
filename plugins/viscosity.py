"""Viscosity: radial damping of the relative normal velocity near contact (the paper's viscosity)."""
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, FieldSpec, Param


@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(
        name="viscosity", form="pair", phase=1, shadows=True, kernel="fisxkit_plugins.kernels.viscosity",
        doc="F_A = -c_AB v_n w u with w = (1 - gap / s)^2 while gap = d - (r_A + r_B) < s = (r_A + r_B)/2; "
            "c_AB = (c_A + c_B)/2 from the per-particle field 'viscosity'.",
        params=(Param("viscosity", "float", 1.0, "N s/m", "default of the per-particle viscosity field "
                      "(materials and nodes may set it; a controller may drive it)", min=0),),
        fields=(FieldSpec("viscosity", (), 1.0, "N s/m", "damping strength at contact", min=0),),
        reads=("position", "velocity", "radius", "viscosity"), writes=("force",))]
