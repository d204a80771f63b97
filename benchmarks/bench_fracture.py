"""Benchmark: fracture events per second, Woodbury updates against refactorisation.

The 3-D uniaxial-tension prism of ``cases/uniaxial_tension_3d.yaml`` at a finer node
spacing, run step by step until ``--events`` fracture events have happened, once with
``mechanics.solver.fracture_updates: woodbury`` (the factorisation is kept and each
event's rank-6 change is applied by Sherman–Morrison–Woodbury) and once with
``refactor`` (the matrix is factorised after every event, the previous behaviour). The
same run reports events per second for both, their ratio, and whether the sequences
of broken elements (element, tooth) are identical.

Usage: ``.venv/bin/python benchmarks/bench_fracture.py [--l-m 0.0035] [--events 60]
[--step 10]``;
writes ``benchmarks/results/fracture.json``.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from _common import write_result

from coupler import load_case, prepare
from coupler.runner import coupled_step


def run(l_m: float, events: int, mode: str, step: float) -> dict:
    case = load_case(Path(__file__).parents[1] / "cases" / "uniaxial_tension_3d.yaml",
                     [f"grid.l_m={l_m}", f"mechanics.solver.fracture_updates={mode}",
                      f"time.step={step}", f"time.output_interval={step}"])
    setup = prepare(case)
    mech = setup.mechanics
    dt = case.config["time"]["step"]
    t_events, steps = 0.0, 0
    while len(mech.events) < events and steps * dt < case.config["time"]["end"]:
        n0 = len(mech.events)
        t0 = time.perf_counter()
        coupled_step(setup, dt)
        el = time.perf_counter() - t0
        steps += 1
        if len(mech.events) > n0:
            t_events += el
    seq = [(int(e[1]), int(e[2])) for e in mech.events[:events]]
    return {"mode": mode, "nodes": setup.grid.n_nodes, "dofs": setup.grid.n_nodes * 6,
            "events": len(mech.events), "time_in_steps_with_events_s": t_events,
            "events_per_s": len(mech.events) / t_events if t_events else float("nan"),
            "factorisations": mech.solver.factorisations, "sequence": seq}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--l-m", type=float, default=0.0035)
    ap.add_argument("--events", type=int, default=60)
    ap.add_argument("--step", type=float, default=10.0,
                    help="coupling step [s] (the case's 2 s makes many factorisations)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "fracture.json"))
    args = ap.parse_args(argv)
    rows = [run(args.l_m, args.events, m, args.step) for m in ("woodbury", "refactor")]
    n = min(len(r["sequence"]) for r in rows)
    same = rows[0]["sequence"][:n] == rows[1]["sequence"][:n]
    ratio = rows[0]["events_per_s"] / rows[1]["events_per_s"]
    for r in rows:
        print(f"{r['mode']:>9}: {r['nodes']} nodes, {r['events']} events, "
              f"{r['events_per_s']:.3f} events/s, {r['factorisations']} factorisations")
    print(f"speed-up {ratio:.1f}x; identical sequence of the first {n} events: {same}")
    write_result(args.out, {"l_m": args.l_m, "ratio_events_per_s": ratio,
                            "identical_sequence": same, "compared_events": n,
                            "runs": [{k: v for k, v in r.items() if k != "sequence"}
                                     for r in rows]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
