"""Linear solves of the lattice with PETSc: a sparse symmetric factorisation (MUMPS LDLᵀ,
which reports null pivots: a lattice free to move) by default, or CG with GAMG and the
rigid-body near-nullspace for large lattices.

Prescribed DOFs are eliminated symmetrically: rows and columns of a copy of the
stiffness matrix are zeroed with a unit diagonal, and the right-hand side carries
``f − K u_D`` on the free rows and ``u_D`` on the prescribed ones, so the system stays
symmetric (and positive definite when the supports hold every rigid-body mode).

On several processes (``mpirun``) the matrix and the solves are distributed; the arrays
this module takes and returns are whole on every process (PETSc order), each process
handing PETSc its own rows and getting the whole solution back (:func:`gather_rows`).
The Woodbury columns ``W = A₀⁻¹ Û`` stay distributed (each process keeps the rows it
owns: their memory and the corrections ``W S⁻¹ Ûᵀ y`` are divided among the processes);
the capacitance matrix ``S`` is small and held whole on every process, its products
``Ûᵀ X`` summed over the processes' rows.
"""
from __future__ import annotations

import numpy as np

from coupler.parallel import any_of, gather_rows, summed

__all__ = ["LatticeSolver", "rigid_body_modes"]


def rigid_body_modes(x: np.ndarray, ndof: int) -> np.ndarray:
    """Rigid-body modes of a lattice: (k, n * ndof) for nodes ``x`` (n, dim).

    3-D: three translations and three rotations ``u = ω × x, θ = ω``; 2-D: two
    translations and the in-plane rotation.
    """
    n, dim = x.shape
    modes = []
    for a in range(dim):
        m = np.zeros((n, ndof))
        m[:, a] = 1.0
        modes.append(m)
    c = x - x.mean(axis=0)
    if dim == 3:
        for a in range(3):
            w = np.zeros(3)
            w[a] = 1.0
            m = np.zeros((n, ndof))
            m[:, :3] = np.cross(w, c)
            m[:, 3 + a] = 1.0
            modes.append(m)
    else:
        m = np.zeros((n, ndof))
        m[:, 0], m[:, 1], m[:, 2] = -c[:, 1], c[:, 0], 1.0
        modes.append(m)
    return np.array([mm.ravel() for mm in modes])


