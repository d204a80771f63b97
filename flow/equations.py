"""Pieces every set of flow equations uses: permeability per cell and per connection,
transmissibilities, and the upstream-weighted phase flux (docs/theory.md §2).

``F_β = T k_rβ ρ_β / μ_β |_upstream × (P_β,a − P_β,b − ρ̄_β g·(x_a − x_b))``, from a to b,
``T = A k_ab / (d_a + d_b)`` with ``k_ab`` the distance-weighted harmonic mean of the
two cells' permeabilities (TOUGH's default) unless a connection's value is set directly.
"""
from __future__ import annotations

import numpy as np

__all__ = ["MassBalance", "phase_flux", "series_conductance"]


def phase_flux(T, grav, P_a, P_b, rho_a, rho_b, mob_a, mob_b):
    """Mass flux [kg s⁻¹] of one phase from a to b and the upstream mask (True: a)."""
    rho = 0.5 * (rho_a + rho_b)
    dphi = P_a - P_b - rho * grav
    up_a = dphi >= 0.0
    return T * np.where(up_a, mob_a, mob_b) * dphi, up_a


def series_conductance(area, d_a, G_a, d_b, G_b):
    """``A / (d_a/G_a + d_b/G_b)``: two half-cell conductances in series, 0 if either is 0."""
    den = d_a * G_b + d_b * G_a
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, area * G_a * G_b / np.where(den > 0, den, 1.0), 0.0)


class MassBalance:
    """The porous medium that every model's mass balance is written on: per-cell
    porosity, cell and connection permeabilities, and the transmissibilities; a model
    (:class:`flow.richards.RichardsEquations`, :class:`flow.twophase.TwoPhaseEquations`)
    adds its accumulation and fluxes.

    ``compliance`` (n,) [Pa⁻¹] and ``reference_pressure`` (n,) [Pa], when set, make the
    pore volume of each cell follow its liquid pressure,
    ``φ (1 + c (P_l − P_ref))``: the storage of a fracture cell whose aperture mechanics
    widens with the pressure (a fixed-stress split). ``None``: rigid pores.
    """

    compliance: np.ndarray | None = None
    reference_pressure: np.ndarray | None = None
    pc_scale: np.ndarray | None = None     # (n,) Leverett factor of P_c (Eq. 14); None: 1

    def retention_of(self, rows=None):
        """The retention law of all cells (``rows`` None) or of the cells ``rows``,
        with their Leverett factors."""
        if self.pc_scale is None:
            return self.ret
        from .constitutive import Scaled

        return Scaled(self.ret, self.pc_scale if rows is None else self.pc_scale[rows])

    def set_capillary_scale(self, scale: np.ndarray) -> None:
        """New Leverett factors (n,) of the cells; the boundary states follow."""
        self.pc_scale = np.asarray(scale, dtype=float).copy()
        self._exterior()

    def __init__(self, owner, porosity: np.ndarray, k_cell: np.ndarray):
        self.owner = owner
        self.conn = owner.conn
        self.T = owner.T
        self.water = owner.water
        self.bset = owner.boundaries
        self.porosity = np.asarray(porosity, dtype=float).copy()
        self.k_cell = np.asarray(k_cell, dtype=float).copy()
        self.k_conn = self._harmonic(self.k_cell)
        self._transmissibilities()

    def _harmonic(self, k_cell: np.ndarray) -> np.ndarray:
        c = self.conn
        return (c.d_a + c.d_b) / (c.d_a / k_cell[c.a] + c.d_b / k_cell[c.b])

    def _transmissibilities(self) -> None:
        c = self.conn
        self.trans = c.area * self.k_conn / (c.d_a + c.d_b)
        self.b_trans = c.b_area * self.k_cell[c.b_cell] / c.b_d

    def set_permeability(self, k_conn=None, k_cell=None) -> None:
        """New cell permeabilities (connections follow) and/or connection values."""
        if k_cell is not None:
            self.k_cell = np.asarray(k_cell, dtype=float).copy()
            self.k_conn = self._harmonic(self.k_cell)
        if k_conn is not None:
            self.k_conn = np.asarray(k_conn, dtype=float).copy()
        self._transmissibilities()

    def pore_volume_factor(self, P_l: np.ndarray):
        """``1 + c (P_l − P_ref)`` per cell (at least 10⁻³), or 1 with rigid pores."""
        if self.compliance is None:
            return 1.0
        return np.maximum(1.0 + self.compliance * (P_l - self.reference_pressure), 1e-3)

    def sources(self, t: float) -> np.ndarray:
        return self.owner.sources(t)
