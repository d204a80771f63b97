"""Where Newton fails without step cutting: ``docs/newton_map.png``.

``cases/dry_infiltration.yaml`` (Richards infiltration into a dry van Genuchten soil)
with λ (retention and relative permeability) and a fixed time step on two axes; each
point runs one hour with steps that may not change (grow 1, minimum = the step, so a
Newton failure, more than 10 iterations, ends the run) and is marked converged or
failed; the same points with the default adaptive control (cut × 0.25 after a failure)
all converge, and the second panel shows how many cuts they needed. About 1 minute.

Usage: ``.venv/bin/python scripts/newton_map.py [OUT.png]``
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

ROOT = Path(__file__).resolve().parents[1]
LAMBDAS = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
STEPS = [3.0, 10.0, 30.0, 100.0, 300.0, 900.0]


def trial(lam: float, dt: float, cutting: bool):
    """(converged, Newton iterations, cuts) of a one-hour run."""
    over = [f"flow.capillary_pressure.lambda={lam}",
            f"flow.relative_permeability.lambda={lam}",
            f"flow.time_stepping.initial={dt}", f"flow.time_stepping.maximum={dt}"]
    if not cutting:
        over += [f"flow.time_stepping.minimum={dt * 0.999}", "flow.time_stepping.grow=1.0"]
    setup = prepare(load_case(ROOT / "cases" / "dry_infiltration.yaml", over))
    try:
        rf, _, _ = coupled_step(setup, 3600.0)
    except RuntimeError:
        return False, 0, 0
    return True, rf.newton_iterations, rf.cuts


def main(out=ROOT / "docs" / "newton_map.png"):
    fixed = np.zeros((len(LAMBDAS), len(STEPS)), bool)
    cuts = np.zeros((len(LAMBDAS), len(STEPS)))
    ok_adaptive = np.zeros_like(fixed)
    for a, lam in enumerate(LAMBDAS):
        for b, dt in enumerate(STEPS):
            fixed[a, b] = trial(lam, dt, False)[0]
            ok, _, c = trial(lam, dt, True)
            ok_adaptive[a, b], cuts[a, b] = ok, c
            print(f"λ = {lam}, Δt = {dt:g} s: fixed steps "
                  f"{'converge' if fixed[a, b] else 'fail'}; adaptive "
                  f"{'converges' if ok else 'fails'} with {c:g} cuts", flush=True)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    X, Y = np.meshgrid(STEPS, LAMBDAS)
    ax = axes[0]
    ax.scatter(X[fixed], Y[fixed], marker="o", color="C2", label="converges")
    ax.scatter(X[~fixed], Y[~fixed], marker="x", color="C3", s=60, label="Newton fails")
    ax.set_title("fixed steps, no cutting", fontsize=10)
    ax = axes[1]
    sc = ax.scatter(X.ravel(), Y.ravel(), c=cuts.ravel(), cmap="viridis", s=80,
                    marker="o")
    ax.scatter(X[~ok_adaptive], Y[~ok_adaptive], marker="x", color="C3", s=60)
    fig.colorbar(sc, ax=ax, label="step cuts in one hour")
    ax.set_title("adaptive steps (cut × 0.25 after a failure)", fontsize=10)
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("time step Δt [s]")
        ax.set_ylabel("van Genuchten λ")
        ax.set_ylim(0.02, 0.75)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower left", ncol=2)
    fig.text(0.01, 0.01, "cases/dry_infiltration.yaml, one hour; Newton: ≤ 10 iterations; "
                         f"{platform.machine()}, the project's Richards component",
             fontsize=6, color="0.4")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*(Path(a) for a in sys.argv[1:]))
