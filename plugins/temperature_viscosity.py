"""Temperature to viscosity: hot fluid thins, cooling fluid thickens (the paper's Figs. 35, 36)."""
from fisxkit import hookimpl
from fisxkit.spec import ControllerSpec, Param


@hookimpl
def fisxkit_plugins():
    return [ControllerSpec(
        name="temperature-viscosity", kernel="fisxkit_plugins.kernels.temperature_viscosity:TemperatureViscosity",
        at=("start-of-step",),
        doc="Before each force pass, sets every selected particle's viscosity from its temperature: a "
            "piecewise-linear table (held constant beyond its ends) or a named curve.",
        params=(
            Param("table", "list", None, doc="[[T, viscosity], ...] with T increasing (K, N s/m)"),
            Param("curve", "choice", None, choices=("arrhenius", "linear"),
                  doc="arrhenius: v_ref exp(activation (1/T - 1/T_ref)); linear: v_ref (1 - slope (T - T_ref)), "
                      "floored at 0"),
            Param("reference_viscosity", "float", None, "N s/m", "v_ref of a curve", min=0),
            Param("reference_temperature", "float", None, "K", "T_ref of a curve", min=0, open_min=True),
            Param("activation", "float", 0.0, "K", "arrhenius: E / R", min=0),
            Param("slope", "float", 0.0, "1/K", "linear: relative change per kelvin"),
            Param("materials", "list", None, doc="only particles of these materials (default all)"),
        ),
        reads=("temperature",), writes=("viscosity",))]
