"""Runs on several processes (``mpirun -n N``) against one process: the same fields
(the lattice's solves distributed over PETSc/MPI, 1e-10 relative with MUMPS), the same
fracture sequence, the flow within its Newton tolerance and its mass balance at rounding
as on one process; bad input refused once with exit 2 on every process; a run stopped and resumed
under mpirun."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from tests.conftest import CASES, ROOT

SCRIPT = ROOT / "tests" / "mpi_case.py"
PRISM = (CASES / "uniaxial_tension_3d.yaml", ["grid.l_m=0.009", "time.output_interval=30"])
CRACK = (CASES / "fluid_driven_crack.yaml", ["grid.l_m=0.012"])
#: the mass balance error (relative to the larger of the mass change and the inflow) of
#: an exactly conservative scheme: rounding (1e-12 to 1e-13 measured)
MASS_ROUNDING = 1e-10
#: fields the flow computes (a Newton iteration: equal within its tolerance)
FLOW_FIELDS = {"liquid_pressure", "fracture_liquid_pressure", "mass_balance_error_water"}


def _mpirun(n: int) -> list[str]:
    mpirun = shutil.which("mpirun")
    assert mpirun is not None, "mpirun (Open MPI, a dependency of python3-dolfinx) is missing"
    root = ["--allow-run-as-root"] if os.geteuid() == 0 else []
    return [mpirun, *root, "--oversubscribe", "-n", str(n)]


def _run(command: list, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMPI_MCA_rmaps_base_oversubscribe": "1"}
    # stdin closed: mpirun forwards its stdin to the first process, and a pytest-xdist
    # worker's stdin is its channel to the controller
    return subprocess.run([str(c) for c in command], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT, env=env, stdin=subprocess.DEVNULL)


def _case_run(case, out, n: int):
    """Results and fracture events of ``case`` on ``n`` processes (1: no launcher)."""
    path, overrides = case
    launcher = _mpirun(n) if n > 1 else []
    r = _run([*launcher, sys.executable, SCRIPT, path, out, *overrides])
    assert r.returncode == 0, r.stdout + r.stderr
    return xr.load_dataset(out), np.load(out.with_suffix(".events.npy"))


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The reference runs on one process, once for the module."""
    d = tmp_path_factory.mktemp("serial")
    return {"prism": _case_run(PRISM, d / "prism.nc", 1),
            "crack": _case_run(CRACK, d / "crack.nc", 1)}


def _differences(a: xr.Dataset, b: xr.Dataset) -> dict[str, float]:
    """max |a − b| / max |a| of every numeric variable (:func:`coupler.results.differences`)."""
    from coupler.results import differences

    return differences(a, b)


def _same_events(a: np.ndarray, b: np.ndarray) -> None:
    assert a.shape == b.shape and a.shape[0] > 0
    np.testing.assert_array_equal(a[:, 1:], b[:, 1:])       # (element, tooth), in order
    np.testing.assert_allclose(a[:, 0], b[:, 0], rtol=1e-10, atol=0.0)


