"""The fracture-event engine's element state and search (seed §2.2.2).

Each element sits on a tooth of its saw-tooth table (:mod:`lattice.softening`): tooth 0
is intact, ``teeth`` fully broken. For the current stiffness the response is affine in
the load factor λ, so each element's stress ratio ``ρ = σ_R / σ̂`` (Eqs. 3–4) reaches 1
at a root of a quadratic; :func:`next_critical` finds the smallest, and
:meth:`FractureState.advance` moves that element to its next tooth.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coupler import parallel

from . import elements as el

__all__ = ["FractureState", "stress_measure", "next_critical", "most_stressed",
           "closure_due", "next_closure"]

#: a force below this fraction of an element's strength times its area is zero (the
#: rounding of a force passing through zero), not a root of ρ = 1
_FORCE_AT_ZERO = 1e-9
#: roots of ρ = 1 within this of the smallest (in λ), or stress ratios within this of
#: the largest, tie: the element with the smallest index goes first, so that rounding
#: (which differs with the number of processes, or from one machine to the next) does
#: not choose between mirror images
TIE = 1e-10


@dataclass
class FractureState:
    """Saw-tooth state of every element (m of them).

    Attributes
    ----------
    tooth : (m,) int, the tooth each element is on (0 intact).
    teeth : (m,) int, teeth to full fracture.
    table_f, table_k : (m, teeth + 1) strength [Pa] and stiffness factor of each tooth,
        filled when an element first breaks.
    contact : (m,) int, the contact layer of each element (-1: none, a material element).
    peel : (m,) bool, contacts that fail only under tension.
    closed : (m,) bool, damaged elements whose crack is closed (``crack_closure``):
        their springs carry compression, and the shear that comes with it, at their
        intact stiffness.
    closures : closings and reopenings of cracks so far.
    """
    tooth: np.ndarray
    teeth: np.ndarray
    table_f: np.ndarray
    table_k: np.ndarray
    contact: np.ndarray
    peel: np.ndarray
    closed: np.ndarray | None = None
    closures: int = 0

    def __post_init__(self):
        if self.closed is None:
            self.closed = np.zeros(self.tooth.size, bool)

    @classmethod
    def intact(cls, m: int, teeth: int, contact: np.ndarray, contact_laws) -> FractureState:
        """Every element intact; material elements with ``teeth`` teeth, contact layer
        elements with their layer's (``contact_laws``: (SawTooth, peel) per layer)."""
        n_teeth = np.full(m, teeth)
        peel = np.zeros(m, bool)
        for k, (law, peels) in enumerate(contact_laws):
            n_teeth[contact == k] = law.teeth
            peel[contact == k] = peels
        width = int(n_teeth.max()) + 1
        return cls(np.zeros(m, dtype=np.int64), n_teeth, np.zeros((m, width)),
                   np.ones((m, width)), contact, peel)

    def open(self, elements: np.ndarray) -> None:
        """Start ``elements`` (bool mask) fully broken (open DFN fractures)."""
        self.tooth[elements] = self.teeth[elements]
        self.table_k[elements, self.teeth[elements]] = 0.0

    def factor(self) -> np.ndarray:
        """(m,) stiffness factor of the present tooth (1 intact, 0 broken)."""
        return self.table_k[np.arange(self.tooth.size), self.tooth]

    def stiffness_factor(self) -> np.ndarray:
        """(m,) factor of the springs: the tooth's, 1 where the crack is closed."""
        return np.where(self.closed, 1.0, self.factor())

    def damaged(self, springs: np.ndarray) -> np.ndarray:
        """``springs`` (m, ndof) with the damage: × the tooth's factor, intact where
        the crack is closed."""
        return springs * self.stiffness_factor()[:, None]

    def strength(self, tensile: np.ndarray) -> np.ndarray:
        """(m,) strength σ̂ [Pa] of the present tooth (``tensile`` on tooth 0; infinite
        once through the teeth)."""
        out = np.where(self.tooth == 0, tensile,
                       self.table_f[np.arange(self.tooth.size), self.tooth])
        return np.where(self.tooth >= self.teeth, np.inf, out)

    def advance(self, e: int, force, springs, tensile, energy, grid, law, cmin) -> float:
        """Move element ``e`` to its next tooth; returns its old stiffness factor.

        On its first break the element's table is built from its strength ``tensile``,
        fracture energy ``energy``, the normal spring ``springs[e, 0]`` and the force
        ``force[e]`` (its projection c = F_n / F_R ≥ ``cmin`` sets the length over which
        the crack opens), with the saw-tooth ``law``.
        """
        old = self.factor()[e]
        if self.tooth[e] == 0:
            fr = np.linalg.norm(force[e, :grid.dim])
            contact = self.contact[e] >= 0
            c = 1.0 if contact else max(abs(force[e, 0]) / fr if fr > 0 else 1.0, cmin)
            f_tab, k_tab = law.table(tensile[[e]], energy[[e]],
                                     springs[[e], 0] * grid.length[[e]] / grid.area[[e]],
                                     grid.length[[e]] * c)
            n = f_tab.shape[1]
            self.table_f[e, :n], self.table_k[e, :n] = f_tab[0], k_tab[0]
            self.table_k[e, n:] = 0.0
        self.tooth[e] += 1
        return old


