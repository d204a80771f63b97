"""The Rigid-Body-Spring Network component (``mechanics.model: rbsn``), with fracture.

Each coupling step the component receives saturation and pressures, turns them into
prestress forces on the normal springs (:mod:`lattice.loading`: swelling/shrinkage
eigenstrain, Eqs. 10–11; Biot pore pressure, Eq. 9 with the pore pressure of Eq. 6, 7 or
8; initial stress), and advances the lattice from the state at the start of the step
(λ = 0) to the state at its end (λ = 1), all loads and prescribed displacements
interpolated linearly in λ, one fracture event at a time (:mod:`lattice.step`, seed
§2.2.2).

The parts, each in its module:

- :mod:`lattice.rbsn_keys`: the case keys and variables;
- :mod:`lattice.supports`: supports, tractions and the layers at supports;
- :mod:`lattice.material`: springs (Eq. 1), strengths and fracture energies;
- :mod:`lattice.fracture`: the saw-tooth state, the stress measure (Eqs. 3–4) and the
  search for the next critical element;
- :mod:`lattice.slip`: the slip caps of sliding bases (secant law);
- :mod:`lattice.friction`, :mod:`lattice.node_contact`: the frictional contacts of
  sliding bases (Coulomb law) at their elements or their nodes
  (:mod:`lattice.contact_events`: their events);
- :mod:`lattice.stiffness`: assembly (dolfinx), solves and Woodbury updates;
- :mod:`lattice.step`: the event loop of one coupling step.

A support with ``bond: interface`` makes the elements from its nodes to free ones a
contact layer; its slips are not cracks: the first crack (``initiation``) is the first
event of another element.

The record of a run: ``events`` lists each fracture event as (time [s], element, tooth
after, load displacement [m], load [N]); ``path`` the (time, load displacement, load)
of every solve; ``initiation`` the (time, displacement) of the first crack (None: none
yet).

>>> RBSN.model, "crack_opening" in RBSN.output_var_names
('rbsn', True)
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from coupler.interface import Component, StepReport

from . import elements as el
from .fracture import FractureState
from .friction import FrictionalContact
from .node_contact import NodeContact
from .loading import FluidLoading, element_mean, pore_pressure
from .material import Material
from .measures import volumetric_strain
from .rbsn_keys import CONTACT_OUTPUTS, INPUTS, LOAD_OUTPUTS, OUTPUTS, SCHEMA, VARIABLES
from .slip import SlipCaps
from .stiffness import LatticeGeometry, Stiffness
from .step import CouplingStep
from .supports import ends_in, layer_membership, read_supports, read_tractions

__all__ = ["RBSN", "pore_pressure"]

_AMBIENT = 101325.0    # [Pa] gas and liquid pressure before the flow sets any


def _copy(fields: dict | None) -> dict | None:
    return None if fields is None else {k: v.copy() for k, v in fields.items()}


class RBSN(Component):
    """Rigid-Body-Spring Network with saw-tooth fracture, assembled through dolfinx."""

    kind = "mechanics"
    model = "rbsn"
    summary = ("Rigid-Body-Spring Network (seed §2.2): springs on the Voronoi facets, "
               "fracture by saw-tooth softening, dolfinx assembly, PETSc solve")
    schema = SCHEMA
    variables = VARIABLES
    input_var_names = INPUTS
    output_var_names = OUTPUTS

    # ------------------------------------------------------------ set-up
    def initialize(self, config: Mapping[str, Any], grid) -> None:
        self.grid = g = grid
        self.time = 0.0
        self.config = config
        self.material = Material.read(config)
        self.loading = FluidLoading.read(g, config)
        self.geometry = LatticeGeometry.of(g)
        self.supports = read_supports(config, g, self.geometry.ndof)
        self.tractions = read_tractions(config, g, self.geometry.ndof)
        if self.supports.load_support is not None:   # load outputs only with a load support
            self.output_var_names = type(self).output_var_names + LOAD_OUTPUTS
        m = g.n_elements
        self.compliant_members = layer_membership(g, self.supports.compliant)
        secant = [b for b in self.supports.sliding if b.law == "secant"]
        self.slip = SlipCaps(secant, layer_membership(g, secant), np.ones(m))
        self.slip_every = int(config["solver"]["slip_check_every"])
        self.slip_tolerance = float(config["solver"]["slip_check_tolerance"])
        self.contact = FrictionalContact.of(g, self.supports.sliding, self.geometry.R,
                                            self.geometry.ndof)
        self.node_contact = NodeContact.of(g, self.supports.sliding, self.geometry.ndof)
        if self.node_contact:
            self.output_var_names = self.output_var_names + CONTACT_OUTPUTS
        self.over_crack_band = 0              # elements longer than 2 l_ch (last step)
        self.fracture = self._intact()
        self.dfn_factor = np.ones(m)          # strength factor of the DFN facets
        dfn = np.asarray(g.fracture) >= 0
        self.dfn_factor[dfn] = self.material.dfn_strength
        self.fracture.open(dfn & (self.dfn_factor == 0.0))   # open fractures start broken
        self.stiffness = Stiffness(self.geometry, config["solver"])
        self.excluded = self._excluded()
        # state
        self.u = np.zeros(g.n_nodes * self.geometry.ndof)
        self.forces = np.zeros((m, self.geometry.ndof))
        self.eigenstrain_now = np.zeros(m)    # eigenstrain of the normal springs
        self.eigenstrain_at_step_start = None  # … at the start of the present step
        self.springs = None                   # undamaged springs (set when started)
        self.springs_before = None            # … of the last step (incremental law)
        self.load = (0.0, 0.0)                # load displacement [m] and load [N]
        self.inputs = {"saturation": np.ones(g.n_nodes),
                       "gas_pressure": np.full(g.n_nodes, _AMBIENT),
                       "liquid_pressure": np.full(g.n_nodes, _AMBIENT),
                       "fracture_liquid_pressure": np.full(m, np.nan),
                       "fracture_gas_pressure": np.full(m, np.nan),
                       "fracture_saturation": np.full(m, np.nan)}
        self.inputs_at_start = None           # inputs at t = 0 (set by the first update)
        self.inputs_before = None             # inputs at the start of the step
        self.events: list[tuple] = []
        self.path: list[tuple] = []
        self._load_elements: np.ndarray | None = None   # those touching the load support
        self.initiation = None
        self.initiation_elements = None       # where a crack counts as initiation (None: all)
        self.stop_at_initiation = False       # end the step at the first crack (its state)
        self._resume = None                   # the state inside a step to finish (restore)

    def start(self) -> None:
        """Build the dolfinx assembler (dolfinx and MPI load here, not in
        ``initialize``: ``coupler validate`` needs neither)."""
        self.stiffness.assembler

    def _intact(self) -> FractureState:
        contact = np.full(self.grid.n_elements, -1)
        for k, layer in enumerate(self.supports.contacts):
            one = ends_in(self.grid, layer.nodes).sum(axis=1) == 1
            contact[one & (contact < 0)] = k
        return FractureState.intact(self.grid.n_elements, self.material.sawtooth.teeth,
                                    contact, [(c.law, c.peel) for c in self.supports.contacts])

    def _excluded(self) -> np.ndarray:
        """Elements left out of the fracture search: one between two nodes whose every
        DOF is held carries nothing to the rest of the lattice, and one bonded to an
        unbreakable support must not break, nor one in series with a frictional contact
        (a Coulomb base at its elements: it slides)."""
        g, nd = self.grid, self.geometry.ndof
        held = np.zeros(g.n_nodes * nd, bool)
        held[self.supports.rows] = True
        node_held = held.reshape(-1, nd).all(axis=1)
        out = (node_held[g.element_nodes].all(axis=1)
               | self.supports.bonded[g.element_nodes].any(axis=1))
        out[self.contact.elements] = True
        return out

    def element_springs(self, saturation: np.ndarray) -> np.ndarray:
        """Undamaged springs (m, ndof) at the element ``saturation`` (m,)
        (:meth:`lattice.material.Material.springs`)."""
        return self.material.springs(self.grid, saturation, self.time,
                                     self.supports.compliant, self.compliant_members)

    def law_of(self, e: int):
        """The saw-tooth law of element ``e`` (its contact layer's, or the material's)."""
        k = self.fracture.contact[e]
        return self.material.sawtooth if k < 0 else self.supports.contacts[k].law

    # ------------------------------------------------------------ values
    def set_value(self, name: str, value) -> None:
        self.inputs[name] = self._check_input(name, value)

    def get_value(self, name: str) -> np.ndarray:
        g = self.grid
        self._ensure_started()
        nd = self.geometry.ndof
        if name == "displacement":
            return self.u.reshape(-1, nd)[:, :g.dim].copy()
        if name == "stress":
            fint = el.internal_forces(self.geometry.B, self.forces, g.element_nodes,
                                      g.n_nodes)
            reactions = np.zeros((g.n_nodes, nd))
            # the held DOFs', and the node contacts' (the plate's force on the node)
            rows = np.concatenate([self.supports.rows, self.node_contact.dofs.ravel()])
            reactions.ravel()[rows] = fint[rows]         # free DOFs are in equilibrium
            return el.nodal_stress(g, self.geometry.R, self.forces, reactions[:, :g.dim])
        if name == "normal_stress":
            return self.forces[:, 0] / g.area
        if name == "damage":
            return 1.0 - self.fracture.factor()
        if name == "crack_opening":
            return self._crack_opening()
        if name == "volumetric_strain":
            return volumetric_strain(self.geometry, self.u)
        if name == "base_traction":
            out = np.full((g.n_nodes, g.dim), np.nan)
            out[self.node_contact.nodes] = self.node_contact.traction(self.forces, g.dim)
            return out
        if name == "load":
            return np.asarray(self.load[1])
        if name == "load_displacement":
            return np.asarray(self.load[0])
        if name == "load_work":
            return np.asarray(self._load_work())
        if name in self.inputs:
            return self.inputs[name].copy()
        raise KeyError(f"rbsn: no output {name!r}")

    # ------------------------------------------------------- constitutive
    def element_mean(self, nodal: np.ndarray) -> np.ndarray:
        return element_mean(self.grid, nodal)

    def reference_pressure(self) -> np.ndarray:
        """(m,) pore pressure [Pa] of the elements at t = 0."""
        return self.loading.element_pore_pressure(self.inputs_at_start, self.time)

    def prestress(self, inp, springs, eigenstrain, p_ref=None) -> np.ndarray:
        """Prestress forces q (m, ndof) of the inputs ``inp`` (:mod:`lattice.loading`)."""
        if p_ref is None:
            p_ref = self.reference_pressure()
        return self.loading.prestress(inp, springs, eigenstrain,
                                      self.fracture.stiffness_factor(), p_ref, self.time,
                                      self.geometry.ndof)

    def step_eigenstrains(self, inp_a, inp_b, springs,
                          start=None) -> tuple[np.ndarray, np.ndarray]:
        """Eigenstrains of the normal springs at the start and end of a step.

        Secant: ``α_s (S − S_0)`` at both ends. Incremental (Eq. 11, ``Δσ' = E Δε_s``):
        where E changed since the last step, the starting eigenstrain is moved so that the
        normal force at the start is the one the last step ended with,
        ``k_new (δ − ε h) = k_old (δ − ε_old h)``, and the step adds ``α_s ΔS``; a step
        resumed inside (a restart file) passes the ``start`` it began with, since the
        state it was cut at is not its start.
        """
        ref = self.inputs_at_start
        if not self.loading.incremental:
            return self.loading.eigenstrain(inp_a, ref), self.loading.eigenstrain(inp_b, ref)
        eps_a = self.eigenstrain_now
        if start is not None:
            eps_a = start
        elif self.springs_before is not None:
            strain = self.normal_strain()
            eps_a = strain - self.springs_before[:, 0] / springs[:, 0] \
                * (strain - self.eigenstrain_now)
        return eps_a, eps_a + self.loading.eigenstrain_change(inp_a, inp_b)

    def external(self, t: float) -> np.ndarray:
        """Nodal forces [N] from the tractions at time ``t``, in PETSc order."""
        f = np.zeros(self.grid.n_nodes * self.geometry.ndof)
        for traction in self.tractions:
            f[traction.dofs] += traction.area * traction.value(t=t)
        out = np.zeros_like(f)
        out[self.stiffness.perm] = f
        return out

    def crack_volume(self, u, s, mask) -> float:
        """``Σ A (δ_n − s_n / k0n)`` over ``mask``, ``s`` the solid forces: the crack
        volume of those facets up to the eigenstrain term, which cancels in the
        differences it is used for."""
        dn = self.geometry.normal_opening(u, mask)
        return float(np.sum(self.grid.area[mask] * (dn - s[mask, 0] / self.springs[mask, 0])))

    # ----------------------------------------------- capabilities (FractureEvents)
    def fracture_event_count(self) -> int:
        return len(self.events)

    def first_crack(self) -> tuple[float, np.ndarray] | None:
        return self.initiation

    def watch_initiation(self, elements: np.ndarray | None, stop: bool) -> None:
        self.initiation_elements = None if elements is None else np.asarray(elements)
        self.stop_at_initiation = bool(stop)

    def measured_elements(self) -> np.ndarray:
        return ~self.excluded

    def crack_elements(self) -> np.ndarray:
        return self.fracture.contact < 0

    def statistics(self) -> dict:
        """The run's work so far: ``fracture_events``, ``factorisations`` of the stiffness
        matrix, ``slip_updates`` (times slip caps were lowered), ``contact_slips`` and
        ``contact_sticks`` (frictional contacts of Coulomb bases, at their elements or
        their nodes, that began to slide, and that stuck again), ``over_crack_band``
        (elements longer than 2 l_ch in the last step: their strength is capped with
        ``strength_cap: crack_band``, as given with ``none``) and ``crack_closures``
        (cracks closed or opened again, ``crack_closure: true``)."""
        return {"fracture_events": len(self.events),
                "factorisations": self.stiffness.solver.factorisations,
                "slip_updates": self.slip.updates,
                "contact_slips": self.contact.slips + self.node_contact.slips,
                "contact_sticks": self.contact.sticks + self.node_contact.sticks,
                "over_crack_band": self.over_crack_band,
                "crack_closures": self.fracture.closures}

    def normal_strain(self, u: np.ndarray | None = None) -> np.ndarray:
        """Total normal strain ``δ_n / h`` of every element (eigenstrain included) for
        the displacements ``u`` (grid DOF order; default the current state)."""
        u = self.u if u is None else np.asarray(u)
        return self.geometry.normal_opening(u) / self.grid.length

    def _crack_opening(self) -> np.ndarray:
        g = self.grid
        if self.inputs_at_start is None:          # not started: nothing has moved
            return np.zeros(g.n_elements)
        fac = self.fracture.factor()
        delta = self.geometry.relative(self.u)
        # the fluid's push is not the solid's
        solid = self.forces[:, 0] + self.loading.fluid_push(
            self.inputs_before, self.reference_pressure(), self.time)
        w = delta[:, 0] - self.eigenstrain_now * g.length - solid / self.springs[:, 0]
        return np.where((fac < 1.0) & ~self.fracture.closed, np.maximum(w, 0.0), 0.0)

    def crack_compliance(self, elements) -> tuple[np.ndarray, np.ndarray]:
        """How the cracks on the facets ``elements`` open under their fluid.

        Returns ``dw/dp`` (k,) [m Pa⁻¹], the opening of each facet per unit of fluid
        pressure raised on all of them at once, under the present damage (one solve
        with the present factors; intact facets: 0), and the fluid pressure (k,) [Pa]
        each facet carried in the last update (the reference pore pressure where it
        carried none, i.e. no load). The flow's fracture cells take these as their
        storage (a fixed-stress split).
        """
        self._ensure_started()
        g = self.grid
        e = np.asarray(elements, dtype=np.int64)
        k = self.fracture.damaged(self.springs)
        solver = self.stiffness.solver
        if solver.K is None:                      # before the first update
            solver.set_operator(self.stiffness.matrix(k),
                                self.stiffness.perm[self.supports.rows])
        q = np.zeros((g.n_elements, self.geometry.ndof))
        q[e, 0] = -g.area[e]                      # a unit pressure on the facets
        (du,) = self.stiffness.solve(None, [self.stiffness.load_vector(q, k)],
                                     [np.zeros(self.supports.rows.size)],
                                     self.supports.rows, factorise=False)
        fac = self.fracture.stiffness_factor()[e]     # a closed crack: 1, no opening
        dn = self.geometry.normal_opening(du, e)
        # w = δ_n − ε h − s_n / k0n with the solid force s_n = fac k0n δ_n + … (see
        # _crack_opening): the unit push adds nothing to it
        dw = np.where(fac < 1.0, (1.0 - fac) * dn, 0.0)
        p_ref = self.reference_pressure()[e]
        pf = self.inputs_before["fracture_liquid_pressure"][e]   # what the last update ended at
        return np.maximum(dw, 0.0), np.where(np.isfinite(pf), pf, p_ref)

    # --------------------------------------------------------------- step
    def load_point(self, s) -> tuple[float, float]:
        """(load displacement [m], load [N]) of the load support for forces ``s``."""
        if not self.supports.load_support:
            return (0.0, 0.0)
        nodes, c = self.supports.load_dof()
        g, nd = self.grid, self.geometry.ndof
        near = self._touching_load()        # the elements with a node on the support
        fint = el.internal_forces(self.geometry.B[near], s[near], g.element_nodes[near],
                                  g.n_nodes)
        force = float(fint.reshape(-1, nd)[nodes, c].sum())
        disp = float(self.u.reshape(-1, nd)[nodes, c].mean())
        return disp, force

    def _touching_load(self) -> np.ndarray:
        """Indices of the elements with a node on the load support (the only ones that
        load it: its reaction is theirs alone, summed in the same order)."""
        if self._load_elements is None:
            on = np.zeros(self.grid.n_nodes, bool)
            on[self.supports.load_dof()[0]] = True
            self._load_elements = np.flatnonzero(on[self.grid.element_nodes].any(axis=1))
        return self._load_elements

    def _load_work(self) -> float:
        """∫ F du along the load path (every solve of every step, events included)."""
        if len(self.path) < 2:
            return 0.0
        path = np.array(self.path)
        u, F = path[:, 1], path[:, 2]
        return float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(u)))

    def update(self, dt: float) -> StepReport:
        self._ensure_started()
        resume, self._resume = self._resume, None
        step = CouplingStep(self, dt, resume)
        step.run()
        self.springs_before = self.springs
        self.load = self.load_point(self.forces)
        self.time = step.t_a + dt
        self.inputs_before = _copy(self.inputs)
        if step.state.dp:     # the step ends at the pressure the fluid was left with
            for name in ("fracture_liquid_pressure", "fracture_gas_pressure"):
                v = self.inputs_before.get(name)
                if v is not None:
                    v[step.wet & np.isfinite(v)] += step.state.dp
        return StepReport(substeps=1, broken_elements=step.state.broken, last_dt=dt)

    def _ensure_started(self):
        """The inputs set before the first update are the state at t = 0."""
        if self.inputs_at_start is not None:
            return
        self.inputs_at_start = _copy(self.inputs)
        self.inputs_before = _copy(self.inputs)
        self.springs = self.element_springs(
            self.element_mean(self.inputs_at_start["saturation"]))
        self.forces = self.prestress(self.inputs_at_start, self.springs,
                                     self.eigenstrain_now).copy()

    # ------------------------------------------------------------ state
    def checkpoint(self) -> dict:
        f = self.fracture
        return {"time": self.time, "u": self.u.copy(), "tooth": f.tooth.copy(),
                "table_f": f.table_f.copy(), "table_k": f.table_k.copy(),
                "inputs": _copy(self.inputs), "ref": _copy(self.inputs_at_start),
                "prev": _copy(self.inputs_before),
                "s": self.forces.copy(), "eps": self.eigenstrain_now.copy(),
                "eps_step_start": (None if self.eigenstrain_at_step_start is None
                                   else self.eigenstrain_at_step_start.copy()),
                "k_prev": self.springs_before, "load": self.load,
                "slip_factor": self.slip.factor.copy(), "contact": self.contact.state(),
                "node_contact": self.node_contact.state(),
                "events": list(self.events), "path": list(self.path),
                "initiation": None if self.initiation is None
                else (self.initiation[0], self.initiation[1].copy()),
                "slip_updates": self.slip.updates,
                "factorisations": self.stiffness.solver.factorisations,
                "closed": f.closed.copy(), "closures": f.closures,
                "in_step": None}

    def restore(self, state: dict) -> None:
        f = self.fracture
        self.time = state["time"]
        self.u = state["u"].copy()
        f.tooth = state["tooth"].copy()
        f.table_f, f.table_k = state["table_f"].copy(), state["table_k"].copy()
        f.closed = np.array(state.get("closed", np.zeros(f.tooth.size, bool)))
        f.closures = int(state.get("closures", 0))
        self.inputs = _copy(state["inputs"])
        self.inputs_at_start = _copy(state["ref"])
        self.inputs_before = _copy(state["prev"])
        self.forces = state["s"].copy()
        self.eigenstrain_now = state["eps"].copy()
        start = state.get("eps_step_start")
        self.eigenstrain_at_step_start = None if start is None else np.array(start)
        self.springs_before = state["k_prev"]
        self.load = state["load"]
        self.slip.factor = state["slip_factor"].copy()
        if "contact" in state:
            self.contact.restore(state["contact"])
        if "node_contact" in state:
            self.node_contact.restore(state["node_contact"])
        self.events[:] = state["events"]
        self.path[:] = state["path"]
        ini = state["initiation"]
        self.initiation = None if ini is None else (ini[0], ini[1].copy())
        self.slip.updates = state["slip_updates"]
        self.stiffness.solver.factorisations = state["factorisations"]
        self._resume = state["in_step"]     # the next update finishes that step
