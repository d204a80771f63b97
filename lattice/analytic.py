"""Closed-form fracture mechanics the lattice is checked against (issue 9).

A crack of half-length ``a`` in a plate of width ``W``, its faces loaded by a fluid at
pressure ``p`` (gauge): by superposition its stress intensity is that of the same
plate under a remote tension ``p``. Plane, ``E'`` the plane modulus (``E`` for the
lattice with β = 1, whose Poisson ratio is 0).
"""
from __future__ import annotations

import numpy as np

__all__ = ["sneddon_compliance", "lefm_breakdown_pressure"]


def sneddon_compliance(a: float, E: float) -> float:
    """Crack volume per unit pressure and thickness [m² Pa⁻¹] of a pressurised crack of
    half-length ``a`` [m] in an infinite plate (Sneddon): ``dV/dp = 2 π a² / E'``."""
    return 2.0 * np.pi * a * a / E


def lefm_breakdown_pressure(a: float, E: float, G_F: float, W: float | None = None) -> float:
    """Fluid pressure [Pa] at which a pressurised crack of half-length ``a`` [m] grows
    (LEFM, Irwin): ``K_I = p √(π a) F = √(E' G_F)``, with Feddersen's finite-width
    factor ``F = √sec(π a / W)`` for a plate of width ``W`` [m] (``None``: infinite).

    >>> round(lefm_breakdown_pressure(0.0375, 1e10, 2.0, 0.3) / 1e6, 4)
    0.396
    """
    F = 1.0 if W is None else np.sqrt(1.0 / np.cos(np.pi * a / W))
    return float(np.sqrt(E * G_F) / (np.sqrt(np.pi * a) * F))
