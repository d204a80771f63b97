"""The flow's PETSc solves: the cells' bandwidth-reducing order and the systems solved
in it (the processes' blocks of rows are regions of the grid)."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from coupler import load_case, prepare
from flow.fv import FlowSolver, cell_order
from tests.conftest import CASES


def _jacobian(case_file, *sets):
    """The first Newton system of a case's flow: (J, R, unknowns per cell, grid)."""
    setup = prepare(load_case(CASES / case_file, list(sets)))
    f = setup.flow
    st, sysm = f.stepper, f.system
    h = 60.0
    R, cache = sysm.residual(st.x, st.state, st.m, h, 0.5 * h)
    J = sysm.jacobian(st.x, st.state, cache, h, 0.5 * h)
    return J, R.ravel(), f.eq.nvar, setup.grid


def _cut(order: np.ndarray, grid, blocks: int) -> float:
    """The fraction of the grid's connections between cells of two different
    contiguous blocks of ``order``."""
    position = np.empty_like(order)
    position[order] = np.arange(order.size)
    part = np.minimum(position * blocks // order.size, blocks - 1)
    i, j = grid.element_nodes.T
    return float(np.mean(part[i] != part[j]))


def test_the_cell_order_makes_contiguous_blocks_regions_of_the_grid():
    """On the Voronoi infiltration grid (random node order: 2 and 3 blocks of it cut
    about 1/2 and 2/3 of the connections, as any random split does) the blocks of the
    cell order are regions: under 6 % of the connections cross between them."""
    J, _, n_var, grid = _jacobian("infiltration_voronoi.yaml")
    order = cell_order(J, n_var)
    assert np.array_equal(np.sort(order), np.arange(grid.n_nodes))
    natural = np.arange(grid.n_nodes)
    assert _cut(natural, grid, 2) > 0.4 and _cut(natural, grid, 3) > 0.55
    assert _cut(order, grid, 2) < 0.06 and _cut(order, grid, 3) < 0.06


@pytest.mark.parametrize("case, sets", [
    ("infiltration_voronoi.yaml", ()),
    ("imbibition_column.yaml", ()),
], ids=["richards", "two-phase"])
@pytest.mark.parametrize("kind", ["direct", "iterative"])
def test_a_system_solved_in_the_cell_order_is_the_system_solved(case, sets, kind):
    """MUMPS and GMRES + ILU(0) solve in the cells' order (every unknown of a cell moved
    together); their solution, put back in the grid's order, solves the system in it:
    MUMPS's backward error ``|J x − b| / (|J| |x|)`` (max norms) within 100 rounding
    errors (LU with pivoting is backward stable), GMRES's residual within 1e-10 of the
    right-hand side's (its preconditioned residual stops at 1e-12); and each is
    SuperLU's solution within the system's condition number times that."""
    J, R, n_var, _ = _jacobian(case, *sets)
    b = -R
    solver = FlowSolver(kind, "ilu", rtol=1e-12)
    solver.small = 0                              # every size to PETSc
    x = solver.solve(J, b, n_var)
    residual = np.abs(J @ x - b).max()
    if kind == "direct":
        backward = residual / (spla.norm(J, np.inf) * np.abs(x).max())
        assert backward < 100 * np.finfo(float).eps, backward
    else:
        assert residual < 1e-10 * np.abs(b).max(), residual / np.abs(b).max()
        assert solver.linear_iterations > 0
    reference = spla.spsolve(J.tocsc(), b)
    kappa = np.linalg.cond(J.toarray(), np.inf)
    bound = kappa * (100 * np.finfo(float).eps if kind == "direct" else 1e-10)
    assert np.abs(x - reference).max() < bound * np.abs(reference).max()
