"""fisxkit: Lagrangian particle physics with projected shadow particles.

``fisxkit.load_scene(path | mapping | YAML text)`` returns a
:class:`~fisxkit.simulation.Simulation` to run, step, change and inspect from Python
(docs/api.md). Importing this package is cheap: numba kernels load on first use.
"""
from .errors import SceneError, SimulationFailure
from .hookspec import hookimpl

__version__ = "0.1.0"
__all__ = ["SceneError", "SimulationFailure", "hookimpl", "load_scene", "load_state", "__version__"]


def load_scene(source, registry=None):
    """Validate and build a scene from a file's path, a mapping of its sections or its YAML
    text; returns a :class:`~fisxkit.simulation.Simulation`. Bad input raises
    :class:`~fisxkit.errors.SceneError` with the messages ``fisxkit validate`` prints."""
    from .simulation import load_scene as _load
    return _load(source, registry)


def load_state(path):
    """Read a checkpoint: (meta, state arrays by field, topology tables)."""
    from .output.checkpoint import read_checkpoint
    return read_checkpoint(path)
