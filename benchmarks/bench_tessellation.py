"""Benchmark: Voronoi tessellation time against scipy's Delaunay on the same points.

Nodes: saturated random sets in the desiccation disk (225 mm across, 16 mm thick) at
about 10k and 100k nodes. For each: the time to insert the nodes, to tessellate them
(mirror images, Delaunay of nodes and images, facets, cells), and scipy's Delaunay of
the nodes alone, each the best of three; the ratio tessellation / Delaunay is the
figure of merit (goal: ≤ 3).
Also the cell-volume error against the cylinder's volume.

Usage: ``.venv/bin/python benchmarks/bench_tessellation.py [--sizes 10000 100000]``;
writes ``benchmarks/results/tessellation.json``.
"""
from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

from scipy.spatial import Delaunay

from geometry import Sample, saturated_nodes, voronoi_grid

RADIUS, HEIGHT = 0.1125, 0.016
# saturated sets hold about one node per 1.37 l_m³ (measured)
DENSITY = 1.37


def _best(fn, repeat: int):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return min(times), result


def run(n_target: int, seed: int = 0, repeat: int = 3) -> dict:
    sample = Sample.cylinder(RADIUS, HEIGHT)
    l_m = (sample.volume / (DENSITY * n_target)) ** (1 / 3)
    t0 = time.perf_counter()
    nodes = saturated_nodes(sample, l_m, seed=seed)
    t_nodes = time.perf_counter() - t0
    def tessellate():
        images = sample.images(nodes.x, 1.3 * 1.05 * l_m)
        return images, voronoi_grid(nodes.x, images, sample.surface_names)[0]

    t_tess, (images, grid) = _best(tessellate, repeat)
    t_del, _ = _best(lambda: Delaunay(nodes.x), repeat)
    err = grid.volume.sum() / sample.volume - 1
    return {"nodes": int(nodes.x.shape[0]), "images": int(images.points.shape[0]),
            "l_m": l_m, "connections": int(grid.n_elements),
            "t_nodes_s": t_nodes, "t_tessellation_s": t_tess, "t_delaunay_s": t_del,
            "ratio_to_delaunay": t_tess / t_del, "volume_error": err,
            "covering_radius_over_l_m": nodes.covering_radius / l_m}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000])
    args = p.parse_args(argv)
    run(2000)  # compile the numba kernels outside the timings
    rows = [run(n) for n in args.sizes]
    print(f"{'nodes':>8} {'images':>7} {'nodes s':>8} {'tess s':>7} {'Delaunay s':>10} "
          f"{'ratio':>6} {'vol. err':>9}")
    for r in rows:
        print(f"{r['nodes']:8d} {r['images']:7d} {r['t_nodes_s']:8.2f} {r['t_tessellation_s']:7.2f} "
              f"{r['t_delaunay_s']:10.2f} {r['ratio_to_delaunay']:6.2f} {r['volume_error']:9.2e}")
    out = Path(__file__).parent / "results" / "tessellation.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": f"{platform.node()} {platform.processor()} "
                                          f"{platform.machine()}, {__import__('os').cpu_count()} cores",
                               "rows": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
