"""The one seam around dolfinx (0.5): lattice elements as an interval mesh, RBSN kernels as
``numba.cfunc`` custom kernels, assembly into PETSc matrices and vectors.

Everything that depends on dolfinx's custom-kernel API (the ufcx ``tabulate_tensor``
signature, ``Form_float64``, ``IntegralType``, coefficient packing) lives here, so that a
dolfinx upgrade touches this file only.

The lattice elements (grid connections) form a mesh of interval cells embedded in 2-D or
3-D, branching at every node. The displacement space is a blocked P1 space with
``ndof = 6`` components per node in 3-D (``u``, ``θ``), 3 in 2-D. Per-element data (the
damaged spring constants, the local frame, the facet centroid and the prestress force
vector) is one DG0 vector coefficient. dolfinx reorders nodes and may reorder cells, so
the maps to the grid's order are built explicitly from ``input_global_indices``.

Under ``mpirun`` every process holds the grid; the first hands its elements to dolfinx,
whose graph partitioner distributes them, so that each process assembles the rows of
its own cells into the one distributed PETSc matrix. DOF indices here are global (PETSc
rows): :meth:`LatticeAssembler.gather` returns a distributed vector whole on every
process.

The kernels recompute the arms ``C − x`` from the cell's vertex coordinates; when
dolfinx lists a cell's vertices as (j, i), B changes sign, which leaves ``Bᵀ D B``
unchanged and is corrected in the load vector.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numba
import numpy as np
from numba.core import cgutils
from numba.core import types as _nt
from numba.extending import intrinsic

from coupler.parallel import gather_rows

__all__ = ["LatticeAssembler"]

for _name in ("ffcx", "UFL", "dolfinx"):
    logging.getLogger(_name).setLevel(logging.WARNING)

_SIG = numba.types.void(
    numba.types.CPointer(numba.types.double),   # A: element tensor
    numba.types.CPointer(numba.types.double),   # w: packed coefficients of the cell
    numba.types.CPointer(numba.types.double),   # c: constants
    numba.types.CPointer(numba.types.double),   # coordinate_dofs: (2, 3)
    numba.types.CPointer(numba.types.intc),     # entity_local_index
    numba.types.CPointer(numba.types.uint8))    # quadrature permutation


def _layout(dim: int):
    """Sizes of the per-element coefficient: springs, frame, centroid, prestress."""
    nd = 6 if dim == 3 else 3
    return nd, nd + dim * dim + dim + nd


@intrinsic
def _stack_buffer(typingctx, size, dtype):
    """A scratch buffer of ``size`` values on the kernel's stack (no heap allocation per
    element, which cost 10 % of the assembly)."""
    if not isinstance(size, _nt.IntegerLiteral):
        raise numba.core.errors.TypingError("the buffer size must be a compile-time constant")
    n = size.literal_value

    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(dtype.dtype),
                                   size=context.get_constant(_nt.intp, n))
    return _nt.CPointer(dtype.dtype)(size, dtype), codegen


@numba.njit(cache=True)
def _b3(w, X, B):
    """B (6, 12) of a 3-D element from its coefficient w and vertex coordinates X."""
    for a in range(6):
        for b in range(12):
            B[a, b] = 0.0
    for v in range(2):
        sign = -1.0 if v == 0 else 1.0
        a0 = w[15] - X[v, 0]
        a1 = w[16] - X[v, 1]
        a2 = w[17] - X[v, 2]
        for r in range(3):
            R0, R1, R2 = w[6 + 3 * r], w[6 + 3 * r + 1], w[6 + 3 * r + 2]
            B[r, 6 * v + 0] = sign * R0
            B[r, 6 * v + 1] = sign * R1
            B[r, 6 * v + 2] = sign * R2
            # R [a]×: row r of R times the skew matrix of a
            B[r, 6 * v + 3] = -sign * (R1 * a2 - R2 * a1)
            B[r, 6 * v + 4] = -sign * (R2 * a0 - R0 * a2)
            B[r, 6 * v + 5] = -sign * (R0 * a1 - R1 * a0)
            B[3 + r, 6 * v + 3] = sign * R0
            B[3 + r, 6 * v + 4] = sign * R1
            B[3 + r, 6 * v + 5] = sign * R2


@numba.njit(cache=True)
def _b2(w, X, B):
    """B (3, 6) of a 2-D element."""
    for a in range(3):
        for b in range(6):
            B[a, b] = 0.0
    for v in range(2):
        sign = -1.0 if v == 0 else 1.0
        ax = w[7] - X[v, 0]
        ay = w[8] - X[v, 1]
        for r in range(2):
            R0, R1 = w[3 + 2 * r], w[3 + 2 * r + 1]
            B[r, 3 * v + 0] = sign * R0
            B[r, 3 * v + 1] = sign * R1
            B[r, 3 * v + 2] = sign * (R0 * -ay + R1 * ax)
        B[2, 3 * v + 2] = sign


def _orientation(w, X, dim):
    # +1 when the cell's vertices are (i, j), −1 when dolfinx lists them as (j, i)
    d = 0.0
    off = 6 if dim == 3 else 3
    for c in range(dim):
        d += (X[1, c] - X[0, c]) * w[off + c]
    return 1.0 if d >= 0.0 else -1.0


_orientation_jit = numba.njit(cache=True)(_orientation)


def _make_kernels(dim: int):
    nd, ncoef = _layout(dim)
    ne = 2 * nd
    bfun = _b3 if dim == 3 else _b2
    qoff = nd + dim * dim + dim

    nb = nd * ne
    ntr = dim   # translational springs and dofs per node; the rotational springs act on
    #             rotations only

    @numba.cfunc(_SIG, nopython=True, fastmath=True)
    def stiffness(A_, w_, c_, coords_, idx_, perm_):
        A = numba.carray(A_, (ne, ne))
        w = numba.carray(w_, (ncoef,))
        X = numba.carray(coords_, (2, 3))
        B = numba.carray(_stack_buffer(nb, numba.float64), (nd, ne))
        DB = numba.carray(_stack_buffer(nd, numba.float64), (nd,))
        bfun(w, X, B)
        # Bᵀ D B, upper triangle mirrored; the rows of the rotational springs (3–5 in 3-D,
        # 2 in 2-D) vanish on the translational dofs
        for p in range(ne):
            rot_p = (p % nd) >= ntr
            for a in range(nd):
                DB[a] = w[a] * B[a, p]
            for q in range(p, ne):
                acc = 0.0
                for a in range(ntr):
                    acc += DB[a] * B[a, q]
                if rot_p and (q % nd) >= ntr:
                    for a in range(ntr, nd):
                        acc += DB[a] * B[a, q]
                A[p, q] += acc
                if q != p:
                    A[q, p] += acc

    @numba.cfunc(_SIG, nopython=True)
    def load(b_, w_, c_, coords_, idx_, perm_):
        b = numba.carray(b_, (ne,))
        w = numba.carray(w_, (ncoef,))
        X = numba.carray(coords_, (2, 3))
        B = numba.carray(_stack_buffer(nb, numba.float64), (nd, ne))
        bfun(w, X, B)
        sgn = _orientation_jit(w, X, dim)
        # prestress forces q0 act as −Bᵀ q0 on the right-hand side
        for p in range(ne):
            acc = 0.0
            for a in range(nd):
                acc += B[a, p] * w[qoff + a]
            b[p] -= sgn * acc

    return stiffness, load


_KERNELS: dict[int, tuple] = {}


def _kernels(dim: int):
    if dim not in _KERNELS:
        _KERNELS[dim] = _make_kernels(dim)
    return _KERNELS[dim]


def _elements_of(cell_nodes: np.ndarray, element_nodes: np.ndarray, n: int) -> np.ndarray:
    """The grid element of each cell given by its two grid nodes (either order)."""
    key = np.sort(cell_nodes, axis=1)
    ekey = np.sort(element_nodes, axis=1)
    order = np.argsort(ekey[:, 0] * n + ekey[:, 1])
    return order[np.searchsorted(ekey[order, 0] * n + ekey[order, 1], key[:, 0] * n + key[:, 1])]


@dataclass
class LatticeAssembler:
    """Assemble RBSN stiffness matrices and load vectors on a grid through dolfinx.

    Parameters
    ----------
    grid : geometry.Grid

    Attributes
    ----------
    node_to_dof : (n,) global dolfinx dof (block) index of each grid node
    cell_to_element : (this process's cells,) grid element of each of its dolfinx cells
    """

    grid: object

    def __post_init__(self):
        import ufl
        from mpi4py import MPI

        import dolfinx
        import dolfinx.cpp as _cpp
        from dolfinx.fem import IntegralType

        g = self.grid
        dim = g.dim
        self.dim = dim
        self.ndof, self.ncoef = _layout(dim)
        self.comm = comm = MPI.COMM_WORLD
        cell = ufl.Cell("interval", geometric_dimension=dim)
        domain = ufl.Mesh(ufl.VectorElement("Lagrange", cell, 1))
        # every process holds the grid; the first hands it to dolfinx, whose graph
        # partitioner distributes the cells over the processes
        cells = np.asarray(g.element_nodes, dtype=np.int64)
        x = np.asarray(g.x, dtype=float)
        if comm.rank:
            cells, x = cells[:0], x[:0]
        self.mesh = dolfinx.mesh.create_mesh(comm, cells, x, domain)
        mesh = self.mesh
        self.V = dolfinx.fem.VectorFunctionSpace(mesh, ("Lagrange", 1), dim=self.ndof)
        self.W = dolfinx.fem.VectorFunctionSpace(mesh, ("DG", 0), dim=self.ncoef)
        self.coef = dolfinx.fem.Function(self.W)
        # explicit maps between dolfinx's order and the grid's (this process's cells)
        ncell = mesh.topology.index_map(1).size_local
        geo = mesh.geometry.dofmap.array.reshape(-1, 2)[:ncell]
        orig = np.asarray(mesh.geometry.input_global_indices, dtype=np.int64)
        cell_nodes = orig[geo]                                 # grid nodes of each cell
        vdofs = self.V.dofmap.list.array.reshape(-1, 2)[:ncell]
        blocks = self.V.dofmap.index_map.local_to_global(vdofs.ravel().astype(np.int32))
        self.node_to_dof = np.empty(g.n_nodes, dtype=np.int64)
        for nodes, dofs in comm.allgather((cell_nodes.ravel(), blocks)):
            self.node_to_dof[nodes] = dofs
        self.cell_to_element = _elements_of(cell_nodes, g.element_nodes, g.n_nodes)
        everywhere = np.concatenate(comm.allgather(self.cell_to_element))
        if not np.array_equal(np.sort(everywhere), np.arange(g.n_elements)):
            raise RuntimeError("dolfinx cells do not map one-to-one onto grid elements")
        self.cell_coef_dof = self.W.dofmap.list.array[:ncell].astype(np.int64)
        stiff, load = _kernels(dim)
        self._keep = (stiff, load)  # the kernels must outlive the forms
        coeffs = [self.coef._cpp_object]
        self.a = _cpp.fem.Form_float64([self.V._cpp_object, self.V._cpp_object],
                                       {IntegralType.cell: ([(-1, stiff.address)], None)},
                                       coeffs, [], False, None)
        self.L = _cpp.fem.Form_float64([self.V._cpp_object],
                                       {IntegralType.cell: ([(-1, load.address)], None)},
                                       coeffs, [], False, None)
        self._cpp = _cpp
        # grid DOF (node * ndof + c) -> PETSc row
        self.perm = (self.node_to_dof[:, None] * self.ndof + np.arange(self.ndof)).ravel()

    # ---------------------------------------------------------------- data
    def set_element_data(self, springs, frames, prestress) -> None:
        """Per-element springs (m, ndof), frames (m, dim, dim), prestress forces (m, ndof)."""
        g = self.grid
        data = np.concatenate([springs, frames.reshape(g.n_elements, -1), g.facet_centroid,
                               prestress], axis=1)
        arr = self.coef.x.array.reshape(-1, self.ncoef)
        arr[self.cell_coef_dof] = data[self.cell_to_element]
        self.coef.x.scatter_forward()

    # ------------------------------------------------------------ assembly
    def matrix(self, mat_type: str = "aij", out=None):
        """The stiffness matrix (PETSc Mat, dolfinx's dof order).

        ``aij`` suits the MUMPS factorisation; ``baij`` (blocks of ndof) assembles about three
        times faster, PETSc's insertion being the cost, and suits CG/GAMG. ``out``, a
        matrix from an earlier call, is overwritten instead of creating a new one (its
        sparsity pattern is reused)."""
        cpp = self._cpp
        A = cpp.fem.petsc.create_matrix(self.a, mat_type) if out is None else out
        A.zeroEntries()
        cpp.fem.petsc.assemble_matrix(A, self.a, cpp.fem.pack_constants(self.a),
                                      cpp.fem.pack_coefficients(self.a), [])
        A.assemble()
        return A

    def vector(self):
        """The prestress load vector ``−Σ Bᵀ q0`` (PETSc Vec, dolfinx's dof order)."""
        from petsc4py import PETSc

        cpp = self._cpp
        b = cpp.la.petsc.create_vector(self.V.dofmap.index_map, self.V.dofmap.index_map_bs)
        b.set(0.0)
        with b.localForm() as loc:
            cpp.fem.assemble_vector(loc.array_w, self.L, cpp.fem.pack_constants(self.L),
                                    cpp.fem.pack_coefficients(self.L))
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        return b

    def gather(self, vec) -> np.ndarray:
        """The whole of a distributed PETSc Vec (dolfinx's dof order) on every process."""
        return gather_rows(self.comm, vec.array)

    def to_grid(self, petsc_array: np.ndarray) -> np.ndarray:
        """A dof vector in dolfinx order as (n_nodes, ndof) in grid order."""
        return np.asarray(petsc_array)[self.perm].reshape(-1, self.ndof)

    def from_grid(self, values: np.ndarray) -> np.ndarray:
        """(n_nodes, ndof) in grid order to a flat array in dolfinx order."""
        out = np.empty(self.perm.size)
        out[self.perm] = np.asarray(values).ravel()
        return out
