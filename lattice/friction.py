"""Frictional contact of sliding bases (``interface_yield``, ``interface_friction``): a
zero-thickness Coulomb contact in series with each element from a base's nodes to free
ones, whose slips are events of the lattice's event loop (:mod:`lattice.step`).

Such an element keeps its own springs ``k`` and prestress ``q`` (untouched); the contact
adds a plastic slip ``s`` (r = dim − 1 components) in the base's plan, whose axes in the
element's local frame are the columns of ``T`` (ndof, r). Its force is

    f = k ⊙ (δ − T s) + q,        δ = B u,

its in-plan force ``τ = Tᵀ f`` [N] and its normal force ``N = gᵀ f`` (``g``: the plan's
normal from the base to the free node, tension positive) obey the Coulomb law

    |τ| ≤ τ_c = max(c a A − μ N, 0)

with ``c`` the cohesion (``interface_yield``, per unit of plan area: a A is the facet's
plan area, :func:`lattice.supports.layer_membership`) and ``μ`` the friction coefficient
(``interface_friction``; 0: Tresca).

Stuck, ``s`` is fixed. Sliding from the slip ``s*``, the in-plan force is
``τ = τ* + η M (s − s*)``: ``τ*`` the one the element had when it began to slide (held
until it sticks again; each step starts with its magnitude set to that step's ``τ_c``),
``M = Tᵀ diag(k) T`` its stiffness in the plan and η = :data:`HARDENING` a hardening so
slight that it changes no force measurably, but keeps a piece whose whole base slides
from being a mechanism (the stiffness would be singular). So the slip follows the
element, ``s = M⁻¹ (Tᵀ (k ⊙ δ) − τ* + η M s*) / (1 + η)`` (``Tᵀ q = 0``: the prestress
acts on the normal spring, normal to the plan): sliding takes
``V Vᵀ / (1 + η)`` from the element's stiffness (``V = diag(k) T L⁻ᵀ``, ``L Lᵀ = M``: rank
r) and puts ``−diag(k) T s`` with that s at δ = 0 in its prestress.

For the current stiffness the response is affine in the load factor λ, so a stuck
element begins to slide at a root of ``|τ(λ)|² = τ_c(λ)²`` (:meth:`FrictionalContact.next_slip`)
and a sliding one sticks where its slip rate turns against ``τ*`` (:meth:`FrictionalContact.due`);
each switch changes the stiffness by a rank-r term, which the solver brings in by Woodbury
like a fracture event. With μ > 0 the friction force of a sliding element is held at its
onset value through the step (its normal force may change meanwhile); with μ = 0 it is
exact. Its direction is the one at the onset (the isotropic law, a force along the slip
rate, would need an iteration).

The elements must be normal to the plan (within :data:`MAX_TILT`): on a node sheet they
are tilted every way, and each would carry the layer's in-plane stress across its own
contact (the interface's traction there is the held nodes' reaction, not any one
element's force).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coupler.schema import CaseError

from . import elements as el
from .supports import ends_in, layer_membership

__all__ = ["FrictionalContact", "ContactEnds", "SpringChange", "switches_due",
           "first_onset", "SLIP_RTOL", "MAX_FLIPS"]

SLIP_RTOL = 1e-9    # an in-plan force within this (relative) of the cap is at the cap
MAX_FLIPS = 4       # an element that switched this often in one step stays sliding
#: a sliding contact's in-plan stiffness, per unit of its stuck one (linear hardening:
#: a piece whose whole base slides is not a mechanism; its force rises η M Δs over τ*)
HARDENING = 1e-6
#: [°] the most an element of a Coulomb base may be off the base's normal
MAX_TILT = 1.0


def _plan_axes(n: np.ndarray) -> np.ndarray:
    """(dim, r) orthonormal axes of the plan of unit normal ``n`` (dim,)."""
    if n.size == 2:
        return np.array([[-n[1]], [n[0]]])
    t1 = np.cross(n, np.eye(3)[np.argmin(np.abs(n))])
    t1 /= np.linalg.norm(t1)
    return np.column_stack([t1, np.cross(n, t1)])


@dataclass
class FrictionalContact:
    """The frictional contacts of the sliding bases and their state.

    Attributes
    ----------
    elements : (k,) the contact elements (grid indices).
    plan : (k, ndof, r) the plan's axes ``T`` in each element's local frame.
    normal : (k, ndof) the plan's normal ``g`` (base → free node) in the local frame.
    plan_area : (k,) plan area a A [m²] of each element's facet.
    base : (k,) index of the base each element belongs to.
    yield_stress : per base, the cohesion ``c`` [Pa] (an expression of S, x, y, z).
    friction : per base, the friction coefficient μ.
    paths : per base, its key in the case (for messages).
    sliding : (k,) bool, elements sliding.
    slip : (k, r) plastic slip [m] of the stuck elements, and of the sliding ones when
        they began to slide (s*), in the plan's axes.
    held_force : (k, r) in-plan force τ* [N] of the sliding elements.
    slips, sticks : switches to sliding and back so far.
    """
    elements: np.ndarray
    plan: np.ndarray
    normal: np.ndarray
    plan_area: np.ndarray
    base: np.ndarray
    yield_stress: list
    friction: list
    paths: list
    sliding: np.ndarray
    slip: np.ndarray
    held_force: np.ndarray
    slips: int = 0
    sticks: int = 0

    @classmethod
    def of(cls, grid, bases, R: np.ndarray, ndof: int) -> FrictionalContact:
        """The contacts of the sliding ``bases`` (:class:`lattice.supports.SlidingBase`,
        those of ``interface_law: coulomb``) on ``grid``, the elements' frames ``R``
        (m, dim, dim). Refuses a base whose elements are not normal to its plan."""
        dim = grid.dim
        bases = [b for b in bases if b.law == "coulomb" and b.contact == "elements"]
        members = layer_membership(grid, bases)
        e = np.flatnonzero(members.layer >= 0)
        k, r = e.size, dim - 1
        plan, normal = np.zeros((k, ndof, r)), np.zeros((k, ndof))
        share = members.share[e]
        for n, base in enumerate(bases):
            sel = members.layer[e] == n
            if not sel.any():
                continue
            # tension positive: from the base to the free node along the local axis i → j
            sign = np.where(ends_in(grid, base.nodes)[e[sel], 0], 1.0, -1.0)
            nrm = members.normals[n] if base.plan_normal is None else base.plan_normal
            along = sign * (R[e[sel], 0] @ nrm)        # axis (base → free) · normal
            if base.plan_normal is not None:     # a planar face: its plan exactly
                A = grid.area[e[sel]]
                share[sel] = (A * along).sum() / A.sum()
            tilt = np.degrees(np.arccos(np.clip(along, -1.0, 1.0)))
            if tilt.max() > MAX_TILT:
                raise CaseError(f"{base.path}.interface_law",
                                f"coulomb needs the elements from the base's nodes normal "
                                f"to its plan (within {MAX_TILT:g}°); here they are up to "
                                f"{tilt.max():.0f}° off (a node sheet's are tilted every "
                                f"way, and each would carry the layer's in-plane stress "
                                f"across its contact): put the contact at the nodes "
                                f"(interface_contact: nodes), or use a regular grid "
                                f"whose bottom row is the base")
            normal[sel, :dim] = np.einsum("kab,b->ka", R[e[sel]], nrm) * sign[:, None]
            plan[sel, :dim] = np.einsum("kab,br->kar", R[e[sel]], _plan_axes(nrm))
        return cls(e, plan, normal, share * grid.area[e], members.layer[e],
                   [b.yield_stress for b in bases], [float(b.friction) for b in bases],
                   [b.path for b in bases], np.zeros(k, bool), np.zeros((k, r)),
                   np.zeros((k, r)))

    def __bool__(self) -> bool:
        return bool(self.elements.size)

    # ------------------------------------------------------------ per step
    def prepare(self, springs, saturation, grid, time: float, forces,
                refresh: bool = True) -> None:
        """The step's element quantities for the springs ``springs`` (m, ndof) and the
        cohesion at the element ``saturation`` (m,); with ``refresh``, the sliding
        elements' held force set to the cap under the present ``forces`` (m, ndof), in
        its direction."""
        e = self.elements
        W = springs[e][:, :, None] * self.plan                     # diag(k) T
        M = np.einsum("kar,kas->krs", self.plan, W)
        self._L = np.linalg.cholesky(M)
        self._V = np.swapaxes(np.linalg.solve(self._L, np.swapaxes(W, 1, 2)), 1, 2)
        self._W = W
        self._cohesion = np.zeros(e.size)
        self._mu = np.zeros(e.size)
        for n, tau in enumerate(self.yield_stress):
            sel = self.base == n
            c = np.broadcast_to(tau.on_points(grid.facet_centroid[e[sel]], time,
                                              S=saturation[e[sel]]), (int(sel.sum()),))
            if not np.all(c > 0):
                raise CaseError(f"{self.paths[n]}.interface_yield",
                                f"must be positive; it is {c.min():g} Pa somewhere")
            self._cohesion[sel] = c * self.plan_area[sel]
            self._mu[sel] = self.friction[n]
        sl = self.sliding
        if refresh and sl.any():
            size = np.linalg.norm(self.held_force[sl], axis=1)
            cap = self.cap(forces)[sl]
            self.held_force[sl] *= np.where(size > 0, cap / np.where(size > 0, size, 1.0),
                                            0.0)[:, None]

    def cap(self, forces) -> np.ndarray:
        """(k,) the Coulomb cap τ_c [N] under ``forces`` (m, ndof)."""
        N = np.einsum("ka,ka->k", self.normal, forces[self.elements])
        return np.maximum(self._cohesion - self._mu * N, 0.0)

    def in_plan(self, forces) -> np.ndarray:
        """(k, r) in-plan forces τ [N] of the contact elements."""
        return np.einsum("kar,ka->kr", self.plan, forces[self.elements])

    def stiffness_change(self, which: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The axes (j, ndof, r) and weights (j, r) of the stiffness that elements
        ``which`` (indices into :attr:`elements`) lose by sliding: ``−V Vᵀ / (1 + η)``."""
        return self._V[which], np.full((which.size, self.plan.shape[2]),
                                       -1.0 / (1.0 + HARDENING))

    def prestress(self, q: np.ndarray) -> np.ndarray:
        """The prestress ``q`` (m, ndof) with the contacts':
        ``−diag(k) T s``, s the slip where stuck, its part that does not follow δ
        where sliding."""
        e, sl = self.elements, self.sliding
        slip = self.slip.copy()
        if sl.any():
            slip[sl] = self._slip_of(np.zeros((e.size, q.shape[1])))
        out = q.copy()
        out[e] -= np.einsum("kar,kr->ka", self._W, slip)
        return out

    def correct_forces(self, forces: np.ndarray, geometry, u: np.ndarray) -> np.ndarray:
        """``forces`` (m, ndof, from the springs and the prestress with the contacts')
        with the sliding elements' lost stiffness, ``−V Vᵀ δ`` for the displacements
        ``u`` (grid DOF order); in place, returned."""
        sl = self.sliding
        if sl.any():
            e = self.elements[sl]
            delta = el.element_deformation(geometry.B[e], u[geometry.edofs[e]])
            V = self._V[sl]
            forces[e] -= np.einsum("kar,kr->ka", V, np.einsum("kar,ka->kr", V, delta)) \
                / (1.0 + HARDENING)
        return forces

    # ------------------------------------------------------------ events
    def _slip_of(self, delta) -> np.ndarray:
        """(j, r) the slip ``M⁻¹ (Tᵀ diag(k) δ − τ* + η M s*) / (1 + η)`` of the j
        sliding elements for the relative displacements ``delta`` (k, ndof) of all."""
        sl = self.sliding
        rhs = np.einsum("kar,ka->kr", self._W[sl], delta[sl]) - self.held_force[sl]
        L = self._L[sl]
        y = np.linalg.solve(L, rhs[:, :, None])
        own = np.linalg.solve(np.swapaxes(L, 1, 2), y)[:, :, 0]
        return (own + HARDENING * self.slip[sl]) / (1.0 + HARDENING)

    def due(self, ends, lam: float, just, flips) -> tuple[np.ndarray, np.ndarray]:
        """Stuck elements that slide now and sliding ones that stick now (indices into
        :attr:`elements`), at λ = ``lam`` of the step's ``ends`` (:class:`ContactEnds`;
        :func:`switches_due`)."""
        f = ends.fa + lam * (ends.fb - ends.fa)
        sl = self.sliding
        rate = (self._slip_of(ends.db) - self._slip_of(ends.da)) if sl.any() else None
        return switches_due(self.in_plan(f), self.cap(f),
                            self.in_plan(ends.fb) - self.in_plan(ends.fa),
                            self.cap(ends.fb) - self.cap(ends.fa), sl, self.held_force,
                            rate, just, flips)

    def ends(self, geometry, ua, ub, sa, sb) -> ContactEnds:
        """The step's :class:`ContactEnds` from the displacements (grid order) and the
        element forces at both ends (``geometry``: :class:`lattice.stiffness.LatticeGeometry`)."""
        B, edofs = geometry.B[self.elements], geometry.edofs[self.elements]
        return ContactEnds(el.element_deformation(B, ua[edofs]),
                           el.element_deformation(B, ub[edofs]), sa, sb)

    def switch(self, slide, stick, ends, lam: float) -> SpringChange:
        """Elements ``slide`` start sliding at their present in-plan force (brought to
        the cap where past it) and ``stick`` stick at their present slip; returns the
        change of their stiffness."""
        which = np.concatenate([slide, stick])
        axes, dk = self.stiffness_change(which)
        dk[slide.size:] *= -1.0                     # sticking gives the stiffness back
        self._switch_state(slide, stick, ends, lam)
        return SpringChange(dk, elements=self.elements[which], axes=axes)

    def _switch_state(self, slide, stick, ends, lam: float) -> None:
        f = ends.fa + lam * (ends.fb - ends.fa)
        if stick.size:
            on = np.flatnonzero(self.sliding)
            pos = np.searchsorted(on, stick)
            delta = ends.da + lam * (ends.db - ends.da)
            self.slip[stick] = self._slip_of(delta)[pos]
            self.sliding[stick] = False
            self.held_force[stick] = 0.0
            self.sticks += stick.size
        if slide.size:
            tau = self.in_plan(f)[slide]
            size = np.linalg.norm(tau, axis=1)
            cap = self.cap(f)[slide]
            self.held_force[slide] = tau * np.minimum(1.0, cap / np.where(size > 0, size,
                                                                          1.0))[:, None]
            self.sliding[slide] = True          # from the slip it has: s*
            self.slips += slide.size

    def next_slip(self, ends, lam0: float) -> float:
        """Smallest λ in (λ0, 1] at which a stuck element's in-plan force reaches its
        cap, rising (:func:`first_onset`); inf where none does."""
        stuck = ~self.sliding
        if not stuck.any():
            return np.inf
        return first_onset(self.in_plan(ends.fa)[stuck], self.in_plan(ends.fb)[stuck],
                           self.cap(ends.fa)[stuck], self.cap(ends.fb)[stuck], lam0)

    # ------------------------------------------------------------ state
    def state(self) -> dict:
        return {"sliding": self.sliding.copy(), "slip": self.slip.copy(),
                "held_force": self.held_force.copy(), "slips": self.slips,
                "sticks": self.sticks}

    def restore(self, state: dict) -> None:
        self.sliding = np.array(state["sliding"], dtype=bool)
        self.slip = np.array(state["slip"], dtype=float)
        self.held_force = np.array(state["held_force"], dtype=float)
        self.slips, self.sticks = int(state["slips"]), int(state["sticks"])


