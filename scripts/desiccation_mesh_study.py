"""Mesh sensitivity of the desiccation crack spacing on the full 225 mm disks of the
compliant-base variant (``cases/desiccation_{16,8}mm_compliant.yaml``).

Runs the 8 and 16 mm compliant-base files at two node spacings each (the file's l_m and
0.8 l_m, the held bottom layer kept at z < l_m / 2), or reads results files of those runs
(``--results``, in the order 16 mm at l_m, at 0.8 l_m, 8 mm at l_m, at 0.8 l_m), and
prints initiation and Colina–Roux spacing: the case's measure (the cracks seen on the
top face) and that of every crack projected through the thickness
(``crack_summary(..., surface=None)``); writes
``benchmarks/results/desiccation_compliant_mesh.json`` and keeps the runs' results files
in ``results/desiccation_compliant_mesh/`` (for ``scripts/desiccation_figures.py``).
About 25 minutes on 2 cores.

Usage: ``.venv/bin/python scripts/desiccation_mesh_study.py [--results A.nc B.nc C.nc D.nc]``
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import write_result  # noqa: E402

from coupler import load_case, prepare, run  # noqa: E402
from coupler.cracks import crack_summary  # noqa: E402
from coupler.results import open_results  # noqa: E402

RUNS = [("16mm", 0.006), ("16mm", 0.0048), ("8mm", 0.004), ("8mm", 0.0032)]


def _overrides(l_m: float) -> list[str]:
    return [f"grid.l_m={l_m}", f"mechanics.supports.base.nodes=z < {l_m / 2}"]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--results", nargs=len(RUNS), type=Path,
                   help="results files of the four runs, instead of running them")
    args = p.parse_args(argv)
    keep = ROOT / "results" / "desiccation_compliant_mesh"
    rows = []
    for k, (case, l_m) in enumerate(RUNS):
        setup = prepare(load_case(ROOT / "cases" / f"desiccation_{case}_compliant.yaml",
                                     _overrides(l_m)))
        if args.results:
            out = args.results[k]
        else:
            keep.mkdir(parents=True, exist_ok=True)
            out = keep / f"desiccation_{case}_compliant_lm{1e3 * l_m:g}mm.nc"
            run(setup.case, out, setup=setup)
        ds = open_results(out)
        if int(ds.sizes["node"]) != setup.grid.n_nodes:
            raise SystemExit(f"{out}: {ds.sizes['node']} nodes, but {case} at l_m = {l_m} "
                             f"has {setup.grid.n_nodes}: give the runs in the order {RUNS}")
        broken = ds["damage"].values[-1] >= setup.case.config["post"]["crack_damage"]
        through = crack_summary(setup.grid, broken)["spacing"]
        r = {"case": case, "l_m": l_m, "nodes": int(ds.sizes["node"]),
             **{k: float(ds[k].values) for k in ("crack_initiation_time",
                                                 "saturation_at_initiation",
                                                 "vertical_strain_at_initiation",
                                                 "mean_crack_spacing", "fracture_events",
                                                 "crack_network_fraction")},
             "through_thickness_spacing": float(through)}
        rows.append(r)
        print(f"{case} l_m = {1e3 * l_m:.1f} mm, {r['nodes']} nodes: initiation "
              f"{r['crack_initiation_time'] / 86400:.2f} d at S = "
              f"{r['saturation_at_initiation']:.4f}, spacing on the top face "
              f"{1e3 * r['mean_crack_spacing']:.1f} mm (through the thickness "
              f"{1e3 * through:.1f} mm), {r['fracture_events']:.0f} events", flush=True)
    for case in ("16mm", "8mm"):
        a, b = (r["mean_crack_spacing"] for r in rows if r["case"] == case)
        print(f"{case}: the two densities' spacings {abs(a - b) / (0.5 * (a + b)):.1%} apart")
    write_result(ROOT / "benchmarks" / "results" / "desiccation_compliant_mesh.json",
                 {"disk_radius_m": 0.1125, "rows": rows})


if __name__ == "__main__":
    main()
