"""Map each particle's temperature to its viscosity strength, every step."""
import numpy as np

from fisxkit.errors import ParamError, excerpt
from fisxkit.selection import Selection, check as check_selection


class TemperatureViscosity:
    @staticmethod
    def check(params, scene):
        """Parameter checks beyond types, run by scene validation."""
        table, curve = params["table"], params["curve"]
        if (table is None) == (curve is None):
            raise ParamError("table" if table is not None else "curve",
                             "give either a 'table' of [temperature, viscosity] rows or a named 'curve', not both")
        if table is not None:
            try:
                rows = np.asarray(table, dtype=np.float64)
            except (TypeError, ValueError):
                rows = None
            if rows is None or rows.ndim != 2 or rows.shape[1] != 2 or len(rows) < 2 or not np.all(np.isfinite(rows)):
                raise ParamError("table", "table must be a list of at least two [temperature, viscosity] number pairs")
            if np.any(np.diff(rows[:, 0]) <= 0):
                raise ParamError("table", "table temperatures must increase strictly from row to row")
            if np.any(rows[:, 1] < 0):
                raise ParamError("table", "table viscosities must be >= 0")
        else:
            for key in ("reference_viscosity", "reference_temperature"):
                if params[key] is None:
                    raise ParamError("curve", f"curve {excerpt(curve)} needs {key}")
        check_selection({"materials": params["materials"]}, scene)

    def __init__(self, params, ctx):
        self.params = params
        if params["table"] is not None:
            rows = np.asarray(params["table"], dtype=np.float64)
            self.t, self.v = rows[:, 0].copy(), rows[:, 1].copy()
        self.selection = Selection({"materials": params["materials"]})  # follows a changing count

    def viscosity(self, temperature):
        p = self.params
        if p["table"] is not None:
            return np.interp(temperature, self.t, self.v)
        if p["curve"] == "arrhenius":
            return p["reference_viscosity"] * np.exp(p["activation"] * (1.0 / temperature - 1.0 / p["reference_temperature"]))
        return np.maximum(p["reference_viscosity"] * (1.0 - p["slope"] * (temperature - p["reference_temperature"])), 0.0)

    def __call__(self, ctx):
        s = ctx.state
        idx = self.selection(ctx)
        s.viscosity[idx] = self.viscosity(s.temperature[idx])
