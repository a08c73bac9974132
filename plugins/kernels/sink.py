"""Remove the free particles inside (or outside) a box."""
import numpy as np

from fisxkit.selection import check as check_selection

from .walls import check_box


class Sink:
    @staticmethod
    def check(params, scene):
        check_box(params)
        check_selection(params, scene)

    def __init__(self, params, ctx):
        self.lo, self.hi = np.asarray(params["min"]), np.asarray(params["max"])
        self.inside = params["remove"] == "inside"
        self.materials = [ctx.material_names.index(m) for m in params["materials"] or ()]
        self.removed = 0

    def __call__(self, ctx):
        s = ctx.state
        inside = np.all((s.position >= self.lo) & (s.position <= self.hi), axis=1)
        drop = (inside if self.inside else ~inside) & ctx.removable()
        if self.materials:
            drop &= np.isin(s.material, self.materials)
        self.removed += ctx.remove_particles(drop)

    def state(self) -> dict:
        return {"removed": self.removed}

    def restore(self, saved: dict):
        self.removed = saved["removed"]
