"""How the flow fields load the lattice (seed §2.3): prestress of the normal springs.

The element force is ``s = k B u + q``; the prestress ``q`` carries the
swelling/shrinkage eigenstrain (Eqs. 10–11), Biot's pore-pressure term (Eq. 9 with the
pore pressure of Eq. 6, 7 or 8), the initial stress, and the push of the fluid in a
fracture cell on the two faces of its facet.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coupler.expressions import Expression

__all__ = ["pore_pressure", "FluidLoading", "element_mean"]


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


def element_mean(grid, nodal: np.ndarray) -> np.ndarray:
    """(m,) mean of a nodal field over each element's two nodes."""
    i, j = grid.element_nodes.T
    return 0.5 * (nodal[i] + nodal[j])


@dataclass(frozen=True)
class FluidLoading:
    """The ``mechanics.coupling`` settings and the initial stress, applied to a grid.

    Attributes
    ----------
    swelling : α_s of Eq. 10, eigenstrain per unit saturation change.
    biot : α_p of Eqs. 5 and 9.
    choice : pore pressure rule, ``max`` (Eq. 6), ``average`` (Eq. 7), ``bishop`` (Eq. 8).
    chi : Bishop's χ(S).
    initial_stress : isotropic initial stress [Pa], tension positive.
    incremental : Eq. 11 step by step (else secant).
    """
    grid: object
    swelling: float
    biot: float
    choice: str
    chi: Expression
    initial_stress: float
    incremental: bool

    @classmethod
    def read(cls, grid, config) -> FluidLoading:
        cp = config["coupling"]
        return cls(grid, cp["swelling_coefficient"], cp["biot_coefficient"],
                   cp["pore_pressure"], Expression(cp["bishop_chi"], names=("S",)),
                   config["initial_stress"], cp["eigenstrain"] == "incremental")

    def element_pore_pressure(self, inp, t: float) -> np.ndarray:
        """(m,) pore pressure [Pa] of the elements (the mean of their nodes')."""
        return element_mean(self.grid, pore_pressure(self.choice, inp, self.chi,
                                                     self.grid.x, t))

    def eigenstrain(self, inp, reference) -> np.ndarray:
        """Swelling/shrinkage strain per element since t = 0 (Eq. 10, summed over steps)."""
        return self.swelling * (element_mean(self.grid, inp["saturation"])
                                - element_mean(self.grid, reference["saturation"]))

    def eigenstrain_change(self, inp_a, inp_b) -> np.ndarray:
        """``α_s ΔS`` of the elements over a step."""
        return self.swelling * (element_mean(self.grid, inp_b["saturation"])
                                - element_mean(self.grid, inp_a["saturation"]))

    def fracture_pressure(self, inp, t: float) -> np.ndarray:
        """(m,) pressure [Pa] of the fluid in each facet's fracture cell (NaN where none):
        its phases combined by the rule of the pore pressure (Eqs. 6–8), so that a cell
        that an opening crack has not yet filled pushes with its gas, not with the
        suction of its liquid; with no gas pressure given the cell is saturated and its
        liquid pushes."""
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
        out[have] = pore_pressure(self.choice, phases, self.chi,
                                  self.grid.facet_centroid[have], t)
        return out

    def fluid_push(self, inp, p_ref: np.ndarray, t: float) -> np.ndarray:
        """(m,) force [N] with which the fluid of the fracture cells pushes the two faces
        of each facet apart, ``A (p_f − p_ref)`` (0 where no fracture cell), ``p_ref``
        the elements' reference pore pressure."""
        pf = self.fracture_pressure(inp, t)
        if not np.isfinite(pf).any():
            return np.zeros(self.grid.n_elements)
        return self.grid.area * np.where(np.isfinite(pf), pf - p_ref, 0.0)

    def prestress(self, inp, springs, eigenstrain, damage_factor, p_ref, t: float,
                  ndof: int) -> np.ndarray:
        """Local prestress forces q (m, ndof) of ``springs`` (undamaged) with the
        eigenstrain ``eigenstrain`` (m,), the stiffness factor ``damage_factor`` (m,)
        and the reference pore pressure ``p_ref`` (m,)."""
        g = self.grid
        q = np.zeros((g.n_elements, ndof))
        dp = self.element_pore_pressure(inp, t) - p_ref
        q[:, 0] = damage_factor * (-springs[:, 0] * eigenstrain * g.length   # Eq. 11
                                   + g.area * (self.initial_stress - self.biot * dp))  # 5, 9
        # fluid in a fracture cell pushes the faces apart over the facet,
        # gauged against the reference pore pressure, whatever the element's damage
        q[:, 0] -= self.fluid_push(inp, p_ref, t)
        return q
