"""Supports, surface tractions and the layers at supports of the RBSN lattice.

A support (``mechanics.supports.<name>``) holds DOFs of a set of nodes, at zero or at
prescribed values; it may carry a layer between its nodes and the free ones:

- a contact layer (``bond: interface``, :class:`ContactLayer`): the elements from its
  nodes to free ones fail with their own strength and softening;
- a compliant layer (``interface_stiffness``, :class:`CompliantLayer`): those elements
  in series with a stiffness per unit plan area; with ``interface_contact: nodes``, the
  stiffness is between each of its nodes and the plate instead, in the base's plan only
  (:mod:`lattice.node_contact`: the soil cannot lift off);
- a sliding base (``interface_yield``, :class:`SlidingBase`): those elements carry at
  most a shear stress for their slip, by a secant cap (:mod:`lattice.slip`) or, with
  ``interface_law: coulomb``, in series with a Coulomb contact in the base's plan
  (:mod:`lattice.friction`).

Everything here is read once from the case and never changes during a run.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from coupler.expressions import Expression
from coupler.schema import CaseError

from .softening import SawTooth

__all__ = ["DOF_NAMES", "ContactLayer", "CompliantLayer", "SlidingBase", "Supports",
           "Traction", "LayerMembership", "read_supports", "read_tractions", "ends_in",
           "layer_membership"]

DOF_NAMES = {3: ("ux", "uy", "uz", "rx", "ry", "rz"), 2: ("ux", "uy", "rz")}


@dataclass(frozen=True)
class ContactLayer:
    """A cohesive contact (``bond: interface``) of strength τ [Pa] that softens to
    nothing over the slip ``slip`` [m] in the saw-teeth of ``law``; ``peel``: it fails
    only while its normal force is tensile."""
    nodes: np.ndarray
    strength: Expression
    slip: float
    law: SawTooth
    peel: bool


@dataclass(frozen=True)
class CompliantLayer:
    """A compliant layer of stiffness k_i [Pa/m] per unit plan area (``path``: its key)."""
    path: str
    nodes: np.ndarray
    stiffness: Expression


@dataclass(frozen=True)
class SlidingBase:
    """A base on which the soil slides past the shear stress ``c + μ σ_n`` per unit plan
    area (``yield_stress`` c [Pa], ``friction`` μ, σ_n the normal compression); with its
    contact at the nodes, ``stiffness`` k_i [Pa/m] per unit plan area holds them until
    they slide (None: held rigidly), and without ``yield_stress`` they never slide."""
    path: str
    nodes: np.ndarray
    yield_stress: Expression | None
    friction: float = 0.0
    plan_normal: np.ndarray | None = None   # a planar surface's (into the sample)
    law: str = "secant"                     # or coulomb (:mod:`lattice.friction`)
    contact: str = "elements"               # coulomb: or nodes (:mod:`lattice.node_contact`)
    surface: str | None = None
    stiffness: Expression | None = None


@dataclass(frozen=True)
class Traction:
    """A traction [Pa] on grid DOFs ``dofs``, each with its boundary area [m²]."""
    dofs: np.ndarray
    area: np.ndarray
    value: Expression


@dataclass(frozen=True)
class PrescribedBlock:
    """The fixed DOFs of one support: one expression (or None: zero) per fixed DOF."""
    nodes: np.ndarray
    components: np.ndarray
    values: tuple


@dataclass
class Supports:
    """What the supports of a case hold, and the layers they carry.

    ``rows`` are the held grid DOFs (where two supports overlap, the first listed holds
    the DOF), ``position`` maps a grid DOF to its index in ``rows`` (-1: free).
    """
    blocks: dict[str, PrescribedBlock]
    rows: np.ndarray
    keep: np.ndarray
    position: np.ndarray
    bonded: np.ndarray                      # nodes of unbreakable supports
    contacts: list[ContactLayer] = field(default_factory=list)
    compliant: list[CompliantLayer] = field(default_factory=list)
    sliding: list[SlidingBase] = field(default_factory=list)
    load_support: str | None = None

    def values(self, x: np.ndarray, t: float) -> np.ndarray:
        """Prescribed values [m or rad] of ``rows`` at time ``t`` (nodes at ``x``)."""
        vals = []
        for block in self.blocks.values():
            out = np.zeros((block.nodes.size, len(block.values)))
            for c, expr in enumerate(block.values):
                if expr is not None:
                    out[:, c] = expr.on_points(x[block.nodes], t)
            vals.append(out.ravel())
        return np.concatenate(vals)[self.keep]

    def load_dof(self) -> tuple[np.ndarray, int]:
        """Nodes of the load support and the DOF component whose reaction is the load:
        the first with a prescribed value, else the first fixed one."""
        block = self.blocks[self.load_support]
        moving = [k for k, e in enumerate(block.values) if e is not None]
        return block.nodes, int(block.components[moving[0] if moving else 0])


def _support_nodes(grid, path: str, sup) -> np.ndarray:
    sel = np.ones(grid.n_nodes, bool)
    if sup["surface"] is None and sup["nodes"] is None:
        raise CaseError(path, "give a surface, a nodes selector, or both")
    if sup["surface"] is not None:
        try:
            on = (np.unique(grid.boundary_node) if sup["surface"] == "boundary"
                  else grid.boundary_nodes(sup["surface"]))
        except KeyError as exc:
            raise CaseError(f"{path}.surface", str(exc.args[0])) from None
        mask = np.zeros(grid.n_nodes, bool)
        mask[on] = True
        sel &= mask
    if sup["nodes"] is not None:
        sel &= Expression(sup["nodes"]).on_points(grid.x, 0.0) > 0
    nodes = np.flatnonzero(sel)
    if nodes.size == 0:
        raise CaseError(path, "selects no node")
    return nodes


def _block(grid, path: str, sup, nodes: np.ndarray) -> PrescribedBlock:
    names = DOF_NAMES[grid.dim]
    fix = list(names) if sup["fix"] is None else sup["fix"]
    comps = []
    for d in fix:
        if d not in names:
            raise CaseError(f"{path}.fix", f"unknown DOF {d!r}; a {grid.dim}-D lattice "
                                           f"has {', '.join(names)}")
        comps.append(names.index(d))
    for d in sup["displacement"]:
        if d not in fix:
            raise CaseError(f"{path}.displacement.{d}", f"{d} is not in fix")
    values = tuple(Expression(sup["displacement"][d]) if d in sup["displacement"] else None
                   for d in fix)
    return PrescribedBlock(nodes, np.array(comps), values)


def _plane_of(grid, surface) -> np.ndarray | None:
    """The unit normal (into the sample) of the boundary ``surface`` where it is a
    plane; None where it is not (or none is named)."""
    if surface is None or surface == "boundary":
        return None
    facets = grid.boundary_facets(surface)
    n = grid.boundary_normal[facets]
    mean = (grid.boundary_area[facets, None] * n).sum(axis=0)
    mean /= np.linalg.norm(mean)
    return -mean if np.all(n @ mean > 1.0 - 1e-9) else None


def _layers(grid, path: str, sup, nodes: np.ndarray, supports: Supports) -> None:
    at_nodes = sup["interface_contact"] == "nodes"
    stiffness = (None if sup["interface_stiffness"] is None
                 else Expression(sup["interface_stiffness"], names=("S",)))
    if stiffness is not None and not at_nodes:
        supports.compliant.append(CompliantLayer(path, nodes, stiffness))
    if sup["interface_yield"] is not None or (at_nodes and stiffness is not None):
        if at_nodes and sup["interface_yield"] is not None \
                and sup["interface_law"] != "coulomb":
            raise CaseError(f"{path}.interface_contact", "nodes only with interface_law: "
                                                         "coulomb")
        if sup["interface_friction"] and sup["interface_yield"] is None:
            raise CaseError(f"{path}.interface_friction", "only with interface_yield")
        if sup["interface_friction"] and sup["interface_law"] != "coulomb":
            raise CaseError(f"{path}.interface_friction", "only with interface_law: "
                                                          "coulomb")
        tau = (None if sup["interface_yield"] is None
               else Expression(sup["interface_yield"], names=("S",)))
        law = "coulomb" if at_nodes else sup["interface_law"]
        supports.sliding.append(SlidingBase(
            path, nodes, tau, float(sup["interface_friction"]),
            _plane_of(grid, sup["surface"]), law, sup["interface_contact"], sup["surface"],
            stiffness if at_nodes else None))
    else:
        if at_nodes:
            raise CaseError(f"{path}.interface_contact", "nodes needs interface_yield or "
                                                         "interface_stiffness")
        for key, default in (("interface_friction", 0.0), ("interface_law", "secant")):
            if sup[key] != default:
                raise CaseError(f"{path}.{key}", "only with interface_yield")
    if (sup["interface_yield"] is not None and sup["interface_law"] == "coulomb"
            and sup["bond"] == "interface"):
        raise CaseError(f"{path}.interface_yield", "a sliding base does not take bond: "
                                                   "interface (its elements slide, they "
                                                   "do not fracture); use one or the other")
    if sup["bond"] == "unbreakable":
        supports.bonded[nodes] = True
    elif sup["bond"] == "interface":
        for key in ("interface_strength", "interface_slip"):
            if sup[key] is None:
                raise CaseError(f"{path}.{key}", "required with bond: interface")
        supports.contacts.append(ContactLayer(
            nodes, Expression(sup["interface_strength"], names=("S",)),
            float(sup["interface_slip"]), SawTooth("linear", sup["interface_teeth"]),
            sup["interface_failure"] == "peel"))
    else:
        for key in ("interface_strength", "interface_slip"):
            if sup[key] is not None:
                raise CaseError(f"{path}.{key}", "only with bond: interface")


def read_supports(config, grid, ndof: int) -> Supports:
    """The supports of ``mechanics`` (``config``) on ``grid``, ``ndof`` DOFs per node."""
    blocks = {}
    for name, sup in config["supports"].items():
        path = f"mechanics.supports.{name}"
        blocks[name] = _block(grid, path, sup, _support_nodes(grid, path, sup))
    if not blocks:
        raise CaseError("mechanics.supports", "the lattice needs supports")
    all_rows = np.concatenate([(b.nodes[:, None] * ndof + b.components[None]).ravel()
                               for b in blocks.values()])
    # where supports overlap (corners, edges), the first one listed holds the DOF
    _, first = np.unique(all_rows, return_index=True)
    keep = np.sort(first)
    rows = all_rows[keep]
    position = np.full(grid.n_nodes * ndof, -1)
    position[rows] = np.arange(rows.size)
    ls = config["load_support"]
    if ls is not None and ls not in blocks:
        raise CaseError("mechanics.load_support", f"unknown support {ls!r}; supports: "
                                                  f"{', '.join(blocks)}")
    supports = Supports(blocks, rows, keep, position, np.zeros(grid.n_nodes, bool),
                        load_support=ls)
    for name, sup in config["supports"].items():
        _layers(grid, f"mechanics.supports.{name}", sup, blocks[name].nodes, supports)
    released = [_released(grid, b, blocks, all_rows, ndof) for b in supports.sliding
                if b.law == "coulomb" and b.contact == "nodes"]
    if released:
        free = np.isin(rows, np.concatenate(released))
        supports.keep, supports.rows = keep[~free], rows[~free]
        supports.position = np.full(grid.n_nodes * ndof, -1)
        supports.position[supports.rows] = np.arange(supports.rows.size)
    return supports


def _released(grid, base: SlidingBase, blocks, all_rows, ndof: int) -> np.ndarray:
    """The grid DOFs that a base with its contact at the nodes no longer holds: its
    nodes' in-plan translations, which it must hold and not move, and no other support
    may hold."""
    from .node_contact import in_plan_dofs

    dofs, _, _ = in_plan_dofs(base, grid, ndof)
    block = blocks[base.path.rsplit(".", 1)[1]]
    held = (block.nodes[:, None] * ndof + block.components[None]).ravel()
    names = DOF_NAMES[grid.dim]
    if not np.isin(dofs, held).all():
        raise CaseError(f"{base.path}.interface_contact",
                        f"nodes needs the base to fix its nodes' in-plan translations "
                        f"({', '.join(names[a] for a in np.unique(dofs % ndof))})")
    for c, expr in zip(block.components, block.values):
        if expr is not None and np.isin(c, dofs % ndof):
            raise CaseError(f"{base.path}.displacement.{names[c]}",
                            "a base whose contact is at its nodes does not move in its "
                            "plan")
    if np.count_nonzero(np.isin(all_rows, dofs)) > dofs.size:
        raise CaseError(f"{base.path}.interface_contact",
                        "another support holds some of its nodes' in-plan translations")
    return dofs.ravel()


def read_tractions(config, grid, ndof: int) -> list[Traction]:
    """The surface tractions of ``mechanics.loads``."""
    names = DOF_NAMES[grid.dim][:grid.dim]
    out = []
    for name, spec in config["loads"].items():
        path = f"mechanics.loads.{name}"
        try:
            facets = grid.boundary_facets(spec["surface"])
        except KeyError as exc:
            raise CaseError(f"{path}.surface", str(exc.args[0])) from None
        area = np.bincount(grid.boundary_node[facets], grid.boundary_area[facets],
                           grid.n_nodes)
        nodes = np.flatnonzero(area > 0)
        for d, text in spec["traction"].items():
            if d not in names:
                raise CaseError(f"{path}.traction.{d}", f"unknown direction; use "
                                                        f"{', '.join(names)}")
            out.append(Traction(nodes * ndof + names.index(d), area[nodes], Expression(text)))
    return out


def ends_in(grid, nodes) -> np.ndarray:
    """(m, 2) bool: which of each element's two nodes are among ``nodes``."""
    on = np.zeros(grid.n_nodes, bool)
    on[nodes] = True
    return on[grid.element_nodes]


