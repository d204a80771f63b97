"""Runs on several processes (``mpirun -n N coupler run CASE``): which process this is,
and the decisions they take together.

Every process builds the grid and the components, and holds their whole state; the
lattice's stiffness matrix and its solves are distributed over the processes (PETSc
over MPI, :mod:`lattice.solver`), each process gets the whole solution back, and what
follows (the fracture-event search, the flow, the coupling) is computed alike on every
process. What only one process may do (write the results and the restart files, take
the output's lock, print) the first one does, and its failure is raised on all of them
(:func:`on_first`); what a process may learn alone (a signal, its clock) is decided
together (:func:`any_of`, :func:`first_says`), so that all take the same path and none
waits for a collective operation that another has left.

MPI (mpi4py) loads only when the launcher started several processes: a run on one
process never starts it here. This module is part of coupler's base layer: the
components use :func:`gather_rows` for their distributed solves.
"""
from __future__ import annotations

import os

__all__ = ["size", "rank", "is_first", "any_of", "first_says", "on_first", "OnFirst",
           "abort", "gather_rows", "summed", "my_share", "smallest", "largest"]

#: the launchers' variables for the number of processes and this one's rank (Open MPI,
#: MPICH/Hydra and Intel MPI, Slurm's PMI)
_SIZE = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE")
_RANK = ("OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK")


def _env(names) -> int | None:
    for name in names:
        if os.environ.get(name, "").isdigit():
            return int(os.environ[name])
    return None


def size() -> int:
    """Number of processes of this run (1 when not started by an MPI launcher)."""
    return _env(_SIZE) or 1


def rank() -> int:
    """This process's rank (0 when not started by an MPI launcher)."""
    return (_env(_RANK) or 0) if size() > 1 else 0


def is_first() -> bool:
    """Whether this is the first process (rank 0): it writes and prints."""
    return rank() == 0


def _comm():
    from mpi4py import MPI

    return MPI.COMM_WORLD


def any_of(*flags: bool) -> tuple[bool, ...]:
    """Each flag true on any process, on every process (one collective call)."""
    if size() == 1:
        return tuple(bool(f) for f in flags)
    import numpy as np
    from mpi4py import MPI

    out = np.zeros(len(flags), dtype=np.int32)
    _comm().Allreduce(np.array(flags, dtype=np.int32), out, op=MPI.MAX)
    return tuple(bool(v) for v in out)


def first_says(value):
    """The first process's ``value``, on every process."""
    return value if size() == 1 else _comm().bcast(value, root=0)


def _portable(exc: BaseException) -> tuple:
    from .schema import CaseError

    if isinstance(exc, CaseError):
        return ("CaseError", exc.path, exc.message)
    if isinstance(exc, (FileNotFoundError, BlockingIOError, OSError, KeyboardInterrupt)):
        return (type(exc).__name__, str(exc))
    return ("RuntimeError", f"{type(exc).__name__}: {exc}" if not isinstance(
        exc, RuntimeError) else str(exc))


def _rebuilt(kind: str, *args) -> BaseException:
    from .schema import CaseError

    if kind == "CaseError":
        return CaseError(*args)
    known = {"FileNotFoundError": FileNotFoundError, "BlockingIOError": BlockingIOError,
             "OSError": OSError, "KeyboardInterrupt": KeyboardInterrupt}
    return known.get(kind, RuntimeError)(*args)


def on_first(action, *args, **kwargs):
    """``action(*args, **kwargs)`` on the first process; its result there (None on the
    others). Its failure is raised on every process (the first's own exception there,
    one of the same kind with its message on the others)."""
    if size() == 1:
        return action(*args, **kwargs)
    result, failure = None, None
    if is_first():
        try:
            result = action(*args, **kwargs)
        except BaseException as exc:          # noqa: B902 - re-raised on every process
            failure = exc
    raised = first_says(None if failure is None else _portable(failure))
    if failure is not None:
        raise failure
    if raised is not None:
        raise _rebuilt(*raised)
    return result


class OnFirst:
    """An object that lives on the first process only (a results writer): a method
    called on every process runs there (:func:`on_first`: its failure raised on every
    process, its result on every process), an attribute read on every process is the
    first's value. Every process must make the same calls in the same order."""

    def __init__(self, make, *args, **kwargs) -> None:
        self._obj = on_first(make, *args, **kwargs)

    def __getattr__(self, name: str):
        obj = self.__dict__.get("_obj")
        here = getattr(obj, name) if obj is not None else None
        # one broadcast: whether it is a method, else its value
        method, value = first_says((True, None) if callable(here) else (False, here))
        if not method:
            return value

        def call(*args, **kwargs):
            return first_says(on_first(lambda: here(*args, **kwargs)))
        return call

    def __setattr__(self, name: str, value) -> None:
        if name == "_obj":
            object.__setattr__(self, name, value)
        elif self._obj is not None:
            setattr(self._obj, name, value)


def abort(code: int = 1) -> None:
    """End every process of the run at once (a failure that only this one met)."""
    if size() > 1:
        _comm().Abort(code)


def gather_rows(comm, rows):
    """This process's rows of a distributed array (``comm``: an mpi4py communicator, or
    one with ``tompi4py``, as PETSc's) joined with the others' in the order of the
    processes (PETSc's ownership ranges), on every process."""
    import numpy as np

    if (comm.getSize() if hasattr(comm, "getSize") else comm.size) == 1:
        return np.array(rows)             # (a PETSc communicator: mpi4py not loaded)
    comm = comm.tompi4py() if hasattr(comm, "tompi4py") else comm
    return np.concatenate(comm.allgather(np.asarray(rows)))


def summed(comm, partial):
    """``partial`` (an array, each process its own share) summed over the processes of
    ``comm`` (mpi4py, or one with ``tompi4py``, as PETSc's), on every process."""
    import numpy as np

    if (comm.getSize() if hasattr(comm, "getSize") else comm.size) == 1:
        return np.array(partial)          # (a PETSc communicator: mpi4py not loaded)
    from mpi4py import MPI

    comm = comm.tompi4py() if hasattr(comm, "tompi4py") else comm
    partial = np.ascontiguousarray(partial, dtype=float)
    out = np.empty_like(partial)
    comm.Allreduce(partial, out, op=MPI.SUM)
    return out


def my_share(n: int):
    """This process's contiguous share ``range`` of ``n`` items (all of them on one
    process): the blocks of ``numpy.array_split``, in the order of the processes."""
    p, r = size(), rank()
    return range(r * (n // p) + min(r, n % p), (r + 1) * (n // p) + min(r + 1, n % p))


def _reduced(value: float, op: str) -> float:
    if size() == 1:
        return float(value)
    from mpi4py import MPI

    return float(_comm().allreduce(float(value), op=MPI.MIN if op == "min" else MPI.MAX))


def smallest(value: float) -> float:
    """The smallest of ``value`` over the processes, on every process."""
    return _reduced(value, "min")


def largest(value: float) -> float:
    """The largest of ``value`` over the processes, on every process."""
    return _reduced(value, "max")
