"""Benchmark: the three desiccation cases at their default node density.

Runs ``cases/desiccation_{16,8,4}mm.yaml`` (with ``--base compliant``, the
``desiccation_{16,8,4}mm_compliant.yaml`` variant) in full (or, with ``--results``, reads
results files those runs wrote) and records per case the nodes, elements, fracture events, wall
time of the run loop, events per second, and the crack measures (initiation time,
saturation and vertical strain at initiation, mean crack spacing, network fraction,
triple junctions), the sliding base's law and τ_y (``interface_yield``) and, with
Coulomb contacts, their slips and sticks, the lattice's factorisations, the fracture
energy and strength cap, and the elements over the crack band's length in the last step
(``over_crack_band``). Writes
``benchmarks/results/desiccation.json`` (``desiccation_compliant.json``).

Usage: ``.venv/bin/python benchmarks/bench_desiccation.py [--base sliding|compliant]
[--results D16.nc D8.nc D4.nc] [--name NAME]`` or ``… --compare OTHER.nc THIS.nc
OTHER_COMMIT THIS_COMMIT --name NAME`` (the cases, on their sliding sheet, take
minutes at 16 and 8 mm and about an hour at 4 mm on 2 cores, the compliant variant
minutes to tens of minutes; ``--name``
names the JSON file, by default ``desiccation`` or ``desiccation_compliant``). Each row says the disk's
diameter, whether the run stopped at its first crack (``post.stop_at_initiation``) and
its ``mechanics.solver.slip_check_every`` and ``slip_check_tolerance``.
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from _common import mechanics_statistics, write_result

from coupler import load_case, run
from coupler.cracks import CRACK_SCALARS, run_settings
from coupler.results import open_results

ROOT = Path(__file__).resolve().parents[1]
BASES = {"sliding": "", "compliant": "_compliant"}


def cases(base: str) -> list[Path]:
    return [ROOT / "cases" / f"desiccation_{h}{BASES[base]}.yaml" for h in ("16mm", "8mm", "4mm")]


def row(path) -> dict:
    ds = open_results(path)
    out = run_settings(ds)
    del out["crack_surface"], out["crack_damage"]
    for name in CRACK_SCALARS:
        if name in ds:
            out[name] = float(ds[name].values)
    statistics = mechanics_statistics(ds)
    out.update({key: statistics[key] for key in ("contact_slips", "contact_sticks",
                                                  "factorisations", "over_crack_band")
                if key in statistics})
    if out.get("wall_time"):
        out["events_per_s"] = out.get("fracture_events", 0.0) / out["wall_time"]
    return out


def compared(other_file, this_file, other_commit: str, this_commit: str) -> dict:
    """Two runs of one case by two commits (``compare_desiccation.sh``): their rows, the
    ratio of their wall times and whether their crack measures agree."""
    rows = [{"commit": c, **row(f)} for c, f in ((other_commit, other_file),
                                                  (this_commit, this_file))]
    same = all(rows[0].get(k) == rows[1].get(k) for k in CRACK_SCALARS
               if k not in ("wall_time", "events_per_s"))
    return {"rows": rows, "same_cracks": same,
            "ratio_other_to_this_wall": rows[0]["wall_time"] / rows[1]["wall_time"]}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--results", nargs="+", type=Path,
                   help="results files of the full cases, instead of running them")
    p.add_argument("--base", choices=sorted(BASES), default="sliding",
                   help="which family of case files to run: the cases (sliding sheet) "
                        "or their compliant-base variant")
    p.add_argument("--name", default=None,
                   help="benchmarks/results/NAME.json is written (default: desiccation, "
                        "or desiccation_compliant with --base compliant)")
    p.add_argument("--compare", nargs=4, metavar=("OTHER.nc", "THIS.nc", "OTHER", "THIS"),
                   help="two results files of one case and the commits that wrote them "
                        "(compare_desiccation.sh): writes their comparison to NAME.json")
    args = p.parse_args(argv)
    if args.compare:
        doc = compared(*args.compare)
        write_result(ROOT / "benchmarks" / "results" / f"{args.name}.json", doc)
        print(doc["ratio_other_to_this_wall"], doc["same_cracks"])
        return
    files = args.results
    if not files:
        tmp = Path(tempfile.mkdtemp(prefix="desiccation_"))
        files = []
        for case in cases(args.base):
            out = tmp / f"{case.stem}.nc"
            print(f"running {case.name} …", flush=True)
            run(load_case(case), out)
            files.append(out)
    rows = [row(f) for f in files]
    print(f"{'case':18s} {'nodes':>6s} {'events':>7s} {'wall s':>8s} {'ev/s':>6s} "
          f"{'t_init d':>8s} {'S_init':>7s} {'eps_v %':>7s} {'spacing mm':>10s}")
    for r in rows:
        print(f"{r['case']:18s} {r['nodes']:6d} {r.get('fracture_events', 0):7.0f} "
              f"{r.get('wall_time', float('nan')):8.1f} {r.get('events_per_s', float('nan')):6.1f} "
              f"{r.get('crack_initiation_time', float('nan')) / 86400:8.2f} "
              f"{r.get('saturation_at_initiation', float('nan')):7.4f} "
              f"{100 * r.get('vertical_strain_at_initiation', float('nan')):7.2f} "
              f"{1e3 * r.get('mean_crack_spacing', float('nan')):10.1f}")
    name = args.name or f"desiccation{BASES[args.base]}"
    write_result(ROOT / "benchmarks" / "results" / f"{name}.json", {"rows": rows})


if __name__ == "__main__":
    main()
