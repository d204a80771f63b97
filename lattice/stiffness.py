"""The lattice's linear algebra: the stiffness matrix assembled by dolfinx, its solves,
and spring changes applied as low-rank (Sherman–Morrison–Woodbury) updates.

A fracture event or a lowered slip cap changes the springs of a few elements: ``K``
changes by ``Bᵀ ΔD B`` on their DOFs, and with ``woodbury`` the factorisation is kept and
the change is brought in as a correction of that rank (:class:`lattice.solver.LatticeSolver`),
whose own columns also give the new end states without a solve (:meth:`Stiffness.resolve`).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from . import elements as el

__all__ = ["LatticeGeometry", "Stiffness"]


@dataclass(frozen=True)
class LatticeGeometry:
    """What never changes about the elements: their frames ``R`` (m, d, d), the
    B matrices (m, ndof, 2 ndof) from node DOFs to the relative displacement at the
    facet, and each element's DOFs ``edofs`` (m, 2 ndof) in grid order."""
    grid: object
    ndof: int
    R: np.ndarray
    B: np.ndarray
    edofs: np.ndarray

    @classmethod
    def of(cls, grid) -> LatticeGeometry:
        nd = el.ndof_per_node(grid.dim)
        R = el.frames(grid)
        i, j = grid.element_nodes.T
        B = el.b_matrix(R, grid.facet_centroid - grid.x[i], grid.facet_centroid - grid.x[j])
        edofs = (grid.element_nodes[:, :, None] * nd + np.arange(nd)).reshape(-1, 2 * nd)
        return cls(grid, nd, R, B, edofs)

    @functools.cached_property
    def _B_sparse(self):
        """The B matrices as one sparse (m ndof, n ndof) matrix over the grid's DOFs."""
        from scipy.sparse import csr_matrix

        m, nd, ne = self.B.shape
        rows = np.broadcast_to(np.arange(m * nd).reshape(m, nd, 1), self.B.shape)
        cols = np.broadcast_to(self.edofs[:, None, :], self.B.shape)
        return csr_matrix((self.B.ravel(), (rows.ravel(), cols.ravel())),
                          shape=(m * nd, self.grid.n_nodes * nd))

    def relative(self, u: np.ndarray) -> np.ndarray:
        """(m, ndof) relative displacement of each element's bodies at its facet (one
        sparse product: a batched einsum over the elements was the event loop's largest
        cost after the solves)."""
        return (self._B_sparse @ u).reshape(-1, self.ndof)

    def forces(self, u: np.ndarray, q: np.ndarray, k: np.ndarray) -> np.ndarray:
        """(m, ndof) element forces ``k B u + q`` (local axes, tension positive)."""
        return k * self.relative(u) + q

    def normal_opening(self, u: np.ndarray, elements=slice(None)) -> np.ndarray:
        """Normal relative displacement δ_n [m] of ``elements``."""
        return np.einsum("mi,mi->m", self.B[elements, 0, :], u[self.edofs[elements]])


