"""Benchmark: where a Newton iteration of 3-D Richards flow spends its time.

Gardner-soil infiltration (``cases/infiltration_column.yaml``'s soil) into the top of
a 1 m cube on a random Voronoi grid of about 10k and 50k cells. A fixed number of
backward-Euler steps is taken; the time of every Newton iteration is split into
property evaluation (retention, relative permeability, density: ``1 + n_var`` times),
Jacobian and residual assembly (fluxes, differencing, COO → CSR), and the linear
solve, for the direct solver (scipy SuperLU) and PETSc GMRES with hypre BoomerAMG.
Goal of the flow issue: the linear solve dominates (properties and assembly together
under a third).

Usage: ``.venv/bin/python benchmarks/bench_flow.py [--sizes 10000 50000]``; writes
``benchmarks/results/flow.json``. ``--newton CELLS SOLVER PRECONDITIONER`` measures one
run (on every process of ``mpirun``) and prints it as a ``RESULT`` line
(``benchmarks/compare_flow_parallel.sh``).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from _common import write_result

from coupler.case import load_text
from coupler.runner import prepare

CASE = """
grid: {{type: voronoi, sample: {{shape: box, size: [1.0, 1.0, 1.0]}}, l_m: {l_m}, seed: 0}}
time: {{end: 120, step: 120}}
flow:
  model: richards
  material: {{porosity: 0.4, permeability: 1.0e-12}}
  capillary_pressure: {{model: exponential, alpha: 2.0447785e-4, S_lr: 0.1}}
  relative_permeability: {{model: power_law, n_l: 1, S_lr: 0.1}}
  initial: {{saturation: 0.145}}
  boundaries:
    surface: {{surface: top, type: fixed, saturation: 0.91}}
  time_stepping: {{initial: 60.0, maximum: 60.0}}
  solver: {{type: {solver}, preconditioner: {preconditioner}, rtol: 1.0e-8}}
"""


def run(n_target: int, solver: str, grid=None, preconditioner: str = "hypre") -> dict:
    l_m = (1.0 / (1.37 * n_target)) ** (1 / 3)
    t0 = time.perf_counter()
    case = load_text(CASE.format(l_m=l_m, solver=solver, preconditioner=preconditioner))
    if grid is None:
        setup = prepare(case)
    else:   # reuse the grid: only the flow component is set up again
        from coupler import registry

        flow = registry.create("flow", "richards")
        flow.initialize(case.config["flow"], grid)
        setup = type("S", (), {"flow": flow, "grid": grid})
    t_setup = time.perf_counter() - t0
    f = setup.flow
    stats = f.system.stats
    t0 = time.perf_counter()
    rep = f.update(120.0)
    wall = time.perf_counter() - t0
    it = stats.iterations
    total = stats.properties + stats.assembly + stats.solve
    return {"cells": setup.grid.n_nodes, "connections": setup.grid.n_elements,
            "solver": solver, "steps": rep.substeps, "newton_iterations": it,
            "t_setup_s": t_setup, "wall_s": wall,
            "per_iteration_s": {"properties": stats.properties / it,
                                "assembly": stats.assembly / it, "solve": stats.solve / it},
            "fraction_solve": stats.solve / total,
            "fraction_properties_and_assembly": (stats.properties + stats.assembly) / total,
            "mass_balance_error": float(f.mass_balance_error()[0]),
            # the cells this process holds (its own and ghosts where it holds a region)
            "cells_held": int(f.system.conn.n_cells)}, setup.grid


def newton(cells: int, solver: str, preconditioner: str) -> None:
    """One run on every process; the first prints it (``RESULT {json}``)."""
    from coupler import parallel

    row, _ = run(cells, solver, preconditioner=preconditioner)
    if parallel.is_first():
        row.update(processes=parallel.size(), preconditioner=preconditioner)
        print("RESULT", json.dumps(row), flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10_000, 50_000])
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "flow.json"))
    ap.add_argument("--newton", nargs=3, metavar=("CELLS", "SOLVER", "PRECONDITIONER"))
    args = ap.parse_args(argv)
    if args.newton:
        newton(int(args.newton[0]), args.newton[1], args.newton[2])
        return 0
    rows = []
    for n in args.sizes:
        grid = None
        for solver in ("direct", "iterative"):
            row, grid = run(n, solver, grid)
            rows.append(row)
            p = row["per_iteration_s"]
            print(f"{row['cells']:>7} cells {solver:>9}: {row['newton_iterations']} its, "
                  f"per iteration properties {p['properties']:.3f} s, assembly "
                  f"{p['assembly']:.3f} s, solve {p['solve']:.3f} s; solve share "
                  f"{row['fraction_solve']:.2f}", flush=True)
    write_result(args.out, {"runs": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
