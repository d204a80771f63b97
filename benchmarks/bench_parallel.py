"""Benchmark: runs on 1 and 2 MPI processes (``mpirun -n P``), strong and weak scaling.

Measured for each process count, one run of each in one session of this script:

- a lattice elastic solve: a random 3-D lattice in a unit cube, the base held, the top
  pulled; dolfinx assembly of the distributed stiffness matrix, the MUMPS Cholesky
  factorisation and solve, CG with GAMG and the rigid-body near-nullspace; strong
  scaling at a fixed size and weak scaling at a fixed number of nodes per process;
- fracture events: the 3-D prism of ``cases/uniaxial_tension_3d.yaml`` on a finer grid
  through its softening, wall time per event (one Woodbury update, or a factorisation,
  and the distributed solves of each event); weak scaling with the node spacing
  l_m / P^(1/3);
- a Newton iteration of 3-D Richards flow (``bench_flow.py``'s infiltration), its linear
  systems distributed, its assembly repeated on every process; weak scaling with the
  cells in proportion to the processes;
- memory: the peak resident set of each process.

A model ``t(P) = t_rep + t_dist / P`` (the part every process repeats, and the part
divided over the processes) is fitted to the 1- and 2-process times of each kind and
projects them to 64 processes, stated with its assumptions.

Usage: ``.venv/bin/python benchmarks/bench_parallel.py [--nodes 30000] [--per-process
15000] [--largest 0]``; writes ``benchmarks/results/parallel.json`` and
``benchmarks/results/parallel.png`` (copied to ``docs/parallel.png`` for the page
"Running in parallel"). ``--largest N`` adds a CG+GAMG solve of an N-node
lattice on 2 processes (N = 200 000: 1.2 M DOFs), ``--largest-cells N`` a Richards step
of N cells. ``--cases STEPS`` instead runs every shipped case for its first STEPS
coupling steps on 1, 2 and 3 processes and writes ``benchmarks/results/parallel_cases.json``
(exit codes, wall times, the largest relative difference of the results); ``--cases 0``
runs each case whole (``parallel_cases_whole.json``), ``--skip PATTERN`` leaves out the
cases whose names match. ``--whole CASE
[--set KEY=VALUE …] [--name NAME]`` runs one case whole on 1 process and then on 2 (each
alone on the machine) and writes ``benchmarks/results/NAME.json`` (default
``parallel_CASE``): wall times, fracture events, factorisations, crack spacing, the
largest relative difference; ``--whole-results ONE.nc TWO.nc`` records two such runs
made by hand instead.
"""
from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from _parallel_cases import (check_cases, mpirun_command, one_thread_env,  # noqa: E402
                             run_whole, whole_case)

PROJECTION = [1, 2, 4, 8, 16, 32, 64]


# ------------------------------------------------------------------ workers
def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _best(comm, action, repeats: int = 2) -> float:
    """Best wall time of ``repeats`` calls [s], the processes starting together."""
    times = []
    for _ in range(repeats):
        comm.Barrier()
        t0 = time.perf_counter()
        action()
        times.append(comm.allreduce(time.perf_counter() - t0, op=_max()))
    return min(times)


def _max():
    from mpi4py import MPI

    return MPI.MAX


