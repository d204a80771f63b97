"""The open slit's opening against Sneddon on the two fracture discretisations (the
seed's Case 1 and Case 2): crack volume over 2π p a² / E' at five node densities,
with the finite plate's expected excess (Feddersen's width correction), drawn to
docs/conforming_slit.png.

    .venv/bin/python scripts/conforming_figures.py       # about 10 s
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from coupler import load_text, prepare  # noqa: E402

SLIT = """
grid:
  type: voronoi
  sample: {{shape: box, size: [0.24, 0.24]}}
  l_m: {l_m}
  seed: 4
  conforming_fractures: {conforming}
  fractures:
    slit: {{type: segment, a: [0.09, 0.12], b: [0.15, 0.12]}}
time: {{end: 1.0, step: 1.0}}
flow:
  model: prescribed
  fields: {{saturation: 1.0, liquid_pressure: 1.0e5, gas_pressure: 1.0e5}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: 1.0e9, dfn_strength: 0.0}}
  supports:
    base: {{surface: bottom}}
"""
A, P, E, W = 0.03, 1.0e6, 1.0e9, 0.24
DENSITIES = (0.006, 0.004, 0.003, 0.0025, 0.002)


def slit_volume(l_m: float, conforming: bool) -> dict:
    """Crack volume of the open slit under the fluid pressure P, over Sneddon's, and
    the length of the marked facets."""
    t0 = time.perf_counter()
    s = prepare(load_text(SLIT.format(l_m=l_m, conforming=str(conforming).lower())))
    m, g = s.mechanics, s.grid
    slit = np.flatnonzero(g.fracture >= 0)
    m.update(1.0)
    pf = np.full(g.n_elements, np.nan)
    pf[slit] = 1.0e5 + P                      # gauge: the pores are at 1e5 Pa
    m.set_value("fracture_liquid_pressure", pf)
    m.update(1.0)
    V = float(np.sum(m.get_value("crack_opening")[slit] * g.area[slit]))
    return {"ratio": V / (2 * np.pi * P * A * A / E), "length": float(g.area[slit].sum()),
            "nodes": g.n_nodes, "wall": time.perf_counter() - t0}


def feddersen_volume_factor(a: float, w: float) -> float:
    """V / V_Sneddon of a centre crack in a plate of width w: (2/a²) ∫₀^a x sec(πx/w) dx
    (the compliance of Feddersen's K = p √(πa) √sec(πa/w))."""
    x = np.linspace(0.0, a, 2001)
    f = x / np.cos(np.pi * x / w)
    return float(2.0 / a ** 2 * np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(x)))


def main() -> int:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = {c: [slit_volume(l, c) for l in DENSITIES] for c in (False, True)}
    fed = feddersen_volume_factor(A, W)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for c, label in ((False, "Case 1 (crossed facets)"), (True, "Case 2 (conforming)")):
        ax.plot(DENSITIES, [r["ratio"] for r in rows[c]], "o-", label=label)
        for l_m, r in zip(DENSITIES, rows[c]):
            print(f"{label}: l_m {l_m} m, {r['nodes']} nodes, V/V_S = {r['ratio']:.4f}, "
                  f"slit facets {1000 * r['length']:.2f} mm, {r['wall']:.1f} s")
    ax.axhline(fed, color="k", lw=0.8, ls="--",
               label=f"Sneddon × Feddersen's width factor ({fed:.3f})")
    ax.set_xlabel("l_m [m]")
    ax.set_ylabel("crack volume / 2π p a² / E'")
    ax.invert_xaxis()
    ax.set_title("open slit (2a = 60 mm, W = 240 mm) under 1 MPa")
    ax.legend(fontsize=8)
    fig.tight_layout()
    out = ROOT / "docs" / "conforming_slit.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
