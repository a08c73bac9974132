"""The single-scope backend: one index space, numba cell list, fused kernels."""
from fisxkit import hookimpl
from fisxkit.spec import BackendSpec, Param


@hookimpl
def fisxkit_plugins():
    return [BackendSpec(name="single-scope", kernel="fisxkit.backends.single_scope:SingleScope",
                        doc="One index space (stable particle ids); Verlet lists with a skin over a cell-sorted "
                            "order, rebuilt when a particle has moved half the skin; one fused traversal per phase.",
                        params=(Param("skin", "float", None, doc="neighbour-list skin as a fraction of the "
                                      "interaction reach: larger lists, fewer rebuilds (default: tuned at each "
                                      "rebuild from how long the lists lasted, from 0.05)", min=0, open_min=True, max=2.0),
                                Param("precision", "choice", "float64", doc="what the pair kernels read: float64, or "
                                      "float32 (half the memory traffic; sums stay float64)",
                                      choices=("float64", "float32"))),
                        bytes_per_particle=1000)]
