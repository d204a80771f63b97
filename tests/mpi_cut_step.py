"""Advance a flow case's component through the API with one Newton iteration failing on
one process only (on one process or under ``mpirun``): ``python tests/mpi_cut_step.py
CASE OUT.npy FAILING_RANK WHERE DURATION [KEY=VALUE ...]``, ``WHERE`` the point of the
iteration that fails (``jacobian``: the step's test hook, ``update``: a floating-point
error in the primary variables' update), once, in the first step that starts at
``DURATION / 3`` or later. The first process writes the saturation, then the step cuts
and Newton iterations, to OUT.npy. Used by tests/test_parallel.py."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from coupler import parallel  # noqa: E402
from coupler.case import load_case  # noqa: E402
from coupler.runner import prepare  # noqa: E402


def main(case_file: str, output: str, failing: str, where: str, duration: str,
         *overrides: str) -> int:
    flow = prepare(load_case(case_file, list(overrides))).flow
    duration, armed = float(duration), [parallel.rank() == int(failing)]

    def fails(t: float) -> bool:
        """True once, on the failing process, at ``t`` ≥ duration / 3."""
        if armed[0] and t >= duration / 3:
            armed[0] = False
            return True
        return False

    if where == "jacobian":
        flow.stepper.fail_hook = lambda t, h, iteration: iteration == 1 and fails(t)
    else:
        equations, update = flow.system.eq, flow.system.eq.update

        def failing_update(x, state, dx):
            if fails(flow.stepper.time):
                raise FloatingPointError("overflow in the update (forced by a test)")
            return update(x, state, dx)

        equations.update = failing_update
    report = flow.update(duration)
    saturation = flow.get_value("saturation")
    if parallel.is_first():
        np.save(output, np.concatenate([saturation, [report.cuts,
                                                     report.newton_iterations]]))
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
