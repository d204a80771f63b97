"""Where explicit staggered coupling fails: ``docs/stability_map.png``.

Terzaghi consolidation (``cases/consolidation.yaml``) with the coupling strength
τ = α²M/E (set through E) and the coupling step on two axes; each point runs the
explicit scheme to t = 2 s and is coloured by its error against Terzaghi's series
(maximum over the column, relative to p0), a cross where the run diverged. The iterated
scheme is run on the same points; the second panel shows its error. Reference:
Terzaghi's series with Biot's p0 and c_v (``flow.analytic.terzaghi``). About 2 min.

Usage: ``.venv/bin/python scripts/stability_map.py [OUT.png]``
"""
from __future__ import annotations

import platform
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from coupler import load_case, prepare  # noqa: E402
from coupler.runner import coupled_step  # noqa: E402
from flow import properties as pr  # noqa: E402
from flow.analytic import terzaghi  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PHI, CW, K, H, SIGMA, T_END = 0.3, 4.5e-10, 1e-14, 1.0, 1e5, 2.0


def error(scheme: str, tau: float, dt: float) -> float:
    E = 1 / (PHI * CW * tau)
    setup = prepare(load_case(ROOT / "cases" / "consolidation.yaml",
                              [f"coupling.scheme={scheme}",
                               f"mechanics.material.youngs_modulus={E}"]))
    for _ in range(int(round(T_END / dt))):
        try:
            coupled_step(setup, dt)
        except RuntimeError:
            return np.inf
    z = setup.grid.x[:, 2]
    p = setup.flow.get_value("liquid_pressure") - 101325.0
    exact, p0 = terzaghi(H - z, T_END, SIGMA, E, 1 / (PHI * CW), K,
                         float(pr.liquid_viscosity(298.15)), H)
    err = float(np.max(np.abs(p - exact)) / p0)
    return err if np.isfinite(err) else np.inf


def main(out: str = str(ROOT / "docs" / "stability_map.png")) -> None:
    taus = np.array([0.25, 0.5, 0.82, 0.95, 1.05, 1.23, 2.0, 4.9])
    steps = np.array([0.05, 0.1, 0.25, 0.5, 1.0])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, scheme in zip(axes, ("explicit", "iterated")):
        errs = np.array([[error(scheme, t, d) for t in taus] for d in steps])
        fin = np.isfinite(errs)
        tt, dd = np.meshgrid(taus, steps)
        sc = ax.scatter(tt[fin], dd[fin], c=np.log10(np.maximum(errs[fin], 1e-4)), s=120,
                        cmap="viridis", vmin=-3, vmax=0, marker="s")
        ax.scatter(tt[~fin], dd[~fin], marker="x", s=80, c="r", label="diverged")
        ax.axvline(1.0, color="k", lw=0.8, ls="--")
        ax.set(xscale="log", yscale="log", xlabel="coupling strength τ = α²M/E",
               title=f"{scheme}: error at t = {T_END:g} s vs Terzaghi")
        if (~fin).any():
            ax.legend(fontsize=8, loc="lower left")
        print(scheme, "\n", np.array2string(errs, precision=3))
    axes[0].set_ylabel("coupling step [s]")
    fig.subplots_adjust(bottom=0.2, right=0.86, wspace=0.08)
    fig.colorbar(sc, cax=fig.add_axes([0.89, 0.2, 0.02, 0.68]),
                 label="log10(max |p − p_Terzaghi| / p0)")
    fig.text(0.01, 0.01, f"machine: {platform.machine()}, {platform.system()}; "
                         f"20-cell column, cases/consolidation.yaml", fontsize=7)
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:])
