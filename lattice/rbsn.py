"""The Rigid-Body-Spring Network component (``mechanics.model: rbsn``), with fracture.

Each coupling step the component receives saturation and pressures, turns them into
prestress forces on the normal springs (swelling/shrinkage eigenstrain, Eqs. 10–11;
Biot pore pressure, Eq. 9 with the pore pressure of Eq. 6, 7 or 8; initial stress), and
advances the lattice from the state at the start of the step (λ = 0) to the state at
its end (λ = 1), all loads and prescribed displacements interpolated linearly in λ.

Fracture is event by event (seed §2.2.2): for the current stiffness the response is
affine in λ, so each element's stress ratio ``ρ = σ_R / σ̂`` (Eqs. 3–4) reaches 1 at a
root of a quadratic. The element with the smallest critical λ (or the largest ρ > 1)
breaks: it moves to its next saw-tooth (reduced stiffness and strength, see
:mod:`lattice.softening`), the system is solved again, and the search goes on from the
same λ until none is critical up to λ = 1. Only one element breaks per solve.

A support with ``bond: interface`` makes the elements from its nodes to free ones a
contact layer: a cohesive contact of strength τ (on the facet stress ``|F| / A``
whatever the sign of F_n, or only under tension with ``interface_failure: peel``; no
friction) that softens linearly to nothing over a slip ``w_c`` in
its own number of teeth, dissipating ``τ w_c / 2`` per unit area. Its slips are not
cracks: the first crack (``initiation``) is the first event of another element.

>>> RBSN.model, "crack_opening" in RBSN.output_var_names
('rbsn', True)
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from coupler.expressions import Expression
from coupler.interface import Component, StepReport, Variable
from coupler.schema import CaseError, Key, Section

from . import elements as el
from coupler.fields import CONTRACT

from .softening import SawTooth

FLOW_INPUTS = CONTRACT[:3]   # saturation, gas and liquid pressure

__all__ = ["RBSN", "pore_pressure"]

_DOFS = {3: ("ux", "uy", "uz", "rx", "ry", "rz"), 2: ("ux", "uy", "rz")}
_TOL = 1e-9
_SLIP_RTOL = 1e-2         # slip caps: stop when no secant factor drops more than this
_SLIP_ITERATIONS = 12     # … or after this many cap updates at a step's start
_SLIP_EVENT_RTOL = 5e-2   # after an element's fracture: lower the caps that drop more than this
_SLIP_EVENT_ITERATIONS = 1  # … in this many updates (the next element to break checks again)
_BEAT_EVERY = 25          # fracture events between two heartbeats of a step


def _weakened(ft: np.ndarray, factor: np.ndarray) -> np.ndarray:
    """Tensile strengths times the DFN factors (an infinite strength stays infinite)."""
    out = np.array(ft, dtype=float)
    sel = (factor < 1.0) & np.isfinite(out)
    out[sel] *= factor[sel]
    return out


def _support_item():
    return Section("A set of nodes with prescribed displacements or rotations.", {
        "surface": Key("string", "boundary surface (or alias: bottom, top, side; boundary: "
                                 "every boundary node)", default=None),
        "nodes": Key("expression", "selector: nodes where this expression of x, y, z is "
                                   "positive (with or instead of surface)", default=None),
        "fix": Key("strings", "DOFs held: ux, uy, uz, rx, ry, rz (2-D: ux, uy, rz); "
                              "default all", default=None),
        "displacement": Key("mapping", "prescribed values of fixed DOFs, DOF name → "
                                       "expression of x, y, z, t [m or rad]; the other "
                                       "fixed DOFs stay 0", default={},
                            item=Key("expression", "prescribed value", unit="m")),
        "bond": Key("string", "breakable: elements to these nodes fracture like any other; "
                              "unbreakable: they never break (a bond to a rigid base or "
                              "loading plate that does not fail); interface: the elements "
                              "from these nodes to free ones are a contact layer with its "
                              "own strength and softening (interface_*)",
                    default="breakable", choices=("breakable", "unbreakable", "interface")),
        "interface_strength": Key("expression", "bond: interface: strength τ of the "
                                                "contact on the facet stress |F|/A (when it "
                                                "may fail: interface_failure; no friction); "
                                                "may use S and x, y, z",
                                  unit="Pa", names=("S",), default=None,
                                  exclusive_minimum=0.0),
        "interface_slip": Key("number", "bond: interface: slip (resultant relative "
                                        "displacement) at which the contact has softened "
                                        "linearly to nothing, w_c", unit="m", default=None,
                              exclusive_minimum=0.0),
        "interface_teeth": Key("integer", "bond: interface: saw-tooth steps of the contact's "
                                          "softening", default=10, minimum=1),
        "interface_failure": Key("string", "bond: interface: cohesive: the contact fails on "
                                           "|F|/A under tension or compression (it can "
                                           "slide); peel: only while its normal force is "
                                           "tensile (on |F|/A), so that under compression "
                                           "it holds in shear (a grooved plate: the soil "
                                           "cannot slide, it can lift off)",
                                 default="cohesive", choices=("cohesive", "peel")),
        "interface_stiffness": Key("expression", "stiffness k_i, per unit of the layer's "
                                                 "plan area, of a compliant layer between "
                                                 "these nodes and the free ones (any bond), "
                                                 "in series with the elements from them to "
                                                 "free nodes: their springs × 1 / (1 + E / "
                                                 "(h k_i a)), h the element length, a the "
                                                 "ratio of plan to facet area of those "
                                                 "elements; a thin layer of modulus E_i and "
                                                 "thickness t has k_i = E_i / t; may use S "
                                                 "and x, y, z",
                                   unit="Pa/m", names=("S",), default=None,
                                   exclusive_minimum=0.0),
        "interface_yield": Key("expression", "shear stress τ_y, per unit of the layer's "
                                             "plan area, at which the soil slides on these "
                                             "nodes (any bond): the elements from them to "
                                             "free nodes carry at most τ_y a A for their "
                                             "slip, the in-plan part of the relative "
                                             "displacement at their facet (a and A as for "
                                             "interface_stiffness); past it their "
                                             "translational springs soften in proportion "
                                             "(secant, irreversible), iterated on each "
                                             "coupling step's end state and checked again "
                                             "after each element that breaks (through "
                                             "its saw-teeth; every N-th with "
                                             "solver.slip_check_every); may use S and "
                                             "x, y, z",
                               unit="Pa", names=("S",), default=None, exclusive_minimum=0.0),
    })


def pore_pressure(choice: str, inp, chi=None, x=None, t: float = 0.0) -> np.ndarray:
    """Pore pressure for Biot's term: max of the phases (Eq. 6), the saturation average
    (Eq. 7) or Bishop's ``χ(S) P_l + (1 − χ) P_g`` (Eq. 8, ``chi`` an expression of S)."""
    S, pg, pl = inp["saturation"], inp["gas_pressure"], inp["liquid_pressure"]
    if choice == "max":
        return np.maximum(pg, pl)
    if choice == "average":
        return S * pl + (1.0 - S) * pg
    w = chi.on_points(x, t, S=S)
    return w * pl + (1.0 - w) * pg


