"""Restart files (coupler.restart): a run stopped or killed part-way, resumed from its
restart file, ends where the uninterrupted run ends: the same fracture events, element
by element, and the same fields (to round-off where the lattice is factorised afresh
inside a step)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import run_to_end
from coupler import load_text, prepare, restart, run
from coupler import runloop as runner
from coupler.post import describe
from coupler.restart import restart_path
from coupler.results import open_results

# a layer on a sheet that slides above τ_y: all its cracks in one coupling step (the
# drying disk's cascade in small), the slip caps checked between the events; its
# strength varies by ±5 % without symmetry, so no two elements tie for the next event
# (on the regular grid, mirror images did, and round-off that differs from one machine
# to the next picked between them)
SLIDING_LAYER = """
grid: {type: regular, size: [0.06, 0.06, 0.01], cells: [12, 12, 4]}
time: {end: 4.0, step: 1.0}
flow: {model: prescribed, fields: {saturation: "1 - 2.0e-3 * t"}}
mechanics:
  model: rbsn
  material:
    youngs_modulus: 1.0e6
    fracture_energy: 1.0
    tensile_strength: "1.5e3 * (1 + 0.05 * sin(4.0e4 * x * y + 313 * x + 171 * y + 97 * z))"
    teeth: 2
  coupling: {swelling_coefficient: 0.358}
  supports:
    base: {surface: bottom, nodes: "z < 0.002", bond: unbreakable, interface_yield: 600.0}
