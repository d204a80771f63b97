"""Frictional contact of sliding bases at their nodes (``interface_law: coulomb``,
``interface_contact: nodes``): each node of the base holds the soil through a Coulomb
contact with the base plate, whose slips are events of the lattice's event loop
(:mod:`lattice.step`), as those of :mod:`lattice.friction`.

Where the elements from a base's nodes are tilted (the node sheet of the desiccation
cases), no one element's force is the interface's traction: the layer's in-plane stress
crosses each of them. The node's reaction is: summed over all its elements, that stress
cancels, and what is left is the traction on the node's footprint. So the contact sits
between the node and the plate. The node's two in-plan DOFs (3-D; one in 2-D) are not
held; a spring to the ground holds them instead,

    τ = k_g (u − s)            (stuck; s the slip)
    τ = τ* + h (u − u*)        (sliding from u*, with the force τ* of its onset)

k_g = PENALTY κ A_f and h = HARDENING κ A_f, with A_f the node's footprint and κ the
base's own stiffness per unit area (the sum of its nodes' normal springs over that of
their footprints): the hold is rigid to 1e-3, alike per unit area (a uniform traction
moves the nodes alike, straining nothing between them), and a piece whose whole base
slides is no mechanism. A base with ``interface_stiffness`` k_i [Pa/m] holds its nodes
through a compliant layer in its plan instead, k_g = k_i A_f (k_i at each step's
saturation), rigidly along its normal (the soil does not lift off); without
``interface_yield`` its nodes never slide (an elastic base: the shear lag of a layer on
it has the transfer length λ = √(E h / k_i)).

τ [N] the force the node puts on the plate (the plate's on the node is −τ; it is the
node's internal force, the reaction a held DOF would have), bounded by the Coulomb cap

    |τ| ≤ τ_c = max(c A_f − μ N, 0)

with ``c`` the cohesion (``interface_yield``) over the node's footprint ``A_f`` (its
cell's facets on the base's surface), μ ``interface_friction`` and N the reaction of the
held normal DOF (tension positive: the soil pulling away from the plate). The normal
DOF and the rotations stay held. A switch changes one node's ground springs by
``h − k_g`` (sliding) or back, rank r, brought in by Woodbury like a fracture event;
its right-hand side (``k_g s`` stuck, ``h u* − τ*`` sliding) changes with it. The
criteria of the events are those of :mod:`lattice.friction` (:func:`switches_due`,
:func:`first_onset`).

The base must be a planar ``surface`` normal to a coordinate axis, hold the in-plan DOFs
of its nodes and prescribe no displacement along them. The elements between two of its
nodes keep their springs and prestress (a node sheet's cells are closed by their
lateral facets, so that the sum above cancels the layer's in-plane stress; with those
elements carrying nothing, on the desiccation disks' sheet, the reaction of a node in
the disk's centre carried 4.3 kPa r.m.s. before it cracked, at f_t ≈ 17 kPa in the
layer, and 0.41 kPa with them). They are the soil's own and break as the soil does
where the base's bond is breakable.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coupler.schema import CaseError

from . import elements as el
from .friction import SpringChange, first_onset, switches_due

__all__ = ["NodeContact", "NodeEnds", "PENALTY", "HARDENING", "in_plan_dofs"]

#: the ground spring of a stuck node, per unit of the base's own stiffness (the sum of
#: the normal springs of its nodes' elements), per unit footprint
PENALTY = 1.0e3
#: a sliding node's spring to the ground, in the same unit
HARDENING = 1.0e-6


def in_plan_dofs(base, grid, ndof: int) -> tuple[np.ndarray, int, float]:
    """Grid DOFs (k, r) of the in-plan translations of the nodes of ``base``
    (:class:`lattice.supports.SlidingBase`), the normal's component and its sign (the
    normal into the sample along ± that axis); refuses a base that is not a planar
    surface normal to a coordinate axis."""
    n = base.plan_normal
    if n is None:
        raise CaseError(f"{base.path}.interface_contact",
                        "nodes needs the base to be a planar surface (name it with "
                        "surface:)")
    axis = int(np.argmax(np.abs(n)))
    if abs(n[axis]) < 1.0 - 1e-9:
        raise CaseError(f"{base.path}.interface_contact",
                        f"nodes needs the base's plane normal to x, y or z; its normal is "
                        f"{np.round(n, 3).tolist()}")
    plan = [a for a in range(grid.dim) if a != axis]
    dofs = base.nodes[:, None] * ndof + np.array(plan)[None]
    return dofs, axis, float(np.sign(n[axis]))


def _footprint(grid, base) -> np.ndarray:
    """(k,) [m²] each base node's cell's facets on the base's surface."""
    facets = grid.boundary_facets(base.surface)
    area = np.bincount(grid.boundary_node[facets], grid.boundary_area[facets],
                       grid.n_nodes)[base.nodes]
    if not np.all(area > 0):
        raise CaseError(f"{base.path}.interface_contact",
                        f"nodes needs every node of the base on its surface; "
                        f"{int(np.sum(area <= 0))} have no facet there")
    return area