class RBSN(Component):
    """Rigid-Body-Spring Network with saw-tooth fracture, assembled through dolfinx."""

    kind = "mechanics"
    model = "rbsn"
    summary = ("Rigid-Body-Spring Network (seed §2.2): springs on the Voronoi facets, "
               "fracture by saw-tooth softening, dolfinx assembly, PETSc solve")
    schema = {
        "material": Section("Elasticity and fracture (Eqs. 1–4).", {
            "youngs_modulus": Key("expression", "Young's modulus E, may use S (saturation) "
                                                "and x, y, z", unit="Pa", names=("S",),
                                  exclusive_minimum=0.0),
            "tensile_strength": Key("expression", "tensile strength f_t, may use S and x, "
                                                  "y, z (default: no fracture)", unit="Pa",
                                    names=("S",), default=None, exclusive_minimum=0.0),
            "fracture_energy": Key("expression", "fracture energy G_F, may use S and x, y, z",
                                   unit="J/m2", names=("S",), default=None,
                                   exclusive_minimum=0.0),
            "softening": Key("string", "tensile softening envelope", default="linear",
                             choices=("linear", "bilinear")),
            "teeth": Key("integer", "saw-tooth steps to complete fracture", default=10,
                         minimum=1),
            "dfn_strength": Key("number", "tensile strength factor of the facets the DFN "
                                          "mapper marked (grid.fractures): 1 intact, 0 "
                                          "open (they start fully broken)", default=1.0,
                                minimum=0.0, maximum=1.0),
            "min_projection": Key("number", "lower bound of c = F_n / F_R in A_P = A c "
                                            "(Eq. 4): 0 is the seed's criterion, whose "
                                            "σ_R diverges for shear-dominated facets",
                                  default=0.5, minimum=0.0, maximum=1.0),
            "beta1": Key("number", "shear/normal spring ratio β1 (Eq. 1)", default=1.0,
                         exclusive_minimum=0.0),
            "beta2": Key("number", "normal spring factor β2 (Eq. 1)", default=1.0,
                         exclusive_minimum=0.0),
        }, optional=False),
        "coupling": Section("How flow fields load the lattice (seed §2.3).", {
            "swelling_coefficient": Key("number", "α_s of Eq. 10: eigenstrain per unit "
                                                  "saturation change", default=0.0),
            "biot_coefficient": Key("number", "α_p of Eqs. 5 and 9", default=0.0,
                                    minimum=0.0, maximum=1.0),
            "pore_pressure": Key("string", "pore pressure: max of the phases (Eq. 6), "
                                           "saturation average (Eq. 7) or Bishop (Eq. 8)",
                                 default="max", choices=("max", "average", "bishop")),
            "bishop_chi": Key("expression", "Bishop's χ(S) for pore_pressure: bishop",
                              default="S", names=("S",)),
            "eigenstrain": Key("string", "secant: σ'_n = E(S) (ε_n − α_s ΔS) with E at the "
                                         "current saturation; incremental: Δσ'_n = E(S) "
                                         "(Δε_n − α_s ΔS) step by step (Eq. 11), so a "
                                         "change of E alone leaves the stress as it is",
                               default="secant", choices=("secant", "incremental")),
        }),
        "initial_stress": Key("number", "initial isotropic stress, tension positive",
                              default=0.0, unit="Pa"),
        "supports": Key("mapping", "named sets of supported or displaced nodes; where two "
                                   "overlap, the first listed holds the DOF", default={},
                        item=_support_item()),
        "loads": Key("mapping", "named surface tractions: each boundary node of the surface "
                                "gets traction × the area of its facets there", default={},
                     item=Section("A traction on a boundary surface.", {
                         "surface": Key("string", "boundary surface or alias"),
                         "traction": Key("mapping", "traction per direction (ux, uy, uz), "
                                                    "expressions of t", item=Key(
                                                        "expression", "traction", unit="Pa")),
                     })),
        "load_support": Key("string", "support whose reaction and displacement are "
                                      "written as load and load_displacement", default=None),
        "solver": Section("Linear solver.", {
            "type": Key("string", "direct: sparse symmetric factorisation (MUMPS LDLᵀ); cg: "
                                  "CG with GAMG and the rigid-body near-nullspace", default="direct",
                        choices=("direct", "cg")),
            "rtol": Key("number", "relative tolerance of CG", default=1e-10,
                        exclusive_minimum=0.0),
            "fracture_updates": Key("string", "after each fracture event: woodbury keeps the "
                                              "factorisation and applies the rank-6 (2-D: "
                                              "3) change by Sherman–Morrison–Woodbury "
                                              "(direct only); refactor factorises again",
                                    default="woodbury", choices=("woodbury", "refactor")),
            "max_rank": Key("integer", "woodbury: refactorise when the correction has this "
                                       "many columns", default=600, minimum=1),
            "slip_check_every": Key("integer", "sliding bases (interface_yield): check the "
                                               "slip caps again after every N-th element "
                                               "that breaks (once through its teeth) and "
                                               "when a step's events end; 1: after each "
                                               "(the cases); 2 halves the checks, their "
                                               "factorisations the main cost of a cracking "
                                               "step (README, desiccation section)",
                                    default=1, minimum=1),
        }),
        "max_events": Key("integer", "most fracture events in one coupling step",
                          default=100000, minimum=1),
        "fracture_fluid": Key("string", "fluid in fracture cells (fracture_liquid_pressure) "
                                        "through a fracture event: volume, it keeps its "
                                        "volume and its pressure drops as the crack widens "
                                        "(a fast event drains nothing); pressure, it keeps "
                                        "its pressure", default="volume",
                              choices=("volume", "pressure")),
    }
    variables = FLOW_INPUTS + (
        Variable("fracture_liquid_pressure", "Pa", "liquid pressure in the fracture cell on "
                 "the facet (NaN where none): its fluid pushes the two faces apart",
                 location="element"),
        Variable("fracture_gas_pressure", "Pa", "gas pressure in the fracture cell on the "
                 "facet (NaN: the cell is saturated, the liquid pushes)", location="element"),
        Variable("fracture_saturation", "1", "liquid saturation of the fracture cell on "
                 "the facet (NaN: 1)", location="element"),
        Variable("displacement", "m", "node displacement", components=("dim",)),
        Variable("stress", "Pa", "Voronoi-cell average stress, tension positive",
                 components=("dim", "dim2")),
        Variable("normal_stress", "Pa", "element normal stress, tension positive",
                 location="element"),
        Variable("damage", "1", "element damage ω", location="element"),
        Variable("crack_opening", "m", "element crack opening", location="element"),
        Variable("volumetric_strain", "1", "volume change of the Voronoi cell over its volume"),
        Variable("load", "N", "reaction force of the load support", location="global"),
        Variable("load_displacement", "m", "mean prescribed displacement of the load support",
                 location="global"),
        Variable("load_work", "J", "work of the load support's reaction along its "
                 "displacement since t = 0 (trapezoids over every solve, saw-tooth drops "
                 "included)", location="global"),
    )
    input_var_names = ("saturation", "gas_pressure", "liquid_pressure",
                       "fracture_liquid_pressure", "fracture_gas_pressure",
                       "fracture_saturation")
    output_var_names = ("displacement", "stress", "normal_stress", "damage", "crack_opening",
                        "volumetric_strain")

    # ------------------------------------------------------------ set-up
    def initialize(self, config: Mapping[str, Any], grid) -> None:
        from ._dolfinx import LatticeAssembler
        from .solver import LinearSolver

        self.grid = g = grid
        self.time = 0.0
        self.cfg = config
        dim = g.dim
        self.nd = el.ndof_per_node(dim)
        mat = config["material"]
        self.E_expr = Expression(mat["youngs_modulus"], names=("S",))
        self.ft_expr = (Expression(mat["tensile_strength"], names=("S",))
                        if mat["tensile_strength"] is not None else None)
        if self.ft_expr is not None and mat["fracture_energy"] is None:
            raise CaseError("mechanics.material.fracture_energy",
                            "required when tensile_strength is given")
        self.gf_expr = (Expression(mat["fracture_energy"], names=("S",))
                        if mat["fracture_energy"] is not None else None)
        self.sawtooth = SawTooth(mat["softening"], mat["teeth"])
        self.cmin = mat["min_projection"]
        cp = config["coupling"]
        self.alpha_s = cp["swelling_coefficient"]
        self.alpha_p = cp["biot_coefficient"]
        self.pp_choice = cp["pore_pressure"]
        self.chi = Expression(cp["bishop_chi"], names=("S",))
        self.incremental = cp["eigenstrain"] == "incremental"
        self.sigma0 = config["initial_stress"]
        # geometry that never changes
        self.R = el.frames(g)
        i, j = g.element_nodes.T
        self.B = el.b_matrix(self.R, g.facet_centroid - g.x[i], g.facet_centroid - g.x[j])
        self.edofs = (g.element_nodes[:, :, None] * self.nd + np.arange(self.nd)).reshape(-1, 2 * self.nd)
        self.centre = g.facet_centroid
        self._supports(config)
        self._loads(config)
        # state
        m = g.n_elements
        self.u = np.zeros(g.n_nodes * self.nd)
        self.tooth = np.zeros(m, dtype=np.int64)
        # contact-layer elements: one node in an interface support, the other free of it
        self.interface = np.full(m, -1)
        for k, (nodes, *_rest) in enumerate(self.interfaces):
            one = self._ends_in(nodes).sum(axis=1) == 1
            self.interface[one & (self.interface < 0)] = k
        # compliant-layer elements: one node in a support with interface_stiffness; their
        # facets make a corrugated surface whose plan (projected) area is |Σ A n| (n the
        # axes, support → free node): k_i is per unit of plan, so each facet's own
        # stiffness per area is k_i |Σ A n| / Σ A
        self.layer, self.layer_share, _ = self._layer_elements(self.layers)
        # slip-limited elements (interface_yield): their translational springs' secant
        # factor, and each layer's mean normal (support → free nodes)
        self.slip_layer, self.slip_share, self.slip_normal = self._layer_elements(
            self.slip_layers)
        self.slip_factor = np.ones(m)
        self.slip_updates = 0                # slip caps lowered (each: one Woodbury update
        #                                      or, for many elements, a factorisation)
        self.teeth = np.full(m, self.sawtooth.teeth)   # teeth to full fracture, per element
        self.peel = np.zeros(m, bool)                   # contacts that fail only in tension
        for k, (*_rest, law, peel) in enumerate(self.interfaces):
            self.teeth[self.interface == k] = law.teeth
            self.peel[self.interface == k] = peel
        width = int(self.teeth.max()) + 1
        self.table_f = np.zeros((m, width))
        self.table_k = np.ones((m, width))
        self.events: list[tuple] = []        # (time, element, tooth after, load u, load F)
        self.initiation = None               # (time, displacement) at the first crack
        self.initiation_elements = None      # where a crack counts as initiation (None: all)
        self.stop_at_initiation = False      # end the step at the first crack (its state)
        self.path: list[tuple] = []          # (time, load displacement, load) at every solve
        self.inputs = {"saturation": np.ones(g.n_nodes),
                       "gas_pressure": np.full(g.n_nodes, 101325.0),
                       "liquid_pressure": np.full(g.n_nodes, 101325.0),
                       "fracture_liquid_pressure": np.full(m, np.nan),
                       "fracture_gas_pressure": np.full(m, np.nan),
                       "fracture_saturation": np.full(m, np.nan)}
        self.weak = np.ones(m)               # strength factor (DFN facets)
        dfn = np.asarray(g.fracture) >= 0
        self.weak[dfn] = mat["dfn_strength"]
        open_ = dfn & (self.weak == 0.0)     # open fractures start fully broken
        self.tooth[open_] = self.teeth[open_]
        self.table_k[open_, self.teeth[open_]] = 0.0
        self.ref = None                      # inputs at t = 0 (set before the first update)
        self.prev = None                     # inputs at the start of the step
        self.assembler = LatticeAssembler(g)
        self.solver = LinearSolver(config["solver"]["type"], config["solver"]["rtol"],
                                   config["solver"]["max_rank"])
        self.slip_every = int(config["solver"]["slip_check_every"])
        self.woodbury = (config["solver"]["fracture_updates"] == "woodbury"
                         and config["solver"]["type"] == "direct")
        self._s = np.zeros((m, self.nd))
        self._load = (0.0, 0.0)
        self.eps = np.zeros(m)               # eigenstrain of the normal springs now
        self._k_prev = None                  # undamaged springs of the last step
        self._resume = None                  # state inside a step to finish (restore)
        # an element between two nodes whose every DOF is held carries nothing to the
        # rest of the lattice, and one bonded to an unbreakable support must not break:
        # both are left out of the fracture search
        held = np.zeros(g.n_nodes * self.nd, bool)
        held[self.bc_rows] = True
        node_held = held.reshape(-1, self.nd).all(axis=1)
        self.inert = (node_held[g.element_nodes].all(axis=1)
                      | self.bonded[g.element_nodes].any(axis=1))

    def _layer_elements(self, layers) -> tuple[np.ndarray, np.ndarray, list]:
        """Which layer each element belongs to (-1: none), its plan-area factor a, and
        each layer's mean unit normal.

        A layer's elements have one node in its support; their facets make a corrugated
        surface whose plan (projected) area is |Σ A n| (n the axes, support → free node),
        so a stiffness or stress per unit plan is ``a = |Σ A n| / Σ A`` per unit facet;
        the plan's normal is Σ A n / |Σ A n|.
        """
        g = self.grid
        which = np.full(g.n_elements, -1)
        share = np.ones(g.n_elements)
        normals = []
        for k, (_path, nodes, _expr) in enumerate(layers):
            ends = self._ends_in(nodes)
            sel = (ends.sum(axis=1) == 1) & (which < 0)
            which[sel] = k
            i, j = g.element_nodes[sel].T
            axis = (g.x[j] - g.x[i]) * np.where(ends[sel, 0], 1.0, -1.0)[:, None]
            axis /= np.linalg.norm(axis, axis=1)[:, None]
            total = (g.area[sel, None] * axis).sum(axis=0)
            plan = np.linalg.norm(total)
            share[sel] = plan / max(g.area[sel].sum(), 1e-300)
            normals.append(total / plan if plan > 0 else total)
        return which, share, normals

    def _slip(self, k_raw: np.ndarray) -> np.ndarray:
        """Springs with the slip caps: ``k_raw`` with the secant factors on the normal and
        shear springs of the slip-limited elements (rotational springs as they are).

        ``update`` solves the step's end state and lowers the caps until none drops by
        more than ``_SLIP_RTOL`` (at most ``_SLIP_ITERATIONS`` updates); once an element
        that broke is through its teeth (the next event is elsewhere; with
        ``solver.slip_check_every`` N, every N-th such element) it checks them again on
        the end state, with ``_SLIP_EVENT_RTOL`` (:meth:`_lower_slip_caps`).
        """
        k = k_raw.copy()
        k[:, :self.grid.dim] *= self.slip_factor[:, None]
        return k

    def _slip_factors(self, k_raw: np.ndarray, S_elem: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The slip factors (m,) that displacements ``u`` call for.

        The slip is the part in the layer's plan of the relative displacement of an
        element's two bodies at its facet; where the force |F| that the undamaged springs
        carry for that slip exceeds the cap ``τ_y a A``, the element's factor drops to
        cap / |F|; it never rises again. The layer's own shrinkage (eigenstrain) and its
        settling normal to the plan are not slip: a layer held where it is carries no
        slip force however it shrinks.
        """
        g = self.grid
        dim = g.dim
        out = self.slip_factor.copy()
        for n, (path, _nodes, expr) in enumerate(self.slip_layers):
            sel = np.flatnonzero(self.slip_layer == n)
            if sel.size == 0:
                continue
            tau = np.broadcast_to(expr.on_points(self.centre[sel], self.time,
                                                 S=S_elem[sel]), (sel.size,))
            if not np.all(tau > 0):
                raise CaseError(f"{path}.interface_yield",
                                f"must be positive; it is {tau.min():g} Pa somewhere")
            R = self.R[sel]
            d = np.einsum("mab,ma->mb", R, np.einsum("mai,mi->ma", self.B[sel, :dim],
                                                     u[self.edofs[sel]]))
            nrm = self.slip_normal[n]
            d -= np.outer(d @ nrm, nrm)                     # in the plan only
            force = np.linalg.norm(k_raw[sel, :dim] * np.einsum("mab,mb->ma", R, d),
                                   axis=1)
            cap = tau * self.slip_share[sel] * g.area[sel]
            with np.errstate(divide="ignore"):
                out[sel] = np.minimum(out[sel], np.where(force > cap, cap / force, 1.0))
        return out

    def _lower_slip_caps(self, k_raw, S_b, ub, K, rtol):
        """Check the slip caps on the end state ``ub`` (at the start of a step, and after
        each element that breaks is through its teeth: a crack unloads the layer next to
        it, which then slides on the base, and the next event must see that). The
        elements whose factor drops by more than ``rtol`` take their new factor
        (:meth:`_change_springs`). Returns those elements and their spring changes
        (k, ndof)."""
        new = self._slip_factors(k_raw, S_b, ub)
        e = np.flatnonzero(new < self.slip_factor * (1.0 - rtol))
        if e.size == 0:
            return e, None
        dim = self.grid.dim
        dk = np.zeros((e.size, self.nd))
        dk[:, :dim] = ((new[e] - self.slip_factor[e]) * self._factor()[e])[:, None] \
            * k_raw[e, :dim]
        self.slip_factor[e] = new[e]
        self._k0 = self._slip(k_raw)
        self._change_springs(e, dk, K)
        return e, dk

    def _ends_in(self, nodes) -> np.ndarray:
        """(m, 2) bool: which of each element's two nodes are among ``nodes``."""
        on = np.zeros(self.grid.n_nodes, bool)
        on[nodes] = True
        return on[self.grid.element_nodes]

    def _supports(self, config):
        g = self.grid
        names = _DOFS[g.dim]
        rows, exprs, owner = [], [], []
        self.support_dofs = {}
        self.bonded = np.zeros(g.n_nodes, bool)   # nodes of unbreakable supports
        self.interfaces = []      # (nodes, τ, slip w_c, saw-tooth, peel) of contact layers
        self.layers = []          # (path, nodes, k_i) of compliant layers (interface_stiffness)
        self.slip_layers = []     # (path, nodes, τ_y) of slip-limited layers (interface_yield)
        for name, sup in config["supports"].items():
            path = f"mechanics.supports.{name}"
            sel = np.ones(g.n_nodes, bool)
            if sup["surface"] is None and sup["nodes"] is None:
                raise CaseError(path, "give a surface, a nodes selector, or both")
            if sup["surface"] is not None:
                try:
                    on = (np.unique(g.boundary_node) if sup["surface"] == "boundary"
                          else g.boundary_nodes(sup["surface"]))
                except KeyError as exc:
                    raise CaseError(f"{path}.surface", str(exc.args[0])) from None
                mask = np.zeros(g.n_nodes, bool)
                mask[on] = True
                sel &= mask
            if sup["nodes"] is not None:
                sel &= Expression(sup["nodes"]).on_points(g.x, 0.0) > 0
            nodes = np.flatnonzero(sel)
            if nodes.size == 0:
                raise CaseError(path, "selects no node")
            comps = []
            fix = list(names) if sup["fix"] is None else sup["fix"]
            for d in fix:
                if d not in names:
                    raise CaseError(f"{path}.fix", f"unknown DOF {d!r}; a {g.dim}-D lattice "
                                                   f"has {', '.join(names)}")
                comps.append(names.index(d))
            dofs = (nodes[:, None] * self.nd + np.array(comps)[None]).ravel()
            rows.append(dofs)
            for d in sup["displacement"]:
                if d not in fix:
                    raise CaseError(f"{path}.displacement.{d}", f"{d} is not in fix")
            per = [Expression(sup["displacement"][d]) if d in sup["displacement"] else None
                   for d in fix]
            exprs.append((per, nodes))
            self.support_dofs[name] = (nodes, np.array(comps))
            if sup["interface_stiffness"] is not None:
                self.layers.append((path, nodes, Expression(sup["interface_stiffness"],
                                                            names=("S",))))
            if sup["interface_yield"] is not None:
                self.slip_layers.append((path, nodes, Expression(sup["interface_yield"],
                                                                 names=("S",))))
            if sup["bond"] == "unbreakable":
                self.bonded[nodes] = True
            elif sup["bond"] == "interface":
                for key in ("interface_strength", "interface_slip"):
                    if sup[key] is None:
                        raise CaseError(f"{path}.{key}", "required with bond: interface")
                self.interfaces.append((nodes, Expression(sup["interface_strength"],
                                                          names=("S",)),
                                        float(sup["interface_slip"]),
                                        SawTooth("linear", sup["interface_teeth"]),
                                        sup["interface_failure"] == "peel"))
            else:
                for key in ("interface_strength", "interface_slip"):
                    if sup[key] is not None:
                        raise CaseError(f"{path}.{key}", "only with bond: interface")
        if not rows:
            raise CaseError("mechanics.supports", "the lattice needs supports")
        all_rows = np.concatenate(rows)
        # where supports overlap (corners, edges), the first one listed holds the DOF
        _, first = np.unique(all_rows, return_index=True)
        self.bc_keep = np.sort(first)
        self.bc_rows = all_rows[self.bc_keep]
        self.bc_pos = np.full(g.n_nodes * self.nd, -1)   # grid DOF → index in bc_rows
        self.bc_pos[self.bc_rows] = np.arange(self.bc_rows.size)
        self.bc_exprs = exprs
        ls = config["load_support"]
        if ls is not None and ls not in self.support_dofs:
            raise CaseError("mechanics.load_support", f"unknown support {ls!r}; supports: "
                                                      f"{', '.join(self.support_dofs)}")
        self.load_support = ls
        if ls is not None:  # load outputs only with a load support
            self.output_var_names = type(self).output_var_names + ("load", "load_displacement",
                                                                 "load_work")

    def _loads(self, config):
        """Surface tractions as (grid DOF indices, per-DOF areas, expression) triples."""
        g = self.grid
        names = _DOFS[g.dim][:g.dim]
        self.loads = []
        for name, spec in config["loads"].items():
            path = f"mechanics.loads.{name}"
            try:
                facets = g.boundary_facets(spec["surface"])
            except KeyError as exc:
                raise CaseError(f"{path}.surface", str(exc.args[0])) from None
            area = np.bincount(g.boundary_node[facets], g.boundary_area[facets], g.n_nodes)
            nodes = np.flatnonzero(area > 0)
            for d, text in spec["traction"].items():
                if d not in names:
                    raise CaseError(f"{path}.traction.{d}", f"unknown direction; use "
                                                            f"{', '.join(names)}")
                self.loads.append((nodes * self.nd + names.index(d), area[nodes],
                                   Expression(text)))

    def _external(self, t: float) -> np.ndarray:
        """Nodal forces from the tractions at time ``t``, in PETSc order."""
        f = np.zeros(self.grid.n_nodes * self.nd)
        for dofs, area, expr in self.loads:
            f[dofs] += area * expr(t=t)
        out = np.zeros_like(f)
        out[self.assembler.perm] = f
        return out

    def _volumetric_strain(self) -> np.ndarray:
        """ΔV/V of each Voronoi cell, ``∮ u·n dA / V`` (divergence theorem).

        On a facet between two nodes ``u`` is the mean of the two rigid-body motions at
        the facet centroid. On a boundary facet it is the cell's rigid-body motion plus
        the stretch of the half cell between node and boundary, ``d ε_nn``, with
        ``ε_nn`` the normal strain of the cell's elements weighted by ``A (n_e·n_b)²``
        (elements across the facet's direction): without it a boundary cell would
        deform by half, its outer half being rigid in the lattice.
        """
        g = self.grid
        dim, nd = g.dim, self.nd
        U = self.u.reshape(-1, nd)
        disp, rot = U[:, :dim], U[:, dim:]

        def at(nodes, points):
            arm = points - g.x[nodes]
            if dim == 3:
                return disp[nodes] + np.cross(rot[nodes], arm)
            return disp[nodes] + rot[nodes, :1] * np.stack([-arm[:, 1], arm[:, 0]], 1)

        i, j = g.element_nodes.T
        uc = 0.5 * (at(i, g.facet_centroid) + at(j, g.facet_centroid))
        flux = g.area * np.einsum("md,md->m", uc, g.normal)
        eps_n = np.einsum("ma,ma->m", self.B[:, 0, :], self.u[self.edofs]) / g.length
        nn = g.normal[:, :, None] * g.normal[:, None, :]
        W = np.zeros((g.n_nodes, dim, dim))
        Te = np.zeros((g.n_nodes, dim, dim))
        for a in range(dim):
            for b in range(dim):
                w = g.area * nn[:, a, b]
                W[:, a, b] = np.bincount(i, w, g.n_nodes) + np.bincount(j, w, g.n_nodes)
                Te[:, a, b] = (np.bincount(i, w * eps_n, g.n_nodes)
                               + np.bincount(j, w * eps_n, g.n_nodes))
        bn, nb = g.boundary_node, g.boundary_normal
        bd = np.abs(np.einsum("bd,bd->b", g.boundary_centroid - g.x[bn], nb))
        den = np.einsum("ka,kab,kb->k", nb, W[bn], nb)
        num = np.einsum("ka,kab,kb->k", nb, Te[bn], nb)
        scale = np.maximum(np.einsum("kaa->k", W[bn]), 1e-300)
        eps_b = np.where(den > 1e-9 * scale, num / np.where(den > 0, den, 1.0), 0.0)
        bflux = g.boundary_area * (np.einsum("bd,bd->b", at(bn, g.boundary_centroid), nb)
                                   + bd * eps_b)
        dv = (np.bincount(i, flux, g.n_nodes) - np.bincount(j, flux, g.n_nodes)
              + np.bincount(bn, bflux, g.n_nodes))
        return dv / g.volume

    # ------------------------------------------------------------ values
    def set_value(self, name: str, value) -> None:
        self.inputs[name] = self._check_input(name, value)

    def get_value(self, name: str) -> np.ndarray:
        g = self.grid
        self._ensure_started()
        if name == "displacement":
            return self.u.reshape(-1, self.nd)[:, :g.dim].copy()
        if name == "stress":
            fint = el.internal_forces(self.B, self._s, g.element_nodes, g.n_nodes)
            reactions = np.zeros((g.n_nodes, self.nd))
            rows = self.bc_rows
            reactions.ravel()[rows] = fint[rows]         # free DOFs are in equilibrium
            return el.nodal_stress(g, self.R, self._s, reactions[:, :g.dim])
        if name == "normal_stress":
            return self._s[:, 0] / g.area
        if name == "damage":
            return 1.0 - self._factor()
        if name == "crack_opening":
            return self._crack_opening()
        if name == "volumetric_strain":
            return self._volumetric_strain()
        if name == "load":
            return np.asarray(self._load[1])
        if name == "load_displacement":
            return np.asarray(self._load[0])
        if name == "load_work":
            return np.asarray(self._load_work())
        if name in self.inputs:
            return self.inputs[name].copy()
        raise KeyError(f"rbsn: no output {name!r}")

    # ------------------------------------------------------- constitutive
    def _elem(self, nodal: np.ndarray) -> np.ndarray:
        i, j = self.grid.element_nodes.T
        return 0.5 * (nodal[i] + nodal[j])

    def _pore_pressure(self, inp) -> np.ndarray:
        return pore_pressure(self.pp_choice, inp, self.chi, self.grid.x, self.time)

    def _field(self, expr, S_elem) -> np.ndarray:
        return expr.on_points(self.centre, self.time, S=S_elem)

    def _interface_strength(self, ft, gf, S_elem):
        """Strength and fracture energy (``τ w_c / 2``, linear softening) of the contacts."""
        ft = np.array(ft, dtype=float)
        gf = np.full(ft.shape, np.nan) if gf is None else np.array(gf, dtype=float)
        for k, (_nodes, expr, slip, *_rest) in enumerate(self.interfaces):
            sel = (self.interface == k) & ~self.inert
            if sel.any():
                tau = expr.on_points(self.centre[sel], self.time, S=S_elem[sel])
                ft[sel] = tau
                gf[sel] = 0.5 * tau * slip
        return ft, gf

    def _factor(self) -> np.ndarray:
        return self.table_k[np.arange(self.grid.n_elements), self.tooth]

    def _springs(self, saturation: np.ndarray) -> np.ndarray:
        """Undamaged spring constants (Eq. 1) with E at the given node saturations; the
        elements through a compliant layer (``interface_stiffness`` k_i, per unit of the
        layer's plan area) in series with it: with a the ratio of the plan to the facets'
        area (1 for a flat layer), an element of facet area A adds the compliance
        ``1 / (k_i a A)`` to every spring, i.e. they are × ``1 / (1 + E / (h k_i a))``, and a
        rigid translation δ of the layer's far side costs the traction k_i δ per unit plan
        along the elements' axes, β1 k_i across them (exact for a flat layer)."""
        mat = self.cfg["material"]
        S = self._elem(saturation)
        E = self._field(self.E_expr, S)
        k = el.spring_stiffness(self.grid, E, mat["beta1"], mat["beta2"])
        for n, (path, _nodes, expr) in enumerate(self.layers):
            sel = self.layer == n
            if sel.any():
                k_i = np.broadcast_to(expr.on_points(self.centre[sel], self.time, S=S[sel]),
                                      (int(sel.sum()),))
                if not np.all(k_i > 0):
                    raise CaseError(f"{path}.interface_stiffness",
                                    f"must be positive; it is {k_i.min():g} Pa/m somewhere")
                E_sel = np.broadcast_to(E, S.shape)[sel]
                k[sel] /= (1.0 + E_sel / (self.grid.length[sel] * k_i
                                          * self.layer_share[sel]))[:, None]
        return k

    def _eigenstrain(self, inp) -> np.ndarray:
        """Swelling/shrinkage strain per element since t = 0 (Eq. 10, summed over steps)."""
        return self.alpha_s * (self._elem(inp["saturation"]) - self._elem(self.ref["saturation"]))

    def _step_eigenstrains(self, inp_a, inp_b, k0) -> tuple[np.ndarray, np.ndarray]:
        """Eigenstrains of the normal springs at the start and end of a step.

        Secant: ``α_s (S − S_0)`` at both ends. Incremental (Eq. 11, ``Δσ' = E Δε_s``):
        where E changed since the last step, the starting eigenstrain is moved so that the
        normal force at the start is the one the last step ended with,
        ``k_new (δ − ε h) = k_old (δ − ε_old h)``, and the step adds ``α_s ΔS``.
        """
        if not self.incremental:
            return self._eigenstrain(inp_a), self._eigenstrain(inp_b)
        eps_a = self.eps
        if self._k_prev is not None:
            strain = self.normal_strain()
            eps_a = strain - self._k_prev[:, 0] / k0[:, 0] * (strain - self.eps)
        d = self.alpha_s * (self._elem(inp_b["saturation"]) - self._elem(inp_a["saturation"]))
        return eps_a, eps_a + d

    def _prestress(self, inp, k0, eps_s, p_ref=None) -> np.ndarray:
        """Local prestress forces q (m, nd): s = D B u + q, ``eps_s`` the eigenstrain,
        ``p_ref`` (m,) the reference pore pressure of the elements (computed if None)."""
        g = self.grid
        q = np.zeros((g.n_elements, self.nd))
        fac = self._factor()
        if p_ref is None:
            p_ref = self._elem(self._pore_pressure(self.ref))
        dp = self._elem(self._pore_pressure(inp)) - p_ref
        q[:, 0] = fac * (-k0[:, 0] * eps_s * g.length         # Eq. 11: σ'_n = E (ε_n − ε_s)
                         + g.area * (self.sigma0 - self.alpha_p * dp))   # Eqs. 5, 9
        # fluid in a fracture cell pushes the faces apart over the facet (issue 9),
        # gauged against the reference pore pressure, whatever the element's damage
        q[:, 0] -= self._fluid_push(inp, p_ref)
        return q

    def _fracture_pressure(self, inp) -> np.ndarray:
        """(m,) pressure [Pa] of the fluid in each facet's fracture cell (NaN where none):
        its phases combined by the rule of the pore pressure (``coupling.pore_pressure``,
        Eqs. 6–8), so that a cell that an opening crack has not yet filled pushes with its
        gas, not with the suction of its liquid; with no gas pressure given the cell is
        saturated and its liquid pushes."""
        pl = inp.get("fracture_liquid_pressure")
        if pl is None:
            return np.full(self.grid.n_elements, np.nan)
        pg = inp.get("fracture_gas_pressure")
        S = inp.get("fracture_saturation")
        if pg is None or S is None:
            return pl
        have = np.isfinite(pl) & np.isfinite(pg) & np.isfinite(S)
        if not have.any():
            return pl
        out = pl.copy()
        phases = {"saturation": S[have], "gas_pressure": pg[have], "liquid_pressure": pl[have]}
        out[have] = pore_pressure(self.pp_choice, phases, self.chi, self.centre[have],
                                  self.time)
        return out

    def _fluid_push(self, inp, p_ref=None) -> np.ndarray:
        """(m,) force [N] with which the fluid of the fracture cells pushes the two faces
        of each facet apart, ``A (p_f − p_ref)`` (0 where no fracture cell)."""
        g = self.grid
        pf = self._fracture_pressure(inp)
        if not np.isfinite(pf).any():
            return np.zeros(g.n_elements)
        if p_ref is None:
            p_ref = self._elem(self._pore_pressure(self.ref))
        return g.area * np.where(np.isfinite(pf), pf - p_ref, 0.0)

    def _bc_values(self, t: float) -> np.ndarray:
        vals = []
        for per, nodes in self.bc_exprs:
            block = np.zeros((nodes.size, len(per)))
            for c, expr in enumerate(per):
                if expr is not None:
                    block[:, c] = expr.on_points(self.grid.x[nodes], t)
            vals.append(block.ravel())
        return np.concatenate(vals)[self.bc_keep]

    # ----------------------------------------------- capabilities (FractureEvents)
    def fracture_event_count(self) -> int:
        return len(self.events)

    def first_crack(self) -> tuple[float, np.ndarray] | None:
        return self.initiation

    def watch_initiation(self, elements: np.ndarray | None, stop: bool) -> None:
        self.initiation_elements = None if elements is None else np.asarray(elements)
        self.stop_at_initiation = bool(stop)

    def measured_elements(self) -> np.ndarray:
        return ~self.inert

    def crack_elements(self) -> np.ndarray:
        return self.interface < 0

    def normal_strain(self, u: np.ndarray | None = None) -> np.ndarray:
        """Total normal strain ``δ_n / h`` of every element (eigenstrain included) for
        the displacements ``u`` (grid DOF order; default the current state)."""
        u = self.u if u is None else np.asarray(u)
        return np.einsum("mi,mi->m", self.B[:, 0, :], u[self.edofs]) / self.grid.length

    def _crack_opening(self) -> np.ndarray:
        g = self.grid
        if self.ref is None:                      # not started: nothing has moved
            return np.zeros(g.n_elements)
        fac = self._factor()
        k0n = self._k0[:, 0]
        delta = np.einsum("mai,mi->ma", self.B, self.u[self.edofs])
        solid = self._s[:, 0] + self._fluid_push(self.prev)   # the fluid's push is not the solid's
        w = delta[:, 0] - self.eps * g.length - solid / k0n
        return np.where(fac < 1.0, np.maximum(w, 0.0), 0.0)

    def crack_compliance(self, elements) -> tuple[np.ndarray, np.ndarray]:
        """How the cracks on the facets ``elements`` open under their fluid.

        Returns ``dw/dp`` (k,) [m Pa⁻¹], the opening of each facet per unit of fluid
        pressure raised on all of them at once, under the present damage (one solve
        with the present factors; intact facets: 0), and the fluid pressure (k,) [Pa]
        each facet carried in the last update (the reference pore pressure where it
        carried none, i.e. no load). The flow's fracture cells take these as their
        storage (a fixed-stress split, issue 9).
        """
        self._ensure_started()
        g = self.grid
        e = np.asarray(elements, dtype=np.int64)
        if self.solver.K is None:                 # before the first update
            self.solver.set_operator(self._assemble(self._k0),
                                     self.assembler.perm[self.bc_rows])
        q = np.zeros((g.n_elements, self.nd))
        q[e, 0] = -g.area[e]                      # a unit pressure on the facets
        U = self.solver.solve_many(self._load_vector(q)[:, None],
                                   np.zeros((self.bc_rows.size, 1)))
        du = self.assembler.to_grid(U[:, 0]).ravel()
        fac = self._factor()[e]
        dn = np.einsum("mi,mi->m", self.B[e, 0, :], du[self.edofs[e]])
        # w = δ_n − ε h − s_n / k0n with the solid force s_n = fac k0n δ_n + … (see
        # _crack_opening): the unit push adds nothing to it
        dw = np.where(fac < 1.0, (1.0 - fac) * dn, 0.0)
        p_ref = self._elem(self._pore_pressure(self.ref))[e]
        pf = self.prev["fracture_liquid_pressure"][e]      # what the last update ended at
        return np.maximum(dw, 0.0), np.where(np.isfinite(pf), pf, p_ref)

    # --------------------------------------------------------------- step
    def _assemble(self, k0):
        fac = self._factor()
        self.assembler.set_element_data(k0 * fac[:, None], self.R, np.zeros_like(k0))
        K = self.assembler.matrix()
        return K

    def _load_vector(self, q) -> np.ndarray:
        """−Σ Bᵀ q assembled by the dolfinx load kernel (PETSc order)."""
        k = self._k0 * self._factor()[:, None]
        self.assembler.set_element_data(k, self.R, q)
        v = self.assembler.vector()
        out = v.array.copy()
        v.destroy()        # dolfinx's Vec is not freed with its Python object
        return out

    def _solve(self, K, qa, qb, bca, bcb, fa=0.0, fb=0.0, factorise=True, qu=None):
        """The end states of the step (and, given ``qu``, the response to that prestress
        alone with the supports held at zero)."""
        P = self.assembler.perm
        if factorise:
            self.solver.set_operator(K, P[self.bc_rows])
        cols = [self._load_vector(qa) + fa, self._load_vector(qb) + fb]
        bcs = [bca, bcb]
        if qu is not None:
            cols.append(self._load_vector(qu))
            bcs.append(np.zeros_like(bca))
        U = self.solver.solve_many(np.column_stack(cols), np.column_stack(bcs))
        return tuple(self.assembler.to_grid(U[:, c]).ravel() for c in range(U.shape[1]))

    def _resolve(self, e, dk, dq, bca, bcb, unit=False):
        """The end states (and the unit response, if solved for) after the springs of
        elements ``e`` (k,) changed by ``dk`` (k, ndof), from the Woodbury update's own
        columns: the right-hand sides changed by ``B_eᵀ c`` only (their prestress change
        ``dq`` (k, ndof, 2) and their share of the prescribed displacements; nothing for
        the unit response, whose prestress does not depend on damage), so no new solve
        is needed."""
        pos = self.bc_pos[self.edofs[e]]            # (k, 2 ndof) DOFs among the held ones
        held = pos >= 0
        uD = np.zeros(pos.shape + (2,))
        uD[held] = np.column_stack([bca, bcb])[pos[held]]
        c = (-dq - dk[:, :, None] * np.einsum("kai,kic->kac", self.B[e], uD)
             ).reshape(-1, 2)
        if unit:                  # the unit-push column solved with the end states
            c = np.column_stack([c, np.zeros(c.shape[0])])
        U = self.solver.resolve(c)
        if U is None:
            return None
        to = self.assembler.to_grid
        return tuple(to(U[:, k]).ravel() for k in range(U.shape[1]))

    def _crack_volume(self, u, s, mask) -> float:
        """``Σ A (δ_n − s_n / k0n)`` over ``mask``, ``s`` the solid forces: the crack
        volume of those facets up to the eigenstrain term, which cancels in the
        differences it is used for."""
        g = self.grid
        dn = np.einsum("mi,mi->m", self.B[mask, 0, :], u[self.edofs[mask]])
        return float(np.sum(g.area[mask] * (dn - s[mask, 0] / self._k0[mask, 0])))

    def _forces(self, u, q, k):
        return k * np.einsum("mai,mi->ma", self.B, u[self.edofs]) + q

    def _load_work(self) -> float:
        """∫ F du along the load path (every solve of every step, events included)."""
        if len(self.path) < 2:
            return 0.0
        path = np.array(self.path)
        u, F = path[:, 1], path[:, 2]
        return float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(u)))

    def _load_state(self, s) -> tuple[float, float]:
        if not self.load_support:
            return (0.0, 0.0)
        nodes, comps = self.support_dofs[self.load_support]
        fint = el.internal_forces(self.B, s, self.grid.element_nodes, self.grid.n_nodes)
        # the first DOF with a prescribed value, else the first fixed one
        per = self.bc_exprs[list(self.support_dofs).index(self.load_support)][0]
        moving = [k for k, e in enumerate(per) if e is not None]
        c = comps[moving[0] if moving else 0]
        force = float(fint.reshape(-1, self.nd)[nodes, c].sum())
        disp = float(self.u.reshape(-1, self.nd)[nodes, c].mean())
        return disp, force

    def update(self, dt: float) -> StepReport:
        g = self.grid
        self._ensure_started()
        t_a, t_b = self.time, self.time + dt
        inp_a, inp_b = self.prev, self.inputs
        # stiffness and strength from the saturation at the end of the step (staggered)
        S_b = self._elem(inp_b["saturation"])
        self._k0 = k0 = self._springs(inp_b["saturation"])
        if self.slip_layers:
            k_raw = k0
            self._k0 = k0 = self._slip(k_raw)
        ft = self._field(self.ft_expr, S_b) if self.ft_expr else np.full(g.n_elements, np.inf)
        ft = np.where(self.inert, np.inf, _weakened(ft, self.weak))
        eps_a, eps_b = self._step_eigenstrains(inp_a, inp_b, k0)
        gf = self._field(self.gf_expr, S_b) if self.gf_expr else None
        if self.interfaces:
            ft, gf = self._interface_strength(ft, gf, S_b)
        bca, bcb = self._bc_values(t_a), self._bc_values(t_b)
        fa, fb = (self._external(t_a), self._external(t_b)) if self.loads else (0.0, 0.0)
        K = self._assemble(k0)
        broken = 0
        lam = 0.0
        U = None                  # solutions carried through an event (Woodbury)
        p_ref = self._elem(self._pore_pressure(self.ref))   # the same all step
        qa, qb = (self._prestress(inp_a, k0, eps_a, p_ref),
                  self._prestress(inp_b, k0, eps_b, p_ref))
        # fluid in the fracture cells keeps its volume through an event: its pressure
        # drops by dp (the same on every wet facet) as the crack widens
        pf = inp_b.get("fracture_liquid_pressure")
        wet = np.isfinite(pf) if pf is not None else np.zeros(g.n_elements, bool)
        qu = None
        if self.cfg["fracture_fluid"] == "volume" and wet.any():
            qu = np.zeros((g.n_elements, self.nd))
            qu[wet, 0] = -g.area[wet]                # a unit rise on the wet facets

        def respring(e, dk, k0, qa, qb):
            """The prestress and end states after the springs of elements ``e`` (k,)
            changed by ``dk`` (k, ndof) (springs ``k0`` now): only their prestress
            changes, and the Woodbury update's own columns give the end states without a
            solve (None without Woodbury: solve afresh)."""
            qa_new, qb_new = (self._prestress(inp_a, k0, eps_a, p_ref),
                              self._prestress(inp_b, k0, eps_b, p_ref))
            dq = np.stack([qa_new[e] - qa[e], qb_new[e] - qb[e]], axis=2)
            U = (self._resolve(e, dk, dq, bca, bcb, unit=qu is not None)
                 if self.woodbury else None)
            return U, qa_new, qb_new

        def settle(U, qa, qb, rtol, iterations, what):
            """The slip caps on the end state (secant iteration): the elements whose cap
            drops by more than ``rtol`` take it (K in place, the factors by Woodbury),
            and the end states are solved again, until none does (or ``iterations``)."""
            k0 = self._k0
            for it in range(iterations):
                if U is None:
                    U = self._solve(K, qa, qb, bca, bcb, fa, fb,
                                    factorise=not self.woodbury, qu=qu)
                slid, dk = self._lower_slip_caps(k_raw, S_b, U[1], K, rtol)
                if slid.size == 0:
                    break
                self.slip_updates += 1
                if self.heartbeat is not None:
                    self.heartbeat(t_a, f"slip caps {what}: update {it + 1}, "
                                        f"{slid.size} elements")
                k0 = self._k0
                U, qa, qb = respring(slid, dk, k0, qa, qb)
            return U, qa, qb, k0

        resume, self._resume = self._resume, None
        if resume is not None:    # inside this step (a restart file): factorise afresh
            U = self._solve(K, qa, qb, bca, bcb, fa, fb, qu=qu)
        elif self.slip_layers:    # the slip caps at the end of the step
            U = self._solve(K, qa, qb, bca, bcb, fa, fb, qu=qu)
            U, qa, qb, k0 = settle(U, qa, qb, _SLIP_RTOL, _SLIP_ITERATIONS, "of the step")
        dp, v_held = 0.0, None
        # the fluid's push on the faces is not carried by the solid: strength, crack
        # opening and crack volume use the solid force, the total plus that push
        aw = np.where(wet, g.area, 0.0)
        push_a, push_b = self._fluid_push(inp_a, p_ref), self._fluid_push(inp_b, p_ref)

        def solid(s_a, s_b, lam_, dp_):
            out = s_a + lam_ * (s_b - s_a)
            out[:, 0] += push_a + lam_ * (push_b - push_a) + dp_ * aw
            return out

        unsettled = -1            # an element broken since the slip caps were checked
        through = 0               # elements through their teeth since then
        stopped = False           # at the first crack (stop_at_initiation)
        if resume is not None:
            if resume["dt"] != dt:
                raise ValueError(f"rbsn: the step resumed is {resume['dt']:g} s long, "
                                 f"not {dt:g} s")
            lam, dp, v_held = resume["lam"], resume["dp"], resume["v_held"]
            broken, unsettled, through = resume["broken"], resume["unsettled"], resume["through"]
        while True:
            if self.safe_point is not None and broken:   # between two fracture events
                self.safe_point(lambda: {"dt": dt, "lam": lam, "dp": dp, "v_held": v_held,
                                         "broken": broken, "unsettled": unsettled,
                                         "through": through})
            k = k0 * self._factor()[:, None]
            if U is None:
                # woodbury: factorise once per step, fracture events update the factors
                U = self._solve(K, qa, qb, bca, bcb, fa, fb,
                                factorise=(broken == 0 and not self.slip_layers)
                                or not self.woodbury, qu=qu)
            ua, ub = U[0], U[1]
            sa, sb = self._forces(ua, qa, k), self._forces(ub, qb, k)
            if qu is not None:
                uu, su = U[2], self._forces(U[2], qu, k)
                if v_held is not None:   # the volume before the event, at this λ
                    mask = wet & (self._factor() < 1.0)
                    su_solid = su.copy()
                    su_solid[:, 0] += aw
                    v_now = self._crack_volume(ua + lam * (ub - ua) + dp * uu,
                                               solid(sa, sb, lam, 0.0) + dp * su_solid, mask)
                    v_unit = self._crack_volume(uu, su_solid, mask)
                    if v_unit > 0:
                        dp -= (v_now - v_held) / v_unit
                    v_held = None
                ua, ub = ua + dp * uu, ub + dp * uu
                sa, sb = sa + dp * su, sb + dp * su
            strength = np.where(self.tooth == 0, ft,
                                self.table_f[np.arange(g.n_elements), self.tooth])
            strength = np.where(self.tooth >= self.teeth, np.inf, strength)
            self.u = ua + lam * (ub - ua)
            s = sa + lam * (sb - sa)
            self._s = s
            self.eps = eps_a + lam * (eps_b - eps_a)
            self.path.append((t_a + lam * dt, *self._load_state(s)))
            if not np.isfinite(ft).any():
                break
            s_solid = solid(sa, sb, lam, dp)
            rho = self._stress_measure(s_solid) / strength
            e = int(np.argmax(rho))
            advance = rho[e] < 1.0 - _TOL       # no element at its strength yet
            if advance:
                lam_next, e = self._next_critical(solid(sa, sb, 0.0, dp),
                                                  solid(sa, sb, 1.0, dp), strength, lam)
            if unsettled >= 0 and e != unsettled:
                # the crack unloads the layer next to it, which slides: the caps are
                # checked once the element that broke is through its teeth (the next
                # event is elsewhere, or there is none), before that next event (with
                # slip_check_every N, once N elements are through, or none is left)
                unsettled = -1
                through += 1
                if through >= self.slip_every or e < 0:
                    through = 0
                    U, qa, qb, k0 = settle(U, qa, qb, _SLIP_EVENT_RTOL,
                                           _SLIP_EVENT_ITERATIONS,
                                           f"after fracture event {broken} of the step")
                    continue
            if e < 0:
                break
            if advance:
                lam = lam_next
                self.u = ua + lam * (ub - ua)
                s = sa + lam * (sb - sa)
                s_solid = solid(sa, sb, lam, dp)
                self._s = s
                self.eps = eps_a + lam * (eps_b - eps_a)
                self.path.append((t_a + lam * dt, *self._load_state(s)))
            if (self.initiation is None and self.interface[e] < 0   # a crack, not a slip
                    and (self.initiation_elements is None or self.initiation_elements[e])):
                self.initiation = (t_a + lam * dt, self.u.copy())
                if self.stop_at_initiation:   # the state at the first crack ends the step
                    stopped = True
                    break
            u_pre = self.u
            dk = self._break(e, s_solid, k0, ft, gf, K)
            broken += 1
            if self.heartbeat is not None and broken % _BEAT_EVERY == 0:
                self.heartbeat(t_a + lam * dt, f"{broken} fracture events in this step")
            if qu is not None:
                v_held = self._crack_volume(u_pre, s_solid, wet & (self._factor() < 1.0))
            U, qa, qb = respring(np.array([e]), dk, k0, qa, qb)
            self.events.append((t_a + lam * dt, e, int(self.tooth[e]), *self.path[-1][1:]))
            if self.slip_layers:  # its slip caps: at the loop's top, once e is through
                unsettled = e
            if broken > self.cfg["max_events"]:
                raise RuntimeError(f"more than {self.cfg['max_events']} fracture events in one "
                                   f"step at t = {t_a:g} s: shorten the coupling step")
        if not stopped:
            self.u = ub
            self._s = sb
            self.eps = eps_b
        self._k_prev = k0
        self._load = self._load_state(self._s)
        self.time = t_b
        self.prev = {k: v.copy() for k, v in self.inputs.items()}
        if dp:          # the step ends at the pressure the fluid was left with
            for name in ("fracture_liquid_pressure", "fracture_gas_pressure"):
                v = self.prev.get(name)
                if v is not None:
                    v[wet & np.isfinite(v)] += dp
        return StepReport(substeps=1, broken_elements=broken, last_dt=dt)

    def _ensure_started(self):
        """The inputs set before the first update are the state at t = 0."""
        if self.ref is not None:
            return
        self.ref = {k: v.copy() for k, v in self.inputs.items()}
        self.prev = {k: v.copy() for k, v in self.inputs.items()}
        self._k0 = self._springs(self.ref["saturation"])
        q = self._prestress(self.ref, self._k0, self.eps)
        self._s = q.copy()

    def _stress_measure(self, s) -> np.ndarray:
        """σ_R of Eqs. 3–4 for the material; ``|F| / A`` for the contact layers, whatever
        the sign of F_n for a cohesive contact (it slides under compression as well), only
        under tension for a peeling one (0 under compression)."""
        out = el.resultant_stress(s, self.grid.area, self.grid.dim, self.cmin)
        c = self.interface >= 0
        if c.any():
            F = s[c, :self.grid.dim]
            load = np.sqrt(np.einsum("ma,ma->m", F, F)) / self.grid.area[c]
            out[c] = np.where(self.peel[c] & (F[:, 0] <= 0), 0.0, load)
        return out

    def _next_critical(self, sa, sb, strength, lam0):
        """Smallest λ in (λ0, 1] where some element reaches ρ = 1, and that element.

        With c = F_n / F_R ≥ c_min, ρ = 1 is ``|F|² = σ̂ A F_n`` (quadratic in λ); with
        c < c_min it is ``|F| = σ̂ A c_min`` with ``F_n > 0`` (also quadratic after
        squaring). Roots of both are candidates, kept where their own regime holds.
        """
        dim = self.grid.dim
        live = np.isfinite(strength)
        Fa = np.where(live[:, None], sa[:, :dim], 0.0)
        dF = np.where(live[:, None], (sb - sa)[:, :dim], 0.0)
        A = self.grid.area * np.where(live, strength, 0.0)
        cmin = self.cmin
        aa = np.einsum("ma,ma->m", dF, dF)
        ab = np.einsum("ma,ma->m", Fa, dF)
        ac = np.einsum("ma,ma->m", Fa, Fa)
        quads = [(aa, 2.0 * ab - A * dF[:, 0], ac - A * Fa[:, 0], "projected")]
        if cmin > 0:
            quads.append((aa, 2.0 * ab, ac - (A * cmin) ** 2, "capped"))
        contact = self.interface >= 0
        if contact.any():
            quads.append((aa, 2.0 * ab, ac - A ** 2, "contact"))    # |F| = A τ_k, any F_n
        best, who = np.inf, -1
        for a, b, c, regime in quads:
            disc2 = b * b - 4 * a * c
            with np.errstate(divide="ignore", invalid="ignore"):
                disc = np.sqrt(np.maximum(disc2, 0.0))
                q = -0.5 * (b + np.copysign(disc, b))
                r1 = np.where(a > 0, q / a, np.where(b != 0, -c / b, np.inf))
                r2 = np.where(q != 0, c / q, np.inf)
            for r in (r1, r2):
                ok = live & np.isfinite(r) & (r > lam0) & (r <= 1.0 + 1e-12) & (disc2 >= 0)
                lam = np.where(ok, r, 0.0)
                F = Fa + lam[:, None] * dF
                fn = F[:, 0]
                fr = np.linalg.norm(F, axis=1)
                if regime == "contact":
                    ok &= contact & (~self.peel | (fn > 0))
                else:
                    ok &= (fn > 0) & ~contact
                    with np.errstate(divide="ignore", invalid="ignore"):
                        cc = np.where(fr > 0, fn / fr, 1.0)
                    ok &= (cc >= cmin) if regime == "projected" else (cc < cmin)
                if ok.any():
                    k = np.flatnonzero(ok)[np.argmin(r[ok])]
                    if r[k] < best:
                        best, who = float(r[k]), int(k)
        return min(best, 1.0), who

    def _break(self, e, s, k0, ft, gf, K):
        """Move element e to its next tooth; update K in place (rank ≤ 2·ndof change).
        Returns the change of its springs (1, ndof)."""
        g = self.grid
        old = self._factor()[e]
        if self.tooth[e] == 0:
            fr = np.linalg.norm(s[e, :g.dim])
            k = self.interface[e]
            c = 1.0 if k >= 0 else max(abs(s[e, 0]) / fr if fr > 0 else 1.0, self.cmin)
            law = self.sawtooth if k < 0 else self.interfaces[k][3]
            f_tab, k_tab = law.table(ft[[e]], gf[[e]],
                                     k0[[e], 0] * g.length[[e]] / g.area[[e]],
                                     g.length[[e]] * c)
            n = f_tab.shape[1]
            self.table_f[e, :n], self.table_k[e, :n] = f_tab[0], k_tab[0]
            self.table_k[e, n:] = 0.0
        self.tooth[e] += 1
        dk = ((self._factor()[e] - old) * k0[e])[None]
        self._change_springs(np.array([e]), dk, K)
        return dk

    def _change_springs(self, e, dk, K):
        """Change the springs of elements ``e`` (k,) by ``dk`` (k, ndof): ``K`` in place
        and the solver's factors with it, by one Woodbury update for all of them (their
        DOFs in order of first appearance, each element's own columns), or by a
        factorisation where the solver does not take that many columns."""
        from petsc4py import PETSc

        perm = self.assembler.perm
        dofs = perm[self.edofs[e]].astype(PETSc.IntType)          # (k, 2 ndof)
        for rows, dK in zip(dofs, el.element_stiffness(self.B[e], dk)):
            K.setValues(rows, rows, dK.ravel(), addv=PETSc.InsertMode.ADD_VALUES)
        K.assemble()
        if not self.woodbury:
            return
        if not self.solver.takes_update(int(np.count_nonzero(dk))):
            self.solver.set_operator(K, self.solver.rows)          # many: factorise again
            return
        flat = dofs.ravel()
        uniq, first, inv = np.unique(flat, return_index=True, return_inverse=True)
        order = np.argsort(first)                  # the DOFs as they first appear
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        inv = rank[inv].reshape(dofs.shape)
        nd = self.nd
        Bt = np.zeros((uniq.size, e.size * nd))
        for c, i in enumerate(e):
            np.add.at(Bt, (inv[c], slice(c * nd, (c + 1) * nd)), self.B[i].T)
        self.solver.add_update(uniq[order], Bt, dk.ravel())

    # ------------------------------------------------------------ state
    def checkpoint(self) -> dict:
        return {"time": self.time, "u": self.u.copy(), "tooth": self.tooth.copy(),
                "table_f": self.table_f.copy(), "table_k": self.table_k.copy(),
                "inputs": {k: v.copy() for k, v in self.inputs.items()},
                "ref": None if self.ref is None else {k: v.copy() for k, v in self.ref.items()},
                "prev": None if self.prev is None else {k: v.copy() for k, v in self.prev.items()},
                "s": self._s.copy(), "eps": self.eps.copy(), "k_prev": self._k_prev,
                "load": self._load,
                "slip_factor": self.slip_factor.copy(),
                "events": list(self.events), "path": list(self.path),
                "initiation": None if self.initiation is None
                else (self.initiation[0], self.initiation[1].copy()),
                "slip_updates": self.slip_updates,
                "factorisations": self.solver.factorisations,
                "in_step": None}

    def restore(self, state: dict) -> None:
        self.time = state["time"]
        self.u = state["u"].copy()
        self.tooth = state["tooth"].copy()
        self.table_f, self.table_k = state["table_f"].copy(), state["table_k"].copy()
        self.inputs = {k: v.copy() for k, v in state["inputs"].items()}
        self.ref = None if state["ref"] is None else {k: v.copy() for k, v in state["ref"].items()}
        self.prev = None if state["prev"] is None else {k: v.copy() for k, v in state["prev"].items()}
        self._s = state["s"].copy()
        self.eps = state["eps"].copy()
        self._k_prev = state["k_prev"]
        self._load = state["load"]
        self.slip_factor = state["slip_factor"].copy()
        self.events[:] = state["events"]
        self.path[:] = state["path"]
        ini = state["initiation"]
        self.initiation = None if ini is None else (ini[0], ini[1].copy())
        self.slip_updates = state["slip_updates"]
        self.solver.factorisations = state["factorisations"]
        self._resume = state["in_step"]     # the next update finishes that step
