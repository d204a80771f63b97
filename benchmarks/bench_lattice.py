"""Benchmark: RBSN assembly rate, solve times and the cost of one fracture event.

Random 3-D lattices of about 10k and 50k nodes in a box. For each: dolfinx assembly of
the stiffness matrix through the numba kernel (elements per second, goal ≥ 1e6/s: best of
three assemblies into the matrix of an earlier one, as a time loop does; the first
assembly into a new matrix and the BAIJ → AIJ conversion are reported too), the MUMPS Cholesky factorisation and solve, CG with GAMG and the
rigid-body near-nullspace, and one fracture event as done now (refactorisation and two
solves).

Usage: ``.venv/bin/python benchmarks/bench_lattice.py [--sizes 10000 50000]``; writes
``benchmarks/results/lattice.json``.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from _common import write_result

from geometry import Sample, random_grid
from lattice import elements as el
from lattice._dolfinx import LatticeAssembler
from lattice.solver import LatticeSolver, rigid_body_modes
from petsc4py import PETSc


def _best(fn, repeats: int = 3) -> float:
    """Best wall time of ``repeats`` calls [s]."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def run(n_target: int, direct_max_dofs: int = 100_000) -> dict:
    sample = Sample.box([1.0, 1.0, 1.0])
    l_m = (1.0 / (1.37 * n_target)) ** (1 / 3)
    grid, _ = random_grid(sample, l_m, seed=0)
    t0 = time.perf_counter()
    asm = LatticeAssembler(grid)
    t_setup = time.perf_counter() - t0
    R = el.frames(grid)
    k = el.spring_stiffness(grid, 30e9)
    asm.set_element_data(k, R, np.zeros_like(k))
    K = asm.matrix()                      # warm-up (numba and dolfinx set-up)
    t0 = time.perf_counter()
    K = asm.matrix()
    t_fresh = time.perf_counter() - t0
    t_asm = _best(lambda: asm.matrix(out=K))
    Kb = asm.matrix("baij")
    t_baij = _best(lambda: asm.matrix("baij", out=Kb))
    t_convert = _best(lambda: Kb.convert("aij", PETSc.Mat()))  # (out=None converts in place)
    nd = 6
    bottom = grid.boundary_nodes("zmin")
    rows = asm.perm[(bottom[:, None] * nd + np.arange(nd)).ravel()]
    f = np.zeros(grid.n_nodes * nd)
    top = grid.boundary_nodes("zmax")
    f[asm.perm[top * nd + 2]] = 1.0
    out = {"nodes": grid.n_nodes, "elements": grid.n_elements, "dofs": grid.n_nodes * nd,
           "t_setup_s": t_setup, "t_assembly_new_matrix_s": t_fresh, "t_assembly_s": t_asm,
           "assembly_elements_per_s": grid.n_elements / t_asm,
           "assembly_baij_elements_per_s": grid.n_elements / t_baij,
           "t_baij_to_aij_s": t_convert}
    do_direct = grid.n_nodes * nd <= direct_max_dofs
    if do_direct:
        direct = LatticeSolver("direct")
        t0 = time.perf_counter()
        direct.set_operator(K, rows)
        out["t_factor_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        u = direct.solve(f, np.zeros(rows.size))
        out["t_direct_solve_s"] = time.perf_counter() - t0
    else:
        out["t_factor_s"] = out["t_direct_solve_s"] = out["t_fracture_event_s"] = float("nan")
    cg = LatticeSolver("cg", rtol=1e-8)
    t0 = time.perf_counter()
    modes = np.array([asm.from_grid(m.reshape(-1, nd)) for m in rigid_body_modes(grid.x, nd)])
    cg.set_operator(K, rows, modes)
    v = cg.solve(f, np.zeros(rows.size))
    out["t_cg_s"] = time.perf_counter() - t0
    out["cg_iterations"] = cg.ksp.getIterationNumber()
    if not do_direct:
        return out
    out["cg_vs_direct_rel_diff"] = float(np.abs(u - v).max() / np.abs(u).max())
    t0 = time.perf_counter()
    direct.set_operator(K, rows)
    direct.solve(f, np.zeros(rows.size))
    direct.solve(f, np.zeros(rows.size))
    out["t_fracture_event_s"] = time.perf_counter() - t0
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[10_000, 50_000])
    p.add_argument("--direct-max-dofs", type=int, default=100_000,
                   help="skip the direct factorisation above this many DOFs (minutes, GBs)")
    args = p.parse_args(argv)
    rows = [run(n, args.direct_max_dofs) for n in args.sizes]
    print(f"{'nodes':>7} {'elements':>9} {'assembly s':>10} {'elem/s':>10} {'baij e/s':>9} "
          f"{'factor s':>9} "
          f"{'solve s':>8} {'CG s':>7} {'CG it':>6} {'event s':>8}")
    for r in rows:
        print(f"{r['nodes']:7d} {r['elements']:9d} {r['t_assembly_s']:10.3f} "
              f"{r['assembly_elements_per_s']:10.3g} {r['assembly_baij_elements_per_s']:9.3g} "
              f"{r['t_factor_s']:9.2f} "
              f"{r['t_direct_solve_s']:8.3f} {r['t_cg_s']:7.2f} {r['cg_iterations']:6d} "
              f"{r['t_fracture_event_s']:8.2f}")
    write_result(Path(__file__).parent / "results" / "lattice.json", {"rows": rows})


if __name__ == "__main__":
    main()
