"""The single-scope backend: one index space, numba cell list, fused kernels."""
from fisxkit import hookimpl
from fisxkit.spec import BackendSpec


@hookimpl
def fisxkit_plugins():
    return [BackendSpec(name="single-scope", kernel="fisxkit.backends.single_scope:SingleScope",
                        doc="One index space (stable particle ids), parallel cell list over spatially "
                            "sorted particles, one fused traversal per phase.",
                        bytes_per_particle=1000)]