@dataclass
class ContactEnds:
    """What the contact's events need at both ends of the step (λ = 0, 1) for the
    present stiffness: the contact elements' relative displacements ``da``, ``db``
    (k, ndof) and the forces of every element ``fa``, ``fb`` (m, ndof)."""
    da: np.ndarray
    db: np.ndarray
    fa: np.ndarray
    fb: np.ndarray


@dataclass
class SpringChange:
    """A change of the lattice's stiffness that contacts switching make: of the springs
    of ``elements`` by ``dk`` along ``axes`` (:meth:`lattice.stiffness.Stiffness.change`),
    or of springs to the ground at grid DOFs ``dofs`` by ``dk`` (k,), whose loads change
    by ``dload`` (k,) [N] (:meth:`lattice.stiffness.Stiffness.change_nodal`)."""
    dk: np.ndarray
    elements: np.ndarray | None = None
    axes: np.ndarray | None = None
    dofs: np.ndarray | None = None
    dload: np.ndarray | None = None


def switches_due(tau, cap, dtau, dcap, sliding, held_force, rate, just,
                 flips) -> tuple[np.ndarray, np.ndarray]:
    """The contacts that begin to slide now and those that stick now (indices).

    ``tau`` (k, r) in-plan forces [N] and ``cap`` (k,) Coulomb caps at this λ, ``dtau``
    and ``dcap`` their changes over the step (both affine in λ for the present
    stiffness); ``held_force`` (k, r) the sliding ones' τ*, ``rate`` (j, r) their slip's
    change over the step (None: none slides). A stuck contact slides where its in-plan
    force is at its cap and rising, or past it; a sliding one sticks where its slip goes
    against its force, or where it slid with no force (its cap at zero: μ > 0 under
    tension) and its cap is back. ``just`` (k,): switched at this λ already; ``flips``
    (k,): switches in this step (past :data:`MAX_FLIPS` a contact stays sliding)."""
    size = np.linalg.norm(tau, axis=1)
    rising = np.einsum("kr,kr->k", tau, dtau) - cap * dcap > 0
    tol = SLIP_RTOL * (cap + size) + 1e-300
    stuck = ~sliding & ~just
    slide = stuck & ((size > cap + tol) | ((size >= cap - tol) & rising))
    stick = np.zeros_like(slide)
    if sliding.any():
        held = np.linalg.norm(held_force[sliding], axis=1)
        against = np.einsum("kr,kr->k", rate, held_force[sliding])
        back = against < -SLIP_RTOL * np.linalg.norm(rate, axis=1) * held
        free = (held == 0.0) & (cap[sliding] > tol[sliding])
        stick[sliding] = (back | free) & ~just[sliding] & (flips[sliding] < MAX_FLIPS)
    return np.flatnonzero(slide), np.flatnonzero(stick)