def _share(elements) -> slice:
    """The slice of the elements ``elements`` (a ``range``; None: all)."""
    return slice(None) if elements is None else slice(elements.start, elements.stop)


def stress_measure(force, grid, cmin: float, state: FractureState,
                   elements=None) -> np.ndarray:
    """σ_R of Eqs. 3–4 for the material; ``|F| / A`` for the contact layers, whatever
    the sign of F_n for a cohesive contact (it slides under compression as well), only
    under tension for a peeling one (0 under compression); of ``elements`` (a
    ``range``, default all; ``force`` (m, ndof) is of every element)."""
    mine = _share(elements)
    force, area = force[mine], grid.area[mine]
    out = el.resultant_stress(force, area, grid.dim, cmin)
    c = state.contact[mine] >= 0
    if c.any():
        F = force[c, :grid.dim]
        load = np.sqrt(np.einsum("ma,ma->m", F, F)) / area[c]
        out[c] = np.where(state.peel[mine][c] & (F[:, 0] <= 0), 0.0, load)
    return out


def _quadratics(Fa, dF, A, cmin, contact):
    aa = np.einsum("ma,ma->m", dF, dF)
    ab = np.einsum("ma,ma->m", Fa, dF)
    ac = np.einsum("ma,ma->m", Fa, Fa)
    quads = [(aa, 2.0 * ab - A * dF[:, 0], ac - A * Fa[:, 0], "projected")]
    if cmin > 0:
        quads.append((aa, 2.0 * ab, ac - (A * cmin) ** 2, "capped"))
    if contact.any():
        quads.append((aa, 2.0 * ab, ac - A ** 2, "contact"))    # |F| = A τ_k, any F_n
    return quads


def next_critical(sa, sb, strength, lam0, grid, cmin: float, state: FractureState,
                  elements=None) -> tuple[float, int]:
    """Smallest λ in (λ0, 1] where some element reaches ρ = 1, and that element (-1:
    none), for forces ``sa`` at λ = 0 and ``sb`` at λ = 1 (m, ndof).

    With c = F_n / F_R ≥ c_min, ρ = 1 is ``|F|² = σ̂ A F_n`` (quadratic in λ); with
    c < c_min it is ``|F| = σ̂ A c_min`` with ``F_n > 0`` (also quadratic after
    squaring). Roots of both are candidates, kept where their own regime holds.
    ``elements`` (a ``range``, default all): the elements this process searches; the
    result is the reduction over the processes' shares (:func:`_first_of`).
    """
    dim = grid.dim
    mine = _share(elements)
    first = 0 if elements is None else elements.start
    live = np.isfinite(strength[mine])
    Fa = np.where(live[:, None], sa[mine, :dim], 0.0)
    dF = np.where(live[:, None], (sb[mine] - sa[mine])[:, :dim], 0.0)
    A = grid.area[mine] * np.where(live, strength[mine], 0.0)
    contact = state.contact[mine] >= 0
    peel = state.peel[mine]
    best = np.full(Fa.shape[0], np.inf)      # each element's smallest valid root
    for a, b, c, regime in _quadratics(Fa, dF, A, cmin, contact):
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
            # F = 0 solves the squared criterion without reaching ρ = 1 (ρ is 0/0
            # there): a facet whose force only passes through zero is not critical
            ok &= fr > _FORCE_AT_ZERO * A
            tension = el.in_tension(fn, fr)
            if regime == "contact":
                ok &= contact & (~peel | tension)
            else:
                ok &= tension & ~contact
                with np.errstate(divide="ignore", invalid="ignore"):
                    cc = np.where(fr > 0, fn / fr, 1.0)
                ok &= (cc >= cmin) if regime == "projected" else (cc < cmin)
            best = np.where(ok & (r < best), r, best)
    return _first_of(best, first)