def _reaction_map(B: np.ndarray, element_nodes: np.ndarray, dofs: np.ndarray):
    """The sparse map (k (r + 1), m' s) from the spring forces (m', s) of the elements
    ``element_nodes`` (m', 2), their ``B`` (m', s, 2 ndof), to their internal forces
    ``Σ_e B_eᵀ s_e`` (:func:`lattice.elements.internal_forces`) on the grid ``dofs``
    (k, r + 1), row by row (one product per event instead of the sum over the
    elements' every DOF)."""
    from scipy.sparse import csr_matrix

    m, s, two_nd = B.shape
    nd = two_nd // 2
    where = np.full((int(element_nodes.max(initial=0)) + 1) * nd, -1)   # grid DOF → row
    inside = dofs.ravel() < where.size
    where[dofs.ravel()[inside]] = np.flatnonzero(inside)
    rows, cols, vals = [], [], []
    for end in (0, 1):
        for a in range(nd):
            row = where[element_nodes[:, end] * nd + a]
            e = np.flatnonzero(row >= 0)
            rows.append(np.repeat(row[e], s))
            cols.append((e[:, None] * s + np.arange(s)).ravel())
            vals.append(B[e, :, end * nd + a].ravel())
    return csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(dofs.size, m * s))


@dataclass
class NodeEnds:
    """The node contacts' displacements ``ua``, ``ub`` (k, r) and normal reactions
    ``Na``, ``Nb`` (k,) [N] at both ends of the step (λ = 0, 1) for the present
    stiffness."""
    ua: np.ndarray
    ub: np.ndarray
    Na: np.ndarray
    Nb: np.ndarray


