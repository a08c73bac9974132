"""Temperature boundary: hold selected particles at a temperature (a heater, a cold substrate)."""
from fisxkit import hookimpl
from fisxkit.selection import PARAMS as SELECT
from fisxkit.spec import ControllerSpec, Param


@hookimpl
def fisxkit_plugins():
    return [ControllerSpec(
        name="hold-temperature", kernel="fisxkit_plugins.kernels.hold_temperature:HoldTemperature",
        at=("start-of-step", "end-of-step"),
        doc="Sets the selected particles' temperature before the force pass and after the step, so they act "
            "as a reservoir: heat flows between them and their neighbours through the thermal dynamic.",
        params=SELECT + (Param("temperature", "signal", unit="K", doc="the held temperature (a number or a "
                                                                       "time function)", min=0, open_min=True),),
        reads=("temperature",), writes=("temperature",))]
