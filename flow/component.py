"""What the Richards and two-phase components share: case keys, boundaries, sources,
time stepping, mass accounting and the component interface.

A concrete model supplies an *equations* object (``flow.richards.RichardsEquations``,
``flow.twophase.TwoPhaseEquations``) with the physics; :class:`FiniteVolumeFlow` holds
the state, drives :class:`flow.fv.TimeStepper`, keeps the mass ledger and answers the
coupler. Boundary conditions and sources: :mod:`flow.boundaries`.
"""
from __future__ import annotations

import abc
from typing import Any, Mapping

import numpy as np

from coupler import parallel
from coupler.expressions import Expression
from coupler.interface import Component, StepReport, Variable
from coupler.schema import CaseError

from coupler.fields import CONTRACT

from . import properties as props
from .constitutive import relperm_from, retention_from
from .fv import Connections, Controls, FlowSolver, System, TimeStepper, cell_order
from .region import Region
from .boundaries import BoundarySet, Sources
from .options import (EVAPORATION, FIXED, FLUX, FlowOptions, boundary_schema, check_range,
                      common_schema)

__all__ = ["FiniteVolumeFlow", "boundary_schema", "common_schema", "BoundarySet",
           "FIXED", "EVAPORATION", "FLUX"]


def _law(read, config, key: str, path: str):
    """The constitutive law of section ``key`` (a table that is not monotonic, or such,
    is bad input there)."""
    try:
        return read(config[key])
    except ValueError as exc:
        raise CaseError(f"{path}.{key}", str(exc)) from None


def _field(cfg, name, grid, path) -> np.ndarray:
    try:
        v = Expression(cfg[name]).on_points(grid.x, 0.0)
    except Exception as exc:  # an expression that cannot be evaluated here
        raise CaseError(f"{path}.{name}", str(exc)) from None
    return np.broadcast_to(np.asarray(v, dtype=float), (grid.n_nodes,)).copy()


