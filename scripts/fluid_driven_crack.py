"""The fluid-driven crack (``cases/fluid_driven_crack.yaml``): ``docs/fluid_driven_crack.png``.

Reads a results file of the case and charts, over time, the injection pressure (the
highest fracture-cell pressure) against the breakdown estimates (LEFM, and the cohesive
crack with the lattice's softening and the fluid where the case lets it in) and
against the pressure rise that Sneddon's crack compliance gives before breakdown; the
crack's extent; the water the fracture cells hold against the water injected; and the
crack pattern at the end, each fracture cell's facet coloured by its pressure. Prints
the breakdown (peak) pressure, the estimates and their ratios. Crack growth is the
appearance of a traction-free (fully broken, damage 1) facet outside the slit; fracture
cells appear earlier, on process-zone facets opened past ``coupling.crack_flow.opening``.

Usage: ``.venv/bin/coupler run cases/fluid_driven_crack.yaml -o results/fdc.nc`` (about
2 min), then ``.venv/bin/python scripts/fluid_driven_crack.py results/fdc.nc [OUT.png]``.
"""
from __future__ import annotations

import platform
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from coupler.post import fracture_series  # noqa: E402
from coupler.results import open_results  # noqa: E402
from flow import properties as pr  # noqa: E402
from lattice.analytic import (cohesive_breakdown_pressure,  # noqa: E402
                              feddersen_factor, lefm_breakdown_pressure,
                              sneddon_compliance)

ROOT = Path(__file__).resolve().parents[1]


def summary(ds) -> dict:
    """Breakdown and estimates of a results dataset of the case (pressures gauge, Pa)."""
    case = yaml.safe_load(ds.attrs["case"])
    (xa, _), (xb, _) = (case["grid"]["fractures"]["slit"][k] for k in ("a", "b"))
    a, W = 0.5 * abs(xb - xa), case["grid"]["sample"]["size"][0]
    mat = case["mechanics"]["material"]
    E, G_F = float(mat["youngs_modulus"]), float(mat["fracture_energy"])
    f_t = float(mat["tensile_strength"])
    fill = float(case["coupling"]["crack_flow"]["opening"])
    p0 = float(case["flow"]["initial"]["liquid_pressure"])
    Q = float(case["flow"]["sources"]["injection"]["rate"])
    rho = float(pr.liquid_density(p0, case["flow"]["material"].get("temperature", 298.15)))
    f = fracture_series(ds)
    t = ds["time"].values
    p = f["pressure"] - p0
    k = int(np.nanargmax(p))
    broken = (ds["damage"].values >= 1.0).sum(axis=1)      # the slit's facets and the crack's
    grown = np.flatnonzero(broken > broken[0])
    p_coh = (cohesive_breakdown_pressure(a, E, f_t, G_F, fill_opening=fill,
                                         F=feddersen_factor(a, W))[0]
             if mat.get("softening", "linear") == "linear" else np.nan)
    return {"t": t, "p": p, "series": f, "a": a, "W": W, "p0": p0, "E": E, "G_F": G_F,
            "Q": Q, "rho": rho,
            "p_peak": float(p[k]), "t_peak": float(t[k]),
            "t_growth": float(t[grown[0]]) if grown.size else np.nan,
            "p_growth": float(p[grown[0] - 1]) if grown.size else np.nan,
            "p_lefm": lefm_breakdown_pressure(a, E, G_F, W), "p_cohesive": p_coh,
            "fill": fill, "broken": broken,
            "compliance": sneddon_compliance(a, E)}


