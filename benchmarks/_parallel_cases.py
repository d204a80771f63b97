"""Shipped cases run on several MPI processes and compared with one process's run
(``bench_parallel.py --cases`` and ``--whole``): the launcher's command, the runs, and
the largest relative difference of their results."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def mpirun_command(processes: int, oversubscribe: bool = True) -> list[str]:
    """The launcher's command for ``processes`` processes (root needs Open MPI's flag)."""
    root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
    return [shutil.which("mpirun"), *root, *(["--oversubscribe"] * oversubscribe), "-n",
            str(processes)]


def one_thread_env() -> dict:
    """The environment of a launched run: one BLAS thread per process."""
    return {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def _case_differences(one: Path, two: Path) -> float:
    """The largest of :func:`coupler.results.differences` of the two results files (not
    the run's wall time, nor the mass balance error, which is rounding)."""
    import xarray as xr

    from coupler.results import differences

    worst = differences(xr.load_dataset(one), xr.load_dataset(two), skip=_NOT_RESULTS)
    return max(worst.values(), default=0.0)


def _output_times(path: Path) -> int:
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return int(ds.sizes.get("time", 0))


#: variables of a results file that are not results of the physics
_NOT_RESULTS = {"wall_time", "mass_balance_error_water", "mass_balance_error_air"}


def check_cases(steps: int, out_dir: Path, counts=(1, 2, 3), skip=()) -> list[dict]:
    """Every shipped case (but those whose names match a pattern of ``skip``) for its
    first ``steps`` coupling steps (0: whole) on 1, 2 and 3 processes (3 oversubscribes
    2 cores): exit codes, wall times and the largest relative difference of the results
    on P processes from one process's."""
    from fnmatch import fnmatch

    from coupler.case import load_case

    env = one_thread_env()

    rows = []
    for case in sorted((HERE.parent / "cases").glob("*.yaml")):
        if any(fnmatch(case.stem, pattern) for pattern in skip):
            continue
        row = {"case": case.stem}
        t = load_case(case).config["time"]            # an output after each step
        times = [k * t["step"] for k in range(1, steps + 1) if k * t["step"] < t["end"]]
        extra = ["--set", f"time.output_times=[{', '.join(map(repr, times))}]"] * bool(times)
        if steps:
            extra += ["--max-steps", str(steps)]
        for P in counts:
            out = out_dir / f"{case.stem}_{P}.nc"
            cmd = [*mpirun_command(P), sys.executable, "-m", "coupler.cli", "run", str(case), "-o",
                   str(out), "--progress", "none", *extra]
            t0 = time.perf_counter()
            r = subprocess.run(cmd, capture_output=True, text=True, env=env,
                               cwd=HERE.parent)
            row[f"exit_{P}"] = r.returncode
            row[f"wall_{P}_s"] = time.perf_counter() - t0
            if r.returncode:
                row[f"message_{P}"] = (r.stderr.strip().splitlines() or [""])[-1]
        one = out_dir / f"{case.stem}_1.nc"
        for P in counts[1:]:
            if row["exit_1"] == 0 and row[f"exit_{P}"] == 0:
                row[f"max_rel_difference_{P}"] = _case_differences(
                    one, out_dir / f"{case.stem}_{P}.nc")
        if row["exit_1"] == 0:
            row["output_times"] = _output_times(one)
        print(f"  {row['case']:32s} exit " + "/".join(str(row[f"exit_{P}"]) for P in counts)
              + "  " + "/".join(f"{row[f'wall_{P}_s']:.1f}" for P in counts) + " s  diff "
              + " ".join(f"{row.get(f'max_rel_difference_{P}', float('nan')):.1e}"
                         for P in counts[1:]), flush=True)
        rows.append(row)
    return rows


def _whole_row(path: Path, processes: int) -> dict:
    """What a whole run wrote: its wall time, fracture events, factorisations and crack
    spacing (those it has)."""
    import xarray as xr

    from _common import mechanics_statistics

    with xr.open_dataset(path) as ds:
        row = {"processes": processes, "status": ds.attrs.get("status")}
        for name in ("wall_time", "fracture_events", "mean_crack_spacing"):
            if name in ds:
                row[name] = float(ds[name].values)
        statistics = mechanics_statistics(ds)
    if "factorisations" in statistics:
        row["factorisations"] = statistics["factorisations"]
    return row


def whole_case(one: Path, two: Path, case: str, overrides=()) -> dict:
    """A case run whole on 1 and on 2 processes (``one``, ``two``: their results files,
    each run alone on the machine): both rows, the largest relative difference of the
    results (:func:`_case_differences`) and the 1 → 2 speed-up."""
    rows = [_whole_row(one, 1), _whole_row(two, 2)]
    return {"case": case, "overrides": list(overrides), "rows": rows,
            "max_rel_difference": _case_differences(one, two),
            "speedup_1_to_2": rows[0]["wall_time"] / rows[1]["wall_time"]}


def run_whole(case: Path, out_dir: Path, overrides=()) -> dict:
    """Run ``case`` whole on 1 process, then on 2 (one after the other, so that each has
    the machine), and compare them (:func:`whole_case`)."""
    sets = [a for o in overrides for a in ("--set", o)]
    files = []
    for P in (1, 2):
        out = out_dir / f"{case.stem}_{P}.nc"
        cmd = [*mpirun_command(P, oversubscribe=False), sys.executable, "-m", "coupler.cli", "run",
               str(case), "-o", str(out), "--progress", "none", *sets]
        subprocess.run(cmd, check=True, env=one_thread_env(), cwd=HERE.parent)
        files.append(out)
    return whole_case(*files, case.stem, overrides)
