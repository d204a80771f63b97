"""Continuum check of the lattice (``mechanics.model: continuum``): small-strain linear
elasticity in dolfinx on a tetrahedral mesh of the sample.

It carries the same loads as the RBSN (docs/theory.md §4): the swelling eigenstrain
``ε_s = α_s ΔS`` (isotropic, Eq. 10), Biot's pore-pressure term ``α_p ΔP`` (Eqs. 5–9
with the pore pressure of Eq. 6, 7 or 8) and an initial isotropic stress:
``σ = C : (ε(u) − ε_s I) + (σ₀ − α_p ΔP) I``, tension positive. Flow fields are
interpolated from the flow grid's nodes to the mesh's cells (linearly along z for a
column, piecewise-linearly on the node set's Delaunay simplices otherwise); results are
evaluated back at the flow grid's nodes (stress and volumetric strain through a lumped
L2 projection onto continuous P1), so that the results file and the coupler see one
grid. With ν = 0 it is the continuum the RBSN with β₁ = β₂ = 1 represents (the
lattice has no Poisson effect).

Supports are rollers or clamps on named boundary faces of the sample's box; tractions
are given per face. The mesh is dolfinx's tetrahedral box mesh of the grid's bounding
box (box samples only), ``mesh.cells`` cells per axis.
"""
from __future__ import annotations

import logging
from typing import Any, Mapping

import numpy as np

from coupler.expressions import Expression
from coupler.interface import Component, StepReport, Variable
from coupler.schema import CaseError, Key, Section

from .loading import pore_pressure
from .rbsn_keys import FLOW_INPUTS, SCHEMA as RBSN_SCHEMA

__all__ = ["Continuum"]

_AXES = ("ux", "uy", "uz")


def _support() -> Section:
    return Section("Zero or prescribed normal (or all) displacements on a face.", {
        "surface": Key("string", "boundary face: xmin, xmax, ymin, ymax, zmin, zmax or an "
                                 "alias (bottom, top, side)"),
        "fix": Key("strings", "components held: ux, uy, uz (default all)", default=None),
        "displacement": Key("mapping", "prescribed values, component → expression of t",
                            default={}, item=Key("expression", "displacement", unit="m")),
    })


def _is_column(grid) -> bool:
    """All nodes on one vertical line (a ``column`` grid)."""
    return bool(np.ptp(grid.x[:, 0]) < 1e-12 and np.ptp(grid.x[:, 1]) < 1e-12)


