"""Results files: contract names, `info`, `export` round trip, `plot`, interruption."""
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from coupler.contract import check_file
from coupler.results import open_results
from tests.conftest import MINIMAL_CASE, ROOT

CHECK = ROOT.parent / "shared" / "tools" / "check_results.py"


def test_run_writes_contract(write_case, cli, tmp_path):
    out = tmp_path / "r.nc"
    code, stdout, err = cli("run", write_case(), "-o", out, "--progress", "none")
    assert code == 0, err
    ds = open_results(out)
    assert ds.attrs["status"] == "completed"
    assert "prescribed" in ds.attrs["case"] and ds.attrs["software_version"]
    np.testing.assert_allclose(ds["time"].values, [0, 21600, 43200, 64800, 86400])
    assert ds["x"].dims == ("node", "dim") and ds["x"].attrs["units"] == "m"
    assert ds["element_nodes"].dims == ("element", "two")
    assert ds["saturation"].dims == ("time", "node")
    assert [str(p) for p in ds["probe"].values] == ["P1"]
    # S = 0.65 + 0.35 t / 1 d, uniform: the last output is fully saturated
    np.testing.assert_allclose(ds["saturation"].values[-1], 1.0, rtol=1e-14)
    for name in ("saturation", "gas_pressure", "liquid_pressure", "x", "volume", "area"):
        assert "long_name" in ds[name].attrs and "units" in ds[name].attrs
    assert check_file(out) == []            # the project's own contract check
    if CHECK.is_file():                      # and the shared tool, where it is beside us
        r = subprocess.run([sys.executable, CHECK, out], capture_output=True, text=True)
        assert r.returncode == 0, r.stdout + r.stderr


def test_info_and_export_round_trip(write_case, cli, tmp_path):
    import meshio

    out = tmp_path / "r.nc"
    assert cli("run", write_case(), "-o", out, "--progress", "none")[0] == 0
    code, text, err = cli("info", out)
    assert code == 0, err
    assert "status: completed" in text and "5 output times, 0 … 86400 s" in text
    assert ", on 1 process\n" in text           # the run's MPI processes
    assert "P1 at (0.01, 0.01, 0.015) m, node 7: saturation = 1" in text

    xdmf = tmp_path / "sub" / "r.xdmf"
    code, _, err = cli("export", out, "-o", xdmf)
    assert code == 0, err
    ds = open_results(out)
    with meshio.xdmf.TimeSeriesReader(xdmf) as reader:
        points, cells = reader.read_points_cells()
        np.testing.assert_allclose(points, ds["x"].values)
        np.testing.assert_array_equal(cells[0].data, ds["element_nodes"].values)
        assert reader.num_steps == ds.sizes["time"]
        for k in range(reader.num_steps):
            t, point_data, cell_data = reader.read_data(k)
            assert t == pytest.approx(ds["time"].values[k])
            np.testing.assert_allclose(point_data["saturation"], ds["saturation"].values[k])
            np.testing.assert_allclose(cell_data["permeability"][0],
                                       ds["permeability"].values[k])


def test_plot_writes_png(write_case, cli, tmp_path):
    out = tmp_path / "r.nc"
    assert cli("run", write_case(), "-o", out, "--progress", "none")[0] == 0
    code, _, err = cli("plot", out, "-o", tmp_path / "f.png", "--var", "saturation")
    assert code == 0, err
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, _, err = cli("plot", out, "--var", "nonsense")
    assert code == 2 and "unknown variable 'nonsense'" in err
    code, _, err = cli("plot", out, "--probe", "P9")
    assert code == 2 and "unknown probe 'P9'" in err


def test_info_missing_file(cli, tmp_path):
    code, _, err = cli("info", tmp_path / "none.nc")
    assert code == 2 and "results file not found" in err