def _lattice(nodes: int, direct: bool) -> dict:
    from mpi4py import MPI

    from geometry import Sample, random_grid
    from lattice import elements as el
    from lattice._dolfinx import LatticeAssembler
    from lattice.solver import LatticeSolver, rigid_body_modes

    comm = MPI.COMM_WORLD
    t0 = time.perf_counter()
    grid, _ = random_grid(Sample.box([1.0, 1.0, 1.0]), (1.0 / (1.37 * nodes)) ** (1 / 3),
                          seed=0)
    t_grid = time.perf_counter() - t0
    comm.Barrier()
    t0 = time.perf_counter()
    asm = LatticeAssembler(grid)
    t_partition = time.perf_counter() - t0
    k = el.spring_stiffness(grid, 30e9)
    asm.set_element_data(k, el.frames(grid), np.zeros_like(k))
    K = asm.matrix()
    t_assembly = _best(comm, lambda: asm.matrix(out=K))
    nd = 6
    bottom, top = grid.boundary_nodes("zmin"), grid.boundary_nodes("zmax")
    rows = asm.perm[(bottom[:, None] * nd + np.arange(nd)).ravel()]
    f = np.zeros(grid.n_nodes * nd)
    f[asm.perm[top * nd + 2]] = 1.0
    out = {"nodes": grid.n_nodes, "elements": grid.n_elements, "dofs": grid.n_nodes * nd,
           "t_grid_s": t_grid, "t_partition_s": t_partition, "t_assembly_s": t_assembly}
    if direct:
        solver = LatticeSolver("direct")
        out["t_factor_s"] = _best(comm, lambda: solver.set_operator(K, rows))
        out["t_direct_solve_s"] = _best(comm, lambda: solver.solve(f, np.zeros(rows.size)))
        u = solver.solve(f, np.zeros(rows.size))
    cg = LatticeSolver("cg", rtol=1e-8)
    modes = np.array([asm.from_grid(m.reshape(-1, nd)) for m in rigid_body_modes(grid.x, nd)])
    solution = []

    def cg_solve():
        cg.set_operator(K, rows, modes)
        solution[:] = [cg.solve(f, np.zeros(rows.size))]
    out["t_cg_s"] = _best(comm, cg_solve, 1 if grid.n_nodes > 100_000 else 2)
    v = solution[0]
    out["cg_iterations"] = cg.ksp.getIterationNumber()
    if direct:
        out["cg_vs_direct_rel_diff"] = float(np.abs(u - v).max() / np.abs(u).max())
    return out


def _events(l_m: float, end: float) -> dict:
    from coupler.case import load_case
    from coupler.runner import coupled_step, prepare

    case = load_case(HERE.parent / "cases" / "uniaxial_tension_3d.yaml",
                     [f"grid.l_m={l_m}"])
    setup = prepare(case)
    for comp in setup.components:
        comp.start()
    dt = case.config["time"]["step"]
    t0 = time.perf_counter()
    for _ in range(int(round(end / dt))):
        coupled_step(setup, dt)
    wall = time.perf_counter() - t0
    m = setup.mechanics
    n = len(m.events)
    return {"nodes": setup.grid.n_nodes, "dofs": setup.grid.n_nodes * 6, "events": n,
            "wall_s": wall, "per_event_s": wall / max(n, 1),
            "factorisations": m.statistics()["factorisations"],
            "events_digest": float(np.sum([e[1] * (i + 1) for i, e in enumerate(m.events)]))}


def _richards(cells: int, direct: bool) -> dict:
    from bench_flow import run

    row, _ = run(cells, "direct" if direct else "iterative")
    split = row["per_iteration_s"]
    return {"cells": row["cells"], "solver": row["solver"],
            "newton_iterations": row["newton_iterations"],
            "per_iteration_s": row["wall_s"] / row["newton_iterations"],
            "t_linear_solve_per_iteration_s": split["solve"],
            "t_properties_and_assembly_per_iteration_s": split["properties"]
            + split["assembly"], "mass_balance_error": row["mass_balance_error"]}