class FiniteVolumeFlow(Component):
    """Base of the TOUGH-style flow components (state, stepping, ledger, interface).

    Subclasses set ``equations_class`` and implement :meth:`_initial_state`.
    """

    kind = "flow"
    components: tuple[str, ...] = ("water",)
    floors: tuple[float, ...] = (1.0,)
    equations_class: type = None
    base_variables = CONTRACT + (
        Variable("capillary_pressure", "Pa", "capillary pressure P_l − P_g"),
        Variable("relative_humidity", "1", "relative humidity of the pore gas (Kelvin)"),
        Variable("cell_permeability", "m2", "absolute permeability of the cell"),
        Variable("capillary_scale", "1", "Leverett factor of the capillary pressure, "
                                         "√(k₀ φ / (k φ₀)) (Eq. 14)"),
    )
    input_var_names = ("porosity", "permeability", "cell_permeability", "capillary_scale")

    # ----------------------------------------------------------- set-up
    def initialize(self, config: Mapping[str, Any], grid) -> None:
        path = "flow"
        self.grid = grid             # the shared grid: what the coupler sees
        self.time = 0.0
        self.config = config
        self.options = FlowOptions.read(config)
        self.fractures = None
        # the flow's own cells: the grid's, and a fracture cell on each fracture facet
        grid = self.flow_grid = self._with_fractures(grid, config["fractures"],
                                                     f"{path}.fractures")
        mat = config["material"]
        self.T = float(mat["temperature"])
        self.water = props.Water.read(config["fluid"])
        porosity = _field(mat, "porosity", grid, f"{path}.material")
        k_cell = _field(mat, "permeability", grid, f"{path}.material")
        for name, v in (("porosity", porosity), ("permeability", k_cell)):
            if not np.all(np.isfinite(v)) or v.min() <= 0 or (name == "porosity"
                                                               and v.max() >= 1):
                raise CaseError(f"{path}.material.{name}",
                                f"values {v.min():g} … {v.max():g} are out of range")
        if self.fractures is not None:
            fc = self.fractures
            porosity[fc.n_matrix:] = self.options.fracture_porosity
            k_cell[fc.n_matrix:] = fc.aperture ** 2 / 12.0
        self.retention = _law(retention_from, config, "capillary_pressure", path)
        self.relperm = _law(relperm_from, config, "relative_permeability", path)
        ts = config["time_stepping"]
        self.controls = Controls(initial=ts["initial"], maximum=ts["maximum"] or np.inf,
                                 minimum=ts["minimum"], grow=ts["grow"], cut=ts["cut"],
                                 grow_below=ts["grow_below"],
                                 max_iterations=ts["max_iterations"],
                                 tolerance=ts["tolerance"])
        self._build(porosity, k_cell)
        x, state = self._initial_state(config["initial"], f"{path}.initial")
        x, state = self._local(x), self._local(state)
        R, cache = self.system.residual(
            x, state, np.zeros((self.conn.n_cells, len(self.components))), 1.0, 0.0)
        self.stepper = TimeStepper(self.system, self.controls, x, state, cache["acc"],
                                   on_step=self._account)
        self._props = cache["p"]
        nbc = len(self.boundaries.names)
        self.mass0 = self.mass()
        self.inflow = np.zeros((nbc, len(self.components)))
        self.rate = np.zeros((nbc, len(self.components)))
        self.sourced = np.zeros(len(self.components))
        self.throughput = np.zeros(len(self.components))
        self.variables = self.base_variables + self.extra_variables() + self._ledger_vars()
        self.output_var_names = tuple(v.name for v in self.variables
                                      if v.name not in ("cell_permeability",
                                                        "capillary_scale"))

    def _build(self, porosity, k_cell) -> None:
        """Connections, boundaries, sources, equations and Newton system of the flow
        grid ``self.flow_grid`` with these cell porosities and permeabilities; of this
        process's region of it where it holds one (:meth:`_region`)."""
        config, grid, path, opts = self.config, self.flow_grid, "flow", self.options
        self.conn = Connections.from_grid(grid, opts.gravity)
        self.boundaries = BoundarySet(config["boundaries"], grid, f"{path}.boundaries",
                                      n_matrix=self.grid.n_nodes, growing=opts.growing)
        self.sources = Sources(config["sources"], grid, self.components, f"{path}.sources",
                               n_matrix=self.grid.n_nodes, growing=opts.growing)
        # built whole first, on every process: bad input is found alike everywhere
        self.eq = self.equations_class(self, porosity, k_cell)
        solver = FlowSolver(opts.solver, opts.preconditioner, opts.rtol)
        self.region = region = self._region(solver)
        if region is not None:
            self.conn = region.connections(self.conn)
            self.boundaries = self.boundaries.restricted(region.facets)
            self.sources = self.sources.restricted(region.local_of(), region.n_own)
            self.eq = self.equations_class(self, porosity[region.cells],
                                           k_cell[region.cells])
        self.system = System(self.eq, self.conn, solver, np.array(self.floors), region)
        if self.fractures is not None:
            self.system.roundoff_cells = self._local(
                np.arange(grid.n_nodes) >= self.fractures.n_matrix)

    def _region(self, solver) -> Region | None:
        """This process's region of the flow grid (:class:`flow.region.Region`), where
        it holds one: on several processes, where the Newton systems go to PETSc (a
        change of the fracture cells makes a new one)."""
        n = self.conn.n_cells
        if parallel.size() == 1 or not solver.uses_petsc(n * len(self.components)):
            return None
        return Region.mine(cell_order(n, self.conn.a, self.conn.b), self.conn)

    # ------------------------------------ the whole and this process's region
    def _local(self, values):
        """A whole array of the grid's cells restricted to this process's region."""
        return values if self.region is None else values[self.region.cells]

    def _whole(self, values):
        """The whole array of the grid's cells from this process's values (its
        region's), on every process."""
        return values if self.region is None else self.region.whole_cells(values)

    def _whole_links(self, values):
        """The whole array of the flow's connections from this process's (its
        region's), on every process."""
        return (values.copy() if self.region is None
                else self.region.whole_links(values, self.flow_grid.n_elements))

    def _total(self, partial):
        """``partial`` (this process's sum over its own cells or facets) summed over
        the processes."""
        return partial if self.region is None else self.region.total(partial)

    def start(self) -> None:
        """Load PETSc (and with it MPI) now when the linear solves will use it."""
        n = self.flow_grid.n_nodes * len(self.components)
        if self.system.solver.uses_petsc(n) or self.options.fracture_facets == "cracks":
            from petsc4py import PETSc  # noqa: F401

    # ----------------------------------------------- capabilities (FractureCells)
    def fracture_cells_enabled(self) -> bool:
        return self.options.fracture_facets != "none"

    def fracture_apertures(self) -> tuple[np.ndarray, np.ndarray] | None:
        fc = self.fractures
        return None if fc is None else (fc.element.copy(), fc.aperture.copy())

    def set_fractures(self, elements, aperture, compliance=None,
                      reference_pressure=None) -> None:
        """Fracture cells on the facets ``elements`` (grid element indices) with
        hydraulic apertures ``aperture`` [m], replacing the present set (a crack grows:
        give the old facets and the new). Mass is unchanged: a cell already there keeps
        its mass when its aperture changes, a new cell starts with none (its first
        guess is the state of the cell on its first side), and the water that the new
        volume holds flows in from the cells around in the next step: the suction of an
        opening crack. The matrix connections keep their permeabilities (what mechanics
        fed back).

        ``compliance`` (nf,) [m Pa⁻¹], with ``reference_pressure`` (nf,) [Pa]: how each
        aperture widens with its cell's liquid pressure about the pressure mechanics
        last saw, ``b (P) = b + s (P − P_ref)``, taken into the cell's storage until the
        next call (a fixed-stress split: without it a stiff fluid in a compliant crack
        makes the staggered coupling unstable)."""
        from geometry.fracture_flow import fracture_flow_grid

        g, st, eq, old, whole = self.grid, self.stepper, self.eq, self.fractures, self._whole
        n = g.n_nodes
        elements = np.asarray(elements, dtype=np.int64)
        b = np.broadcast_to(np.asarray(aperture, dtype=float), elements.shape)
        flow_grid, fc = fracture_flow_grid(g, elements, b)
        nf = fc.n_fracture
        ia = g.element_nodes[elements, 0]
        # the whole flow (put together from the regions), rebuilt with the new cells
        x_was, state_was, m_was = whole(st.x), whole(st.state), whole(st.m)
        x = np.concatenate([x_was[:n], x_was[ia]])
        state = np.concatenate([state_was[:n], state_was[ia]])
        v_old = np.zeros(nf)                          # fracture volume before
        m_old = np.zeros((nf, st.m.shape[1]))         # and its mass per volume
        old_k = self._element_permeability()       # what mechanics fed back, by element
        if old is not None:
            old_k[old.element] = np.nan             # not matrix connections until now
            where = np.full(g.n_elements, -1)
            where[old.element] = np.arange(old.n_fracture)
            j = where[elements]
            kept = np.flatnonzero(j >= 0)
            x[n + kept] = x_was[n + j[kept]]
            state[n + kept] = state_was[n + j[kept]]
            v_old[kept] = self.flow_grid.volume[n + j[kept]]
            m_old[kept] = m_was[n + j[kept]]
        porosity = np.concatenate([whole(eq.porosity)[:n],
                                   np.full(nf, self.options.fracture_porosity)])
        k_cell = np.concatenate([whole(eq.k_cell)[:n], b ** 2 / 12.0])
        self.fractures, self.flow_grid = fc, flow_grid
        self._build(porosity, k_cell)
        # a fracture cell keeps its mass (a new one has none): the water that a new or
        # wider crack holds flows in during the next step, the total is unchanged
        m = np.concatenate([m_was[:n], m_old * (v_old / flow_grid.volume[n:])[:, None]])
        self.eq.set_permeability(k_conn=self._matrix_permeability(old_k))
        if compliance is not None:
            s = np.broadcast_to(np.asarray(compliance, dtype=float), elements.shape)
            p_ref = np.broadcast_to(np.asarray(reference_pressure, dtype=float),
                                    elements.shape)
            if not (np.all(np.isfinite(s)) and np.all(np.isfinite(p_ref))):
                raise ValueError(f"{self.model}: fracture compliance and reference "
                                 f"pressure must be finite")
            self.eq.compliance = self._local(
                np.concatenate([np.zeros(n), np.maximum(s, 0.0) / b]))
            self.eq.reference_pressure = self._local(np.concatenate([np.zeros(n), p_ref]))
        x, state, m = self._local(x), self._local(state), self._local(m)
        self.stepper = TimeStepper(self.system, self.controls, x, state, m, time=st.time,
                                   dt=st.dt, on_step=self._account, fail_hook=st.fail_hook)
        self._props = self.eq.properties(x, state)

    def _with_fractures(self, grid, cfg, path):
        """The flow grid: ``grid``, or ``grid`` with fracture cells (``self.fractures``)."""
        if cfg["facets"] in ("none", "cracks"):
            return grid
        from geometry.fracture_flow import fracture_flow_grid

        elements = np.flatnonzero(np.asarray(grid.fracture) >= 0)
        if not elements.size:
            raise CaseError(f"{path}.facets", "the grid has no fracture facets (map "
                                              "fractures with grid.fractures)")
        try:
            b = Expression(cfg["aperture"]).on_points(grid.facet_centroid[elements], 0.0)
        except Exception as exc:
            raise CaseError(f"{path}.aperture", str(exc)) from None
        b = np.broadcast_to(np.asarray(b, dtype=float), elements.shape)
        if not np.all(np.isfinite(b)) or b.min() <= 0:
            raise CaseError(f"{path}.aperture", f"values {b.min():g} … {b.max():g}: "
                                                f"apertures must be > 0")
        flow_grid, self.fractures = fracture_flow_grid(grid, elements, b)
        return flow_grid

    def extra_variables(self) -> tuple[Variable, ...]:
        if self.options.fracture_facets == "none":
            return ()
        return (Variable("fracture_liquid_pressure", "Pa", "liquid pressure of the fracture "
                         "cell on the facet (NaN where none)", location="element"),
                Variable("fracture_saturation", "1", "liquid saturation of the fracture "
                         "cell on the facet (NaN where none)", location="element"),
                Variable("fracture_gas_pressure", "Pa", "gas pressure of the fracture "
                         "cell on the facet (NaN where none)", location="element"),
                Variable("fracture_aperture", "m", "hydraulic aperture of the fracture "
                         "cell on the facet (NaN where none)", location="element"))

    def _on_facets(self, values: np.ndarray) -> np.ndarray:
        """Fracture-cell values on the grid's elements, NaN where no fracture cell."""
        fc = self.fractures
        out = np.full(self.grid.n_elements, np.nan)
        if fc is not None:
            out[fc.element] = values[fc.n_matrix:] if values.shape[0] > fc.n_fracture \
                else values
        return out

    def _matrix_part(self, values: np.ndarray) -> np.ndarray:
        fc = self.fractures
        if fc is not None and values.ndim and values.shape[0] == fc.n_matrix + fc.n_fracture:
            return values[:fc.n_matrix]
        return values

    def _ledger_vars(self) -> tuple[Variable, ...]:
        out = []
        for c in self.components:
            out.append(Variable(f"mass_{c}", "kg", f"{c} mass in the domain", "global"))
            out.append(Variable(f"mass_balance_error_{c}", "1",
                                f"{c} mass change − inflow − sources, relative to the "
                                f"larger of the change, the gross throughput and 0.1 % of "
                                f"the initial mass",
                                "global"))
            for b in self.boundaries.names:
                out.append(Variable(f"inflow_{b}_{c}", "kg",
                                    f"cumulative {c} mass into the domain through {b}",
                                    "global"))
                out.append(Variable(f"rate_{b}_{c}", "kg/s",
                                    f"{c} mass rate into the domain through {b}", "global"))
        return tuple(out)

    @abc.abstractmethod
    def _initial_state(self, cfg, path) -> tuple[np.ndarray, np.ndarray]:
        """Primary variables (n, nvar) and phase states (n,) from ``flow.initial``."""

    # ---------------------------------------------------------- ledger
    def mass(self) -> np.ndarray:
        """(ncomp,) mass of each component in the domain [kg]."""
        own = slice(None) if self.region is None else slice(0, self.region.n_own)
        return self._total(self.conn.volume[own] @ self.stepper.m[own])

    def _account(self, h: float, cache: dict) -> None:
        qb, src = cache["qb"], cache["src"]       # (a region's: its own facets' and cells')
        idx = self.boundaries.index
        nbc, nc = len(self.boundaries.names), len(self.components)
        rate = np.array([qb[idx == k].sum(axis=0) for k in range(nbc)]).reshape(nbc, nc)
        parts = self._total(np.concatenate([rate.ravel(), src.sum(axis=0),
                                            np.abs(qb).sum(axis=0) + np.abs(src).sum(axis=0)]))
        self.rate = parts[:nbc * nc].reshape(nbc, nc)
        self.inflow += h * self.rate
        self.sourced += h * parts[nbc * nc:nbc * nc + nc]
        self.throughput += h * parts[nbc * nc + nc:]
        self._props = cache["p"]

    def mass_balance_error(self) -> np.ndarray:
        """(ncomp,) relative mass-balance error since t = 0."""
        dm = self.mass() - self.mass0
        err = dm - self.inflow.sum(axis=0) - self.sourced
        scale = np.maximum(np.maximum(np.abs(dm), self.throughput),
                           1e-3 * np.abs(self.mass0) + 1e-300)
        return err / scale

    # ------------------------------------------------------- interface
    def update(self, dt: float) -> StepReport:
        if dt <= 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        if not np.isfinite(self.stepper.controls.maximum) and self.options.maximum_step is None:
            self.stepper.controls.maximum = dt
        self.stepper.between_steps = self._between_steps
        try:
            rep = self.stepper.advance(dt)
        finally:
            self.stepper.between_steps = None
        self.time = self.stepper.time
        return StepReport(newton_iterations=rep["iterations"], substeps=rep["steps"],
                          cuts=rep["cuts"], last_dt=rep["last_dt"])

    def _between_steps(self, t: float, report: dict) -> None:
        """Between two flow steps of a coupling step: progress, and a point where the
        run may stop (not one it resumes from: the step is run again from its start)."""
        if self.heartbeat is not None:
            self.heartbeat(t, f"flow step {report['steps']} (dt {report['last_dt']:.3g} s, "
                              f"{report['cuts']} cut)")
        if self.safe_point is not None:
            self.safe_point(None)

    def get_value(self, name: str) -> np.ndarray:
        p = self._props
        eq = self.eq
        fc = self.fractures
        if name == "fracture_liquid_pressure":
            return self._on_facets(self._whole(eq.output(p, "liquid_pressure")))
        if name == "fracture_saturation":
            return self._on_facets(self._whole(eq.output(p, "saturation")))
        if name == "fracture_gas_pressure":
            return self._on_facets(self._whole(eq.output(p, "gas_pressure")))
        if name == "fracture_aperture":
            return self._on_facets(fc.aperture if fc is not None else np.zeros(0))
        simple = {"porosity": lambda: self._matrix_part(self._whole(eq.porosity.copy())),
                  "permeability": self._element_permeability,
                  "cell_permeability": lambda: self._matrix_part(
                      self._whole(eq.k_cell.copy())),
                  "capillary_scale": lambda: (np.ones(self.grid.n_nodes)
                                              if eq.pc_scale is None
                                              else self._matrix_part(
                                                  self._whole(eq.pc_scale.copy())))}
        if name in simple:
            return simple[name]()
        for c_i, c in enumerate(self.components):
            if name == f"mass_{c}":
                return np.asarray(self.mass()[c_i])
            if name == f"mass_balance_error_{c}":
                return np.asarray(self.mass_balance_error()[c_i])
            for k, b in enumerate(self.boundaries.names):
                if name == f"inflow_{b}_{c}":
                    return np.asarray(self.inflow[k, c_i])
                if name == f"rate_{b}_{c}":
                    return np.asarray(self.rate[k, c_i])
        out = eq.output(p, name)
        if out is None:
            raise KeyError(f"{self.model}: no output {name!r}; outputs: "
                           f"{', '.join(self.output_var_names)}")
        return self._matrix_part(self._whole(np.array(out, dtype=float)))

    def _element_permeability(self) -> np.ndarray:
        """Connection permeabilities on the grid's elements; a fracture facet gives its
        fracture cell's ``b² / 12``."""
        k = self._whole_links(self.eq.k_conn)
        fc = self.fractures
        if fc is None:
            return k
        out = np.empty(self.grid.n_elements)
        sel = fc.source >= 0
        out[fc.source[sel]] = k[sel]
        out[fc.element] = self._whole(self.eq.k_cell)[fc.n_matrix:]
        return out

    def _matrix_permeability(self, k_elem: np.ndarray) -> np.ndarray:
        """Flow-connection permeabilities (of this process's region) with each matrix
        connection taken from its grid element in ``k_elem`` (all of the grid's; NaN:
        keep the connection's own); the fracture connections keep theirs."""
        fc = self.fractures
        element = np.arange(k_elem.size) if fc is None else fc.source   # -1: fracture
        if self.region is not None:
            element = element[self.region.links]
        k = self.eq.k_conn.copy()
        sel = np.flatnonzero(element >= 0)
        given = k_elem[element[sel]]
        k[sel] = np.where(np.isnan(given), k[sel], given)
        return k

    def set_value(self, name: str, value) -> None:
        value = self._check_input(name, value)
        check_range(self.model, name, value)      # whole: alike on every process
        eq = self.eq
        if name == "permeability":
            eq.set_permeability(k_conn=self._matrix_permeability(value))
        elif name == "porosity":
            eq.porosity = self._with_matrix(value, eq.porosity)
        elif name == "capillary_scale":
            eq.set_capillary_scale(self._with_matrix(value, np.ones(eq.porosity.size)))
        else:
            eq.set_permeability(k_cell=self._with_matrix(value, eq.k_cell))

    def _with_matrix(self, value: np.ndarray, current: np.ndarray) -> np.ndarray:
        """The flow's cells' values (this process's) with those of the grid's cells
        from ``value`` (of every grid cell) and the fracture cells' from ``current``."""
        cells = np.arange(current.size) if self.region is None else self.region.cells
        out = current.copy()
        matrix = cells < self.grid.n_nodes
        out[matrix] = value[cells[matrix]]
        return out

    def checkpoint(self) -> dict:
        """The whole state (put together from the processes' regions, on every one)."""
        st, eq, whole = self.stepper, self.eq, self._whole
        k_conn = self._whole_links(eq.k_conn)
        return {"time": self.time, "x": whole(st.x.copy()), "state": whole(st.state.copy()),
                "m": whole(st.m.copy()), "dt": st.dt, "inflow": self.inflow.copy(),
                "rate": self.rate.copy(), "sourced": self.sourced.copy(),
                "throughput": self.throughput.copy(),
                "porosity": whole(eq.porosity.copy()), "k_conn": k_conn,
                "k_cell": whole(eq.k_cell.copy()),
                "pc_scale": None if eq.pc_scale is None else whole(eq.pc_scale.copy())}

    def restore(self, state: dict) -> None:
        st, local = self.stepper, self._local
        self.time = st.time = float(state["time"])
        st.x, st.state = local(state["x"].copy()), local(state["state"].copy())
        st.m = local(state["m"].copy())
        st.dt = float(state["dt"])
        self.inflow, self.rate = state["inflow"].copy(), state["rate"].copy()
        self.sourced = state["sourced"].copy()
        self.throughput = state["throughput"].copy()
        self.eq.porosity = local(state["porosity"].copy())
        k_conn = state["k_conn"].copy()
        self.eq.set_permeability(k_conn=k_conn if self.region is None
                                 else k_conn[self.region.links],
                                 k_cell=local(state["k_cell"].copy()))
        if state.get("pc_scale") is not None:
            self.eq.set_capillary_scale(local(state["pc_scale"]))
        self._props = self.eq.properties(st.x, st.state)
