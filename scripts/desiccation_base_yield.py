"""The desiccation disks' crack spacing against the base's yield stress τ_y, with the
seed's spacings widened by the ±15 % the calibration asks (``docs/desiccation_base_yield.png``),
from the benchmark record ``benchmarks/results/desiccation_base_yield.json``
(``benchmarks/bench_desiccation.py --results … --name desiccation_base_yield``).

Each thickness gets its own panel: the spacing of the cracks on the top face at each
τ_y, and the band from 0.85 × the seed's lower value to 1.15 × its upper one. A τ_y that
fits both thicknesses would put both points in their bands.

Usage: ``.venv/bin/python scripts/desiccation_base_yield.py [--out docs]``.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from desiccation_figures import SEED_SPACING  # noqa: E402  (the seed's spacings [m], §4.3)

ROOT = Path(__file__).resolve().parents[1]
RECORD = ROOT / "benchmarks" / "results" / "desiccation_base_yield.json"
TOLERANCE = 0.15


def spacing_against_yield(rows: list[dict], out: Path) -> None:
    """One panel per thickness: spacing [mm] against τ_y [kPa], the seed's band shaded."""
    thicknesses = sorted({r["thickness"] for r in rows})
    fig, axes = plt.subplots(1, len(thicknesses), figsize=(4.2 * len(thicknesses), 3.6),
                             squeeze=False)
    for ax, h in zip(axes[0], thicknesses):
        pts = sorted((r["base_yield"] / 1e3, 1e3 * r["mean_crack_spacing"])
                     for r in rows if r["thickness"] == h)
        ax.plot(*zip(*pts), "o-", color="C0", label="this project (grid seed 1)")
        lo, hi = SEED_SPACING[round(h, 3)]
        ax.axhspan(1e3 * lo * (1 - TOLERANCE), 1e3 * hi * (1 + TOLERANCE), color="C3",
                   alpha=0.15, label=f"seed's spacings ± {100 * TOLERANCE:.0f} %")
        for v in (lo, hi):
            ax.axhline(1e3 * v, color="C3", lw=0.8)
        ax.set_title(f"{1e3 * h:g} mm disk, 225 mm across", fontsize=10)
        ax.set_xlabel("base yield stress τ_y [kPa]")
        ax.set_ylabel("mean crack spacing, top face [mm]")
        ax.set_ylim(0, None)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle("No one τ_y puts both thicknesses in the seed's band", fontsize=10)
    fig.text(0.01, 0.01, f"record: {RECORD.relative_to(ROOT)}; reference: the seed's "
                         "simulated spacings (its §4.3)", fontsize=6, color="0.4")
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    fig.savefig(out, dpi=130)
    print(f"wrote {out}")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=ROOT / "docs")
    args = p.parse_args(argv)
    rows = json.loads(RECORD.read_text())["rows"]
    args.out.mkdir(parents=True, exist_ok=True)
    spacing_against_yield(rows, args.out / "desiccation_base_yield.png")


if __name__ == "__main__":
    main()