def first_onset(ta, tb, ca, cb, lam0: float) -> float:
    """Smallest λ in (λ0, 1] at which an in-plan force ``ta + λ (tb − ta)`` (k, r)
    reaches its cap ``ca + λ (cb − ca)`` (k,), rising: a root of ``|τ|² = τ_c²``
    (quadratic in λ) where the cap is not negative; inf where none does."""
    dt, dc = tb - ta, cb - ca
    a = np.einsum("kr,kr->k", dt, dt) - dc * dc
    b = 2.0 * (np.einsum("kr,kr->k", ta, dt) - ca * dc)
    c = np.einsum("kr,kr->k", ta, ta) - ca * ca
    disc2 = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        disc = np.sqrt(np.maximum(disc2, 0.0))
        q = -0.5 * (b + np.copysign(disc, b))
        roots = (np.where(a != 0, q / a, np.where(b != 0, -c / b, np.inf)),
                 np.where(q != 0, c / q, np.inf))
    best = np.inf
    for r in roots:
        r = np.where(np.isfinite(r), r, np.inf)
        ok = np.isfinite(r) & (r > lam0) & (r <= 1.0 + 1e-12) & (disc2 >= 0)
        r0 = np.where(ok, r, 0.0)
        ok &= (2.0 * a * r0 + b > 0) & (ca + r0 * dc >= 0)
        if ok.any():
            best = min(best, float(r[ok].min()))
    return best
