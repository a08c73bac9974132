"""What ``fisxkit validate`` checks of the declared plugins' code, with nothing compiled.

Dynamics: the scene's Model and initial State are built (NumPy only: the generators and table
builders run, each declared kernel module is imported and its ``constants(params)`` called)
and planned by ``fusion.plan``, the check a run makes before it generates its kernels: every
function a form needs exists, every argument is a name fisxkit passes, every constant is a
number. Controllers: the class a descriptor names can be built as ``Class(params, ctx)`` and
its instances called as ``instance(ctx)``.
"""
from __future__ import annotations

import inspect

from .build import build
from .errors import PluginError
from .fusion import plan, who
from .registry import load, registry as default_registry


def check(config, registry=None) -> None:
    """Raise :class:`PluginError` for the first declared plugin whose code breaks its contract."""
    reg = registry or default_registry()
    model, state = build(config, reg)
    plan(model, state)
    for name, _ in config.controllers:
        spec = reg.get("controller", name)
        check_controller(spec, load(spec.kernel, spec))


def check_controller(spec, factory) -> None:
    """``factory`` (the descriptor's ``module:Class``) is built as ``factory(params, ctx)`` and
    what it builds is called as ``instance(ctx)``."""
    if not _accepts(factory, 2):
        raise PluginError(f"{who(spec)}: fisxkit builds a controller as {spec.kernel}(params, ctx), which "
                          f"its signature {_signature(factory)} does not accept")
    if not inspect.isclass(factory):
        return
    if not any("__call__" in vars(k) for k in factory.__mro__[:-1]):
        raise PluginError(f"{who(spec)}: {spec.kernel} defines no __call__(self, ctx); fisxkit calls a "
                          f"controller as instance(ctx) at each point of its 'at'")
    if not _accepts(factory.__call__, 2):
        raise PluginError(f"{who(spec)}: fisxkit calls a controller as instance(ctx), which "
                          f"{spec.kernel}.__call__{_signature(factory.__call__)} does not accept")


def _accepts(fn, count) -> bool:
    try:
        inspect.signature(fn).bind(*range(count))
    except TypeError:
        return False
    return True


def _signature(fn) -> str:
    return str(inspect.signature(fn))
