"""Linear solves of the lattice with PETSc: a sparse symmetric factorisation (MUMPS LDLᵀ,
which reports null pivots: a lattice free to move) by default, or CG with GAMG and the
rigid-body near-nullspace for large lattices.

Prescribed DOFs are eliminated symmetrically: rows and columns of a copy of the
stiffness matrix are zeroed with a unit diagonal, and the right-hand side carries
``f − K u_D`` on the free rows and ``u_D`` on the prescribed ones, so the system stays
symmetric (and positive definite when the supports hold every rigid-body mode).
"""
from __future__ import annotations

import numpy as np

__all__ = ["LinearSolver", "rigid_body_modes"]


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


class LinearSolver:
    """Factor (or precondition) a constrained stiffness matrix once, solve many times.

    Parameters
    ----------
    kind : {"direct", "cg"}
    rtol : float
        Relative tolerance of CG.
    """

    def __init__(self, kind: str = "direct", rtol: float = 1e-10):
        if kind not in ("direct", "cg"):
            raise ValueError(f"unknown solver {kind!r}; use direct or cg")
        self.kind = kind
        self.rtol = rtol
        self.ksp = None
        self.factorisations = 0
        self.solves = 0

    def set_operator(self, K, rows: np.ndarray, nullspace_vectors=None) -> None:
        """Constrain a copy of ``K`` (PETSc Mat, unconstrained) at ``rows`` and set it up."""
        from petsc4py import PETSc

        self.K = K
        self.rows = np.asarray(rows, dtype=PETSc.IntType)
        A = K.copy()
        A.zeroRowsColumns(self.rows, 1.0)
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
                    pv.array[:] = v
                    vecs.append(pv)
                A.setNearNullSpace(PETSc.NullSpace().create(vectors=vecs))
        try:
            ksp.setUp()
        except PETSc.Error as exc:
            raise RuntimeError(f"lattice factorisation failed ({exc}); is part of the lattice "
                               f"free to move as a rigid body (missing supports)?") from None
        if self.kind == "direct":
            null = pc.getFactorMatrix().getMumpsInfog(28)
            if null > 0:
                raise RuntimeError(f"the lattice stiffness is singular ({null} null pivots): "
                                   f"part of it can move as a rigid body; add supports, or "
                                   f"check for elements that fracture has isolated")
        self.A = A
        self.factorisations += 1

    def solve(self, f: np.ndarray, bc_values: np.ndarray) -> np.ndarray:
        """Solve ``K u = f`` with ``u[rows] = bc_values``; arrays in PETSc order."""
        K = self.K
        xd = K.createVecRight()
        xd.set(0.0)
        xd.array[self.rows] = bc_values
        b = K.createVecLeft()
        K.mult(xd, b)
        b.aypx(-1.0, _vec(K, f))                 # b = f − K u_D
        b.array[self.rows] = bc_values
        u = K.createVecRight()
        self.ksp.solve(b, u)
        reason = self.ksp.getConvergedReason()
        if reason < 0:
            raise RuntimeError(f"lattice solve failed (PETSc KSP reason {reason}); "
                               f"is the lattice free to move as a rigid body?")
        self.solves += 1
        return u.array.copy()


def _vec(K, values: np.ndarray):
    v = K.createVecLeft()
    v.array[:] = values
    return v
