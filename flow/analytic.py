"""Analytical and semi-analytical solutions that the flow models are checked against.

Used by the tests, the figures and the accuracy studies; independent of the finite-
volume code (they share only the constitutive laws of :mod:`flow.constitutive`).

- :func:`gardner_infiltration`: Richards' equation for Gardner's exponential soil is
  linear in ``S* = exp(α P_c)`` (k_r = S*): advection–diffusion with
  ``D = k / (μ Δθ α)``, ``v = k ρ g / (μ Δθ)``; for a surface held at ``S*_0`` over a
  uniform ``S*_i`` its solution is Ogata and Banks' (1961).
- :func:`mcwhorter_sunada`: counter-current imbibition with zero total flux
  (McWhorter and Sunada 1990), by the fixed-point iteration of Fučík et al. (2007).
- :func:`terzaghi`: one-dimensional consolidation under a sudden load, with Biot's
  undrained pressure ``p₀ = α M σ/(E + α² M)`` and ``c_v = (k/μ) E M/(E + α² M)``
  (E the constrained modulus, M the Biot modulus).

>>> round(float(gardner_infiltration(0.0, 60.0)), 12)      # the surface value
0.91
"""
from __future__ import annotations

import numpy as np
from scipy.special import erfc, erfcx

from . import properties as pr

__all__ = ["gardner_infiltration", "gardner_rms", "mcwhorter_sunada", "terzaghi"]


def gardner_infiltration(depth, t, k=1e-12, porosity=0.4, S_lr=0.1, alpha=2.0447785e-4,
                         se_initial=0.05, se_surface=0.9, T=298.15, g=9.81):
    """Saturation at ``depth`` [m] below a surface held at ``se_surface`` (effective
    saturation), time ``t`` [s]; ``alpha`` [Pa⁻¹], ``k`` [m²]."""
    rho = float(pr.liquid_density(101325.0, T))
    mu = float(pr.liquid_viscosity(T))
    dth = porosity * (1 - S_lr)
    D, v = k / (mu * dth * alpha), k * rho * g / (mu * dth)
    depth = np.asarray(depth, dtype=float)
    s = 2 * np.sqrt(D * t)
    a, b = (depth - v * t) / s, (depth + v * t) / s
    u = se_initial + (se_surface - se_initial) / 2 * (
        erfc(a) + np.exp(v * depth / D - b * b) * erfcx(b))
    return S_lr + (1 - S_lr) * u


def mcwhorter_sunada(t, retention, relperm, S_initial, S_inlet, porosity, k,
                     mu_l, mu_g, n=20000, tol=1e-13):
    """Saturations ``S`` (n + 1,) and their positions ``x`` [m] at time ``t`` [s].

    ``x(S, t) = (2A/φ) F'(S) √t`` with ``F(S) = 1 − (φ/2A²) ∫_S^{S0} (β − S) D/F dβ``,
    ``A² = (φ/2) ∫_{Si}^{S0} (β − Si) D/F dβ`` and the capillary diffusivity
    ``D = k λ_l λ_g/(λ_l + λ_g) dP_c/dS``.
    """
    si, s0 = S_initial, S_inlet
    s = np.linspace(si, s0, n + 1)
    m, ds = 0.5 * (s[1:] + s[:-1]), s[1] - s[0]
    h = 1e-7
    dpc = (retention.capillary_pressure(m + h) - retention.capillary_pressure(m - h)) / (2 * h)
    lw, lg = relperm.liquid(m) / mu_l, relperm.gas(m) / mu_g
    D = k * lw * lg / (lw + lg) * dpc
    F = (m - si) / (s0 - si)
    for _ in range(1000):
        w = D / F * ds
        cw = np.cumsum(w[::-1])[::-1]
        I = np.append(np.cumsum((m * w)[::-1])[::-1] - s[:-1] * cw, 0.0)
        nodes = 1 - I / I[0]
        F_new = 0.5 * (nodes[1:] + nodes[:-1])
        if np.max(np.abs(F_new - F)) < tol:
            break
        F = F_new
    A = np.sqrt(porosity / 2 * I[0])
    return s, 2 * A / porosity * np.append(cw, 0.0) / I[0] * np.sqrt(t)


def terzaghi(depth, t, load, E, M, k, mu, height, alpha=1.0, terms=400):
    """Pore-pressure rise [Pa] at ``depth`` [m] below the drained top of a layer of
    ``height`` [m] sealed at its base, ``t`` [s] after a load ``load`` [Pa]; returns
    the rise and ``p₀``. ``E`` constrained modulus, ``M`` Biot modulus [Pa]; ``k`` [m²],
    ``mu`` [Pa s]."""
    p0 = alpha * M * load / (E + alpha ** 2 * M)
    cv = k / mu * E * M / (E + alpha ** 2 * M)
    m = np.arange(terms)[:, None]
    a = (2 * m + 1) * np.pi / 2
    depth = np.atleast_1d(np.asarray(depth, dtype=float))
    return (4 * p0 / ((2 * m + 1) * np.pi) * np.sin(a * depth / height)
            * np.exp(-a * a * cv * t / height ** 2)).sum(0), p0


def gardner_rms(ds, cfg: dict, metric: dict) -> float:
    """RMS difference of the final saturation to Ogata–Banks' series for Gardner's soil
    (:func:`gardner_infiltration`), parameters read from the run's case: the study
    metric ``gardner_rms`` (:data:`coupler.study.METRICS`)."""
    from coupler.schema import CaseError

    fl = cfg["flow"]
    cap, kr = fl["capillary_pressure"], fl["relative_permeability"]
    if cap["model"] != "exponential" or kr["model"] != "power_law" or kr["n_l"] != 1:
        raise CaseError("metric.kind", "gardner_rms needs an exponential retention and "
                                       "k_r = S* (power_law, n_l = 1)")
    S_lr = cap["S_lr"]
    bcs = fl["boundaries"]
    top = next(b for b in bcs.values() if b["surface"] == "top")
    z = ds["x"].values[:, 2]
    length = float(cfg["grid"]["length"])
    t = float(ds["time"].values[-1])
    se = lambda s: (s - S_lr) / (1 - S_lr)  # noqa: E731
    exact = gardner_infiltration(length - z, t, k=fl["material"]["permeability"],
                                 porosity=fl["material"]["porosity"], S_lr=S_lr,
                                 alpha=cap["alpha"], se_initial=se(fl["initial"]["saturation"]),
                                 se_surface=se(top["saturation"]))
    S = ds["saturation"].isel(time=-1).values
    return float(np.sqrt(np.mean((S - exact) ** 2)))
