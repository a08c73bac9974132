"""Wall friction: the skin friction of a fluid sliding along faces and cylinders."""
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, FieldSpec, Param


@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(
        name="wall-friction", form="pair", phase=1, shadows=True, between_particles=False,
        kernel="fisxkit_plugins.kernels.wall_friction",
        doc="F_A = -(C_f / 2) (m_A / (2 r_A)) |v_t| v_t while particle A touches a face or cylinder (gap < 0): "
            "the wall shear stress (1/2) rho C_f |v_t|^2 of a layer of depth 2 r_A on its footprint, v_t the "
            "tangential relative velocity, m_A the particle's mass (whatever the wall's), C_f the geometry's "
            "field 'skin_friction' at the shadow. Acts only through shadows: never between two particles, "
            "nor between two cylinders.",
        params=(Param("skin_friction", "float", 0.005, "", "default of the per-particle skin-friction "
                      "coefficient C_f (Fanning); a contact takes the geometry's value", min=0),),
        fields=(FieldSpec("skin_friction", (), 0.005, "", "skin-friction coefficient C_f of a wall", min=0),),
        reads=("position", "velocity", "radius", "inv_mass", "skin_friction"), writes=("force",))]