@dataclass(frozen=True)
class LayerMembership:
    """Which layer each element belongs to (``layer``, -1: none), its plan-area factor
    ``share`` (a) and each layer's mean unit normal (support → free nodes)."""
    layer: np.ndarray
    share: np.ndarray
    normals: list


def layer_membership(grid, layers) -> LayerMembership:
    """The elements with one node in each layer's support.

    Their facets make a corrugated surface whose plan (projected) area is |Σ A n| (n the
    axes, support → free node), so a stiffness or stress per unit plan is
    ``a = |Σ A n| / Σ A`` per unit facet; the plan's normal is Σ A n / |Σ A n|.
    """
    which = np.full(grid.n_elements, -1)
    share = np.ones(grid.n_elements)
    normals = []
    for k, layer in enumerate(layers):
        ends = ends_in(grid, layer.nodes)
        sel = (ends.sum(axis=1) == 1) & (which < 0)
        which[sel] = k
        i, j = grid.element_nodes[sel].T
        axis = (grid.x[j] - grid.x[i]) * np.where(ends[sel, 0], 1.0, -1.0)[:, None]
        axis /= np.linalg.norm(axis, axis=1)[:, None]
        total = (grid.area[sel, None] * axis).sum(axis=0)
        plan = np.linalg.norm(total)
        share[sel] = plan / max(grid.area[sel].sum(), 1e-300)
        normals.append(total / plan if plan > 0 else total)
    return LayerMembership(which, share, normals)
