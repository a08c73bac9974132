"""Row scratch on the stack for the generated pair loops.

A half traversal (each pair once) writes each pair's share to the partner's row, and LLVM
cannot vectorise a loop that gathers from arrays it may also be writing. The generated loops
instead put each share into a block of this scratch and add the block to the partners' rows
after: an array on the stack provably aliases no argument, so the loop that gathers and
computes vectorises (AVX2 gathers here; fluid-box's pair loop 8.2 against 12.3 ns an entry on
one thread).
"""
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

BLOCK = 64  # list entries staged at a time


@intrinsic
def stack_block(typingctx):
    """A pointer to ``BLOCK`` uninitialised float64 on the calling function's stack (in its
    entry block: one block a call, however often the call site runs); wrap it with
    ``numba.carray(stack_block(), BLOCK)`` in the function that uses it."""
    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.float64),
                                   size=context.get_constant(types.intp, BLOCK))
    return types.CPointer(types.float64)(), codegen


@intrinsic
def stack_rows(typingctx):
    """As ``stack_block``, ``BLOCK`` uninitialised int64: a cell traversal's rows within the
    cutoff, compacted before the block's pairs are computed."""
    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.int64),
                                   size=context.get_constant(types.intp, BLOCK))
    return types.CPointer(types.int64)(), codegen