def worker(kind: str, size: int, direct: bool, end: float) -> None:
    """One measurement on every process of ``mpirun``; the first prints it as JSON."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    if kind == "lattice":
        out = _lattice(size, direct)
    elif kind == "events":
        out = _events(size / 1e6, end)
    else:
        out = _richards(size, direct)
    out["processes"] = comm.size
    out["peak_rss_mb_per_process"] = comm.gather(_peak_rss_mb(), root=0)
    if comm.rank == 0:
        print("RESULT " + json.dumps(out), flush=True)


# ------------------------------------------------------------------ driver
def _launch(processes: int, kind: str, size: int, direct: bool = True,
            end: float = 0.0) -> dict:
    cmd = [*mpirun_command(processes), sys.executable, __file__, "--worker", kind, "--size",
           str(size), "--end", str(end)] + ([] if direct else ["--no-direct"])
    env = one_thread_env()
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    # the line may be framed by what the launcher prints (a terminal reset, "\x1b[0m")
    lines = [ln.split("RESULT ", 1)[1] for ln in r.stdout.splitlines() if "RESULT " in ln]
    if r.returncode or not lines:
        raise RuntimeError(f"{kind} on {processes}: exit {r.returncode}: {r.stdout[-2000:]}"
                           f"{r.stderr[-2000:]}")
    out, _ = json.JSONDecoder().raw_decode(lines[-1])
    out["launch_wall_s"] = time.perf_counter() - t0
    print(f"  {kind:8s} P={processes} size={size}: " + ", ".join(
        f"{k}={v:.3g}" for k, v in out.items() if isinstance(v, float)), flush=True)
    return out


def _best_run(runs: list[dict]) -> dict:
    """Of several runs of one measurement, each time its best (memory: the largest)."""
    best = dict(runs[0])
    for key, value in runs[0].items():
        if isinstance(value, float) and key.startswith(("t_", "per_", "wall")):
            best[key] = min(r[key] for r in runs)
    best["peak_rss_mb_per_process"] = [max(v) for v in zip(
        *(r["peak_rss_mb_per_process"] for r in runs))]
    best["rounds"] = len(runs)
    return best


def _fit(t1: float, t2: float) -> dict:
    """``t(P) = t_rep + t_dist / P`` through the times on 1 and 2 processes (a speed-up
    above 2, or below 1, is bounded to an ideal, or a repeated, part)."""
    t_dist = min(max(2.0 * (t1 - t2), 0.0), t1)
    t_rep = t1 - t_dist
    return {"t_repeated_s": t_rep, "t_distributed_s": t_dist,
            "projected_s": {str(p): t_rep + t_dist / p for p in PROJECTION}}


def _figure(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, w, b) = plt.subplots(1, 3, figsize=(14, 4))
    curves = (("factorisation (MUMPS)", "t_factor_s", "strong", "weak"),
              ("CG + GAMG", "t_cg_s", "strong", "weak"),
              ("assembly", "t_assembly_s", "strong", "weak"),
              ("per fracture event", "per_event_s", "events", "weak events"),
              ("Newton iteration (flow)", "per_iteration_s", "richards", "weak richards"))
    for label, key, strong, weak in curves:
        for axis, name in ((a, strong), (w, weak)):
            rows = result[name]
            t = np.array([r[key] for r in rows])
            axis.plot([r["processes"] for r in rows], t[0] / t, "o-", label=label)
    a.plot([1, 2], [1, 2], "k--", lw=0.8, label="ideal")
    a.set(xlabel="processes", ylabel="speed-up over 1 process", xticks=[1, 2],
          title=f"strong scaling ({result['strong'][0]['nodes']} lattice nodes)")
    w.axhline(1.0, color="k", ls="--", lw=0.8, label="ideal")
    w.set(xlabel="processes", ylabel="t(1) / t(P), work per process fixed", xticks=[1, 2],
          title="weak scaling")
    a.legend(fontsize=7)
    for label, fit in result["model"].items():
        b.loglog(PROJECTION, [fit["projected_s"][str(p)] for p in PROJECTION], "o-",
                 label=label)
    b.set(xlabel="processes", ylabel="projected time [s]",
          title="t(P) = t_rep + t_dist / P, fitted to 1 and 2")
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def _arguments() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--worker", default=None)
    p.add_argument("--size", type=int, default=0)
    p.add_argument("--end", type=float, default=0.0)
    p.add_argument("--no-direct", action="store_true")
    p.add_argument("--nodes", type=int, default=30_000, help="strong scaling: lattice nodes")
    p.add_argument("--per-process", type=int, default=15_000,
                   help="weak scaling: lattice nodes per process")
    p.add_argument("--event-l-m", type=float, default=0.0025,
                   help="fracture events: the prism's node spacing [m]")
    p.add_argument("--cells", type=int, default=20_000, help="Richards: cells")
    p.add_argument("--largest", type=int, default=0,
                   help="also a CG+GAMG solve of this many lattice nodes on 2 processes")
    p.add_argument("--largest-cells", type=int, default=0,
                   help="also a Richards step of this many cells on 2 processes (GMRES "
                        "with BoomerAMG)")
    p.add_argument("--rounds", type=int, default=2,
                   help="runs of each measurement per process count (the best is kept)")
    p.add_argument("--cases", type=int, default=None, metavar="STEPS",
                   help="instead: every shipped case for its first STEPS coupling steps "
                        "on 1, 2 and 3 processes (benchmarks/results/parallel_cases.json; "
                        "0: each case whole, parallel_cases_whole.json)")
    p.add_argument("--skip", action="append", default=[], metavar="PATTERN",
                   help="with --cases: leave out the cases whose names match PATTERN")
    p.add_argument("--whole", type=Path, default=None, metavar="CASE",
                   help="instead: CASE run whole on 1 and on 2 processes, one after the "
                        "other (benchmarks/results/NAME.json, --name)")
    p.add_argument("--whole-results", nargs=2, type=Path, metavar=("ONE.nc", "TWO.nc"),
                   help="with --whole: the results files of the two runs, instead of "
                        "running them")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="with --whole: an override of the case")
    p.add_argument("--name", default=None, help="with --whole: the results JSON's name")
    return p


def _scaling(args) -> None:
    """Strong and weak scaling on 1 and 2 processes, the largest problems and the
    projection: parallel.json and its figure."""
    from _common import write_result

    plan = {"strong": lambda P: ("lattice", args.nodes, {}),
            "weak": lambda P: ("lattice", args.per_process * P, {}),
            "events": lambda P: ("events", int(round(args.event_l_m * 1e6)), {"end": 150.0}),
            # the prism's nodes in proportion to the processes: l_m / P^(1/3)
            "weak events": lambda P: ("events", int(round(args.event_l_m * 1e6 / P ** (1 / 3))),
                                      {"end": 150.0}),
            "richards": lambda P: ("richards", args.cells, {}),
            "weak richards": lambda P: ("richards", args.cells * P, {})}
    result = {name: [] for name in plan}
    partial = HERE / "results" / "parallel.partial.json"
    for name, what in plan.items():      # rounds 1 2 1 2: the best of two per count
        runs = {1: [], 2: []}
        for _ in range(args.rounds):
            for P in (1, 2):
                kind, size, extra = what(P)
                runs[P].append(_launch(P, kind, size, **extra))
        for P in (1, 2):
            result[name].append(_best_run(runs[P]))
        partial.write_text(json.dumps(result, indent=1) + "\n")   # kept if a later one fails
    if args.largest:
        result["largest"] = [_launch(2, "lattice", args.largest, direct=False)]
        partial.write_text(json.dumps(result, indent=1) + "\n")
    if args.largest_cells:
        result["largest"] = result.get("largest", []) + [
            _launch(2, "richards", args.largest_cells, direct=False)]
    same = len({r["events_digest"] for r in result["events"]}) == 1
    result["events_same_sequence"] = same
    result["rows"] = [{"measurement": name, **r} for name in (*plan, "largest")
                      for r in result.get(name, [])]
    pairs = {"factorisation": ("strong", "t_factor_s"), "CG + GAMG": ("strong", "t_cg_s"),
             "assembly": ("strong", "t_assembly_s"),
             "fracture event": ("events", "per_event_s"),
             "Newton iteration": ("richards", "per_iteration_s")}
    result["model"] = {label: _fit(result[k][0][key], result[k][1][key])
                       for label, (k, key) in pairs.items()}
    result["assumptions"] = (
        "t(P) = t_rep + t_dist / P through two points (1 and 2 processes on a 2-core "
        "machine): the distributed part divides ideally, communication is left out (it "
        "grows with P, so the projection is a lower bound on time beyond a node), and "
        "the repeated part (every process holds the whole state: the fracture search, "
        "the Woodbury corrections, the flow) stays constant")
    write_result(HERE / "results" / "parallel.json", result)
    partial.unlink(missing_ok=True)
    _figure(result, HERE / "results" / "parallel.png")
    shutil.copyfile(HERE / "results" / "parallel.png", HERE.parent / "docs" / "parallel.png")




def main(argv=None) -> None:
    args = _arguments().parse_args(argv)
    if args.worker:
        worker(args.worker, args.size, not args.no_direct, args.end)
        return
    from _common import write_result

    if args.whole:
        import tempfile

        if args.whole_results:
            doc = whole_case(*args.whole_results, args.whole.stem, args.set)
        else:
            with tempfile.TemporaryDirectory() as tmp:
                doc = run_whole(args.whole, Path(tmp), args.set)
        write_result(HERE / "results" / f"{args.name or 'parallel_' + args.whole.stem}.json",
                     doc)
        print(json.dumps(doc, indent=1))
        return
    if args.cases is not None:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            rows = check_cases(args.cases, Path(tmp), skip=args.skip)
        name = "parallel_cases" if args.cases else "parallel_cases_whole"
        write_result(HERE / "results" / f"{name}.json",
                     {"coupling_steps": args.cases or "all", "skipped": args.skip,
                      "rows": rows})
        return

    _scaling(args)


if __name__ == "__main__":
    main()
