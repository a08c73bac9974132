"""The multi-scope backend: tiles of the global cell grid with halos, run in parallel."""
from fisxkit import hookimpl
from fisxkit.spec import BackendSpec, Param


@hookimpl
def fisxkit_plugins():
    return [BackendSpec(
        name="multi-scope", kernel="fisxkit.backends.multi_scope:MultiScope",
        doc="The cell grid cut into tiles; each tile a scope of its particles and a halo (the ring of cells "
            "around it, and the vertices of the faces and cylinders it meets), tiles in parallel over threads, "
            "every particle's share summed in a fixed order. Matches single-scope to round-off.",
        params=(Param("tiles", "list", None, doc="tiles along x, y and z, e.g. [2, 2, 2] (default: automatic, "
                      "from the particle density and the cache size)"),
                Param("tile_size", "float", None, "m", "tile edge (rounded down to whole cells; at least the "
                      "interaction cutoff)", min=0, open_min=True),
                Param("cache_bytes", "int", None, "bytes", "automatic tiles: the cache a tile's particles should "
                      "fill (default: one core's L2 cache)", min=1024)),
        bytes_per_particle=1500)]
