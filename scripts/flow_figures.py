"""The flow verification figure of the README: ``docs/flow_verification.png``.

Runs three case files through the coupler (``coupler.run``, as the CLI does) and plots
them against their references: Gardner infiltration against Ogata–Banks, imbibition
against McWhorter–Sunada, evaporation against seed Eq. 15. About 10 s.

Usage: ``.venv/bin/python scripts/flow_figures.py [OUT.png]``
"""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from coupler import load_case, run  # noqa: E402
from coupler.results import open_results  # noqa: E402
from flow import properties as pr  # noqa: E402
from flow.analytic import gardner_infiltration, mcwhorter_sunada  # noqa: E402
from flow.constitutive import VanGenuchten, VanGenuchtenMualem  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def main(out: str = str(ROOT / "docs" / "flow_verification.png")) -> None:
    tmp = Path(tempfile.mkdtemp())
    ds = {}
    for name in ("infiltration_column", "imbibition_column", "evaporation_column"):
        case = load_case(ROOT / "cases" / f"{name}.yaml")
        assert run(case, tmp / f"{name}.nc").status == "completed"
        ds[name] = open_results(tmp / f"{name}.nc")
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))

    d = ds["infiltration_column"]
    z = d["x"].values[:, 2]
    depth = np.linspace(0, 2, 400)
    for k, t in enumerate(d["time"].values[1:], 1):
        line, = ax[0].plot(2 - z, d["saturation"].values[k], "o", ms=2.5)
        ax[0].plot(depth, gardner_infiltration(depth, t), "-", color=line.get_color(),
                   lw=1, label=f"t = {t / 3600:g} h")
    ax[0].set(xlabel="depth [m]", ylabel="liquid saturation",
              title="Richards, Gardner soil: dots 100 cells,\nlines Ogata–Banks (exact)")
    ax[0].legend(fontsize=8)

    d = ds["imbibition_column"]
    z = d["x"].values[:, 2]
    mu_l, mu_g = float(pr.liquid_viscosity(298.15)), float(pr.gas_viscosity(0.0, 298.15))
    for k, t in enumerate(d["time"].values[1:], 1):
        S, x = mcwhorter_sunada(t, VanGenuchten(5e3, 0.5, S_lin=1.0),
                                VanGenuchtenMualem(0.5), 0.2, 0.9, 0.3, 1e-12, mu_l, mu_g)
        line, = ax[1].plot(z, d["saturation"].values[k], "o", ms=2, markevery=3)
        ax[1].plot(x, S, "-", color=line.get_color(), lw=1, label=f"t = {t / 60:g} min")
    ax[1].set(xlim=(0, 0.25), xlabel="distance from the inlet [m]",
              title="two-phase imbibition: dots 300 cells,\nlines McWhorter–Sunada")
    ax[1].legend(fontsize=8)

    d = ds["evaporation_column"]
    t = d["time"].values
    T = 295.15
    c0 = pr.saturated_vapour_pressure(T) * pr.M_WATER / (pr.R * T)
    rate = 2.83e-5 * c0 * (1 - 0.757) / 0.37
    area = 1e-2
    ax[2].plot(t / 86400, -d["inflow_top_water"].values / area, "o-", ms=3,
               label="water lost (model)")
    ax[2].plot(t / 86400, rate * t, "k--", lw=1, label="Eq. 15, C0 = saturated")
    ax[2].set(xlabel="time [d]", ylabel="water lost [kg/m²]",
              title="evaporation through δ = 0.37 m, 22 °C, 75.7 % RH")
    tw = ax[2].twinx()
    tw.plot(t / 86400, d["saturation"].values[:, -1], "g:", label="top-cell saturation")
    tw.set_ylabel("top-cell saturation", color="g")
    ax[2].legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(*sys.argv[1:])