class Stiffness:
    """Assembly and solves of the constrained lattice, in dolfinx/PETSc DOF order.

    Parameters
    ----------
    geometry : the elements (:class:`LatticeGeometry`).
    solver_config : the ``mechanics.solver`` section.
    """

    def __init__(self, geometry: LatticeGeometry, solver_config) -> None:
        from .solver import LatticeSolver

        self.geometry = geometry
        self._assembler = None
        self.solver = LatticeSolver(solver_config["type"], solver_config["rtol"],
                                    solver_config["max_rank"])
        self.woodbury = (solver_config["fracture_updates"] == "woodbury"
                         and solver_config["type"] == "direct")

    @property
    def assembler(self):
        """The dolfinx assembler, built on first use (``coupler validate`` never loads
        dolfinx)."""
        if self._assembler is None:
            from ._dolfinx import LatticeAssembler

            self._assembler = LatticeAssembler(self.geometry.grid)
        return self._assembler

    @property
    def perm(self) -> np.ndarray:
        """Grid DOF → PETSc DOF."""
        return self.assembler.perm

    def matrix(self, springs: np.ndarray):
        """The stiffness matrix (PETSc Mat) of springs ``springs`` (m, ndof)."""
        self.assembler.set_element_data(springs, self.geometry.R, np.zeros_like(springs))
        return self.assembler.matrix()

    def load_vector(self, q: np.ndarray, springs: np.ndarray) -> np.ndarray:
        """−Σ Bᵀ q assembled by the dolfinx load kernel (PETSc order)."""
        self.assembler.set_element_data(springs, self.geometry.R, q)
        v = self.assembler.vector()
        out = self.assembler.gather(v)
        v.destroy()        # dolfinx's Vec is not freed with its Python object
        return out

    def solve(self, K, rhs: list, held_values: list, held_rows, factorise: bool = True):
        """Solutions (grid order) for the right-hand sides ``rhs`` (PETSc order) with the
        held DOFs ``held_rows`` (grid order) at ``held_values``; ``factorise``: factorise
        ``K`` first."""
        if factorise:
            self.solver.set_operator(K, self.perm[held_rows])
        U = self.solver.solve_many(np.column_stack(rhs), np.column_stack(held_values))
        return tuple(self.assembler.to_grid(U[:, c]).ravel() for c in range(U.shape[1]))

    def resolve(self, columns: np.ndarray):
        """The last solutions after the latest update, with its own columns' right-hand
        sides changed by ``columns`` (Woodbury); None where the solver cannot."""
        U = self.solver.resolve(columns)
        if U is None:
            return None
        to = self.assembler.to_grid
        return tuple(to(U[:, k]).ravel() for k in range(U.shape[1]))

    def add(self, e: np.ndarray, dk: np.ndarray, K, axes=None):
        """Add the change of :meth:`change` to ``K`` alone (the factors as they are);
        returns each element's columns ``B_cᵀ v`` (k, 2 ndof, r) and DOFs (PETSc
        order)."""
        from petsc4py import PETSc

        B = self.geometry.B[e]
        cols = (np.swapaxes(B, 1, 2) if axes is None
                else np.einsum("kai,kar->kir", B, axes))            # (k, 2 ndof, r)
        dofs = self.perm[self.geometry.edofs[e]].astype(PETSc.IntType)   # (k, 2 ndof)
        if K.getComm().getRank() == 0:      # every process holds the change: one adds it
            for rows, dK in zip(dofs, el.element_stiffness(np.swapaxes(cols, 1, 2), dk)):
                K.setValues(rows, rows, dK.ravel(), addv=PETSc.InsertMode.ADD_VALUES)
        K.assemble()
        return cols, dofs

    def change(self, e: np.ndarray, dk: np.ndarray, K, axes=None) -> None:
        """Change the springs of elements ``e`` (k,) by ``dk`` (k, ndof): ``K`` in place
        and the solver's factors with it, by one Woodbury update for all of them (their
        DOFs in order of first appearance, each element's own columns), or by a
        factorisation where the solver does not take that many columns.

        With ``axes`` (k, ndof, r) the change of element c is ``Σ_a dk[c, a] v vᵀ`` over
        its axes ``v = axes[c, :, a]`` in the local frame (``dk`` (k, r)): a frictional
        contact's (:mod:`lattice.friction`); without, the springs' own axes."""
        cols, dofs = self.add(e, dk, K, axes)
        if not self._takes(dk, K):
            return
        flat = dofs.ravel()
        uniq, first, inv = np.unique(flat, return_index=True, return_inverse=True)
        order = np.argsort(first)                  # the DOFs as they first appear
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        inv = rank[inv].reshape(dofs.shape)
        r = cols.shape[2]
        Bt = np.zeros((uniq.size, e.size * r))
        for c in range(e.size):
            np.add.at(Bt, (inv[c], slice(c * r, (c + 1) * r)), cols[c])
        self.solver.add_update(uniq[order], Bt, dk.ravel())

    def add_nodal(self, dofs: np.ndarray, dk: np.ndarray, K) -> np.ndarray:
        """Add springs to the ground ``dk`` (k,) [N/m] at grid DOFs ``dofs`` (k,) to ``K``
        alone; returns their PETSc DOFs."""
        from petsc4py import PETSc

        rows = self.perm[np.asarray(dofs)].astype(PETSc.IntType)
        if K.getComm().getRank() == 0:      # every process holds the change: one adds it
            for r, d in zip(rows, np.asarray(dk, dtype=float)):
                K.setValue(r, r, d, addv=PETSc.InsertMode.ADD_VALUES)
        K.assemble()
        return rows

    def change_nodal(self, dofs: np.ndarray, dk: np.ndarray, K) -> None:
        """Change springs to the ground at grid DOFs ``dofs`` (k,) by ``dk`` (k,): ``K``
        in place and the factors with it (one Woodbury update of unit columns, or a
        factorisation where the solver does not take that many)."""
        rows = self.add_nodal(dofs, dk, K)
        if self._takes(dk, K):
            self.solver.add_update(rows, np.eye(rows.size), np.asarray(dk, dtype=float))

    def _takes(self, dk: np.ndarray, K) -> bool:
        """Whether a change ``dk`` already in ``K`` goes to the factors by Woodbury;
        False without Woodbury, or where the solver does not take that many columns
        (then ``K`` is factorised again here)."""
        if not self.woodbury:
            return False
        if not self.solver.takes_update(int(np.count_nonzero(dk))):
            self.solver.set_operator(K, self.solver.rows)          # many: factorise again
            return False
        return True