post: {cracks: true, crack_surface: top}
"""


def _figures():
    """scripts/desiccation_figures.py, as a module."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "desiccation_figures.py"
    spec = importlib.util.spec_from_file_location("desiccation_figures", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class _Killed(BaseException):
    """A kill: nothing of the run's own clean-up after it counts."""


class _CutShort:
    """A progress display that stops the run at the ``at``-th fracture event of a step:
    by asking (as Ctrl-C), or by a kill."""

    def __init__(self, at: int, kill: bool):
        self.at, self.kill = at, kill
        self.stop = runner.StopToken()

    def start(self, end):
        pass

    def note(self, t, text):
        if f"{self.at} fracture events" in text:
            if self.kill:
                raise _Killed
            self.stop.request()

    def step(self, *args):
        pass

    def finish(self, outcome):
        pass


def _same_run(a, b, rtol):
    for name in a.data_vars:
        if a[name].dtype.kind == "f" and name != "wall_time":
            np.testing.assert_allclose(b[name].values, a[name].values, rtol=rtol,
                                       atol=rtol * float(np.nanmax(np.abs(a[name].values))
                                                         if a[name].size else 0.0),
                                       err_msg=name)


@pytest.mark.parametrize("how", ["stopped", "killed"])
@pytest.mark.slow
def test_a_run_cut_short_inside_its_cascade_resumes_to_the_same_cracks(tmp_path, how):
    """Stopped (a stop asked for: the restart file is written at the next point between
    two events) or killed (``restart_every: 0``: one at every such point) inside the
    step that holds all 72 fracture events, the resumed run breaks the same elements
    through the same teeth in the same order, and ends with the fields of the
    uninterrupted run within 1e-9 (the lattice is factorised afresh where it resumes,
    not updated event by event)."""
    full = prepare(load_text(SLIDING_LAYER))
    run_to_end(full.case, tmp_path / "full.nc", setup=full)
    ev = full.mechanics.events
    assert len(ev) > 50 and len({int(e[0]) for e in ev}) == 1     # one step's cascade

    out = tmp_path / "cut.nc"
    extra = ["output.restart_every=0"] if how == "killed" else []
    cut = prepare(load_text(SLIDING_LAYER, extra))
    if how == "killed":
        with pytest.raises(_Killed):
            run(cut.case, out, setup=cut, progress=_CutShort(50, kill=True))
    else:
        shows = _CutShort(25, kill=False)
        outcome = run(cut.case, out, setup=cut, progress=shows, stop=shows.stop)
        assert outcome.status == "interrupted" and "--resume" in outcome.message
        assert "inside the coupling step from t = 2 s, after its fracture event 25" \
            in outcome.message
        text = describe(out)           # where it stands, read from the restart file
        assert "restart file: cut.nc.restart" in text
        assert ("inside the coupling step from t = 2 s (1 s), after its fracture event 25 "
                "(25 in the run)") in text
    state = restart.read(restart_path(out))
    inside = state["mechanics"]["in_step"]
    assert state["step_dt"] == 1.0 and inside["broken"] == (25 if how == "stopped" else 49)
    assert len(state["mechanics"]["events"]) == inside["broken"]
    if how == "stopped":     # the cracks so far, from the lattice restored from the file,
        so_far = _figures().so_far(out, tmp_path / "so_far.png")   # are its events' breaks
        # (this soft layer stores nearly G_F at its peak: one event takes an element through)
        assert so_far["broken"] == len({e[1] for e in state["mechanics"]["events"]}) == 25
        assert "after its fracture event 25" in so_far["where"]

    if how == "killed":          # killed again inside the resumed step: its restart
        twice = prepare(load_text(SLIDING_LAYER, extra))  # file stands in that step too
        with pytest.raises(_Killed):
            run(twice.case, out, setup=twice, resume=True, progress=_CutShort(50, kill=True))
        state = restart.read(restart_path(out))
        assert (state["t"], state["step_dt"], state["n_times"]) == (2.0, 1.0, 3)
    again = prepare(load_text(SLIDING_LAYER, extra))
    outcome = run(again.case, out, setup=again, resume=True)
    assert outcome.status == "completed" and not restart_path(out).exists()
    assert [e[1:3] for e in again.mechanics.events] == [e[1:3] for e in ev]
    a, b = open_results(tmp_path / "full.nc"), open_results(out)
    assert "inside a coupling step" in b.attrs["resumed"]
    text = describe(out)
    assert "restart file" not in text and f"resumed {b.attrs['resumed']}" in text
    assert b.sizes["time"] == a.sizes["time"]
    _same_run(a, b, 1e-9)
    assert float(b.mean_crack_spacing) == pytest.approx(float(a.mean_crack_spacing), rel=1e-12)


def test_the_cracks_so_far_of_a_file_still_being_written_are_refused(tmp_path):
    """``desiccation_figures.py --so-far`` on a results file that a run holds open (its
    HDF5 lock): exit 2 with the reason and the way to read it, not a traceback."""
    import subprocess
    import sys

    import h5py

    path = tmp_path / "running.nc"
    with h5py.File(path, "w") as f:
        f["x"] = np.arange(3)
    script = Path(__file__).resolve().parents[1] / "scripts" / "desiccation_figures.py"
    with h5py.File(path, "a"):                    # a writer holds the file
        r = subprocess.run([sys.executable, script, "--so-far", path, "--out", tmp_path],
                           capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "is open for writing" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_a_run_stopped_between_steps_resumes_exactly(tmp_path):
    """Stopped at the end of a step, the resumed run is the uninterrupted run to the
    last bit: the state restored is the state it left."""
    from test_cracks import _weak_corner_layer

    class StopAfter(_CutShort):
        def __init__(self, n):
            super().__init__(0, False)
            self.n = n

        def step(self, *args):
            self.n -= 1
            if self.n == 0:
                self.stop.request()

    longer = ["time.end=8.0"]
    full = prepare(_weak_corner_layer("top", overrides=longer))
    run_to_end(full.case, tmp_path / "full.nc", setup=full)
    part = prepare(_weak_corner_layer("top", overrides=longer))
    shows = StopAfter(5)
    outcome = run(part.case, tmp_path / "part.nc", setup=part, progress=shows, stop=shows.stop)
    assert outcome.status == "interrupted" and outcome.n_outputs == 6
    assert "written at t = 5 s, between two coupling steps" in describe(tmp_path / "part.nc")
    again = prepare(_weak_corner_layer("top", overrides=longer))
    assert run(again.case, tmp_path / "part.nc", setup=again, resume=True).status == "completed"
    assert again.mechanics.events == full.mechanics.events
    _same_run(open_results(tmp_path / "full.nc"), open_results(tmp_path / "part.nc"), 0.0)


@pytest.mark.slow
def test_resume_refuses_a_missing_or_foreign_restart_file(tmp_path, write_case, cli):
    """``coupler run --resume``: no restart file, one that another case (other --set
    values) wrote, one whose results file lacks a variable asked for, or one without its
    results file, is bad input (exit 2) that says so."""
    case = write_case(SLIDING_LAYER)
    out = tmp_path / "r.nc"
    code, _, err = cli("run", case, "-o", out, "--resume", "--progress", "none")
    assert code == 2 and "no restart file" in err
    setup = prepare(load_text(SLIDING_LAYER, ["output.variables=[damage]"]))
    shows = _CutShort(25, kill=False)
    run(setup.case, out, setup=setup, progress=shows, stop=shows.stop)
    assert restart_path(out).exists()
    code, _, err = cli("run", case, "-o", out, "--resume", "--set", "time.end=3.0",
                       "--progress", "none")
    assert code == 2 and "another case" in err
    code, _, err = cli("run", case, "-o", out, "--resume", "--progress", "none")
    assert code == 2 and "and not saturation" in err     # every variable, asked for now
    out.unlink()                                   # the results it goes on from
    code, _, err = cli("run", case, "-o", out, "--resume", "--progress", "none")
    assert code == 2 and "is not there" in err
