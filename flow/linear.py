"""The linear solves of the flow's Newton systems, and how they are divided among the
processes under ``mpirun``.

- :class:`FlowSolver`: scipy's SuperLU for small systems, PETSc's MUMPS LU for large
  ones, PETSc GMRES with ILU(0) or hypre BoomerAMG as the iterative option.
- :func:`cell_order`: the cells' bandwidth-reducing order the PETSc systems are solved
  in; contiguous blocks of it are each process's rows, regions of the grid.
- :class:`Share`: the cells, and the connections that reach them, whose rows of the
  Jacobian one process assembles.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from coupler.parallel import my_share

__all__ = ["FlowSolver", "ConvergenceFailure", "cell_order", "Share"]


class ConvergenceFailure(RuntimeError):
    """A Newton solve that did not converge (the step is cut and retried)."""


class FlowSolver:
    """Solves the Newton systems ``J dx = −R``.

    ``direct`` uses scipy's SuperLU for small systems (at most ``small`` unknowns:
    no PETSc objects to build, nothing to tune) and PETSc's MUMPS LU above: on a 3-D
    grid of 10k cells SuperLU's column ordering fills in five times more and is five
    times slower (``benchmarks/bench_flow.py``). The Jacobian's sparsity never changes,
    so MUMPS keeps its symbolic analysis from one Newton iteration to the next.
    ``iterative`` is PETSc GMRES with ILU(0) or hypre BoomerAMG.

    A PETSc system is solved in a bandwidth-reducing order of the cells (reverse
    Cuthill–McKee on the grid's connections, :func:`cell_order`): ILU(0) drops less in
    it than in the grid's random node order, and a contiguous block of it is one region
    of the grid. Under ``mpirun`` a PETSc system is distributed over the processes by
    contiguous blocks of cells of that order: each process assembles the Jacobian's
    rows of its block (:class:`System`), hands them to PETSc, MUMPS or GMRES solve
    together, and each gets the whole solution back; so a process's rows are one
    region and few connections cross between processes. ILU(0) becomes block Jacobi
    with an ILU(0) block per process. SuperLU's small systems are assembled and solved
    whole on each process, in the grid's order.

    Parameters
    ----------
    kind : str
        ``direct`` or ``iterative``.
    pc : str
        Preconditioner of the iterative solver: ``ilu`` or ``hypre``.
    rtol : float
        Relative tolerance of the iterative solver.
    """

    small = 2000

    def __init__(self, kind: str = "direct", pc: str = "ilu", rtol: float = 1e-10):
        if kind not in ("direct", "iterative"):
            raise ValueError(f"linear solver must be 'direct' or 'iterative', got {kind!r}")
        self.kind, self.pc, self.rtol = kind, pc, rtol
        self._petsc = None
        #: iterations of the iterative solver, summed over its solves
        self.linear_iterations = 0

    def uses_petsc(self, n_unknowns: int) -> bool:
        """Whether systems of ``n_unknowns`` go to PETSc (and MPI starts with it)."""
        return self.kind != "direct" or n_unknowns > self.small

    def solve(self, A: sp.csr_matrix, b: np.ndarray, position: np.ndarray,
              n_var: int = 1, n_cells: int | None = None) -> np.ndarray:
        """The solution of ``A x = b`` at this process's cells.

        ``A`` and ``b`` are over the process's cells (all of them on one process, or
        where the state is whole on every process; its own cells and ghosts where it
        holds its region, :class:`flow.region.Region`), ``n_var`` unknowns per cell
        (consecutive); ``position`` (its cells) the place of each in the order the
        system is solved in (:func:`cell_order`), of ``n_cells`` (default: its cells)
        in all. Under ``mpirun`` only the rows of the cells whose positions are this
        process's contiguous block are read; the solution comes back at every cell of
        ``A``."""
        n_cells = position.size if n_cells is None else n_cells
        if self.kind == "direct" and n_cells * n_var <= self.small:
            return spla.spsolve(A.tocsc(), b)
        from petsc4py import PETSc

        comm = PETSc.COMM_WORLD                   # under mpirun: the rows distributed
        A = A.tocsr()
        if self._petsc is None or not self._petsc.fits(A):
            self._set_up(A, comm, position, n_var, n_cells)
        sys_ = self._petsc
        values = A.data[sys_.positions]            # this process's rows, permuted
        if sys_.fresh:
            n = n_cells * n_var
            m = sys_.rows.size
            M = PETSc.Mat().createAIJ(((m, n), (m, n)),
                                      csr=(sys_.indptr, sys_.indices, values), comm=comm)
            sys_.start(M, self._ksp(M, comm))
        else:
            sys_.M.zeroEntries()
            sys_.M.setValuesCSR(sys_.indptr, sys_.indices, values)
            sys_.M.assemble()
            sys_.ksp.setOperators(sys_.M)
        sys_.rhs.setArray(b[sys_.rows])
        sys_.ksp.solve(sys_.rhs, sys_.x)
        self.linear_iterations += sys_.ksp.getIterationNumber()
        if sys_.ksp.getConvergedReason() < 0:
            raise ConvergenceFailure(f"linear solver failed (PETSc reason "
                                     f"{sys_.ksp.getConvergedReason()})")
        sys_.scatter.scatter(sys_.x, sys_.here, addv=PETSc.InsertMode.INSERT,
                             mode=PETSc.ScatterMode.FORWARD)
        return sys_.here.getArray().copy()

    def _set_up(self, A: sp.csr_matrix, comm, position: np.ndarray, n_var: int,
                n_cells: int) -> None:
        """This process's rows, their columns in the solved order and where their
        entries lie in ``A.data``, for the sparsity pattern of ``A`` (the same for
        every Newton iteration)."""
        from petsc4py import PETSc

        if self._petsc is not None:
            self._petsc.destroy()
        index = (position[:, None] * n_var + np.arange(n_var)).ravel()  # A's unknowns
        share = my_share(n_cells)                   # PETSc's split of the rows, too
        r0, r1 = share.start * n_var, share.stop * n_var
        rows = np.flatnonzero((index >= r0) & (index < r1))
        rows = rows[np.argsort(index[rows])]
        if rows.size != r1 - r0:
            raise ValueError(f"the flow system holds {rows.size} of this process's "
                             f"{r1 - r0} rows")
        # the positions of A's entries, permuted as the values will be (1-based: no
        # entry is an explicit zero that indexing might drop)
        probe = sp.csr_matrix((np.arange(1.0, A.nnz + 1.0), A.indices, A.indptr),
                              shape=A.shape)[rows]
        mine = sp.csr_matrix((probe.data, index[probe.indices], probe.indptr),
                             shape=(rows.size, n_cells * n_var))
        mine.sort_indices()
        self._petsc = _PetscSystem(
            shape=A.shape, pattern=(A.indptr.copy(), A.indices.copy()), rows=rows,
            index=index.astype(PETSc.IntType), positions=mine.data.astype(np.int64) - 1,
            indptr=mine.indptr.astype(PETSc.IntType),
            indices=mine.indices.astype(PETSc.IntType))

    def _ksp(self, M, comm):
        from petsc4py import PETSc

        ksp = PETSc.KSP().create(comm)
        ksp.setOperators(M)
        pc = ksp.getPC()
        if self.kind == "direct":
            ksp.setType("preonly")
            pc.setType("lu")
            pc.setFactorSolverType("mumps")
        else:
            ksp.setType("gmres")
            ksp.setGMRESRestart(200)
            # ILU(0) is serial: on several processes, block Jacobi with ILU(0) blocks
            pc.setType("bjacobi" if self.pc == "ilu" and comm.getSize() > 1 else self.pc)
            ksp.setTolerances(rtol=self.rtol, atol=0.0, max_it=2000)
        return ksp


@dataclass
class _PetscSystem:
    """The PETSc objects of one sparsity pattern: the rows of ``A`` this process gives
    PETSc, in PETSc's order (its block), ``index`` the place of each unknown of ``A``
    in PETSc's order, the positions of the rows' values in the Jacobian's ``data``
    and their CSR structure; the matrix, solver, vectors, and the scatter that brings
    the solution's values at ``A``'s unknowns (``here``) from the processes that own
    them."""

    shape: tuple
    pattern: tuple
    rows: np.ndarray
    index: np.ndarray
    positions: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    M: object = None
    ksp: object = None
    x: object = None
    rhs: object = None
    here: object = None
    scatter: object = None

    def fits(self, A: sp.csr_matrix) -> bool:
        """Whether ``A`` has this system's sparsity pattern, entry for entry."""
        return (A.shape == self.shape and np.array_equal(A.indptr, self.pattern[0])
                and np.array_equal(A.indices, self.pattern[1]))

    @property
    def fresh(self) -> bool:
        return self.M is None

    def start(self, M, ksp) -> None:
        from petsc4py import PETSc

        self.M, self.ksp = M, ksp
        self.x, self.rhs = M.createVecs()
        self.here = PETSc.Vec().createSeq(self.index.size, comm=PETSc.COMM_SELF)
        wanted = PETSc.IS().createGeneral(self.index, comm=PETSc.COMM_SELF)
        self.scatter = PETSc.Scatter().create(self.x, wanted, self.here, None)
        wanted.destroy()

    def destroy(self) -> None:
        for obj in (self.scatter, self.ksp, self.M, self.x, self.rhs, self.here):
            if obj is not None:
                obj.destroy()


