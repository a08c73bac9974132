"""Compiling a composition's kernels in parallel, on its first run.

numba compiles one function at a time in a process. On a composition's first run
``Simulation.prepare_kernels`` makes a first force pass in which a backend hands each
generated kernel, with the arguments it would have run on, to :class:`Aside`: a forked child
compiles it for those argument types into numba's cache (which writes each entry whole, by
rename) and exits, while this process goes on to the next kernel instead of running it. The
second pass runs every kernel, loading what the children compiled. One more child starts
first, on the core the pass leaves idle while it compiles the cell and list kernels: it
compiles the fixed kernels whose types are known before the pass (the scalar shadow geometry,
the sums each generated driver calls, the integrator's). Every child but the one compiling the
longest phase driver (the critical path) runs at the lowest priority. Only where ``fork`` is safe
and useful: Linux, one process (never under MPI), numba's cache on, more than one core.
"""
from __future__ import annotations

import os
import sys

import numba

from .cache import cached_on_disk, compiled_since

FAILED = 255  # a child's exit status when its compilation failed
LIGHT = 19  # the niceness of every child but the heavy one's: it holds a core, they share the rest


class Aside:
    """Forked compilations of kernels, waited for by :meth:`finish`."""

    def __init__(self):
        self.children = []
        self.refused = False  # a fork failed: compile here from then on

    @staticmethod
    def possible(comm) -> bool:
        return (sys.platform.startswith("linux") and hasattr(os, "fork") and comm.size == 1
                and (os.cpu_count() or 1) > 1 and not numba.config.DISABLE_JIT)

    def take(self, kernel, args, heavy=False) -> bool:
        """Compile ``kernel`` for the types of ``args`` in a child process; False (run it here)
        where it is compiled already or is no cached numba function. A child not ``heavy``
        runs at the lowest priority: the heavy one (the longest compilation, the critical path)
        holds a core, the others fill the time it leaves."""
        if not cached_on_disk(kernel):
            return False
        sig = tuple(numba.typeof(a) for a in args)
        if sig in kernel.overloads:
            return False
        return self.call(lambda: kernel.compile(sig), sys.modules[kernel.py_func.__module__], 0 if heavy else LIGHT)

    def call(self, compile_some, module, nice=LIGHT) -> bool:
        """Run ``compile_some()`` in a child process, which counts the functions of ``module`` it
        compiled (those ``module`` names: a generated module names the shared sums it calls).
        False where no child could be started (a process limit, memory): from then on nothing is
        forked, and what would have been compiled aside is compiled here when it first runs."""
        if self.refused:
            return False
        sys.stdout.flush()
        sys.stderr.flush()
        try:
            pid = os.fork()
        except OSError:
            self.refused = True
            return False
        if pid == 0:  # the child: compile, say how many functions of the module it compiled, leave
            code = FAILED
            try:
                os.nice(nice)
                before = compiled_since(module, 0)
                compile_some()
                code = min(compiled_since(module, before), FAILED - 1)
            finally:
                os._exit(code)
        self.children.append(pid)
        return True

    def finish(self) -> int:
        """Wait for every child; how many functions of their kernels' modules they compiled (a
        child that failed counts none: the second pass compiles its kernel here, and reports
        its error)."""
        done = 0
        for pid in self.children:
            _, status = os.waitpid(pid, 0)
            code = os.waitstatus_to_exitcode(status)
            if 0 <= code < FAILED:
                done += code
        self.children = []
        return done
