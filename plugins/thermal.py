"""Thermal coupling: conservative heat exchange between nearby particles."""
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, FieldSpec, Output, Param


@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(
        name="thermal", form="pair", phase=1, shadows=True, kernel="fisxkit_plugins.kernels.thermal",
        doc="Within d < 2 (r_A + r_B) heat flows at q = g (T_B - T_A), g = (g_A + g_B)/2; "
            "dT_A/dt = q / c_A, dT_B/dt = -q / c_B, so sum c T is conserved. Fixed particles keep "
            "their temperature when hold_fixed is true (heaters, cold substrates).",
        params=(
            Param("temperature", "float", 293.15, "K", "default of the temperature field", min=0, open_min=True),
            Param("heat_capacity", "float", 1.0, "J/K", "default heat capacity c per particle", min=0, open_min=True),
            Param("conductance", "float", 1.0, "W/K", "default exchange rate g per particle", min=0),
            Param("hold_fixed", "bool", True, doc="fixed particles hold their temperature"),
        ),
        fields=(FieldSpec("temperature", (), 293.15, "K", min=0, open_min=True),
                FieldSpec("heat_capacity", (), 1.0, "J/K", min=0, open_min=True),
                FieldSpec("conductance", (), 1.0, "W/K", min=0),
                FieldSpec("heat", (), 0.0, "W", "heat flowing in, accumulated every step")),
        outputs=(Output("heat", (), "opposite"),), advances=("temperature",),
        reads=("position", "radius", "temperature", "conductance", "heat_capacity", "inv_mass"),
        writes=("heat", "temperature"))]
