"""The case keys and the variables of the RBSN component (``mechanics.model: rbsn``).

The schema is read by :mod:`coupler.schema` (validation, the generated case reference);
:class:`lattice.rbsn.RBSN` declares it as its own.
"""
from __future__ import annotations

from coupler.fields import CONTRACT
from coupler.interface import Variable
from coupler.schema import Key, Section

__all__ = ["SCHEMA", "VARIABLES", "INPUTS", "OUTPUTS", "LOAD_OUTPUTS", "CONTACT_OUTPUTS",
           "FLOW_INPUTS", "support_item"]

FLOW_INPUTS = CONTRACT[:3]   # saturation, gas and liquid pressure


def support_item() -> Section:
    """The section of one named support (``mechanics.supports.<name>``)."""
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
                                                 "thickness t has k_i = E_i / t; with "
                                                 "interface_contact: nodes, between each "
                                                 "of these nodes and the plate instead, "
                                                 "in the base's plan only (k_i times the "
                                                 "node's footprint; held along the "
                                                 "normal), up to interface_yield where "
                                                 "given; may use S and x, y, z",
                                   unit="Pa/m", names=("S",), default=None,
                                   exclusive_minimum=0.0),
        "interface_yield": Key("expression", "shear stress τ_y (the cohesion c with "
                                             "interface_law: coulomb), per unit of the "
                                             "layer's plan area, at which the soil "
                                             "slides on these nodes: the elements from "
                                             "them to free nodes carry at most τ_y a A "
                                             "for their slip (a and A as for "
                                             "interface_stiffness), by interface_law; "
                                             "may use S and x, y, z",
                               unit="Pa", names=("S",), default=None, exclusive_minimum=0.0),
        "interface_law": Key("string", "interface_yield: secant: past τ_y the elements' "
                                       "translational springs soften in proportion to "
                                       "the in-plan part of the relative displacement "
                                       "at their facet (irreversible), iterated on each "
                                       "coupling step's end state and checked again "
                                       "after each element that breaks (every N-th "
                                       "with solver.slip_check_every); coulomb: each "
                                       "element is in series with a zero-thickness "
                                       "Coulomb contact in the plan, sliding where its "
                                       "in-plan force reaches (c + μ σ_n) a A (σ_n the "
                                       "normal compression, μ interface_friction), its "
                                       "springs and prestress untouched; each slip and "
                                       "stick an event of the step; those elements do "
                                       "not fracture, and must be normal to the plan "
                                       "(a regular grid's bottom row); or, with "
                                       "interface_contact: nodes, the contact at each "
                                       "of these nodes",
                             default="secant", choices=("secant", "coulomb")),
        "interface_contact": Key("string", "interface_law: coulomb or "
                                           "interface_stiffness: where the contact "
                                           "is: elements (in series with each element "
                                           "from these nodes) or nodes (between each "
                                           "node and the plate: its in-plan DOFs held "
                                           "by a spring, stiff or k_i times its "
                                           "footprint, that slides where the node's "
                                           "reaction reaches (c + μ σ_n) times its "
                                           "footprint on the surface, never without "
                                           "interface_yield; for a node sheet, whose "
                                           "elements are tilted; the base a planar "
                                           "surface normal to x, y or z)",
                                 default="elements", choices=("elements", "nodes")),
        "interface_friction": Key("number", "interface_law: coulomb: friction "
                                            "coefficient μ (0: Tresca)", default=0.0,
                                  minimum=0.0),
    })


SCHEMA = {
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
        "strength_cap": Key("string", "elements longer than 2 l_ch (l_ch = E G_F / "
                                      "f_t², their length h) store more than G_F "
                                      "elastically at their peak and break at once, "
                                      "dissipating more: crack_band caps their strength "
                                      "at √(2 E G_F / h), so that they dissipate G_F on "
                                      "any grid (coupler info counts them); refuse: bad "
                                      "input naming them; none: as given",
                            default="none", choices=("none", "crack_band", "refuse")),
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
        "eigenstrain": Key("string", "incremental: Δσ'_n = E(S) (Δε_n − α_s ΔS) step by "
                                     "step (Eq. 11), so a change of E alone leaves the "
                                     "stress as it is; secant: σ'_n = E(S) (ε_n − "
                                     "α_s ΔS) with E at the current saturation (the "
                                     "same where E does not depend on S)",
                           default="incremental", choices=("incremental", "secant")),
    }),
    "initial_stress": Key("number", "initial isotropic stress, tension positive",
                          default=0.0, unit="Pa"),
    "supports": Key("mapping", "named sets of supported or displaced nodes; where two "
                               "overlap, the first listed holds the DOF", default={},
                    item=support_item()),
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
                                           "step (docs/desiccation.md)",
                                default=1, minimum=1),
        "slip_check_tolerance": Key("number", "sliding bases (interface_yield): at "
                                              "those checks, lower the caps that drop "
                                              "by more than this fraction (the rest "
                                              "wait for a later check); larger, fewer "
                                              "elements change per check and fewer "
                                              "factorisations follow "
                                              "(docs/desiccation.md)",
                                    default=0.05, exclusive_minimum=0.0, maximum=0.9),
    }),
    "max_events": Key("integer", "most fracture events in one coupling step",
                      default=100000, minimum=1),
    "crack_closure": Key("bool", "true: a damaged element whose gap (its normal "
                                 "elongation less the stress-free one) closes carries "
                                 "compression, and the shear that comes with it, with "
                                 "its intact springs, and gives them up where the gap "
                                 "opens again (contact in compression, no tension; no "
                                 "friction limit on the shear of a closed crack), each "
                                 "closing and opening an event of the loop; an element "
                                 "that switches 4 times in one step stays open for the "
                                 "rest of it; false: a broken element loses its "
                                 "stiffness in compression too", default=False),
    "fracture_fluid": Key("string", "fluid in fracture cells (fracture_liquid_pressure) "
                                    "through a fracture event: volume, it keeps its "
                                    "volume and its pressure drops as the crack widens "
                                    "(a fast event drains nothing); pressure, it keeps "
                                    "its pressure", default="volume",
                          choices=("volume", "pressure")),
}
VARIABLES = FLOW_INPUTS + (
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
    Variable("base_traction", "Pa", "traction the soil puts on a Coulomb base at each of "
             "its nodes (interface_contact: nodes), over the node's footprint: in plan "
             "the contact's force, along the normal the held reaction (tension "
             "positive); NaN at the other nodes", components=("dim",)),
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

INPUTS = ("saturation", "gas_pressure", "liquid_pressure", "fracture_liquid_pressure",
          "fracture_gas_pressure", "fracture_saturation")
OUTPUTS = ("displacement", "stress", "normal_stress", "damage", "crack_opening",
           "volumetric_strain")
LOAD_OUTPUTS = ("load", "load_displacement", "load_work")   # with a load support
CONTACT_OUTPUTS = ("base_traction",)         # with Coulomb contacts at a base's nodes
