"""Run a case through the API, on one process or under ``mpirun``, and keep the lattice's
fracture events: ``python tests/mpi_case.py CASE OUT.nc [KEY=VALUE ...]`` writes the
results to OUT.nc and the events, (time [s], element, tooth after) per row, to
OUT.events.npy (by the first process; none without a lattice). Used by tests/test_parallel.py."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coupler import parallel  # noqa: E402
from coupler.case import load_case  # noqa: E402
from coupler.runloop import run  # noqa: E402
from coupler.runner import prepare  # noqa: E402


def main(case_file: str, output: str, *overrides: str) -> int:
    case = load_case(case_file, list(overrides))
    setup = prepare(case)
    outcome = run(case, output, setup=setup)
    if parallel.is_first():
        mech = setup.mechanics
        events = np.array([e[:3] for e in getattr(mech, "events", [])], dtype=float)
        np.save(Path(output).with_suffix(".events.npy"), events.reshape(-1, 3))
        print(outcome.status, outcome.message)
    return 0 if outcome.status == "completed" else 1


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