def figure(ds, out: Path) -> dict:
    s = summary(ds)
    t, p, f = s["t"], s["p"], s["series"]
    fig, ax = plt.subplots(2, 2, figsize=(11, 8.5))
    a0 = ax[0, 0]
    a0.plot(t, p / 1e6, "k-", label="injection (highest fracture-cell) pressure")
    a0.axhline(s["p_lefm"] / 1e6, color="C3", ls="--",
               label=f"LEFM breakdown {s['p_lefm'] / 1e6:.3f} MPa (Feddersen width factor)")
    c = np.maximum(0.5 * f["extent"], s["a"])
    p_c = [lefm_breakdown_pressure(ci, s["E"], s["G_F"], s["W"]) for ci in c]
    a0.plot(t, np.asarray(p_c) / 1e6, color="C3", lw=0.8,
            label="LEFM at the crack's present half-length (extent / 2)")
    a0.axhline(s["p_cohesive"] / 1e6, color="C2", ls="-.",
               label=f"cohesive crack {s['p_cohesive'] / 1e6:.3f} MPa (fluid past "
                     f"{s['fill'] * 1e6:g} µm, same width factor)")
    a0.plot(t, s["Q"] * t / (s["rho"] * s["compliance"]) / 1e6, color="C0", ls=":",
            label="Sneddon: Q t / (ρ 2πa²/E')")
    a0.plot([s["t_peak"]], [s["p_peak"] / 1e6], "o", color="C3",
            label=f"peak {s['p_peak'] / 1e6:.3f} MPa at {s['t_peak']:g} s")
    if np.isfinite(s["t_growth"]):
        a0.axvline(s["t_growth"], color="0.5", lw=0.8, ls=":",
                   label=f"first traction-free facet beyond the slit ({s['t_growth']:g} s)")
    a0.set(xlabel="time [s]", ylabel="pressure above the initial [MPa]",
           ylim=(0, 1.25 * s["p_peak"] / 1e6))
    a0.legend(fontsize=7, loc="lower right")
    a1 = ax[0, 1]
    a1.plot(t, f["extent"] * 1e3, "k-")
    a1.axhline(2e3 * s["a"], color="0.6", ls="--", label="slit 2a")
    a1.set(xlabel="time [s]", ylabel="extent of the fracture cells [mm]")
    a1.legend(fontsize=8)
    a2 = ax[1, 0]
    a2.plot(t, f["volume"] * 1e6, "k-", label="held by the fracture cells, Σ A b S "
                                              "(a new cell counts full until it is solved)")
    a2.plot(t, (f["volume"][0] + s["Q"] * t / s["rho"]) * 1e6, "C0:",
            label="initial + injected, Q t / ρ")
    a2.set(xlabel="time [s]", ylabel="water volume [cm³ per m thickness]")
    a2.legend(fontsize=8)
    a3 = ax[1, 1]
    pf = ds["fracture_liquid_pressure"].values[-1]
    on = np.isfinite(pf)
    x = ds["x"].values
    i, j = ds["element_nodes"].values[on].T
    mid = ds["facet_centroid"].values[on]
    # each facet is drawn as a short segment across its element, at its centroid
    d = x[j] - x[i]
    n = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
    half = 0.5 * ds["area"].values[on][:, None] * n
    c = (pf[on] - pf[on].min()) / max(np.ptp(pf[on]), 1e-300)
    for k in range(mid.shape[0]):
        a3.plot(*np.column_stack([mid[k] - half[k], mid[k] + half[k]]), lw=1.5,
                color=plt.cm.viridis(c[k]))
    a3.plot([0.5 * s["W"] - s["a"], 0.5 * s["W"] + s["a"]], [mid[:, 1].mean()] * 2, "--",
            color="0.6", lw=0.8, label="the slit")
    a3.legend(fontsize=8, loc="upper right")
    sm = plt.cm.ScalarMappable(cmap="viridis", norm=plt.Normalize(
        (pf[on].min() - s["p0"]) / 1e6, (pf[on].max() - s["p0"]) / 1e6))
    fig.colorbar(sm, ax=a3, orientation="horizontal", label="pressure above the initial [MPa]")
    cx, cy = mid.mean(axis=0)
    span = 0.6 * max(np.ptp(mid[:, 0]), np.ptp(mid[:, 1]))
    a3.set(xlim=(cx - span, cx + span), ylim=(cy - 0.5 * span, cy + 0.5 * span))
    a3.set(aspect="equal", xlabel="x [m]", ylabel="y [m]",
           title=f"fracture cells at t = {t[-1]:g} s ({on.sum()}), coloured by pressure")
    fig.suptitle(f"Fluid-driven crack: {ds.sizes['node']} nodes; peak / LEFM = "
                 f"{s['p_peak'] / s['p_lefm']:.2f}, peak / cohesive = "
                 f"{s['p_peak'] / s['p_cohesive']:.2f}   ({platform.node()}, "
                 f"{platform.processor() or platform.machine()})", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    return s


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "docs" / "fluid_driven_crack.png"
    s = figure(open_results(sys.argv[1]), out)
    print(f"peak (breakdown) pressure {s['p_peak'] / 1e6:.4f} MPa at t = {s['t_peak']:g} s; "
          f"first crack growth at t = {s['t_growth']:g} s ({s['p_growth'] / 1e6:.4f} MPa)")
    print(f"LEFM estimate {s['p_lefm'] / 1e6:.4f} MPa: peak / LEFM = "
          f"{s['p_peak'] / s['p_lefm']:.3f}, growth / LEFM = {s['p_growth'] / s['p_lefm']:.3f}")
    print(f"cohesive-crack estimate {s['p_cohesive'] / 1e6:.4f} MPa (fluid past "
          f"{s['fill'] * 1e6:g} um): peak / cohesive = {s['p_peak'] / s['p_cohesive']:.3f}")
    c_end = max(0.5 * s["series"]["extent"][-1], s["a"])
    p_end = lefm_breakdown_pressure(c_end, s["E"], s["G_F"], s["W"])
    print(f"at the end: half-length {c_end * 1e3:.1f} mm, pressure {s['p'][-1] / 1e6:.4f} MPa "
          f"= {s['p'][-1] / p_end:.3f} x LEFM at that length")
    print(f"wrote {out}")