def cell_order(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A bandwidth-reducing order (reverse Cuthill–McKee) of ``n`` cells joined by the
    connections ``a → b``: ``order[k]`` is the k-th cell. Its contiguous blocks are
    regions of the grid (level sets of a sweep from a peripheral cell), whatever the
    grid's own numbering."""
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    graph = sp.csr_matrix((np.ones(2 * len(a)), (np.concatenate([a, b]),
                                                  np.concatenate([b, a]))), shape=(n, n))
    return np.asarray(reverse_cuthill_mckee(graph, symmetric_mode=True), dtype=np.int64)


@dataclass(frozen=True)
class Share:
    """What one process assembles of the Jacobian: its cells (its contiguous block of
    the cell order, :func:`coupler.parallel.my_share`), the connections that reach
    them, and among those the positions whose first (``rows_at_a``) or second
    (``rows_at_b``) cell is its own; ``whole``: every cell and connection (one process,
    or systems solved whole). ``conn``: the :class:`flow.fv.Connections`."""

    cells: np.ndarray
    links: np.ndarray
    rows_at_a: np.ndarray
    rows_at_b: np.ndarray
    whole: bool

    @classmethod
    def all_of(cls, conn) -> "Share":
        every = np.arange(len(conn.a))
        return cls(np.arange(conn.n_cells), every, every, every, True)

    @classmethod
    def own_rows(cls, conn, n_own: int) -> "Share":
        """Of a process's region (``conn`` in its local numbering, its own cells the
        first ``n_own``): its own cells, and every connection (each reaches one)."""
        every = np.arange(len(conn.a))
        return cls(np.arange(n_own), every, np.flatnonzero(conn.a < n_own),
                   np.flatnonzero(conn.b < n_own), False)

    @classmethod
    def mine(cls, order: np.ndarray, conn) -> "Share":
        own = np.zeros(conn.n_cells, bool)
        own[order[my_share(order.size)]] = True
        links = np.flatnonzero(own[conn.a] | own[conn.b])
        return cls(np.flatnonzero(own), links, np.flatnonzero(own[conn.a[links]]),
                   np.flatnonzero(own[conn.b[links]]), False)
