"""Changing a declared dynamic's parameters during a run: ``sim.set_params(dynamic, **values)``,
``sim.params[dynamic].update(...)`` and, from a controller, ``ctx.set_params(dynamic, **values)``.

A change is checked exactly as the scene file's value would be (the same messages, pointing at
the dynamic in the scene file), turned into the kernel's constants by the plugin's own
``constants(params)``, and takes effect from the next force pass. Refused: a parameter that is
a per-particle field or a per-binder column (the dynamic's value is only their initial value:
change ``state.FIELD`` or the table instead), or one read only when the scene is built (its
change would leave the kernel's constants as they are). Changes are saved in checkpoints and
restored on resume.
"""
from __future__ import annotations

from collections.abc import Mapping

from .errors import Problem, SceneError
from .scene.params import Checker, did_you_mean


def set_params(sim, dynamic, values: dict) -> None:
    """Check ``values`` for the declared ``dynamic`` and make them its parameters."""
    config, model = sim.config, sim.model
    names = [d.spec.name for d in model.dynamics]
    if dynamic not in names:
        raise SceneError([Problem(config.file, *config.mark(("dynamics",)), "dynamics", dynamic,
                                  f"the scene declares no dynamic {dynamic!r}; declared: {', '.join(names) or 'none'}"
                                  + did_you_mean(dynamic, names))])
    bound = model.dynamic(dynamic)
    spec, where, path = bound.spec, f"dynamics/{dynamic}", ("dynamics", dynamic)
    values = {k: v.tolist() if hasattr(v, "tolist") else v for k, v in values.items()}  # numpy values read as plain
    c = Checker(config.marked)
    known = {p.name: p for p in spec.params}
    c.unknown_keys(values, set(known), path, where)
    checked = {k: c.value(v, known[k], path + (k,), where) for k, v in values.items() if k in known}
    if c.problems:
        raise SceneError(c.problems)
    fields = {f.name for f in spec.fields}
    columns = {p.name for p in getattr(spec, "component", ())}
    params = dict(bound.params)
    for key, value in checked.items():
        if value == params[key]:
            continue
        if key in fields:
            c.add(path + (key,), where, key, f"{key!r} is a particle field: the dynamic's value is only each "
                                             f"particle's initial value; change state.{key}[rows] instead")
            continue
        if key in columns:
            c.add(path + (key,), where, key, f"{key!r} is a column of the {spec.table} table: the dynamic's value is "
                                             f"only each row's initial value; change "
                                             f"state.tables[{spec.table!r}][{key!r}] instead")
            continue
        trial = dict(params, **{key: value})
        if _constants(bound, trial) == bound.constants:
            c.add(path + (key,), where, key, f"{key!r} is read only when the scene is built; changing it during a "
                                             f"run would change nothing")
            continue
        params[key] = value
    if c.problems:
        raise SceneError(c.problems)
    constants = _constants(bound, params)
    if _widths(constants) != _widths(bound.constants):
        raise SceneError([Problem(config.file, *config.mark(path), where, "",
                                  "the new values change the shape of the kernel's constants (a vector where "
                                  "a number was, or the reverse); the compiled kernel cannot take them")])
    bound.params, bound.constants = params, constants
    changed = sim.param_changes.setdefault(dynamic, {})
    changed.update({k: values[k] for k in checked if params[k] == checked[k]})
    sim.backend.update_params()


def _widths(constants) -> dict:
    return {k: len(v) if isinstance(v, (tuple, list)) else 0 for k, v in constants.items()}


def _constants(bound, params) -> dict:
    module = bound.module
    return module.constants(params) if hasattr(module, "constants") else dict(params)


class DynamicParams(Mapping):
    """One dynamic's current parameters (read only); ``update(**values)`` changes them."""

    def __init__(self, sim, name):
        self._sim, self.name = sim, name

    def _params(self):
        return self._sim.model.dynamic(self.name).params

    def __getitem__(self, key):
        return self._params()[key]

    def __iter__(self):
        return iter(self._params())

    def __len__(self):
        return len(self._params())

    def update(self, values=None, /, **more):
        self._sim.set_params(self.name, **dict(values or {}, **more))

    def __repr__(self):
        return f"DynamicParams({self.name!r}, {dict(self._params())!r})"


class SceneParams(Mapping):
    """``sim.params``: each declared dynamic's :class:`DynamicParams`, by name."""

    def __init__(self, sim):
        self._sim = sim

    def __getitem__(self, name):
        self._sim.model.dynamic(name)  # KeyError for a dynamic the scene does not declare
        return DynamicParams(self._sim, name)

    def __iter__(self):
        return iter(d.spec.name for d in self._sim.model.dynamics)

    def __len__(self):
        return len(self._sim.model.dynamics)
