"""The plugin contract: the one hook a fisxkit plugin implements.

A plugin package declares an entry point in the ``fisxkit.plugins`` group::

    [project.entry-points."fisxkit.plugins"]
    my-plugin = "my_package.plugin"

and that module implements::

    from fisxkit import hookimpl
    from fisxkit.spec import DynamicSpec, Param

    @hookimpl
    def fisxkit_plugins():
        return [DynamicSpec(name="my-force", kernel="my_package.kernel", params=(...))]

The entry module must stay cheap: descriptors only. The module named by ``kernel`` is
imported, and its numba code compiled, only when a scene declares the plugin. The built-in
plugins under ``plugins/`` take exactly this path.
"""
import pluggy

PROJECT = "fisxkit"
ENTRY_POINT_GROUP = "fisxkit.plugins"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def fisxkit_plugins():
    """Return a sequence of :mod:`fisxkit.spec` descriptors (dynamics, controllers,
    generators, backends) that this plugin provides."""
