"""Plugin discovery: every plugin, built-in or third party, comes from one entry-point group."""
from __future__ import annotations

import importlib
from dataclasses import replace
from functools import lru_cache
from importlib import metadata

import pluggy

from . import hookspec
from .errors import PluginError


class Registry:
    """All plugin descriptors by kind and name, each tagged with its distribution."""

    def __init__(self, specs):
        self.by_kind: dict[str, dict[str, object]] = {}
        for spec in specs:
            table = self.by_kind.setdefault(spec.kind, {})
            if spec.name in table:
                other = table[spec.name]
                raise PluginError(
                    f"two plugins are named {spec.name!r} ({spec.kind}): one from distribution "
                    f"{other.dist!r}, one from distribution {spec.dist!r}; uninstall one of them")
            table[spec.name] = spec

    def names(self, kind: str) -> list[str]:
        return sorted(self.by_kind.get(kind, {}))

    def get(self, kind: str, name: str):
        return self.by_kind.get(kind, {}).get(name)

    def all(self):
        for kind in sorted(self.by_kind):
            for name in sorted(self.by_kind[kind]):
                yield self.by_kind[kind][name]


def discover() -> Registry:
    """Load every entry point of the ``fisxkit.plugins`` group through pluggy."""
    pm = pluggy.PluginManager(hookspec.PROJECT)
    pm.add_hookspecs(hookspec)
    origin = {}
    for dist in metadata.distributions():
        for ep in dist.entry_points:
            if ep.group != hookspec.ENTRY_POINT_GROUP:
                continue
            dist_name = dist.metadata["Name"]
            key = f"{dist_name}:{ep.name}"
            if pm.get_plugin(key) is not None:
                continue  # the same distribution seen twice on sys.path
            try:
                module = ep.load()
            except Exception as exc:  # a broken entry module must not hide the others' names
                raise PluginError(f"plugin entry point {ep.name!r} of distribution {dist_name!r} "
                                  f"({ep.value}) failed to import: {exc}") from exc
            if pm.is_registered(module):
                continue
            pm.register(module, name=key)
            origin[key] = dist_name
    specs = []
    for impl in pm.hook.fisxkit_plugins.get_hookimpls():
        dist_name = origin[impl.plugin_name]
        for spec in impl.function() or ():
            specs.append(replace(spec, dist=dist_name))
    return Registry(specs)


@lru_cache(maxsize=None)
def registry() -> Registry:
    return discover()


def load(path: str, spec=None):
    """Import ``module`` or ``module:attribute``: the one place a plugin's code is imported."""
    module_name, _, attr = path.partition(":")
    try:
        module = importlib.import_module(module_name)
        return getattr(module, attr) if attr else module
    except Exception as exc:
        who = f"plugin {spec.name!r} of distribution {spec.dist!r}: " if spec is not None else ""
        raise PluginError(f"{who}cannot load {path}: {type(exc).__name__}: {exc}") from exc
