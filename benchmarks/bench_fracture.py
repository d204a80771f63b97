"""Benchmark: fracture events per second, Woodbury updates against refactorisation.

The 3-D uniaxial-tension prism of ``cases/uniaxial_tension_3d.yaml`` at a finer node
spacing, run until ``--events`` fracture events have happened, once with
``mechanics.solver.fracture_updates: woodbury`` (the factorisation is kept and each
event's rank-6 change is applied by Sherman–Morrison–Woodbury, refactorising when the
correction reaches ``max_rank`` columns) and once with ``refactor`` (the matrix is
factorised after every event, the previous behaviour). Every event is time-stamped;
the rate is events per second between the first and the last event of a run, so it
counts everything a run does between events (the fracture search, the solves, the
Woodbury refactorisations). At 20k nodes a refactorising event costs about 20 s here,
so that run may stop earlier (``--baseline-events``); the broken-element sequences
(element, tooth) are compared over the events both runs made.

Usage: ``.venv/bin/python benchmarks/bench_fracture.py [--l-m 0.0035] [--events 60]
[--baseline-events N] [--step 10]``; writes ``benchmarks/results/fracture.json``.
The issue-8 record: ``--l-m 0.00125 --events 400 --baseline-events 25``
(20 k nodes, about 25 min).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from _common import write_result

from coupler import load_case, prepare
from coupler.runner import coupled_step


class _Enough(Exception):
    pass


class _TimedEvents(list):
    """The component's event list, time-stamping each event; stops the run at ``limit``."""

    def __init__(self, limit: int):
        super().__init__()
        self.limit, self.stamps = limit, []

    def append(self, item):
        super().append(item)
        self.stamps.append(time.perf_counter())
        if len(self) % 50 == 0:
            print(f"    {len(self)} events", flush=True)
        if len(self) >= self.limit:
            raise _Enough


def run(l_m: float, events: int, mode: str, step: float) -> dict:
    case = load_case(Path(__file__).parents[1] / "cases" / "uniaxial_tension_3d.yaml",
                     [f"grid.l_m={l_m}", f"mechanics.solver.fracture_updates={mode}",
                      f"time.step={step}", f"time.output_interval={step}",
                      "mechanics.max_events=1000000"])
    setup = prepare(case)
    mech = setup.mechanics
    mech.events = log = _TimedEvents(events)
    dt = case.config["time"]["step"]
    print(f"  {mode}: {setup.grid.n_nodes} nodes", flush=True)
    steps = 0
    try:
        while steps * dt < case.config["time"]["end"]:
            coupled_step(setup, dt)
            steps += 1
    except _Enough:
        pass
    n = len(log)
    span = log.stamps[-1] - log.stamps[0] if n > 1 else float("nan")
    return {"mode": mode, "nodes": setup.grid.n_nodes, "dofs": setup.grid.n_nodes * 6,
            "events": n, "time_first_to_last_event_s": span,
            "events_per_s": (n - 1) / span if n > 1 else float("nan"),
            "factorisations": mech.statistics()["factorisations"],
            "sequence": [(int(e[1]), int(e[2])) for e in log]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--l-m", type=float, default=0.0035)
    ap.add_argument("--events", type=int, default=60)
    ap.add_argument("--baseline-events", type=int, default=None,
                    help="events of the refactorising run (default: --events)")
    ap.add_argument("--step", type=float, default=10.0,
                    help="coupling step [s] (the case's 2 s makes many factorisations)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "fracture.json"))
    args = ap.parse_args(argv)
    rows = [run(args.l_m, args.events, "woodbury", args.step),
            run(args.l_m, args.baseline_events or args.events, "refactor", args.step)]
    n = min(len(r["sequence"]) for r in rows)
    same = rows[0]["sequence"][:n] == rows[1]["sequence"][:n]
    ratio = rows[0]["events_per_s"] / rows[1]["events_per_s"]
    for r in rows:
        print(f"{r['mode']:>9}: {r['nodes']} nodes, {r['events']} events, "
              f"{r['events_per_s']:.3f} events/s, {r['factorisations']} factorisations")
    print(f"speed-up {ratio:.1f}x; identical sequence of the first {n} events: {same}")
    write_result(args.out, {"l_m": args.l_m, "step_s": args.step,
                            "ratio_events_per_s": ratio,
                            "identical_sequence": same, "compared_events": n,
                            "runs": [{k: v for k, v in r.items() if k != "sequence"}
                                     for r in rows]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
