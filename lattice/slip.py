"""Slip caps of sliding bases (``interface_yield``): a secant limit on the force that the
elements from a base's nodes to free ones carry for their slip.

The slip of such an element is the part in the layer's plan of the relative displacement
of its two bodies at its facet; where the force |F| that the undamaged springs carry for
that slip exceeds the cap ``τ_y a A`` (a the plan-area factor, A the facet area), the
element's translational springs are scaled by cap / |F|; the factor never rises again.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coupler.schema import CaseError

from .supports import LayerMembership, SlidingBase

__all__ = ["SlipCaps", "SLIP_RTOL", "SLIP_ITERATIONS",
           "SLIP_EVENT_ITERATIONS"]

SLIP_RTOL = 1e-2           # at a step's start: stop when no factor drops more than this
SLIP_ITERATIONS = 12       # … or after this many cap updates
SLIP_EVENT_ITERATIONS = 1  # after a fracture event: one update (the next one checks again)


@dataclass
class SlipCaps:
    """The secant factors (m,) of the slip-limited elements and how often they fell.

    Parameters
    ----------
    bases : the sliding bases of the supports.
    members : which base each element belongs to (:func:`lattice.supports.layer_membership`).
    factor : (m,) secant factor of each element's translational springs (1: no slip).
    updates : how many times caps were lowered (each one Woodbury update or, for many
        elements, a factorisation).
    """
    bases: list[SlidingBase]
    members: LayerMembership
    factor: np.ndarray
    updates: int = 0

    def __bool__(self) -> bool:
        return bool(self.bases)

    def apply(self, springs: np.ndarray, dim: int) -> np.ndarray:
        """``springs`` with the secant factors on the translational (normal and shear)
        springs; the rotational springs as they are."""
        k = springs.copy()
        k[:, :dim] *= self.factor[:, None]
        return k

    def factors_for(self, springs, saturation, u, lattice, time: float) -> np.ndarray:
        """The factors (m,) that displacements ``u`` (grid DOF order) call for, with the
        undamaged, uncapped ``springs`` and the element ``saturation``.

        The layer's own shrinkage (eigenstrain) and its settling normal to the plan are
        not slip: a layer held where it is carries no slip force however it shrinks.
        """
        g = lattice.grid
        dim = g.dim
        out = self.factor.copy()
        for n, base in enumerate(self.bases):
            sel = np.flatnonzero(self.members.layer == n)
            if sel.size == 0:
                continue
            tau = np.broadcast_to(base.yield_stress.on_points(
                g.facet_centroid[sel], time, S=saturation[sel]), (sel.size,))
            if not np.all(tau > 0):
                raise CaseError(f"{base.path}.interface_yield",
                                f"must be positive; it is {tau.min():g} Pa somewhere")
            R = lattice.R[sel]
            d = np.einsum("mab,ma->mb", R, np.einsum("mai,mi->ma", lattice.B[sel, :dim],
                                                     u[lattice.edofs[sel]]))
            nrm = self.members.normals[n]
            d -= np.outer(d @ nrm, nrm)                     # in the plan only
            force = np.linalg.norm(springs[sel, :dim] * np.einsum("mab,mb->ma", R, d),
                                   axis=1)
            cap = tau * self.members.share[sel] * g.area[sel]
            with np.errstate(divide="ignore"):
                out[sel] = np.minimum(out[sel], np.where(force > cap, cap / force, 1.0))
        return out

    def lower(self, springs, saturation, u, lattice, time, damage_factor, rtol):
        """Lower the caps that displacements ``u`` call for where they drop by more than
        ``rtol``. Returns those elements (k,) and the change of their springs (k, ndof),
        the damage factor ``damage_factor`` (m,) included (None where none drops)."""
        new = self.factors_for(springs, saturation, u, lattice, time)
        e = np.flatnonzero(new < self.factor * (1.0 - rtol))
        if e.size == 0:
            return e, None
        dim = lattice.grid.dim
        dk = np.zeros((e.size, springs.shape[1]))
        dk[:, :dim] = ((new[e] - self.factor[e]) * damage_factor[e])[:, None] \
            * springs[e, :dim]
        self.factor[e] = new[e]
        return e, dk