class Continuum(Component):
    """Linear elasticity on tetrahedra (dolfinx), loaded like the lattice."""

    kind = "mechanics"
    model = "continuum"
    summary = ("continuum check: small-strain linear elasticity (dolfinx, P1 tetrahedra) "
               "with the lattice's eigenstrain, Biot and initial-stress loads")
    schema = {
        "material": Section("Elasticity.", {
            "youngs_modulus": Key("expression", "Young's modulus E, may use S", unit="Pa",
                                  names=("S",), exclusive_minimum=0.0),
            "poissons_ratio": Key("number", "Poisson's ratio ν (0: the lattice's)",
                                  default=0.0, minimum=0.0, exclusive_maximum=0.5),
        }, optional=False),
        "coupling": RBSN_SCHEMA["coupling"],   # the lattice's keys: one case runs either
        "initial_stress": Key("number", "initial isotropic stress, tension positive",
                              default=0.0, unit="Pa"),
        "supports": Key("mapping", "named face supports", default={}, item=_support()),
        "loads": Key("mapping", "named face tractions", default={}, item=Section(
            "A traction on a face.", {
                "surface": Key("string", "boundary face or alias"),
                "traction": Key("mapping", "traction per direction (ux, uy, uz), "
                                           "expressions of t",
                                item=Key("expression", "traction", unit="Pa")),
            })),
        "mesh": Section("The tetrahedral mesh.", {
            "cells": Key("integers", "boxes per axis, each cut into 6 tetrahedra (default: "
                                     "one box per cell or element of a column, else boxes of "
                                     "its mean cell size)", default=None,
                         length=(3,), minimum=1),
        }),
    }
    variables = FLOW_INPUTS + (
        Variable("displacement", "m", "displacement at the node", components=("dim",)),
        Variable("stress", "Pa", "stress at the node, tension positive",
                 components=("dim", "dim2")),
        Variable("volumetric_strain", "1", "trace of the strain at the node"),
    )
    input_var_names = ("saturation", "gas_pressure", "liquid_pressure")
    output_var_names = ("displacement", "stress", "volumetric_strain")

    def initialize(self, config: Mapping[str, Any], grid) -> None:
        if grid.dim != 3:
            raise CaseError("mechanics.model", "the continuum component is 3-D only")
        for name in ("ffcx", "UFL", "root"):
            logging.getLogger(name).setLevel(logging.WARNING)
        from mpi4py import MPI
        from dolfinx import fem, mesh

        self.grid, self.cfg, self.time = grid, config, 0.0
        cp = config["coupling"]
        self.alpha_s = cp["swelling_coefficient"]
        self.alpha_p = cp["biot_coefficient"]
        self.pp_choice = cp["pore_pressure"]
        self.chi = Expression(cp["bishop_chi"], names=("S",))
        self.E = Expression(config["material"]["youngs_modulus"], names=("S",))
        if cp["eigenstrain"] == "incremental" and "S" in self.E.variables:
            raise CaseError("mechanics.coupling.eigenstrain",
                            "the continuum component has the secant law only (σ = "
                            "C(E(S)) (ε − ε_s)); with a modulus that depends on S, set "
                            "eigenstrain: secant, or run the rbsn model for Eq. 11")
        self.nu = config["material"]["poissons_ratio"]
        lo, hi = grid.bounds
        cells = config["mesh"]["cells"] or self._default_cells(lo, hi)
        self.lo, self.hi = lo, hi
        self.mesh = mesh.create_box(MPI.COMM_SELF, [lo, hi], list(cells),
                                    mesh.CellType.tetrahedron)
        self.V = fem.VectorFunctionSpace(self.mesh, ("Lagrange", 1))
        self.Q = fem.FunctionSpace(self.mesh, ("DG", 0))
        self.uh = fem.Function(self.V)
        self.fields = {k: fem.Function(self.Q) for k in ("E", "eig", "pre")}
        self._faces()
        self._setup_points()
        self._interp = self._interpolator()
        self.inputs = {"saturation": np.ones(grid.n_nodes),
                       "gas_pressure": np.full(grid.n_nodes, 101325.0),
                       "liquid_pressure": np.full(grid.n_nodes, 101325.0)}
        self.ref = None
        self._forms()

    # ------------------------------------------------------------- set-up
    def _default_cells(self, lo, hi):
        """One box per cell for a column (its cells are boxes), else boxes of the mean
        cell size."""
        g = self.grid
        if _is_column(g):
            on_ends = np.isclose(g.x[:, 2].min(), lo[2]) and np.isclose(g.x[:, 2].max(), hi[2])
            return [1, 1, g.n_nodes - 1 if on_ends else g.n_nodes]
        h = np.cbrt(g.volume.mean())
        return [max(1, int(round((b - a) / h))) for a, b in zip(lo, hi)]

    def _faces(self):
        """Boundary faces of the box and the aliases the grid uses for them."""
        from dolfinx import mesh

        lo, hi = self.lo, self.hi
        tol = 1e-9 * float(np.max(hi - lo))
        self.face_marker = {}
        for d, ax in enumerate("xyz"):
            for side, val in (("min", lo[d]), ("max", hi[d])):
                self.face_marker[f"{ax}{side}"] = (
                    lambda x, d=d, val=val: np.abs(x[d] - val) < tol)
        self.face_alias = dict(self.grid.surface_aliases)
        self.fdim = self.mesh.topology.dim - 1
        self._locate = lambda name: mesh.locate_entities_boundary(
            self.mesh, self.fdim, self.face_marker[name])

    def _face_names(self, name: str, path: str) -> tuple[str, ...]:
        names = self.face_alias.get(name, (name,))
        for n in names:
            if n not in self.face_marker:
                raise CaseError(path, f"unknown face {name!r}; faces: "
                                      f"{', '.join(self.face_marker)} and aliases "
                                      f"{', '.join(self.face_alias)}")
        return names

    def _setup_points(self):
        """Cells of the mesh containing the flow grid's nodes (for output)."""
        from dolfinx import geometry

        tree = geometry.BoundingBoxTree(self.mesh, self.mesh.topology.dim)
        pts = np.asarray(self.grid.x, dtype=float)
        cand = geometry.compute_collisions(tree, pts)
        coll = geometry.compute_colliding_cells(self.mesh, cand, pts)
        cells = np.array([coll.links(k)[0] if len(coll.links(k)) else -1
                          for k in range(pts.shape[0])])
        if np.any(cells < 0):
            raise CaseError("mechanics.mesh", "some grid nodes lie outside the mesh")
        self._out_cells = cells
        # cell midpoints, where the flow fields are sampled
        self._mid = self.Q.tabulate_dof_coordinates()

    def _interpolator(self):
        """Maps nodal values of the flow grid to the mesh's cell midpoints."""
        x = self.grid.x
        if _is_column(self.grid):
            order = np.argsort(x[:, 2])
            z = x[order, 2]
            return lambda v: np.interp(self._mid[:, 2], z, v[order])
        from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

        def f(v):
            lin = LinearNDInterpolator(x, v)(self._mid)
            near = NearestNDInterpolator(x, v)(self._mid)
            return np.where(np.isfinite(lin), lin, near)
        return f

    def _forms(self):
        import ufl
        from dolfinx import fem
        from petsc4py import PETSc

        u, v = ufl.TrialFunction(self.V), ufl.TestFunction(self.V)
        E, eig, pre = self.fields["E"], self.fields["eig"], self.fields["pre"]
        nu = self.nu
        mu = E / (2 * (1 + nu))
        lmb = E * nu / ((1 + nu) * (1 - 2 * nu))
        I3 = ufl.Identity(3)
        eps = lambda w: ufl.sym(ufl.grad(w))  # noqa: E731
        sig = lambda e: 2 * mu * e + lmb * ufl.tr(e) * I3  # noqa: E731
        self._sigma = sig(eps(self.uh) - eig * I3) + pre * I3
        self._eps_v = ufl.tr(eps(self.uh))
        # supports
        bcs, self._bc_expr = [], []
        for name, sup in self.cfg["supports"].items():
            path = f"mechanics.supports.{name}"
            fix = sup["fix"] or list(_AXES)
            for d in fix:
                if d not in _AXES:
                    raise CaseError(f"{path}.fix", f"unknown component {d!r}")
            for face in self._face_names(sup["surface"], f"{path}.surface"):
                facets = self._locate(face)
                for d in fix:
                    k = _AXES.index(d)
                    dofs = fem.locate_dofs_topological(self.V.sub(k), self.fdim, facets)
                    value = fem.Constant(self.mesh, PETSc.ScalarType(0.0))
                    bcs.append(fem.dirichletbc(value, dofs, self.V.sub(k)))
                    if d in sup["displacement"]:
                        self._bc_expr.append((value, Expression(sup["displacement"][d])))
        if not bcs:
            raise CaseError("mechanics.supports", "the solid needs supports")
        self.bcs = bcs
        # tractions on the faces, by measure on marked facets
        from dolfinx.mesh import meshtags

        marks, ids, self._tractions = [], [], []
        for k, (name, spec) in enumerate(self.cfg["loads"].items(), start=1):
            for face in self._face_names(spec["surface"], f"mechanics.loads.{name}.surface"):
                f = self._locate(face)
                marks.append(f)
                ids.append(np.full(f.size, k, dtype=np.int32))
            vec = [fem.Constant(self.mesh, PETSc.ScalarType(0.0)) for _ in range(3)]
            exprs = {}
            for d, text in spec["traction"].items():
                if d not in _AXES:
                    raise CaseError(f"mechanics.loads.{name}.traction.{d}",
                                    "use ux, uy or uz")
                exprs[_AXES.index(d)] = Expression(text)
            self._tractions.append((k, vec, exprs))
        L = -ufl.inner(sig(-eig * I3) + pre * I3, eps(v)) * ufl.dx
        if marks:
            order = np.argsort(np.concatenate(marks))
            tags = meshtags(self.mesh, self.fdim, np.concatenate(marks)[order],
                            np.concatenate(ids)[order])
            ds = ufl.Measure("ds", domain=self.mesh, subdomain_data=tags)
            for k, vec, _ in self._tractions:
                L = L + ufl.inner(ufl.as_vector(vec), v) * ds(k)
        self.a = fem.form(ufl.inner(sig(eps(u)), eps(v)) * ufl.dx)
        self.L = fem.form(L)
        # lumped L2 projections onto continuous P1 (nodal values for the output)
        self.TP = fem.TensorFunctionSpace(self.mesh, ("Lagrange", 1))
        self.SP = fem.FunctionSpace(self.mesh, ("Lagrange", 1))
        tau, w = ufl.TestFunction(self.TP), ufl.TestFunction(self.SP)
        ones = ufl.as_matrix([[1.0] * 3] * 3)
        self._proj = {"stress": (fem.form(ufl.inner(self._sigma, tau) * ufl.dx),
                                 fem.form(ufl.inner(ones, tau) * ufl.dx), self.TP),
                      "volumetric_strain": (fem.form(self._eps_v * w * ufl.dx),
                                            fem.form(1.0 * w * ufl.dx), self.SP)}

    # ---------------------------------------------------------- physics
    def _pore_pressure(self, inp):
        return pore_pressure(self.pp_choice, inp, self.chi, self.grid.x, self.time)

    def _load_fields(self, t):
        ip = self._interp
        S = ip(self.inputs["saturation"])
        S0 = ip(self.ref["saturation"])
        dp = ip(self._pore_pressure(self.inputs)) - ip(self._pore_pressure(self.ref))
        self.fields["E"].x.array[:] = self.E.on_points(self._mid, t, S=S)
        self.fields["eig"].x.array[:] = self.alpha_s * (S - S0)
        self.fields["pre"].x.array[:] = self.cfg["initial_stress"] - self.alpha_p * dp
        for value, expr in self._bc_expr:
            value.value = expr(t=t)
        for _, vec, exprs in self._tractions:
            for k, e in exprs.items():
                vec[k].value = e(t=t)

    def _solve(self):
        from dolfinx.fem.petsc import assemble_matrix, assemble_vector, apply_lifting, \
            set_bc
        from petsc4py import PETSc

        A = assemble_matrix(self.a, bcs=self.bcs)
        A.assemble()
        b = assemble_vector(self.L)
        apply_lifting(b, [self.a], bcs=[self.bcs])
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        set_bc(b, self.bcs)
        ksp = PETSc.KSP().create(self.mesh.comm)
        ksp.setOperators(A)
        ksp.setType("preonly")
        ksp.getPC().setType("cholesky")
        ksp.getPC().setFactorSolverType("mumps")
        ksp.solve(b, self.uh.vector)
        self.uh.x.scatter_forward()
        ksp.destroy(); A.destroy(); b.destroy()

    def _ensure_started(self):
        if self.ref is None:
            self.ref = {k: v.copy() for k, v in self.inputs.items()}
            self._load_fields(0.0)
            self._solve()

    # --------------------------------------------------------- interface
    def set_value(self, name, value):
        self.inputs[name] = self._check_input(name, value)

    def update(self, dt: float) -> StepReport:
        self._ensure_started()
        self.time += dt
        self._load_fields(self.time)
        self._solve()
        return StepReport(substeps=1, last_dt=dt)

    def get_value(self, name):
        from dolfinx import fem

        self._ensure_started()
        pts = np.asarray(self.grid.x, dtype=float)
        if name == "displacement":
            return self.uh.eval(pts, self._out_cells)
        if name in self._proj:
            form, lumped, space = self._proj[name]
            f = fem.Function(space)
            f.x.array[:] = (fem.assemble_vector(form).array
                            / fem.assemble_vector(lumped).array)
            out = f.eval(pts, self._out_cells)
            return out.reshape(-1, 3, 3) if name == "stress" else out[:, 0]
        if name in self.inputs:
            return self.inputs[name].copy()
        raise KeyError(f"continuum: no output {name!r}")

    def checkpoint(self) -> dict:
        return {"time": self.time, "u": self.uh.x.array.copy(),
                "inputs": {k: v.copy() for k, v in self.inputs.items()},
                "ref": None if self.ref is None else {k: v.copy() for k, v in self.ref.items()}}

    def restore(self, state: dict) -> None:
        self.time = state["time"]
        self.uh.x.array[:] = state["u"]
        self.inputs = {k: v.copy() for k, v in state["inputs"].items()}
        self.ref = None if state["ref"] is None else {k: v.copy() for k, v in state["ref"].items()}
