"""fisxkit: Lagrangian particle physics with projected shadow particles.

``fisxkit.load_scene(path)`` returns a :class:`~fisxkit.simulation.Simulation` to step and
inspect from Python. Importing this package is cheap: numba kernels load on first use.
"""
from .hookspec import hookimpl

__version__ = "0.1.0"
__all__ = ["hookimpl", "load_scene", "load_state", "__version__"]


def load_scene(path):
    """Validate and build a scene file; returns a Simulation (see ``fisxkit.simulation``)."""
    from .simulation import load_scene as _load
    return _load(path)


def load_state(path):
    """Read a checkpoint: (meta, state arrays by field, topology tables)."""
    from .output.checkpoint import read_checkpoint
    return read_checkpoint(path)
