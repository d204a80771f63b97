"""The flow's PETSc solves: the cells' bandwidth-reducing order and the systems solved
in it (the processes' blocks of rows are regions of the grid)."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from coupler import load_case, prepare
from flow.fv import System
from flow.linear import FlowSolver, cell_order
from tests.conftest import CASES


STEP = 60.0    # s


def _jacobian(case_file, *sets):
    """The first Newton system of a case's flow, at the first step of ``STEP``:
    (J, R, its flow system, grid, what ``residual`` returned for the Jacobian)."""
    setup = prepare(load_case(CASES / case_file, list(sets)))
    st, sysm = setup.flow.stepper, setup.flow.system
    R, cache = sysm.residual(st.x, st.state, st.m, STEP, 0.5 * STEP)
    J = sysm.jacobian(st.x, st.state, cache, STEP, 0.5 * STEP)
    return J, R.ravel(), sysm, setup.grid, (st, cache)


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
    grid = _jacobian("infiltration_voronoi.yaml")[3]
    order = cell_order(grid.n_nodes, *grid.element_nodes.T)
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
    J, R, sysm, _, _ = _jacobian(case, *sets)
    b = -R
    solver = FlowSolver(kind, "ilu", rtol=1e-12)
    solver.small = 0                              # every size to PETSc
    x = solver.solve(J, b, sysm.position, sysm.eq.nvar)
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


@pytest.mark.parametrize("case", ["infiltration_voronoi.yaml", "imbibition_column.yaml"],
                         ids=["richards", "two-phase"])
def test_the_processes_rows_of_the_jacobian_make_the_whole_jacobian(case, monkeypatch):
    """Each of three processes (as the launcher names them) differences only its own
    cells' rows of the Jacobian: every row is some process's, and the three parts add
    up to the Jacobian of one process exactly (the same fluxes, differenced alike)."""
    J, _, whole, _, (st, cache) = _jacobian(case)
    parts = []
    for rank in range(3):
        monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "3")
        monkeypatch.setenv("OMPI_COMM_WORLD_RANK", str(rank))
        mine = System(whole.eq, whole.conn, FlowSolver("iterative"), whole.floors)
        parts.append(mine.jacobian(st.x, st.state, cache, STEP, 0.5 * STEP).tocsr())
    monkeypatch.delenv("OMPI_COMM_WORLD_SIZE")
    rows = [np.flatnonzero(np.diff(p.indptr)) for p in parts]
    assert sum(r.size for r in rows) == J.shape[0]
    assert np.array_equal(np.sort(np.concatenate(rows)), np.arange(J.shape[0]))
    assert sum(r.size for r in rows[:2]) < J.shape[0]       # none took all
    assert abs(parts[0] + parts[1] + parts[2] - J).max() == 0.0


#: a point source in the middle of the infiltration column (its cell is one process's)
WELL = "flow.sources={well: {component: water, position: [0.02, 0.02, 0.3], rate: 1.0e-6}}"


@pytest.mark.parametrize("case, sets", [("infiltration_voronoi.yaml", [WELL]),
                                        ("imbibition_column.yaml", [])],
                         ids=["richards", "two-phase"])
def test_each_process_region_gives_its_rows_of_the_one_process_system(case, sets,
                                                                      monkeypatch):
    """Each of three processes (as the launcher names them) holds the flow on its own
    cells and one layer of ghosts: the own cells of the three are every cell once, the
    ghosts are the cells one connection away, and each process's residual and Jacobian
    rows of its own cells, and their convergence measure, are those of one process
    exactly (the same properties and fluxes, summed in the same order); a point
    source is in one process's cells."""
    sets = ["flow.solver.type=iterative", *sets]
    J, R, whole, grid, (st, cache) = _jacobian(case, *sets)
    nv = whole.eq.nvar
    R = R.reshape(-1, nv)
    err = whole.scaled(R, cache, STEP, 1e-6)
    monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "3")
    owners, parts, sourced = [], [], []
    for rank in range(3):
        monkeypatch.setenv("OMPI_COMM_WORLD_RANK", str(rank))
        flow = prepare(load_case(CASES / case, sets)).flow
        region, sysm, mine = flow.region, flow.system, flow.stepper
        own, ghosts = region.cells[:region.n_own], region.cells[region.n_own:]
        i, j = grid.element_nodes.T
        near = np.zeros(grid.n_nodes, bool)
        touching = np.isin(i, own) | np.isin(j, own)
        near[i[touching]] = near[j[touching]] = True
        near[own] = False
        assert np.array_equal(np.sort(ghosts), np.flatnonzero(near))
        assert np.array_equal(mine.x, st.x[region.cells])
        Rl, cl = sysm.residual(mine.x, mine.state, mine.m, STEP, 0.5 * STEP)
        assert np.array_equal(Rl[:region.n_own], R[own])
        sourced.append(cl["src"].sum())
        assert np.array_equal(sysm.scaled(Rl, cl, STEP, 1e-6)[:region.n_own], err[own])
        Jl = sysm.jacobian(mine.x, mine.state, cl, STEP, 0.5 * STEP).tocoo()
        dof = (region.cells[:, None] * nv + np.arange(nv)).ravel()
        parts.append(sp.csr_matrix((Jl.data, (dof[Jl.row], dof[Jl.col])), shape=J.shape))
        owners.append(own)
    monkeypatch.delenv("OMPI_COMM_WORLD_SIZE")
    assert np.array_equal(np.sort(np.concatenate(owners)), np.arange(grid.n_nodes))
    assert abs(parts[0] + parts[1] + parts[2] - J).max() == 0.0
    assert np.count_nonzero(sourced) == len(sets) - 1     # the well's, on one process
    assert sum(sourced) == cache["src"].sum()
