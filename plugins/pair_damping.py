"""Dissipative pair damping within a range (the DPD dissipative term; the fluid-box workload)."""
from fisxkit import hookimpl
from fisxkit.spec import DynamicSpec, Param


@hookimpl
def fisxkit_plugins():
    return [DynamicSpec(
        name="pair-damping", form="pair", phase=1, shadows=True, kernel="fisxkit_plugins.kernels.pair_damping",
        doc="F_A = -c ((v_A - v_B)·u) (1 - d/h) u for d < h: damps relative normal motion, conserves momentum.",
        params=(
            Param("damping", "float", 0.5, "N s/m", "damping coefficient c", min=0),
            Param("range", "float", 2.0, "m", "interaction range h", min=0, open_min=True),
        ),
        reads=("position", "velocity"), writes=("force",))]