class LatticeSolver:
    """Factor (or precondition) a constrained stiffness matrix once, solve many times.

    Parameters
    ----------
    kind : {"direct", "cg"}
    rtol : float
        Relative tolerance of CG.
    max_rank : int
        Columns of the low-rank (Woodbury) correction before the matrix is factorised
        again.
    max_update : int
        Columns one update may bring; a larger one factorises again (their solve would
        cost about as much: on the 16 mm desiccation disk, 17 862 DOFs, a factorisation
        takes as long as some 160 columns).
    """

    def __init__(self, kind: str = "direct", rtol: float = 1e-10, max_rank: int = 600,
                 max_update: int = 150):
        if kind not in ("direct", "cg"):
            raise ValueError(f"unknown solver {kind!r}; use direct or cg")
        self.kind = kind
        self.rtol = rtol
        self.max_rank = max_rank
        self.max_update = max_update
        self.ksp = None
        self.K = None                                # the operator, once set
        self.factorisations = 0
        self.solves = 0
        self._reset_updates()

    # ----------------------------------------------------- low-rank updates
    def _reset_updates(self):
        self._Ut = None                              # Ûᵀ on this process's rows (rank, n_own)
        self._Wbuf = None                            # (n_own, capacity): A₀⁻¹ Û in [:, :rank]
        self._S = np.zeros((0, 0))
        self._S_lu = None                            # LU factors of S
        self._Y0 = None                              # A₀⁻¹ B of the last solve_many (own rows)
        self._bc = None                              # and its held values
        self._last = None                            # (first, end, kept springs) of the
        #                                              last update's columns
    @property
    def _W(self) -> np.ndarray:
        return self._Wbuf[:, :self.rank]

    @property
    def rank(self) -> int:
        """Columns of the low-rank correction held since the last factorisation."""
        return int(self._S.shape[0])

    def add_update(self, dofs: np.ndarray, Bt: np.ndarray, dD: np.ndarray) -> None:
        """Record ``K ← K + P Bt diag(dD) Btᵀ Pᵀ`` (one element, ``dofs`` in PETSc order).

        The factorisation is kept; solves apply the Sherman–Morrison–Woodbury formula
        ``A⁻¹ = A₀⁻¹ − W S⁻¹ Ûᵀ A₀⁻¹`` with ``Û`` the update's columns (zero on
        constrained rows), ``W = A₀⁻¹ Û`` and ``S = diag(dD)⁻¹ + Ûᵀ W``. ``K`` itself must
        be changed by the caller as well (it lifts prescribed displacements). When the
        rank passes ``max_rank``, one update brings more than ``max_update`` columns (its
        solve would cost about as much as a factorisation), or ``S`` becomes singular
        (the change frees part of the lattice), the matrix is factorised again.
        """
        dofs = np.asarray(dofs)
        nz = np.abs(dD) > 0
        self._last = None
        if not nz.any():
            self._last = (self.rank, self.rank, nz)
            return
        if not self.takes_update(int(nz.sum())):
            self.set_operator(self.K, self.rows)
            return
        keep = ~np.isin(dofs, self.rows)
        Bt = np.where(keep[:, None], np.asarray(Bt, dtype=float), 0.0)
        Bt, dD = Bt[:, nz], np.asarray(dD, dtype=float)[nz]
        from scipy.linalg import lapack, lu_factor

        W = self._solve0_sparse(dofs, Bt)            # all columns in one MUMPS solve
        r0 = self.rank
        r1 = r0 + dD.size
        if self._Wbuf is None or self._Wbuf.shape[1] < r1:   # grow by doubling
            cap = min(self.max_rank, max(2 * r1, 48))
            buf = np.empty((W.shape[0], cap))
            if r0:
                buf[:, :r0] = self._W
            self._Wbuf = buf
        self._Wbuf[:, r0:r1] = W
        # new blocks of S = C⁻¹ + Ûᵀ W: old rows × new columns, and the new rows, summed
        # over the processes' rows in one reduction
        own = self._own_rows(dofs)
        new_rows = Bt[own].T @ self._Wbuf[dofs[own] - self._first, :r1]   # (k, r_old + k)
        old_new = (self._Ut @ W if r0 else np.zeros((0, dD.size)))
        blocks = summed(self._comm, np.concatenate([old_new.ravel(), new_rows.ravel()]))
        self._Ut = self._stacked(dofs[own] - self._first, Bt[own])
        S = np.zeros((r1, r1))
        S[:r0, :r0] = self._S
        S[:r0, r0:] = blocks[:old_new.size].reshape(old_new.shape)
        S[r0:, :] = blocks[old_new.size:].reshape(dD.size, r1)      # (k, r_old + k)
        S[r0:, r0:] += np.diag(1.0 / dD)
        self._S = S
        # a mechanism makes S singular: estimate its condition (Jacobi-scaled, LAPACK's
        # gecon on the LU factors that the solves reuse) and let MUMPS judge
        d = np.sqrt(np.abs(np.diag(S)))
        Ss = S / np.outer(d, d)
        lu, piv = lu_factor(Ss, check_finite=False)
        rcond, _ = lapack.dgecon(lu, np.abs(Ss).sum(axis=0).max(), norm="1")
        if not rcond > 1e-12:
            self.set_operator(self.K, self.rows)
            return
        self._S_lu = (lu, piv, d)
        self._last = (r0, r1, nz)

    def takes_update(self, columns: int) -> bool:
        """Whether an update of that many columns is applied by Woodbury (else
        :meth:`add_update` factorises again)."""
        return (self.kind == "direct" and self.rank + columns <= self.max_rank
                and columns <= self.max_update)

    def _own_rows(self, dofs: np.ndarray) -> np.ndarray:
        """(len(dofs),) bool: the DOFs (PETSc order) among this process's rows."""
        return (dofs >= self._first) & (dofs < self._first + self._n_own)

    def _stacked(self, rows: np.ndarray, Bt: np.ndarray):
        """``Ûᵀ`` on this process's rows (one sparse matrix (rank, n_own)) with the
        columns ``Bt`` (k, columns) of a new update at its own ``rows`` (k,) below
        those recorded so far (in place of a stack rebuilt from every update: 4 % of an
        event of the 15 276-DOF prism)."""
        from scipy.sparse import csr_matrix, vstack

        k = Bt.shape[1]
        new = csr_matrix((Bt.T.ravel(), (np.repeat(np.arange(k), rows.size),
                                         np.tile(rows, k))), shape=(k, self._n_own))
        return new if self._Ut is None else vstack([self._Ut, new], format="csr")

    def _apply_Ut(self, X_own: np.ndarray) -> np.ndarray:
        """``Ûᵀ X`` (rank, columns of X) from this process's rows of X."""
        if self._Ut is None:
            return np.zeros((0, X_own.shape[1]))
        return summed(self._comm, self._Ut @ X_own)

    def _solve0_many(self, B: np.ndarray) -> np.ndarray:
        """This process's rows of ``A₀⁻¹ B`` for the columns of B (n, k): one
        multi-right-hand-side solve with the factors (about 3× faster than k solves at
        6 columns)."""
        from petsc4py import PETSc

        n, k = B.shape
        r0, r1 = self.A.getOwnershipRange()
        Bm = PETSc.Mat().createDense([(r1 - r0, n), (PETSc.DECIDE, k)],
                                     array=np.asfortranarray(B[r0:r1]),
                                     comm=self.A.getComm())
        X = self._factor_solve(Bm, k)
        Bm.destroy()
        return X

    def _factor_solve(self, B, k: int) -> np.ndarray:
        """This process's rows of ``A₀⁻¹ B`` for a PETSc matrix ``B`` of ``k`` columns:
        one solve with the factors."""
        from petsc4py import PETSc

        n = self.A.getSize()[0]
        r0, r1 = self.A.getOwnershipRange()
        Xm = PETSc.Mat().createDense([(r1 - r0, n), (PETSc.DECIDE, k)],  # own rows
                                     comm=self.A.getComm())
        Xm.setUp()
        self.ksp.getPC().getFactorMatrix().matSolve(B, Xm)
        self.solves += k
        X = np.array(Xm.getDenseArray())
        Xm.destroy()
        return X

    def _solve0_sparse(self, dofs: np.ndarray, Bt: np.ndarray) -> np.ndarray:
        """This process's rows of ``A₀⁻¹ Û`` for update columns ``Û`` that are nonzero
        at ``dofs`` (k,) alone, with values ``Bt`` (k, columns): one solve with a sparse
        right-hand side, for which MUMPS prunes its forward elimination to the part of
        the elimination tree the columns reach (the same numbers; an event of the
        15 276-DOF prism 1.28× faster on one process:
        ``benchmarks/results/compare_events_sparse.json``).

        MUMPS takes a sparse right-hand side whole on its host (the first process):
        there ``Ûᵀ`` is one sparse matrix over all the columns, elsewhere empty.
        """
        from petsc4py import PETSc

        n, k = self.K.getSize()[0], Bt.shape[1]
        comm = self.A.getComm()
        host = comm.getRank() == 0
        order = np.argsort(dofs)
        nnz = dofs.size if host else 0
        indptr = (np.arange(k + 1) * nnz).astype(PETSc.IntType) if host else \
            np.zeros(1, PETSc.IntType)
        indices = np.tile(np.asarray(dofs)[order], k if host else 0).astype(PETSc.IntType)
        values = np.ascontiguousarray(Bt[order].T).ravel() if host else np.zeros(0)
        Ut = PETSc.Mat().createAIJ([(k if host else 0, k), (n if host else 0, n)],
                                   csr=(indptr, indices, values), comm=comm)
        U = PETSc.Mat().createTranspose(Ut)
        X = self._factor_solve(U, k)
        _destroy(U, Ut)
        return X

    def _apply_Sinv(self, Y: np.ndarray) -> np.ndarray:
        """``S⁻¹ Y`` from the LU factors of the Jacobi-scaled S."""
        from scipy.linalg import lu_solve

        lu, piv, d = self._S_lu
        return lu_solve((lu, piv), Y / d[:, None], check_finite=False) / d[:, None]

    def set_operator(self, K, rows: np.ndarray, nullspace_vectors=None) -> None:
        """Constrain a copy of ``K`` (PETSc Mat, unconstrained) at ``rows`` and set it up.

        The solver owns ``K`` from here on: the operator it replaces (and its constrained
        copy) are destroyed, since PETSc matrices from dolfinx are not freed with their
        Python objects (some 15 MB per operator on a 6000-node lattice)."""
        from petsc4py import PETSc

        rows = np.asarray(rows, dtype=PETSc.IntType)
        again = self._same_pattern(K, rows)
        old = [m for m in (self.K, getattr(self, "A", None))
               if m is not None and m is not K and not (again and m is self.A)]
        self.K = K
        self.rows = rows
        self._comm = K.getComm()          # PETSc's: mpi4py loads only on several
        r0, r1 = K.getOwnershipRange()
        self._first, self._n_own = r0, r1 - r0
        if again:     # K's values into the constrained copy: MUMPS keeps its analysis
            A = self.A
            K.copy(A, structure=PETSc.Mat.Structure.SAME_NONZERO_PATTERN)
        else:
            A = K.copy()
        self._nonzeros = K.getInfo()["nz_used"]
        A.zeroRowsColumns(self.rows[(self.rows >= r0) & (self.rows < r1)], 1.0)
        # symmetric, not SPD: MUMPS then factors with LDLᵀ (SYM = 2), which detects
        # null pivots (a lattice free to move) instead of returning garbage
        A.setOption(PETSc.Mat.Option.SYMMETRIC, True)
        if self.ksp is None:
            self.ksp = PETSc.KSP().create(K.getComm())
        ksp = self.ksp
        ksp.setOperators(A)
        pc = ksp.getPC()
        if self.kind == "direct":
            ksp.setType("preonly")
            pc.setType("cholesky")
            pc.setFactorSolverType("mumps")
            pc.setFactorSetUpSolverType()
            pc.getFactorMatrix().setMumpsIcntl(24, 1)   # detect null pivots
            pc.getFactorMatrix().setMumpsCntl(3, 1e-10)  # |pivot| ≤ 1e-10 ‖A‖ is null
        else:
            ksp.setType("cg")
            pc.setType("gamg")
            ksp.setTolerances(rtol=self.rtol, atol=1e-300, max_it=20000)
            if nullspace_vectors is not None:
                vecs = []
                for v in nullspace_vectors:
                    pv = A.createVecRight()
                    pv.array[:] = v[r0:r1]
                    vecs.append(pv)
                A.setNearNullSpace(PETSc.NullSpace().create(vectors=vecs))
        try:
            ksp.setUp()
        except PETSc.Error as exc:
            raise RuntimeError(f"lattice factorisation failed ({exc}); is part of the lattice "
                               f"free to move as a rigid body (missing supports)?") from None
        if self.kind == "direct":
            info = pc.getFactorMatrix().getMumpsInfog(1)
            if info < 0:         # PETSc records a failed factorisation without raising
                raise RuntimeError(f"lattice factorisation failed (MUMPS INFOG(1) = {info}, "
                                   f"INFOG(2) = {pc.getFactorMatrix().getMumpsInfog(2)})")
            null = pc.getFactorMatrix().getMumpsInfog(28)
            if null > 0:
                raise RuntimeError(f"the lattice stiffness is singular ({null} null pivots): "
                                   f"part of it can move as a rigid body; add supports, or "
                                   f"check for elements that fracture has isolated")
        self.A = A
        _destroy(*old)
        self.factorisations += 1
        self._reset_updates()

    def _same_pattern(self, K, rows: np.ndarray) -> bool:
        """Whether ``K`` is the operator factorised last, changed in its values alone,
        with the same held ``rows``: then its factorisation keeps MUMPS's analysis (the
        ordering and the symbolic factorisation, some 20 % of a factorisation of the
        8 mm desiccation disk: 415–485 → 335–395 ms, the same factors). Decided alike on every
        process."""
        if self.kind != "direct" or getattr(self, "A", None) is None or K is not self.K:
            return False
        same = (np.array_equal(rows, self.rows)
                and K.getInfo()["nz_used"] == self._nonzeros)   # no entry added
        return not any_of(not same)[0]

    def _gather(self, rows: np.ndarray) -> np.ndarray:
        return gather_rows(self._comm, rows)

    def _lifted(self, F: np.ndarray, bc_values: np.ndarray) -> np.ndarray:
        """The right-hand sides ``F − K u_D`` (n, k) with ``u_D`` the held values
        ``bc_values`` (one column each), which the held rows carry."""
        K = self.K
        r0, r1 = K.getOwnershipRange()
        B = np.array(F, dtype=float)
        xd, b = K.createVecRight(), K.createVecLeft()
        held = np.zeros(B.shape[0])
        for c in range(B.shape[1]):
            held[self.rows] = bc_values[:, c]
            xd.array[:] = held[r0:r1]
            K.mult(xd, b)
            B[:, c] -= self._gather(b.array)
        _destroy(xd, b)
        B[self.rows] = bc_values
        return B

    def solve(self, f: np.ndarray, bc_values: np.ndarray) -> np.ndarray:
        """Solve ``K u = f`` with ``u[rows] = bc_values``; whole arrays in PETSc order
        (on every process)."""
        bc = np.asarray(bc_values, dtype=float)[:, None]
        rhs = self._lifted(np.asarray(f, dtype=float)[:, None], bc)
        r0, r1 = self.K.getOwnershipRange()
        b = _vec(self.K, rhs[r0:r1, 0])
        u = self.K.createVecRight()
        self.ksp.solve(b, u)
        reason = self.ksp.getConvergedReason()
        y = np.array(u.array)
        _destroy(b, u)
        if reason < 0:
            raise RuntimeError(f"lattice solve failed (PETSc KSP reason {reason}); "
                               f"is the lattice free to move as a rigid body?")
        self.solves += 1
        return self._corrected(y[:, None], bc)[:, 0]

    def solve_many(self, F: np.ndarray, bc_values: np.ndarray) -> np.ndarray:
        """Solve for the columns of ``F`` (n, k) with ``u[rows] = bc_values[:, c]``
        (direct solver: one multi-right-hand-side solve)."""
        if self.kind != "direct":
            return np.column_stack([self.solve(F[:, c], bc_values[:, c])
                                    for c in range(F.shape[1])])
        self._Y0 = self._solve0_many(self._lifted(F, np.asarray(bc_values, dtype=float)))
        self._bc = np.array(bc_values, dtype=float)
        return self._corrected(self._Y0, self._bc)

    def _corrected(self, Y0: np.ndarray, bc: np.ndarray) -> np.ndarray:
        """``A⁻¹ B`` (whole, on every process) from this process's rows of
        ``Y0 = A₀⁻¹ B`` (Sherman–Morrison–Woodbury), held rows ``bc``."""
        Y = Y0.copy()
        if self.rank:
            Y -= self._W @ self._apply_Sinv(self._apply_Ut(Y0))
        Y = self._gather(Y)
        if self.rank:
            Y[self.rows] = bc
        return Y

    def resolve(self, c: np.ndarray) -> np.ndarray | None:
        """The last :meth:`solve_many` again after :meth:`add_update`, without a solve.

        When the right-hand sides changed by ``Û c`` with ``Û`` the update's columns
        (``c`` (ndof, k), one row per spring of the updated element: a changed prestress
        ``−Δq`` and the lifted prescribed displacements ``−ΔD B u_D``), then
        ``A₀⁻¹ ΔB = W c`` with the columns ``W`` that the update computed anyway.
        Returns None where the update refactorised (solve afresh then).
        """
        if self._Y0 is None or self._last is None:
            return None
        r0, r1, nz = self._last
        c = np.asarray(c, dtype=float)[nz]
        if r1 > r0:
            self._Y0 += self._Wbuf[:, r0:r1] @ c
        self._last = None
        return self._corrected(self._Y0, self._bc)


def _destroy(*objs) -> None:
    """Free PETSc objects now: a Vec whose ``.array`` was taken is otherwise kept alive
    (about one vector per solve, gigabytes over a long fracture run)."""
    for o in objs:
        o.destroy()


def _vec(K, values: np.ndarray):
    v = K.createVecLeft()
    v.array[:] = values
    return v
