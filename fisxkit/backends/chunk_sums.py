"""The sums every generated ``single-scope`` phase driver ends with, written once: compiled on a
machine's first run and loaded from numba's cache by every scene after (a generated driver
calls them; it does not carry loops of its own for them). Rows are flattened to
``(rows, components)``; every sum adds the chunks in chunk order, so results do not depend on
the thread count."""
from __future__ import annotations

from numba import njit, prange, types


@njit(parallel=True, cache=True)
def add_chunks(bufs, so):
    """``so[i] += sum over k of bufs[k, i]`` (``bufs``: chunks x values), the buffers cleared."""
    for i in prange(bufs.shape[1]):
        acc = 0.0
        for k in range(bufs.shape[0]):
            acc += bufs[k, i]
            bufs[k, i] = 0.0
        so[i] += acc


@njit(parallel=True, cache=True)
def add_vertex_chunks(vrows, bufs, so):
    """``so[vrows[v], c] += sum over k of bufs[k, v, c]``: the shadow vertices' buffers, cleared."""
    for v in prange(vrows.shape[0]):
        s = vrows[v]
        for c in range(so.shape[1]):
            acc = 0.0
            for k in range(bufs.shape[0]):
                acc += bufs[k, v, c]
                bufs[k, v, c] = 0.0
            so[s, c] += acc


@njit(parallel=True, cache=True)
def scatter_sorted(n, order, so, out):
    """``out[order[s]] += so[s]`` for the ``n`` sorted rows, ``so`` cleared."""
    for s in prange(n):
        o = order[s]
        for c in range(so.shape[1]):
            out[o, c] += so[s, c]
            so[s, c] = 0.0


@njit(parallel=True, cache=True)
def set_sorted(n, order, so, out):
    """``out[order[s]] = so[s]`` for the ``n`` sorted rows (the first phase to write ``out``: the
    backend does not zero it), ``so`` cleared."""
    for s in prange(n):
        o = order[s]
        for c in range(so.shape[1]):
            out[o, c] = so[s, c]
            so[s, c] = 0.0


# the types every generated driver passes: float64 sums, int32 rows (fisxkit/backends/cells.py);
# tuples of types, not strings (numba's cache keys an entry on the signature as given)
_ROWS, _SUMS = types.int32[::1], types.float64[:, ::1]
SIGNATURES = {"add_chunks": (add_chunks, (_SUMS, types.float64[::1])),
              "add_vertex_chunks": (add_vertex_chunks, (_ROWS, types.float64[:, :, ::1], _SUMS)),
              "scatter_sorted": (scatter_sorted, (types.int64, _ROWS, _SUMS, _SUMS)),
              "set_sorted": (set_sorted, (types.int64, _ROWS, _SUMS, _SUMS))}


def compile_all(names=SIGNATURES):
    """Compile (or load) the sums ``names`` for the types the generated drivers pass."""
    for name in names:
        function, signature = SIGNATURES[name]
        function.compile(signature)