def _first_of(best: np.ndarray, first: int = 0) -> tuple[float, int]:
    """The smallest root in ``best`` (elements ``first``, ``first + 1``, … of this
    process) over all processes, and its element: among the roots within :data:`TIE`
    of it, the smallest index (two reductions: the same on any number of processes)."""
    lam = parallel.smallest(best.min() if best.size else np.inf)
    if not np.isfinite(lam):
        return 1.0, -1
    near = np.flatnonzero(best <= lam + TIE)
    e = parallel.smallest(first + near[0] if near.size else np.inf)
    return min(lam, 1.0), int(e)


def most_stressed(rho: np.ndarray, first: int = 0) -> tuple[int, float]:
    """The element of the largest stress ratio ``rho`` (of elements ``first``,
    ``first + 1``, … of this process) over all processes, and that ratio: among those
    within :data:`TIE` of it (relative), the smallest index."""
    top = parallel.largest(rho.max() if rho.size else -np.inf)
    near = np.flatnonzero(rho >= top - TIE * abs(top))
    return int(parallel.smallest(first + near[0] if near.size else np.inf)), top


CLOSURE_RTOL = 1e-9    # a gap within this (relative) of 0 is at closure
MAX_FLIPS = 4          # an element that switched this often in one step stays open


def closable(state: FractureState) -> np.ndarray:
    """(m,) bool: material elements with damage, whose crack can close."""
    return (state.factor() < 1.0) & (state.contact < 0)


def closure_due(state: FractureState, g_now, g_rate, just,
                flips) -> tuple[np.ndarray, np.ndarray]:
    """Elements whose crack closes now and those whose closed crack opens now.

    A crack closes where its gap ``g_now`` (m,) [m] is below 0, or at 0 and falling
    (``g_rate``: its change per unit λ); a closed one opens where its gap is above 0,
    or at 0 and rising. ``just`` (m,) bool: elements switched at this λ already (they
    switch back only once past 0); ``flips`` (m,): switches of each element in this
    step. A loose piece can have a negative gap open and a positive one closed, and
    would switch without end: after ``MAX_FLIPS`` the element stays open.
    """
    tol = CLOSURE_RTOL * (np.abs(g_now) + np.abs(g_rate)) + 1e-300
    can = closable(state) & (flips < MAX_FLIPS)
    to_close = can & ~state.closed & ((g_now < -tol)
                                      | ((g_now <= tol) & (g_rate < 0) & ~just))
    to_open = state.closed & ((g_now > tol) | ((g_now >= -tol) & (g_rate > 0) & ~just))
    return np.flatnonzero(to_close), np.flatnonzero(to_open)


def next_closure(state: FractureState, g_a, g_b, lam0: float, flips) -> float:
    """Smallest λ in (λ0, 1] at which a damaged element's gap (``g_a`` [m] at λ = 0,
    ``g_b`` at λ = 1, affine between) reaches 0 falling (an open crack closes) or,
    closed, rising (it opens); inf where none does."""
    can = closable(state) & ~((flips >= MAX_FLIPS) & ~state.closed)
    dg = g_b - g_a
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(dg != 0, -g_a / dg, np.inf)
    ok = can & (r > lam0) & (r <= 1.0 + 1e-12) & np.where(state.closed, dg > 0, dg < 0)
    return float(r[ok].min()) if ok.any() else np.inf
