"""The processes of a run: one (``Serial``) or the ranks of an MPI launch (``MPI``, through
mpi4py), behind the few collective operations the scheduler, the controllers, the backend and
the outputs use. ``mpiexec -n K fisxkit run SCENE`` starts K processes; mpi4py is imported only
then (``PMI_SIZE`` or ``OMPI_COMM_WORLD_SIZE`` above 1 in the environment).

Every collective must be called by every rank in the same order: the scheduler and the
controllers run the same code on every rank (controllers are deterministic), so they do.
"""
from __future__ import annotations

import os

import numpy as np


def launched_ranks() -> int:
    """How many processes the MPI launcher started (1 outside mpiexec)."""
    return _env_count("PMI_SIZE", "OMPI_COMM_WORLD_SIZE")


def local_ranks() -> int:
    """How many of the run's processes share this machine (1 outside mpiexec)."""
    return _env_count("MPI_LOCALNRANKS", "OMPI_COMM_WORLD_LOCAL_SIZE")


def _env_count(*keys) -> int:
    for key in keys:
        try:
            return max(int(os.environ[key]), 1)
        except (KeyError, ValueError):
            continue
    return 1


class Serial:
    """One process: every collective is the identity."""

    rank, size = 0, 1

    def sum(self, value):
        return value

    def max(self, value):
        return value

    def min(self, value):
        return value

    def allgather(self, value) -> list:
        return [value]

    def bcast(self, value):
        return value

    def alltoallv(self, arrays_by_rank) -> list:
        """``arrays_by_rank[r]``: what goes to rank r; returns what came from each rank."""
        return list(arrays_by_rank)

    def gatherv(self, array):
        """The concatenation of every rank's ``array`` on rank 0 (None elsewhere)."""
        return array

    def alltoall(self, values) -> list:
        """``values[r]`` (a small object) to rank r; what every rank sent here."""
        return list(values)

    def barrier(self):
        pass

    def abort(self, code):
        raise SystemExit(code)


class MPI(Serial):
    def __init__(self, comm=None):
        from mpi4py import MPI as _mpi
        self._mpi = _mpi
        self.comm = comm or _mpi.COMM_WORLD
        self.rank, self.size = self.comm.Get_rank(), self.comm.Get_size()

    def _reduce(self, value, op):
        if np.ndim(value) == 0:
            return type(value)(self.comm.allreduce(value, op=op)) if isinstance(value, (int, float)) else \
                self.comm.allreduce(value, op=op)
        a = np.ascontiguousarray(value)
        out = np.empty_like(a)
        self.comm.Allreduce(a, out, op=op)
        return out

    def sum(self, value):
        return self._reduce(value, self._mpi.SUM)

    def max(self, value):
        return self._reduce(value, self._mpi.MAX)

    def min(self, value):
        return self._reduce(value, self._mpi.MIN)

    def allgather(self, value) -> list:
        return self.comm.allgather(value)

    def bcast(self, value):
        return self.comm.bcast(value, root=0)

    def alltoallv(self, arrays_by_rank) -> list:
        """Arrays of one dtype and row shape to every rank; what every rank sent here."""
        first = next(a for a in arrays_by_rank)
        tail, dtype = first.shape[1:], first.dtype
        width = int(np.prod(tail)) if tail else 1
        send = np.ascontiguousarray(np.concatenate(arrays_by_rank)) if len(arrays_by_rank) else first
        counts = np.array([len(a) * width for a in arrays_by_rank], np.int64)
        recv_counts = np.empty(self.size, np.int64)
        self.comm.Alltoall(counts, recv_counts)
        recv = np.empty(int(recv_counts.sum()), dtype)
        sdispl = np.concatenate([[0], np.cumsum(counts)[:-1]])
        rdispl = np.concatenate([[0], np.cumsum(recv_counts)[:-1]])
        from mpi4py.util.dtlib import from_numpy_dtype
        mpi_type = from_numpy_dtype(dtype)
        self.comm.Alltoallv([send.reshape(-1), counts, sdispl, mpi_type], [recv, recv_counts, rdispl, mpi_type])
        out = []
        for r in range(self.size):
            part = recv[rdispl[r]:rdispl[r] + recv_counts[r]]
            out.append(part.reshape((-1,) + tail))
        return out

    def alltoall(self, values) -> list:
        return self.comm.alltoall(list(values))

    def gatherv(self, array):
        parts = self.comm.gather(np.ascontiguousarray(array), root=0)
        return np.concatenate(parts) if self.rank == 0 else None

    def barrier(self):
        self.comm.Barrier()

    def abort(self, code):
        self.comm.Abort(code)


_world = None


def world():
    """The processes of this run (cached)."""
    global _world
    if _world is None:
        _world = MPI() if launched_ranks() > 1 else Serial()
    return _world