@dataclass
class NodeContact:
    """The node contacts of the sliding bases and their state.

    Attributes
    ----------
    nodes : (k,) the base nodes.
    dofs : (k, r) their in-plan DOFs (grid order).
    normal_dof : (k,) their normal DOF; ``normal_sign`` (k,): ±1, the normal into the
        sample along that axis.
    footprint : (k,) [m²] their footprints.
    base : (k,) index of each node's base; ``yield_stress`` (None: it never slides),
        ``friction``, ``stiffness`` (None: held rigidly), ``paths`` per base.
    near : the elements with a node among ``nodes`` (their reactions).
    sliding : (k,) bool.
    anchor : (k, r) [m] the slip s of the stuck nodes, the onset displacement u* of the
        sliding ones.
    held_force : (k, r) τ* [N] of the sliding nodes.
    slips, sticks : switches so far.
    """
    nodes: np.ndarray
    dofs: np.ndarray
    normal_dof: np.ndarray
    normal_sign: np.ndarray
    footprint: np.ndarray
    base: np.ndarray
    yield_stress: list
    friction: list
    stiffness: list
    paths: list
    near: np.ndarray
    sliding: np.ndarray
    anchor: np.ndarray
    held_force: np.ndarray
    slips: int = 0
    sticks: int = 0

    @classmethod
    def of(cls, grid, bases, ndof: int) -> NodeContact:
        """The node contacts of the ``bases`` with ``interface_contact: nodes``."""
        bases = [b for b in bases if b.law == "coulomb" and b.contact == "nodes"]
        parts = []
        for n, base in enumerate(bases):
            dofs, axis, sign = in_plan_dofs(base, grid, ndof)
            k = base.nodes.size
            parts.append((base.nodes, dofs, base.nodes * ndof + axis, np.full(k, sign),
                          _footprint(grid, base), np.full(k, n)))
        r = grid.dim - 1
        if parts:
            cols = [np.concatenate(c) for c in zip(*parts)]
        else:
            cols = [np.zeros(0, int), np.zeros((0, r), int), np.zeros(0, int),
                    np.zeros(0), np.zeros(0), np.zeros(0, int)]
        nodes = cols[0]
        on = np.zeros(grid.n_nodes, bool)
        on[nodes] = True
        near = np.flatnonzero(on[grid.element_nodes].any(axis=1))
        k = nodes.size
        return cls(nodes, cols[1], cols[2], cols[3], cols[4], cols[5],
                   [b.yield_stress for b in bases], [float(b.friction) for b in bases],
                   [b.stiffness for b in bases], [b.path for b in bases], near,
                   np.zeros(k, bool), np.zeros((k, r)), np.zeros((k, r)))

    def __bool__(self) -> bool:
        return bool(self.nodes.size)

    # ------------------------------------------------------------ per step
    def prepare(self, springs, saturation, grid, geometry, time: float, forces,
                refresh: bool = True) -> None:
        """The step's ground springs for the element springs ``springs`` (m, ndof) and
        the cohesion at the nodal ``saturation`` (n,); with ``refresh``, the sliding
        nodes' held force set to the cap under the present ``forces`` (m, ndof), in
        its direction."""
        own = np.bincount(grid.element_nodes[self.near].ravel(),
                          np.repeat(springs[self.near, 0], 2), grid.n_nodes)[self.nodes]
        # per unit footprint alike (a uniform traction moves the nodes alike)
        per_area = np.zeros(self.nodes.size)
        for n in range(len(self.paths)):
            sel = self.base == n
            per_area[sel] = own[sel].sum() / self.footprint[sel].sum()
        self._reactions = _reaction_map(geometry.B[self.near], grid.element_nodes[self.near],
                                        np.column_stack([self.dofs, self.normal_dof]))
        self._hold = PENALTY * per_area * self.footprint
        self._slack = HARDENING * per_area * self.footprint
        self._cohesion = np.full(self.nodes.size, np.inf)     # inf: never slides
        self._mu = np.zeros(self.nodes.size)
        for n, (tau, k_i) in enumerate(zip(self.yield_stress, self.stiffness)):
            sel = self.base == n
            if k_i is not None:
                self._hold[sel] = self._per_node(k_i, n, sel, saturation, grid, time,
                                                 "interface_stiffness", "Pa/m")
            if tau is not None:
                self._cohesion[sel] = self._per_node(tau, n, sel, saturation, grid, time,
                                                     "interface_yield", "Pa")
                self._mu[sel] = self.friction[n]
        sl = self.sliding
        if refresh and sl.any():
            size = np.linalg.norm(self.held_force[sl], axis=1)
            cap = self.cap(self.normal_force(forces))[sl]
            self.held_force[sl] *= np.where(size > 0, cap / np.where(size > 0, size, 1.0),
                                            0.0)[:, None]

    def _per_node(self, expr, n: int, sel, saturation, grid, time: float, key: str,
                  unit: str) -> np.ndarray:
        """An expression per unit footprint at base ``n``'s nodes ``sel``, times their
        footprints; refused where it is not positive."""
        nodes = self.nodes[sel]
        value = np.broadcast_to(expr.on_points(grid.x[nodes], time, S=saturation[nodes]),
                                (nodes.size,))
        if not np.all(value > 0):
            raise CaseError(f"{self.paths[n]}.{key}",
                            f"must be positive; it is {value.min():g} {unit} somewhere")
        return value * self.footprint[sel]

    def springs(self) -> np.ndarray:
        """(k, r) [N/m] the ground springs on :attr:`dofs`: k_g stuck, h sliding."""
        k = np.where(self.sliding, self._slack, self._hold)
        return np.repeat(k[:, None], self.dofs.shape[1], axis=1)

    def loads(self) -> np.ndarray:
        """(k, r) [N] what the ground springs put on the right-hand side at
        :attr:`dofs`: ``k_g s`` stuck, ``h u* − τ*`` sliding."""
        sl = self.sliding[:, None]
        return np.where(sl, self._slack[:, None] * self.anchor - self.held_force,
                        self._hold[:, None] * self.anchor)

    def force(self, u_plan: np.ndarray) -> np.ndarray:
        """(k, r) [N] the in-plan forces τ for the nodes' in-plan displacements."""
        return self.springs() * u_plan - self.loads()

    def _internal_forces(self, forces: np.ndarray) -> np.ndarray:
        """(k, r + 1) [N] the elements' internal forces on the base nodes' in-plan
        DOFs and, last, on their normal DOF."""
        return (self._reactions @ forces[self.near].ravel()).reshape(self.nodes.size, -1)

    def normal_force(self, forces: np.ndarray) -> np.ndarray:
        """(k,) [N] the held normal DOFs' reactions N under the element ``forces``
        (m, ndof), tension positive."""
        return -self.normal_sign * self._internal_forces(forces)[:, -1]

    def traction(self, forces: np.ndarray, dim: int) -> np.ndarray:
        """(k, dim) [Pa] the traction each node puts on the plate, over its footprint,
        under the element ``forces`` (m, ndof): in plan the contact force τ, along the
        normal the held reaction N (tension positive); zero before the first step.
        τ is the elements' internal force on the node (equal to the ground spring's
        at equilibrium, without the rounding that its stiffness, 10³ the soil's,
        multiplies)."""
        out = np.zeros((self.nodes.size, dim))
        if not self.nodes.size or not hasattr(self, "_reactions"):
            return out
        ndof = el.ndof_per_node(dim)
        rows = np.arange(self.nodes.size)
        fint = self._internal_forces(forces)
        out[rows[:, None], self.dofs % ndof] = -fint[:, :-1]
        out[rows, self.normal_dof % ndof] = -self.normal_sign * fint[:, -1]
        return out / self.footprint[:, None]

    def cap(self, N: np.ndarray) -> np.ndarray:
        """(k,) the Coulomb cap τ_c [N] for the normal reactions ``N`` (inf where the
        base has no ``interface_yield``)."""
        return self._cap(N, slice(None))

    def _cap(self, N: np.ndarray, which) -> np.ndarray:
        """The Coulomb caps of the nodes ``which`` for their normal reactions ``N``."""
        return np.maximum(self._cohesion[which] - self._mu[which] * N, 0.0)

    # ------------------------------------------------------------ events
    def ends(self, geometry, ua, ub, sa, sb) -> NodeEnds:
        """The step's :class:`NodeEnds` from the displacements (grid order) and the
        element forces at both ends (``geometry``: that of :meth:`prepare`)."""
        return NodeEnds(ua[self.dofs], ub[self.dofs], self.normal_force(sa),
                        self.normal_force(sb))

    def due(self, ends: NodeEnds, lam: float, just, flips):
        """Stuck nodes that slide now and sliding ones that stick now (indices into
        :attr:`nodes`), at λ = ``lam`` (:func:`lattice.friction.switches_due`)."""
        y = np.flatnonzero(np.isfinite(self._cohesion))     # only these ever slide
        if not y.size:
            return y, y
        ta, tb = self.force(ends.ua)[y], self.force(ends.ub)[y]
        Na, Nb = ends.Na[y], ends.Nb[y]
        ca, cb = self._cap(Na, y), self._cap(Nb, y)
        sl = self.sliding[y]
        rate = (ends.ub - ends.ua)[y][sl] if sl.any() else None
        slide, stick = switches_due(ta + lam * (tb - ta),
                                    self._cap(Na + lam * (Nb - Na), y), tb - ta, cb - ca,
                                    sl, self.held_force[y], rate, just[y], flips[y])
        return y[slide], y[stick]

    def next_slip(self, ends: NodeEnds, lam0: float) -> float:
        """Smallest λ in (λ0, 1] at which a stuck node's force reaches its cap, rising;
        inf where none does."""
        stuck = np.flatnonzero(~self.sliding & np.isfinite(self._cohesion))
        if not stuck.size:
            return np.inf
        return first_onset(self.force(ends.ua)[stuck], self.force(ends.ub)[stuck],
                           self._cap(ends.Na[stuck], stuck),
                           self._cap(ends.Nb[stuck], stuck), lam0)

    def switch(self, slide, stick, ends: NodeEnds, lam: float) -> SpringChange:
        """Nodes ``slide`` start sliding at their present force (brought to the cap
        where past it), ``stick`` stick where they are (their force kept); returns the
        change of the ground springs and of their loads."""
        which = np.concatenate([slide, stick])
        before_k, before_f = self.springs()[which], self.loads()[which]
        u_now = ends.ua + lam * (ends.ub - ends.ua)
        u, tau = u_now[which], self.force(u_now)[which]
        n = slide.size
        if stick.size:
            self.anchor[stick] = u[n:] - tau[n:] / self._hold[stick, None]
            self.sliding[stick] = False
            self.held_force[stick] = 0.0
            self.sticks += stick.size
        if n:
            size = np.linalg.norm(tau[:n], axis=1)
            cap = self.cap(ends.Na + lam * (ends.Nb - ends.Na))[slide]
            self.held_force[slide] = tau[:n] * np.minimum(
                1.0, cap / np.where(size > 0, size, 1.0))[:, None]
            self.anchor[slide] = u[:n]
            self.sliding[slide] = True
            self.slips += n
        return SpringChange((self.springs()[which] - before_k).ravel(),
                            dofs=self.dofs[which].ravel(),
                            dload=(self.loads()[which] - before_f).ravel())

    # ------------------------------------------------------------ state
    def state(self) -> dict:
        return {"sliding": self.sliding.copy(), "anchor": self.anchor.copy(),
                "held_force": self.held_force.copy(), "slips": self.slips,
                "sticks": self.sticks}

    def restore(self, state: dict) -> None:
        self.sliding = np.array(state["sliding"], dtype=bool)
        self.anchor = np.array(state["anchor"], dtype=float)
        self.held_force = np.array(state["held_force"], dtype=float)
        self.slips, self.sticks = int(state["slips"]), int(state["sticks"])
