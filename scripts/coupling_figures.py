"""The coupling figure of the README: ``docs/consolidation.png``.

Terzaghi consolidation (``cases/consolidation.yaml``, coupling strength τ = 4.9) with
the explicit and the iterated staggered schemes, against Terzaghi's series: pressure at
the sealed base over time, and the profile at t = 10 s. About 10 s.

Usage: ``.venv/bin/python scripts/coupling_figures.py [OUT.png]``
"""
from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from coupler import load_case, prepare  # noqa: E402
from coupler.runner import coupled_step  # noqa: E402
from flow import properties as pr  # noqa: E402
from flow.analytic import terzaghi as analytic_terzaghi  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PHI, CW, E, K, H, SIGMA = 0.3, 4.5e-10, 1.5e9, 1e-14, 1.0, 1e5


def terzaghi(depth, t):
    """Pore-pressure rise [Pa] below the drained top (flow.analytic.terzaghi)."""
    out = analytic_terzaghi(depth, t, SIGMA, E, 1 / (PHI * CW), K,
                            float(pr.liquid_viscosity(298.15)), H)
    return out[0]


def series(scheme, steps=40, dt=0.5):
    setup = prepare(load_case(ROOT / "cases" / "consolidation.yaml",
                              [f"coupling.scheme={scheme}"]))
    t, base, profile, passes = [0.0], [0.0], None, []
    for n in range(1, steps + 1):
        try:
            _, _, it = coupled_step(setup, dt)
        except RuntimeError:
            break
        p = setup.flow.get_value("liquid_pressure") - 101325.0
        t.append(n * dt)
        base.append(p[0])
        passes.append(it)
        if abs(n * dt - 10.0) < 1e-9:
            profile = p
    return np.array(t), np.array(base), profile, setup.grid.x[:, 2], passes


def main(out: str = str(ROOT / "docs" / "consolidation.png")) -> None:
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    tt = np.linspace(0.01, 20, 400)
    ax[0].plot(tt, [terzaghi(np.array([H - 0.025]), t)[0] / 1e3 for t in tt], "k-", lw=1,
               label="Terzaghi (exact)")
    for scheme, style in (("iterated", "o"), ("explicit", "s--")):
        t, base, prof, z, passes = series(scheme)
        label = (f"{scheme}: diverges, stops after {len(t) - 1} steps" if scheme == "explicit" else
                 f"{scheme}: {min(passes)}–{max(passes)} passes per step")
        ax[0].plot(t, base / 1e3, style, ms=3, label=label)
        if prof is not None:
            ax[1].plot(H - z, prof / 1e3, style, ms=3, label=scheme)
    zz = np.linspace(0, H, 200)
    ax[1].plot(zz, terzaghi(zz, 10.0) / 1e3, "k-", lw=1, label="Terzaghi")
    ax[0].set(ylim=(-50, 250), xlabel="time [s]", ylabel="pore-pressure rise, base node [kPa]",
              title="consolidation, τ = α²M/E = 4.9, coupling step 0.5 s")
    ax[1].set(xlabel="depth below the drained top [m]", ylabel="pore-pressure rise [kPa]",
              title="profile at t = 10 s")
    for a in ax:
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:])
