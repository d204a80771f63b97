"""Closed-form fracture mechanics the lattice is checked against.

A crack of half-length ``a`` in a plate of width ``W``, its faces loaded by a fluid at
pressure ``p`` (gauge): by superposition its stress intensity is that of the same
plate under a remote tension ``p``. Plane, ``E'`` the plane modulus (``E`` for the
lattice with β = 1, whose Poisson ratio is 0).
"""
from __future__ import annotations

import numpy as np

__all__ = ["sneddon_compliance", "feddersen_factor", "lefm_breakdown_pressure",
           "cohesive_breakdown_pressure"]


def sneddon_compliance(a: float, E: float) -> float:
    """Crack volume per unit pressure and thickness [m² Pa⁻¹] of a pressurised crack of
    half-length ``a`` [m] in an infinite plate (Sneddon): ``dV/dp = 2 π a² / E'``."""
    return 2.0 * np.pi * a * a / E


def feddersen_factor(a: float, W: float | None) -> float:
    """Feddersen's finite-width factor ``F = √sec(π a / W)`` of ``K = p √(π a) F`` for a
    centre crack of half-length ``a`` [m] in a strip of width ``W`` [m] (``None``: 1)."""
    return 1.0 if W is None else float(np.sqrt(1.0 / np.cos(np.pi * a / W)))


