"""Which particles a controller acts on: the ``nodes``, ``materials`` and ``ids`` parameters
shared by controllers, their validation and their evaluation."""
from __future__ import annotations

from .errors import ParamError, excerpt
from .scene.params import did_you_mean
from .spec import Param

PARAMS = (
    Param("nodes", "list", None, doc="node paths (children included), e.g. [/plane]; default all"),
    Param("materials", "list", None, doc="material names; default all"),
    Param("ids", "list", None, doc="particle ids; default all"),
)


def check(params, scene):
    """Report unknown node paths and material names, and ids that are not integers."""
    for key, known in (("nodes", scene.nodes), ("materials", list(scene.materials))):
        names = params.get(key) or ()
        unknown = [str(x) for x in names if x not in known]
        if unknown:
            raise ParamError(key, f"unknown {key[:-1]}{'s' * (len(unknown) > 1)} {', '.join(unknown)}; declared: "
                                  f"{', '.join(known) or 'none'}" + did_you_mean(unknown[0], known))
    ids = params.get("ids")
    if ids is not None and not all(isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in ids):
        raise ParamError("ids", f"expected a list of particle ids (integers >= 0), got {excerpt(ids)}")


class Selection:
    """The selected particles' rows, recomputed only when the state's rows change (its
    generation)."""

    def __init__(self, params):
        self.nodes, self.materials, self.ids = params.get("nodes"), params.get("materials"), params.get("ids")
        self._key, self._idx = None, None

    def __call__(self, ctx):
        key = ctx.state.generation
        if key != self._key:
            self._idx = ctx.select(self.nodes, self.materials, self.ids)
            self._key = key
        return self._idx
