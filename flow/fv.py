"""Integral finite differences on the shared grid, fully implicit, Newton on all cells.

The machinery that the Richards and two-phase components share (docs/theory.md §2):

- :class:`Connections`: TOUGH's CONNE data from a :class:`geometry.Grid`, interior
  connections and boundary facets, with the gravity term of each.
- :class:`System`: residual and Jacobian of backward Euler for any set of equations that
  gives per-cell properties, accumulation (mass per volume) and connection fluxes. The
  Jacobian is differenced consistently, as TOUGH does: each primary variable is
  perturbed in all cells at once; cell terms see their own perturbation, and every
  connection flux is evaluated twice per variable, once with the upstream-end perturbed
  and once with the downstream-end, so that no Python loop runs over cells or
  connections. ``1 + n_var`` property evaluations and ``1 + 2 n_var`` flux evaluations
  make one Jacobian.
- :class:`FlowSolver` (:mod:`flow.linear`): sparse LU by default (the Jacobian is
  non-symmetric, from upstream weighting, and LU never fails to converge): scipy's
  SuperLU for small systems, PETSc's MUMPS for large ones; PETSc GMRES with ILU(0) or
  hypre BoomerAMG as the iterative option for large grids.
- :class:`TimeStepper`: TOUGH's adaptive steps: grow after a Newton solve that took few
  iterations, cut by a factor and restart from the last converged state after a failed
  one, stop with a clear message below the minimum step.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from coupler import parallel
from coupler.parallel import summed

from .linear import ConvergenceFailure, FlowSolver, Share, cell_order

__all__ = ["Connections", "System", "FlowSolver", "TimeStepper", "ConvergenceFailure",
           "StepStats", "take", "cell_order"]


def take(props: dict, idx) -> dict:
    """The properties of the cells ``idx`` (a gather of every array)."""
    return {k: v[idx] for k, v in props.items()}


@dataclass(frozen=True)
class Connections:
    """Interior connections ``a → b`` and boundary facets of a grid.

    ``m`` connections, ``nb`` boundary facets. ``grav`` is ``g · (x_a − x_b)``
    [m² s⁻²], so that the flow potential difference of a phase of density ρ is
    ``P_a − P_b − ρ grav`` (the gravity vector points along −z in 3-D, −y in 2-D).
    """

    #: (m,) first and second cell of each connection
    a: np.ndarray
    b: np.ndarray
    #: (m,) facet area [m²]
    area: np.ndarray
    #: (m,) distances of the two nodes to the facet [m]
    d_a: np.ndarray
    d_b: np.ndarray
    #: (m,) g·(x_a − x_b) [m² s⁻²]
    grav: np.ndarray
    #: (nb,) cell owning each boundary facet
    b_cell: np.ndarray
    #: (nb,) boundary facet area [m²]
    b_area: np.ndarray
    #: (nb,) node-to-facet distance [m]
    b_d: np.ndarray
    #: (nb,) g·(x_facet − x_cell) [m² s⁻²]: the exterior is side a of a boundary link
    b_grav: np.ndarray
    #: (n,) cell volumes [m³]
    volume: np.ndarray

    @classmethod
    def from_grid(cls, grid, gravity: float = 9.81) -> "Connections":
        g = np.zeros(grid.dim)
        g[-1] = -gravity
        i, j = grid.element_nodes.T
        grav = (grid.x[i] - grid.x[j]) @ g
        bc = grid.boundary_node
        b_d = np.abs(np.einsum("kd,kd->k", grid.boundary_centroid - grid.x[bc],
                               grid.boundary_normal))
        # a node on its boundary face (b_d = 0) is pinned to the boundary state
        b_d = np.maximum(b_d, 1e-3 * np.max(grid.length))
        b_grav = (grid.boundary_centroid - grid.x[bc]) @ g
        return cls(a=i.copy(), b=j.copy(), area=grid.area.copy(), d_a=grid.d[:, 0].copy(),
                   d_b=grid.d[:, 1].copy(), grav=grav, b_cell=bc.copy(),
                   b_area=grid.boundary_area.copy(), b_d=b_d, b_grav=b_grav,
                   volume=grid.volume.copy())

    @property
    def n_cells(self) -> int:
        return self.volume.shape[0]


@dataclass
class StepStats:
    """Time spent in one run of :class:`System`, split for the benchmark [s]."""

    properties: float = 0.0
    assembly: float = 0.0
    solve: float = 0.0
    iterations: int = 0


class System:
    """Backward-Euler residual and differenced Jacobian of a set of balance equations.

    ``equations`` provides ``nvar``, ``ncomp``, ``properties(x, state)``,
    ``accumulation(p)`` (n, ncomp) [kg m⁻³], ``flux(pa, pb, links=None)`` (m, ncomp)
    [kg s⁻¹] from a to b (of every connection, or of those ``links``),
    ``boundary_inflow(p_cells, t)`` (nb, ncomp) [kg s⁻¹] into the domain, ``sources(t)``
    (n, ncomp) [kg s⁻¹] and ``perturbation(x, state)`` (n, nvar).

    Under ``mpirun``, where the Newton systems are solved by PETSc, each process
    differences the Jacobian's rows of its own cells only (a contiguous block of
    :attr:`order`, the rows PETSc takes from it). With a ``region``
    (:class:`flow.region.Region`) the equations and ``conn`` are that process's region
    only, in its local numbering: its residual rows of its own cells count, the
    convergence measure is the largest over the processes, and the Newton update comes
    back at its own cells and ghosts; without one the residual, its convergence
    measure and the update are whole on every process.
    """

    def __init__(self, equations, conn: Connections, solver: FlowSolver,
                 floors: np.ndarray, region=None):
        self.eq = equations
        self.conn = conn
        self.solver = solver
        self.floors = np.asarray(floors, dtype=float)
        self.region = region
        #: (n,) bool or None: cells whose convergence allows for the rounding of
        #: their own primary variables (see :meth:`scaled`)
        self.roundoff_cells = None
        self.stats = StepStats()
        n, nv, nc = conn.n_cells, equations.nvar, equations.ncomp
        if region is not None:
            #: (n,) the grid's cells in the order the PETSc systems are solved in
            self.order = region.order
            #: the Jacobian's rows this process assembles: its share under mpirun,
            #: where PETSc solves; all of them otherwise
            self.share = share = Share.own_rows(conn, region.n_own)
            #: (n,) the place of each of this process's cells in :attr:`order`
            self.position = region.position
        else:
            self.order = cell_order(n, conn.a, conn.b)
            self.share = share = (Share.mine(self.order, conn)
                                  if parallel.size() > 1 and solver.uses_petsc(n * nv)
                                  else Share.all_of(conn))
            self.position = np.empty(n, dtype=np.int64)
            self.position[self.order] = np.arange(n)
        a, b = conn.a[share.links], conn.b[share.links]
        cells, up, down = share.cells, share.rows_at_a, share.rows_at_b
        # sparsity pattern of the four connection blocks and the diagonal, once: the
        # rows of the cells this process assembles (all on one process)
        r = lambda c: (c[:, None, None] * nc + np.arange(nc)[None, :, None])  # noqa: E731
        q = lambda c: (c[:, None, None] * nv + np.arange(nv)[None, None, :])  # noqa: E731
        shape = lambda c: np.broadcast_to(r(c), (len(c), nc, nv))  # noqa: E731
        rows = [shape(cells), shape(a[up]), shape(a[up]), shape(b[down]), shape(b[down])]
        cols = [np.broadcast_to(q(c), (len(c), nc, nv))
                for c in (cells, a[up], b[up], a[down], b[down])]
        self._shape = (n * nc, n * nv)
        self._pattern = _Pattern.of(np.concatenate([x.ravel() for x in rows]),
                                    np.concatenate([x.ravel() for x in cols]), self._shape)

    def residual(self, x, state, m_old, dt, t):
        """Residual [kg s⁻¹] per cell and component, and what the Jacobian reuses."""
        eq, c = self.eq, self.conn
        t0 = _time.perf_counter()
        p = eq.properties(x, state)
        t1 = _time.perf_counter()
        acc = eq.accumulation(p)
        q = eq.flux(take(p, c.a), take(p, c.b))
        qb = eq.boundary_inflow(take(p, c.b_cell), t)
        src = eq.sources(t)
        R = c.volume[:, None] * (acc - m_old) / dt - src
        for k in range(eq.ncomp):
            R[:, k] += (np.bincount(c.a, q[:, k], c.n_cells)
                        - np.bincount(c.b, q[:, k], c.n_cells)
                        - np.bincount(c.b_cell, qb[:, k], c.n_cells))
        self.stats.properties += t1 - t0
        self.stats.assembly += _time.perf_counter() - t1
        return R, dict(p=p, acc=acc, q=q, qb=qb, src=src)

    def scaled(self, R, cache, dt, tol, jx=None) -> np.ndarray:
        """The residual in units of what convergence allows: converged where ``≤ 1``.

        TOUGH's relative measure ``|R| dt / (V max(|M|, floor)) ≤ tol``, plus an
        allowance of 100 rounding errors of the gross flux through the cell: near
        equilibrium, and at large steps, the residual is a difference of large,
        nearly equal fluxes and cannot be smaller than their rounding error. With
        ``jx`` (n, nvar), ``|∂R_k/∂x_k| |x_k|`` from the last Jacobian, and in the
        cells ``roundoff_cells`` (the fracture cells), also 100 rounding errors of
        the cell's own primary variables: a fracture cell of tiny volume between large
        conductances cannot be balanced closer than the last bits of its pressure
        move its fluxes.
        """
        c = self.conn
        n = c.n_cells
        gross = np.abs(cache["src"]).copy()
        aq, aqb = np.abs(cache["q"]), np.abs(cache["qb"])
        for k in range(gross.shape[1]):
            gross[:, k] += (np.bincount(c.a, aq[:, k], n) + np.bincount(c.b, aq[:, k], n)
                            + np.bincount(c.b_cell, aqb[:, k], n))
        scale = c.volume[:, None] * np.maximum(np.abs(cache["acc"]), self.floors[None, :])
        eps = np.finfo(float).eps
        floor = 100.0 * eps * gross
        if jx is not None and self.roundoff_cells is not None:
            sel = self.roundoff_cells
            floor[sel] += 100.0 * eps * jx[sel]
        return np.abs(R) / (tol * scale / dt + floor)

    def error(self, R, cache, dt, tol, jx=None) -> float:
        """The largest of :meth:`scaled` over the cells that count (a process's own
        cells where it holds a region, over every process), ``inf`` where a residual is
        not finite or ``None`` (its evaluation failed)."""
        own = slice(None) if self.region is None else slice(0, self.region.n_own)
        if R is not None and np.all(np.isfinite(R[own])):
            err = float(self.scaled(R, cache, dt, tol, jx)[own].max(initial=0.0))
        else:
            err = np.inf
        return err if self.region is None else parallel.largest(err)

    def anywhere(self, flag: bool) -> bool:
        """Whether ``flag`` holds on any process (of a region's), or here."""
        return self.any_of(flag)[0]

    def any_of(self, *flags: bool) -> tuple[bool, ...]:
        """Each flag true on any process (of a region's: one collective call), or here."""
        if self.region is None:
            return tuple(bool(f) for f in flags)
        return parallel.any_of(*(bool(f) for f in flags))

    def jacobian(self, x, state, cache, dt, t) -> sp.csr_matrix:
        """The Jacobian of the residual; under ``mpirun`` with a distributed solve, only
        the rows of this process's cells (the others are left empty: each process
        differences the fluxes of the connections that reach its cells)."""
        eq, c, share = self.eq, self.conn, self.share
        p0, acc0, q0, qb0 = cache["p"], cache["acc"], cache["q"], cache["qb"]
        n, nv, nc = c.n_cells, eq.nvar, eq.ncomp
        links = share.links
        a, b = c.a[links], c.b[links]
        eps = eq.perturbation(x, state)
        d_acc = np.empty((n, nc, nv))
        d_qa = np.empty((len(a), nc, nv))
        d_qb = np.empty((len(a), nc, nv))
        d_bnd = np.empty((len(c.b_cell), nc, nv))
        pa0, pb0, q0 = take(p0, a), take(p0, b), q0[links]
        flux_links = None if share.whole else links
        for k in range(nv):
            xk = x.copy()
            xk[:, k] += eps[:, k]
            t0 = _time.perf_counter()
            pk = eq.properties(xk, state)
            t1 = _time.perf_counter()
            d_acc[:, :, k] = (eq.accumulation(pk) - acc0) / eps[:, k, None]
            d_qa[:, :, k] = (eq.flux(take(pk, a), pb0, flux_links) - q0) / eps[a, k, None]
            d_qb[:, :, k] = (eq.flux(pa0, take(pk, b), flux_links) - q0) / eps[b, k, None]
            d_bnd[:, :, k] = ((eq.boundary_inflow(take(pk, c.b_cell), t) - qb0)
                              / eps[c.b_cell, k, None])
            self.stats.properties += t1 - t0
            self.stats.assembly += _time.perf_counter() - t1
        t1 = _time.perf_counter()
        diag = c.volume[:, None, None] * d_acc / dt
        # boundary terms enter the diagonal blocks: R_n -= inflow_n
        for i in range(nc):
            for k in range(nv):
                diag[:, i, k] -= np.bincount(c.b_cell, d_bnd[:, i, k], n)
        up, down = share.rows_at_a, share.rows_at_b
        data = np.concatenate([diag[share.cells].ravel(), d_qa[up].ravel(),
                               d_qb[up].ravel(), (-d_qa[down]).ravel(),
                               (-d_qb[down]).ravel()])
        J = self._pattern.matrix(data)
        self.stats.assembly += _time.perf_counter() - t1
        return J

    def diagonal(self, J) -> np.ndarray:
        """The diagonal of a Jacobian from :meth:`jacobian`, whole on every process."""
        d = J.diagonal()
        if self.share.whole or self.region is not None:
            return d             # (a region's: its own rows, the only ones that count)
        from petsc4py import PETSc

        return summed(PETSc.COMM_WORLD, d)

    def solve(self, J, R) -> np.ndarray:
        t0 = _time.perf_counter()
        dx = self.solver.solve(J, -R.ravel(), self.position, self.eq.nvar,
                               self.order.size)
        self.stats.solve += _time.perf_counter() - t0
        self.stats.iterations += 1
        return dx.reshape(-1, self.eq.nvar)


@dataclass(frozen=True)
class _Pattern:
    """The Jacobian's sparsity pattern (CSR, rows and their columns in order) and the
    entry (``slot``) each of its differenced terms adds to, so that each Jacobian is
    one weighted count instead of a sort of its terms; an entry's terms are summed in
    the order they are given (the diagonal's, then the connections' in order)."""

    indptr: np.ndarray
    indices: np.ndarray
    slot: np.ndarray
    shape: tuple

    @classmethod
    def of(cls, rows: np.ndarray, cols: np.ndarray, shape: tuple) -> "_Pattern":
        keys, slot = np.unique(rows.astype(np.int64) * shape[1] + cols, return_inverse=True)
        indptr = np.zeros(shape[0] + 1, dtype=np.int64)
        np.cumsum(np.bincount(keys // shape[1], minlength=shape[0]), out=indptr[1:])
        return cls(indptr, keys % shape[1], slot.ravel(), shape)

    def matrix(self, terms: np.ndarray) -> sp.csr_matrix:
        """The matrix whose entries are the sums of ``terms`` (one per slot)."""
        values = np.bincount(self.slot, weights=terms, minlength=self.indices.size)
        return sp.csr_matrix((values, self.indices, self.indptr), shape=self.shape)


@dataclass
class Controls:
    """Time-step and Newton controls (the ``time_stepping`` section of a flow model)."""

    initial: float = 1.0
    maximum: float = np.inf
    minimum: float = 1e-6
    grow: float = 2.0
    cut: float = 0.25
    grow_below: int = 4
    max_iterations: int = 10
    tolerance: float = 1e-9


@dataclass
class TimeStepper:
    """Adaptive backward-Euler steps for one :class:`System` (TOUGH's step control).

    ``x``, ``state`` and ``m`` (mass per volume, (n, ncomp)) are the last converged
    solution; a failed Newton solve never leaves them changed.
    """

    system: System
    controls: Controls
    x: np.ndarray
    state: np.ndarray
    m: np.ndarray
    time: float = 0.0
    dt: float = field(default=0.0)
    #: called after each converged step with (h, cache) for the mass accounting
    on_step: object = None
    #: called after each step, converged or cut, with (time, report so far): where a
    #: long advance reports progress and may be stopped (it may raise KeyboardInterrupt;
    #: the last converged state is kept)
    between_steps: object = None
    #: a test hook: called with (time, h, iteration); True forces a failed iteration
    fail_hook: object = None

    def __post_init__(self):
        if self.dt <= 0:
            self.dt = self.controls.initial

    def newton(self, h: float):
        """One backward-Euler step of length ``h``; returns (x, state, cache, iterations).

        With a region on each process, what each computes alone (its properties and
        residual, its Jacobian rows, its update) may fail on one process only: every
        such failure is agreed on by all (:meth:`System.anywhere`) before the next
        collective call, so that every process cuts the step together."""
        sysm, c = self.system, self.controls
        x, state = self.x.copy(), self.state.copy()
        t_mid = self.time + 0.5 * h   # sources and given fluxes: midpoint rule in time
        switched = False
        jx = None
        for it in range(c.max_iterations + 1):
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                R, cache, failed = _attempt(2, sysm.residual, x, state, self.m, h, t_mid)
            err = sysm.error(R, cache, h, c.tolerance, jx)   # (inf where R is None)
            if not np.isfinite(err):
                raise ConvergenceFailure(_reason(failed, "residual is not finite"))
            if err <= 1.0 and not switched and it > 0:
                return x, state, cache, it
            if it == c.max_iterations:
                break
            J, failed = _attempt(1, self._jacobian, x, state, cache, h, t_mid, it)
            if sysm.anywhere(failed is not None):
                raise ConvergenceFailure(_reason(failed,
                                                 "Jacobian failed on another process"))
            if sysm.roundoff_cells is not None and J.shape[0] == J.shape[1]:
                jx = np.abs(sysm.diagonal(J)).reshape(x.shape) * np.abs(x)
            dx = sysm.solve(J, R)
            if sysm.anywhere(not np.all(np.isfinite(dx))):
                raise ConvergenceFailure("Newton update is not finite (singular Jacobian)")
            x, state, switched, failed = _attempt(3, sysm.eq.update, x, state, dx)
            switched, failed_anywhere = sysm.any_of(switched, failed is not None)
            if failed_anywhere:
                raise ConvergenceFailure(_reason(failed,
                                                 "Newton update failed on another process"))
        raise ConvergenceFailure(f"no convergence in {c.max_iterations} Newton iterations "
                                 f"(residual {err:.2e} × the tolerance {c.tolerance:g})")

    def _jacobian(self, x, state, cache, h, t_mid, iteration):
        if self.fail_hook is not None and self.fail_hook(self.time, h, iteration):
            raise ConvergenceFailure("failure forced by a test")
        return self.system.jacobian(x, state, cache, h, t_mid)

    def advance(self, duration: float) -> dict:
        """Advance by ``duration`` [s] in as many steps as needed."""
        c = self.controls
        end = self.time + duration
        report = dict(iterations=0, steps=0, cuts=0, last_dt=0.0)
        while self.time < end * (1 - 1e-14) and end - self.time > 1e-12 * max(duration, 1):
            h = min(self.dt, end - self.time, c.maximum)
            if end - (self.time + h) < 1e-6 * h:
                h = end - self.time
            try:
                x, state, cache, its = self.newton(h)
            except _STEP_FAILURES as exc:
                report["cuts"] += 1
                self.dt = h * c.cut
                if self.dt < c.minimum:
                    raise RuntimeError(
                        f"time step fell below the minimum {c.minimum:g} s at t = "
                        f"{self.time:g} s ({exc}); the last converged state is kept") from None
                if self.between_steps is not None:
                    self.between_steps(self.time, report)
                continue
            self.x, self.state, self.m = x, state, cache["acc"]
            self.time = end if abs(end - (self.time + h)) < 1e-9 * h else self.time + h
            if self.on_step is not None:
                self.on_step(h, cache)
            report["iterations"] += its
            report["steps"] += 1
            report["last_dt"] = h
            if its <= c.grow_below and h >= self.dt * (1 - 1e-12):
                self.dt = min(self.dt * c.grow, c.maximum)
            if self.between_steps is not None:
                self.between_steps(self.time, report)
        return report


#: what a Newton iteration may raise on one process that cuts the step
_STEP_FAILURES = (ConvergenceFailure, FloatingPointError, ValueError)


def _attempt(n: int, call, *args) -> tuple:
    """``call(*args)``'s ``n`` results followed by ``None``, or ``n`` times ``None``
    followed by the failure it raised (one of the step's)."""
    try:
        out = call(*args)
    except _STEP_FAILURES as exc:
        return (None,) * n + (exc,)
    return (*(out if n > 1 else (out,)), None)


def _reason(failure, otherwise: str) -> str:
    """The failure's message on the process where it happened, ``otherwise`` on the
    others."""
    return str(failure) if failure is not None else otherwise