def feddersen_volume_factor(a: float, W: float) -> float:
    """Crack volume of a centre crack of half-length ``a`` under pressure in a plate of
    width ``W``, over Sneddon's infinite-plate ``2π p a² / E'``: the compliance of
    Feddersen's ``K = p √(πa) √sec(πa/W)``, ``(2/a²) ∫₀^a x sec(πx/W) dx``.

    >>> round(feddersen_volume_factor(0.03, 0.24), 4)
    1.0403
    """
    x = np.linspace(0.0, a, 4001)
    f = x / np.cos(np.pi * x / W)
    return float(2.0 / a ** 2 * np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def lefm_breakdown_pressure(a: float, E: float, G_F: float, W: float | None = None) -> float:
    """Fluid pressure [Pa] at which a pressurised crack of half-length ``a`` [m] grows
    (LEFM, Irwin): ``K_I = p √(π a) F = √(E' G_F)``, with Feddersen's finite-width
    factor ``F = √sec(π a / W)`` for a plate of width ``W`` [m] (``None``: infinite).

    >>> round(lefm_breakdown_pressure(0.0375, 1e10, 2.0, 0.3) / 1e6, 4)
    0.396
    """
    return float(np.sqrt(E * G_F) / (np.sqrt(np.pi * a) * feddersen_factor(a, W)))


# ---------------------------------------------------------------- cohesive crack
_GX, _GW = np.polynomial.legendre.leggauss(24)


def _opening_matrix(L: float, x: np.ndarray, edges: np.ndarray, E: float) -> np.ndarray:
    """Total opening at ``x`` (n,) of a crack |s| < L in an infinite plate per unit
    symmetric face pressure on each panel ``edges[j] < |s| < edges[j+1]``: (n, m) [m/Pa].

    ``w(x) = 4/(π E') ∫₀ᴸ q(s) ln|(A + B)/(A − B)| ds``, ``A = √(L² − x²)``,
    ``B = √(L² − s²)``; the kernel is ``2 ln(A + B) − ln|s − x| − ln(s + x)``, whose
    ``ln|s − x|`` part is integrated exactly and the rest by Gauss–Legendre on each panel.
    """
    s0, s1 = edges[:-1], edges[1:]
    A = np.sqrt(np.maximum(L * L - x * x, 0.0))[:, None, None]
    mid, half = 0.5 * (s0 + s1), 0.5 * (s1 - s0)
    s = mid[:, None] + half[:, None] * _GX[None, :]                    # (m, g)
    B = np.sqrt(np.maximum(L * L - s * s, 0.0))[None]
    xx = x[:, None, None]
    smooth = np.sum((2.0 * np.log(A + B) - np.log(s[None] + xx)) * _GW, axis=2) * half

    def prim(t):                      # ∫ ln|t| dt = t ln|t| − t
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(t == 0.0, 0.0, t * np.log(np.abs(t)) - t)
    xs = x[:, None]
    sing = prim(s1[None] - xs) - prim(s0[None] - xs)
    return 4.0 / (np.pi * E) * (smooth - sing)


def _cohesive_state(L, a, E, f_t, G_F, fill, remote, panels):
    """Load p [Pa] and openings of the fictitious crack of half-length L > a whose faces
    carry p on |s| < a and where wet, and the linear softening traction where the
    opening is below w_c (Hillerborg); the tip at L closes smoothly (K = 0)."""
    wc = 2.0 * G_F / f_t
    enters = wc if fill is None else fill      # the opening past which the fluid is in

    def wetted(w):
        return np.ones(panels, bool) if remote else w >= enters
    t = np.linspace(0.0, 1.0, panels + 1)
    edges = a + (L - a) * 0.5 * (1.0 - np.cos(np.pi * t))        # fine at both ends
    x = 0.5 * (edges[1:] + edges[:-1])
    pts = np.r_[x, a]
    # the slit as panels graded towards its tip (the kernel is near-singular there)
    slit = a - (L - a) * np.r_[np.geomspace(a / (L - a), 1e-3, 4 * panels), 0.0]
    I_slit = _opening_matrix(L, pts, np.unique(np.r_[0.0, slit[slit > 0], a]), E).sum(1)
    I = _opening_matrix(L, pts, edges, E)
    Kw = np.arcsin(np.minimum(edges[1:] / L, 1.0)) - np.arcsin(edges[:-1] / L)
    K_slit = np.arcsin(a / L)
    w = np.zeros(panels)
    for _ in range(100):
        coh, wet = w < wc, wetted(w)
        # w = p (I_slit + I wet) − I coh f_t (1 − w / w_c);  K(L) = 0
        M = np.zeros((panels + 1, panels + 1))
        M[:panels, :panels] = np.eye(panels) - I[:panels] * (coh * f_t / wc)[None]
        M[:panels, panels] = -(I_slit[:panels] + I[:panels] @ wet)
        M[panels, :panels] = Kw * coh * f_t / wc
        M[panels, panels] = K_slit + Kw @ wet
        r = np.r_[-I[:panels] @ (coh * f_t), Kw @ (coh * f_t)]
        sol = np.linalg.solve(M, r)
        w_new, p = sol[:panels], sol[panels]
        same = np.array_equal(w_new < wc, coh) and np.array_equal(wetted(w_new), wet)
        w = w_new
        if same:
            break
    else:                                # the active sets cycle: no state at this L
        return np.nan, np.nan
    q = p * wetted(w) - (w < wc) * f_t * (1.0 - w / wc)
    w_a = p * I_slit[-1] + I[-1] @ q
    return p, w_a


def cohesive_breakdown_pressure(a: float, E: float, f_t: float, G_F: float, *,
                                fill_opening: float | None = None, loading: str = "pressure",
                                F: float = 1.0, panels: int = 60) -> tuple[float, float]:
    """Peak load [Pa] of a crack of half-length ``a`` [m] with a cohesive process zone
    (Hillerborg's fictitious crack, linear softening ``σ = f_t (1 − w / w_c)``,
    ``w_c = 2 G_F / f_t``, the lattice's envelope) in an infinite plate, and the length
    of the process zone [m] at the peak.

    ``loading="pressure"``: a fluid at pressure p fills the crack |x| < a and the parts
    of the process zone opened wider than ``fill_opening`` [m] (``None``: only those
    opened past w_c, i.e. traction-free); the rest of the process zone carries no
    pressure. ``"remote"``: a remote tension p normal to the crack (by superposition the
    pressure on the whole fictitious crack). The process zone of length c ahead of each
    tip is solved as a linear system (panels of constant traction, openings by the
    plane crack's Green function, the tip at a + c closing smoothly, K = 0) for a set of
    c, and the largest p is kept; beyond ``w(a) = w_c`` the traction-free crack grows
    with its fluid. ``F`` divides the result: a finite-body factor of ``K = p√(πa) F``
    applied to the whole load (an approximation). For ``a ≫ l_ch = E' G_F / f_t²`` the
    peak tends to the LEFM pressure; for a crack loaded by its fluid only it stays above
    it longer than under remote tension, because the process zone carries no pressure.

    >>> p, c = cohesive_breakdown_pressure(0.0375, 1e10, 2e6, 2.0, loading="remote")
    >>> bool(0.9 < p / lefm_breakdown_pressure(0.0375, 1e10, 2.0) < 1.0)
    True
    """
    if loading not in ("pressure", "remote"):
        raise ValueError(f"loading must be 'pressure' or 'remote', got {loading!r}")
    if min(a, E, f_t, G_F) <= 0:
        raise ValueError("a, E, f_t and G_F must be positive")
    from scipy.optimize import minimize_scalar

    l_ch = E * G_F / f_t ** 2
    remote = loading == "remote"

    def neg(logc):
        p = _cohesive_state(a + np.exp(logc), a, E, f_t, G_F, fill_opening, remote,
                            panels)[0]
        return -p if np.isfinite(p) else np.inf
    grid = np.log(l_ch) + np.linspace(np.log(0.02), np.log(3.0), 25)
    vals = np.array([neg(g) for g in grid])
    k = int(np.argmin(vals))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    best = minimize_scalar(neg, bounds=(lo, hi), method="bounded",
                           options={"xatol": 1e-3})
    logc = best.x if best.fun < vals[k] else grid[k]
    return float(-min(best.fun, vals[k]) / F), float(np.exp(logc))