def test_failed_run_keeps_results(write_case, cli, tmp_path):
    """Saturation leaves [0, 1] after 1.5 days: exit 1, the earlier outputs kept."""
    case = write_case(MINIMAL_CASE.replace("time: {end: 86400,", "time: {end: 172800,"))
    out = tmp_path / "r.nc"
    code, _, err = cli("run", case, "-o", out, "--progress", "none")
    assert code == 1
    assert "failed at t = 86400 s" in err and "outside [0, 1]" in err
    ds = open_results(out)
    assert ds.attrs["status"].startswith("failed")
    np.testing.assert_allclose(ds["time"].values, [0, 21600, 43200, 64800, 86400])


# A case slow enough to interrupt: many coupling steps between output times.
SLOW_CASE = """
grid: {type: regular, size: [1, 1, 1], cells: [30, 30, 30]}
time: {end: 1.0e6, step: 1.0, output_interval: 20.0}
flow:
  model: prescribed
  fields:
    saturation: "0.5 + 0.4 * sin(x + y + z + t / 1000) ** 2"
output: {variables: [saturation]}
"""


def _start_slow_run(tmp_path):
    case = tmp_path / "slow.yaml"
    case.write_text(SLOW_CASE)
    out = tmp_path / "slow.nc"
    proc = subprocess.Popen(
        [sys.executable, "-m", "coupler.cli", "run", str(case), "-o", str(out),
         "--progress", "plain"],
        stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=ROOT,
        env={**os.environ, "PYTHONPATH": str(ROOT)})
    written = -1
    for line in proc.stderr:  # wait until three output times after t = 0 are written
        if "written" in line:
            written = int(line.split("output ")[1].split()[0])
            if written >= 3:
                break
    return proc, out, written


def _check_prefix(out, at_least):
    from coupler.expressions import Expression

    ds = open_results(out)
    n = ds.sizes["time"]
    assert n >= at_least + 1
    np.testing.assert_allclose(ds["time"].values, 20.0 * np.arange(n))
    f = Expression("0.5 + 0.4 * sin(x + y + z + t / 1000) ** 2")
    for k in range(n):
        np.testing.assert_allclose(ds["saturation"].values[k],
                                   f.on_points(ds["x"].values, 20.0 * k), rtol=1e-14)
    return ds


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_sigint_keeps_completed_outputs(tmp_path, sig):
    """Ctrl-C or SIGTERM: the run stops at the end of its step, its file closed."""
    proc, out, written = _start_slow_run(tmp_path)
    assert written >= 3, "the run did not report output times"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted at t =" in err
    ds = _check_prefix(out, written)
    assert ds.attrs["status"] == "interrupted"


def test_sigkill_keeps_flushed_outputs(tmp_path):
    """Even a process killed without warning leaves its flushed output times readable."""
    proc, out, written = _start_slow_run(tmp_path)
    assert written >= 3
    proc.kill()
    proc.communicate(timeout=60)
    ds = _check_prefix(out, written)
    assert "status" not in ds.attrs  # never closed


def test_differences_of_two_results_are_relative_to_the_first():
    """coupler.results.differences: max |a − b| / max |a| per numeric variable
    (absolute where a is all zero), 0 for equal values and infinities, inf where the
    NaNs are not in the same places; other variables and those skipped are left out."""
    import xarray as xr

    from coupler.results import differences

    a = xr.Dataset({"u": ("n", [1.0, -4.0, 2.0]), "z": ("n", [0.0, 0.0, 0.0]),
                    "w": ("n", [np.inf, np.nan, 1.0]), "k": ("n", [1, 2, 3]),
                    "t": ("n", [1.0, 2.0, 3.0])})
    b = a.copy(deep=True)
    b["u"][1] = -4.0 + 4.0e-3
    b["z"][0] = 2.0e-12
    b["t"][0] = 5.0
    assert differences(a, b, skip=("t",)) == {"u": pytest.approx(1e-3, rel=1e-9),
                                              "z": pytest.approx(2e-12), "w": 0.0}
    b["w"][1] = 0.0
    assert differences(a, b)["w"] == np.inf and differences(a, b)["t"] == pytest.approx(4 / 3)
