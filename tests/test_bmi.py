"""The BMI adapters (``coupler.bmi``): bmi-tester passes on each registered component,
and two adapters coupled through BMI calls alone reproduce ``coupler run``."""
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml

from coupler.bmi import FlowBmi, MechanicsBmi  # noqa: F401 (named in ADAPTERS)
from coupler.results import open_results
from tests.conftest import CASES, ROOT

BMI_TEST = ROOT / ".venv" / "bin" / "bmi-test"

# (adapter, case, the model it wraps)
ADAPTERS = [("FlowBmi", "wetting_column.yaml", "prescribed"),
            ("FlowBmi", "infiltration_column.yaml", "richards"),
            ("FlowBmi", "swelling.yaml", "two-phase"),
            ("MechanicsBmi", "swelling.yaml", "rbsn"),
            ("MechanicsBmi", "uniaxial_tension_2d.yaml", "rbsn"),
            ("MechanicsBmi", "swelling_continuum.yaml", "continuum")]


@pytest.mark.parametrize("adapter,case,model", ADAPTERS)
def test_bmi_tester_passes(tmp_path, adapter, case, model):
    """``cd DIR && bmi-test coupler.bmi:ADAPTER --root-dir . --config-file CASE`` (DIR
    holding the case file and the base it extends) passes every stage of bmi-tester
    0.5."""
    name = case
    while name:
        shutil.copy(CASES / name, tmp_path / name)
        name = yaml.safe_load((CASES / name).read_text()).get("extends")
    r = subprocess.run([str(BMI_TEST), f"coupler.bmi:{adapter}", "--root-dir", ".",
                        "--config-file", case], cwd=tmp_path, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert "All tests passed" in r.stderr
    bmi = globals()[adapter]()
    bmi.initialize(str(CASES / case))
    assert bmi.get_component_name().endswith(model)


def test_bmi_values_indices_and_pointers():
    """get_value_at_indices and set_value_at_indices address the flat array;
    get_value_ptr is refreshed in place by update and set_value."""
    mech = MechanicsBmi()
    mech.initialize(str(CASES / "swelling.yaml"))
    n = mech.get_grid_node_count(0)
    assert mech.get_var_nbytes("stress") == n * 9 * 8
    assert mech.get_var_location("normal_stress") == "edge"
    assert mech.get_grid_edge_count(0) == n - 1
    edges = mech.get_grid_edge_nodes(0, np.empty(2 * (n - 1), dtype=np.int64))
    np.testing.assert_array_equal(edges.reshape(-1, 2)[:, 1] - edges.reshape(-1, 2)[:, 0],
                                  1)                     # a column: node i to i + 1
    ptr = mech.get_value_ptr("displacement")
    S = mech.get_value("saturation", np.empty(n))
    mech.set_value_at_indices("saturation", np.array([0, 1]), np.array([0.5, 0.6]))
    assert mech.get_value_at_indices("saturation", np.empty(2), np.array([0, 1])).tolist() \
        == [0.5, 0.6]
    assert mech.get_value("saturation", np.empty(n))[2:].tolist() == S[2:].tolist()
    before = ptr.copy()
    mech.update()
    assert mech.get_current_time() == mech.get_time_step()
    assert not np.array_equal(ptr, before)               # the same array, new values
    np.testing.assert_array_equal(ptr, mech.get_value("displacement", np.empty(3 * n)))


@pytest.mark.slow
def test_bmi_coupling_reproduces_coupler_run(tmp_path):
    """examples/bmi_swelling.py (flow and lattice adapters, fields passed by name each
    coupling step, BMI calls only) ends with the stress at P1 of ``coupler run`` to
    1e-9."""
    out = tmp_path / "s.nc"
    r = subprocess.run([str(ROOT / ".venv" / "bin" / "coupler"), "run",
                        str(CASES / "swelling.yaml"), "-o", str(out), "--progress", "none"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    ds = open_results(out)
    p1 = int(ds.probe_node.sel(probe="P1"))
    expected = float(ds.stress.isel(node=p1, time=-1, dim=2, dim2=2))
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "bmi_swelling.py"),
                        str(CASES / "swelling.yaml")], capture_output=True, text=True,
                       timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    got = float(r.stdout.split("stress_zz at P1:")[1].split()[0])
    assert got == pytest.approx(expected, rel=1e-9)
    assert expected == pytest.approx(-5.10e6, rel=1e-3)     # the case's figure
    assert len((ROOT / "examples" / "bmi_swelling.py").read_text().splitlines()) <= 40


def test_bmi_refuses_a_file_without_its_section(tmp_path):
    from coupler.schema import CaseError

    case = tmp_path / "c.yaml"
    case.write_text((CASES / "wetting_column.yaml").read_text())
    with pytest.raises(CaseError, match="mechanics section is missing"):
        MechanicsBmi().initialize(str(case))
