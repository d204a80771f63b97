"""Tensile softening as saw-tooth laws written in crack opening (seed §2.2, Fig. 2).

An element that reaches its strength does not soften continuously: it jumps to the next
tooth, a reduced stiffness factor ``1 − ω_k`` and a reduced strength ``f_k``, and the
structure is solved again (sequentially linear analysis). The teeth follow a softening
envelope ``σ(w)`` in crack opening w:

- ``linear``: ``σ = f_t (1 − w / w_c)``, ``w_c = 2 G_F / f_t``;
- ``bilinear`` (Petersson 1981): kink at ``(0.8 G_F / f_t, f_t / 3)``, ``w_c = 3.6 G_F / f_t``.

In the direction of the resultant force an element behaves as a bar of length
``L = h |n · e_F|`` and section ``A_P = A |n · e_F|`` (both equal springs, β1 = β2 = 1),
so tooth k has compliance ``C_k = L / E + w_k / f_k`` per unit of ``A_P``. A jump at
fixed elongation from tooth k to k + 1 dissipates ``½ δ_k (f_k − δ_k / C_{k+1})`` with
``δ_k = f_k C_k``. The teeth are placed at openings ``w_k = γ w_c k / N`` and the factor
γ is solved per element so that the teeth dissipate exactly ``G_F A_P``: the energy
consumed is then the fracture energy times the projected crack area, on any mesh.

>>> law = SawTooth("linear", teeth=10)
>>> f, factor = law.table(np.array([3e6]), np.array([100.0]), np.array([30e9]),
...                       np.array([0.01]))
>>> bool(abs(law.dissipation(f, factor, np.array([30e9]), np.array([0.01]))[0] - 100) < 1e-8)
True
"""
from __future__ import annotations

import numpy as np

__all__ = ["SawTooth"]

_WC = {"linear": 2.0, "bilinear": 3.6}


class SawTooth:
    """Saw-tooth tables for a softening envelope.

    Parameters
    ----------
    law : {"linear", "bilinear"}
    teeth : int
        Number of teeth N; after tooth N − 1 the element is fully broken (ω = 1).
    """

    def __init__(self, law: str = "linear", teeth: int = 10):
        if law not in _WC:
            raise ValueError(f"unknown softening law {law!r}; use linear or bilinear")
        if teeth < 1:
            raise ValueError(f"teeth must be ≥ 1, got {teeth}")
        self.law = law
        self.teeth = int(teeth)

    def envelope(self, x: np.ndarray) -> np.ndarray:
        """Normalised envelope ``σ / f_t`` at normalised opening ``x = w / w_c``."""
        x = np.asarray(x, dtype=float)
        if self.law == "linear":
            return np.clip(1.0 - x, 0.0, 1.0)
        xk = 0.8 / 3.6
        return np.where(x < xk, 1.0 - (2.0 / 3.0) * x / xk,
                        np.clip((1.0 - x) / (1.0 - xk) / 3.0, 0.0, None))

    def _compliance(self, ft, gf, E, L, gamma):
        N = self.teeth
        k = np.arange(N)
        rel = self.envelope(k / N)                              # f_k / f_t, k = 0..N-1
        wc = _WC[self.law] * gf / ft
        w = gamma[:, None] * wc[:, None] * (k / N)[None]        # opening at each tooth
        f = ft[:, None] * rel[None]
        C = (L / E)[:, None] + w / f
        return f, C

    def _dissipation(self, f, C):
        delta = f * C
        nxt = np.concatenate([delta[:, :-1] / C[:, 1:], np.zeros((f.shape[0], 1))], axis=1)
        return 0.5 * (delta * (f - nxt)).sum(axis=1)

    def table(self, ft, gf, E, L):
        """Strengths ``(m, N + 1)`` [Pa] and stiffness factors ``(m, N + 1)`` of the teeth.

        Parameters
        ----------
        ft : (m,) tensile strength [Pa]
        gf : (m,) fracture energy [J/m²]
        E : (m,) Young's modulus [Pa]
        L : (m,) effective length ``h |n · e_F|`` [m]
        """
        ft, gf, E, L = (np.asarray(a, dtype=float) for a in (ft, gf, E, L))
        lo = np.zeros_like(ft)
        hi = np.ones_like(ft)
        for _ in range(200):  # bracket, then bisect γ so that dissipation = G_F
            f, C = self._compliance(ft, gf, E, L, hi)
            short = self._dissipation(f, C) < gf
            if not short.any():
                break
            hi = np.where(short, 2.0 * hi, hi)
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            f, C = self._compliance(ft, gf, E, L, mid)
            low = self._dissipation(f, C) < gf
            lo = np.where(low, mid, lo)
            hi = np.where(low, hi, mid)
        f, C = self._compliance(ft, gf, E, L, 0.5 * (lo + hi))
        factor = (L / E)[:, None] / C
        strength = np.concatenate([f, np.zeros((f.shape[0], 1))], axis=1)
        factor = np.concatenate([factor, np.zeros((f.shape[0], 1))], axis=1)
        return strength, factor

    def dissipation(self, strength, factor, E, L):
        """Energy per unit projected area [J/m²] dissipated by the teeth of a table."""
        f = strength[:, :-1]
        C = (np.asarray(L) / np.asarray(E))[:, None] / factor[:, :-1]
        return self._dissipation(f, C)