@pytest.mark.parametrize("n", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_prism_in_tension_on_several_processes_is_the_one_process_run(serial, tmp_path, n):
    """The 3-D prism through its softening (280 fracture events): every field at every
    output time within 1e-10 of one process, the same events in the same order."""
    ref, ref_events = serial["prism"]
    res, events = _case_run(PRISM, tmp_path / "p.nc", n)
    worst = _differences(ref, res)
    assert worst and max(worst.values()) < 1e-10, worst
    _same_events(ref_events, events)
    assert res.attrs["status"] == "completed"
    assert (int(ref.attrs["processes"]), int(res.attrs["processes"])) == (1, n)


def test_fluid_driven_crack_on_two_processes_is_the_one_process_run(serial, tmp_path):
    """The coupled case (Richards flow in the matrix and the crack, the lattice cracking
    under the fluid's push): the lattice's fields within 1e-10, the flow's within what
    its Newton tolerance leaves (1e-8 of the pressure scale), the same events, and a
    mass balance error at rounding on both."""
    ref, ref_events = serial["crack"]
    res, events = _case_run(CRACK, tmp_path / "c.nc", 2)
    worst = _differences(ref, res)
    solid = {k: v for k, v in worst.items() if k not in FLOW_FIELDS}
    assert max(solid.values()) < 1e-10, solid
    assert worst["liquid_pressure"] < 1e-8 and worst["fracture_liquid_pressure"] < 1e-8
    _same_events(ref_events, events)
    for run in (ref, res):      # water conserved to rounding on 1 process and on 2
        assert np.abs(run["mass_balance_error_water"]).max() < MASS_ROUNDING


def test_fluid_driven_crack_with_its_flow_in_regions_is_the_one_process_run(tmp_path):
    """The fluid-driven crack with its flow's Newton systems on PETSc (GMRES): each of
    two processes holds the flow on its region, made again at each change of the
    fracture cells; the same events, the fields within 1e-8 (GMRES stops at 1e-10 of
    the residual), the mass balance error at rounding."""
    case = (CRACK[0], [*CRACK[1], "flow.solver.type=iterative"])
    ref, ref_events = _case_run(case, tmp_path / "one.nc", 1)
    res, events = _case_run(case, tmp_path / "two.nc", 2)
    worst = _differences(ref, res)
    del worst["mass_balance_error_water"]
    assert max(worst.values()) < 1e-8, worst
    _same_events(ref_events, events)
    assert np.abs(res["mass_balance_error_water"]).max() < MASS_ROUNDING


@pytest.mark.parametrize("n", [2, pytest.param(3, marks=pytest.mark.slow)])
def test_mirror_images_and_closing_cracks_on_several_processes(tmp_path, n):
    """The bar of tests/test_closure.py (a regular grid: its mirror-image elements tie,
    its end elements are sheared with a normal force that is rounding) dried until it
    cracks, wetted until its crack closes: the same events and every field within
    1e-10 on ``n`` processes as on one (ties go to the smaller element index, a normal
    force within 1e-9 of the resultant is none, whatever the rounding of the solve)."""
    from tests.test_closure import WETTED_BAR

    case = tmp_path / "bar.yaml"
    case.write_text(WETTED_BAR)
    bar = (case, ["mechanics.crack_closure=true"])
    ref, ref_events = _case_run(bar, tmp_path / "one.nc", 1)
    res, events = _case_run(bar, tmp_path / "many.nc", n)
    worst = _differences(ref, res)
    assert max(worst.values()) < 1e-10, worst
    _same_events(ref_events, events)
    assert "crack_closures = 4" in res.attrs["mechanics_statistics"]


@pytest.mark.parametrize("contact", ["elements", "nodes"])
def test_a_coulomb_base_slides_alike_on_two_processes(contact, tmp_path):
    """The pressed block of tests/test_friction.py sheared to and fro (its 16 Coulomb
    contacts, at its base's elements or nodes, slide, stick and slide back, each switch
    an event): every field within 1e-10 on two processes as on one, the same slips and
    sticks."""
    from tests.test_friction import C, THERE_AND_BACK, _block

    case = tmp_path / "block.yaml"
    case.write_text(_block(contact, c=C, friction=", interface_friction: 0.5", p=5.0e3,
                           ux=THERE_AND_BACK))
    ref, _ = _case_run((case, []), tmp_path / "one.nc", 1)
    res, _ = _case_run((case, []), tmp_path / "two.nc", 2)
    worst = _differences(ref, res)
    assert max(worst.values()) < 1e-10, worst
    for ds in (ref, res):
        assert "contact_slips = 32, contact_sticks = 16" in ds.attrs["mechanics_statistics"]


@pytest.mark.parametrize("solver", [["flow.solver.type=direct", "grid.l_m=0.0068"],
                                    pytest.param(["flow.solver.type=iterative",
                                                  "flow.solver.preconditioner=hypre"],
                                                 marks=pytest.mark.slow),
                                    pytest.param(["flow.solver.type=iterative",
                                                  "flow.solver.preconditioner=ilu"],
                                                 marks=pytest.mark.slow)],
                         ids=["mumps", "gmres-boomeramg", "gmres-bjacobi-ilu"])
def test_richards_flow_on_two_processes_is_the_one_process_run(tmp_path, solver):
    """3-D Richards infiltration with its Newton systems distributed over two processes
    (MUMPS on 2 240 unknowns, GMRES with BoomerAMG, or block-Jacobi ILU(0) where one
    process has ILU(0)): the fields within 1e-8 of one process (GMRES stops at 1e-10 of
    the residual), the mass balance error at rounding on both."""
    case = (CASES / "infiltration_voronoi.yaml", solver)
    ref, _ = _case_run(case, tmp_path / "one.nc", 1)
    res, _ = _case_run(case, tmp_path / "two.nc", 2)
    worst = _differences(ref, res)
    assert worst["saturation"] < 1e-8 and worst["liquid_pressure"] < 1e-8, worst
    for run in (ref, res):
        assert np.abs(run["mass_balance_error_water"]).max() < MASS_ROUNDING


def test_two_phase_flow_in_regions_stops_and_resumes_on_two_and_on_one(tmp_path):
    """Two-phase imbibition with its Newton systems on PETSc: each of two processes
    holds the flow on its own cells and ghosts; stopped after two steps, its restart
    file (the regions put together) resumes on two processes and on one to the
    one-process run's fields within 1e-8 (GMRES stops at 1e-10 of the residual), the
    mass balance at rounding."""
    path, sets = CASES / "imbibition_column.yaml", ["flow.solver.type=iterative"]
    ref, _ = _case_run((path, sets), tmp_path / "one.nc", 1)
    out = tmp_path / "two.nc"
    run = [sys.executable, "-m", "coupler.cli", "run", path, "-o", out, "--progress",
           "none", *sum((["--set", s] for s in sets), [])]
    r = _run([*_mpirun(2), *run, "--max-steps", "2"])
    assert r.returncode == 0 and "stopped at t = 1800 s" in r.stdout, r.stdout + r.stderr
    restart = out.with_name(out.name + ".restart")
    copy = tmp_path / "copy.nc"
    shutil.copy(out, copy)
    shutil.copy(restart, copy.with_name(copy.name + ".restart"))
    r = _run([*_mpirun(2), *run, "--resume"])
    assert r.returncode == 0, r.stdout + r.stderr
    run[run.index(out)] = copy
    r = _run([*run, "--resume"])
    assert r.returncode == 0, r.stdout + r.stderr
    for resumed in (out, copy):
        res = xr.load_dataset(resumed)
        worst = _differences(ref, res)
        assert worst["saturation"] < 1e-8 and worst["gas_pressure"] < 1e-8, worst
        for c in ("water", "air"):
            assert np.abs(res[f"mass_balance_error_{c}"]).max() < MASS_ROUNDING


@pytest.mark.parametrize("where", ["jacobian", "update"])
def test_a_newton_iteration_failing_on_one_process_cuts_the_step_on_all(tmp_path, where):
    """Richards flow in regions on two processes (GMRES with BoomerAMG), one Newton
    iteration failing on the second process alone (its Jacobian, or a floating-point
    error in its update): both cut the step together and go on (no process waits on a
    collective call the other left), to the fields of one process where the same
    iteration fails, within 1e-8, with the same one cut and the same Newton
    iterations."""
    runs = []
    for n, failing in ((1, 0), (2, 1)):
        out = tmp_path / f"{n}.npy"
        launcher = _mpirun(n) if n > 1 else []
        r = _run([*launcher, sys.executable, ROOT / "tests" / "mpi_cut_step.py",
                  CASES / "infiltration_voronoi.yaml", out, failing, where, 300.0,
                  "flow.solver.type=iterative"], timeout=120)
        assert r.returncode == 0, r.stdout + r.stderr
        runs.append(np.load(out))
    (one, two), cells = runs, runs[0].size - 2
    assert one[cells] == two[cells] == 1                      # one cut on each
    assert one[cells + 1] == two[cells + 1]                    # Newton iterations
    assert np.abs(two[:cells] - one[:cells]).max() < 1e-8 * np.abs(one[:cells]).max()


def test_bad_input_is_refused_once_with_exit_2_on_every_process(write_case):
    """A bad key, and a command that runs on one process only: exit 2, one message."""
    bad = write_case("grid: {type: column, length: -1, cells: 10}\ntime: {end: 1, step: 1}\n"
                     "flow: {model: prescribed, fields: {saturation: 1.0}}\n")
    for args in (["run", bad, "-o", bad.with_suffix(".nc")], ["schema"]):
        r = _run([*_mpirun(2), sys.executable, "-m", "coupler.cli", *args])
        assert r.returncode == 2, r.stdout + r.stderr
        assert r.stderr.count("error:") == 1, r.stderr
    assert not bad.with_suffix(".nc").exists()


def test_a_run_stopped_under_mpirun_resumes_under_mpirun(serial, tmp_path):
    """``--max-steps`` stops every process at the same step, with one restart file;
    ``--resume`` goes on from it to the one-process results."""
    ref, _ = serial["prism"]
    out = tmp_path / "s.nc"
    base = [*_mpirun(2), sys.executable, "-m", "coupler.cli", "run", PRISM[0], "-o", out,
            "--progress", "none", *sum((["--set", s] for s in PRISM[1]), [])]
    r = _run([*base, "--max-steps", "40"])
    assert r.returncode == 0 and "stopped at t = 80 s" in r.stdout, r.stdout + r.stderr
    assert out.with_name(out.name + ".restart").exists()
    r = _run([*base, "--resume"])
    assert r.returncode == 0 and r.stdout.count("completed:") == 1, r.stdout + r.stderr
    worst = _differences(ref, xr.load_dataset(out))
    assert max(worst.values()) < 1e-10, worst


def test_a_failure_of_the_first_process_alone_is_raised_on_every_process():
    """``on_first`` (what only the first process does: write the results, take the
    lock): the first's failure is raised on the others too, as a failure of the same
    kind with its message, and its result is the first's there."""
    code = ("import sys\n"
            "from coupler import parallel\n"
            "from coupler.schema import CaseError\n"
            "def write():\n"
            "    raise CaseError('-o', 'cannot write out.nc: No space left on device')\n"
            "try:\n"
            "    parallel.on_first(write)\n"
            "except CaseError as exc:\n"
            "    sys.stdout.write(f'{parallel.rank()} raised {exc}\\n')\n"
            "agreed = parallel.first_says(parallel.rank() + 7)\n"
            "sys.stdout.write(f'{parallel.rank()} agreed {agreed}\\n')\n")
    r = _run([*_mpirun(2), sys.executable, "-c", code])
    assert r.returncode == 0, r.stdout + r.stderr
    for rank in (0, 1):
        assert f"{rank} raised -o: cannot write out.nc: No space left on device" in r.stdout
        assert f"{rank} agreed 7" in r.stdout


@pytest.mark.slow
def test_a_run_started_on_one_process_resumes_on_two(serial, tmp_path):
    """A restart file holds the whole state: one process stops after 40 steps, two
    go on from its restart file to the uninterrupted run's results."""
    ref, _ = serial["prism"]
    out = tmp_path / "r.nc"
    run = [sys.executable, "-m", "coupler.cli", "run", PRISM[0], "-o", out, "--progress",
           "none", *sum((["--set", s] for s in PRISM[1]), [])]
    r = _run([*run, "--max-steps", "40"])
    assert r.returncode == 0 and "stopped at t = 80 s" in r.stdout, r.stdout + r.stderr
    r = _run([*_mpirun(2), *run, "--resume"])
    assert r.returncode == 0, r.stdout + r.stderr
    worst = _differences(ref, xr.load_dataset(out))
    assert max(worst.values()) < 1e-10, worst

