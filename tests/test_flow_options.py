"""Benchmark-style flow options: constant water properties, incompressible water from a
saturated start, retention and relative permeability as tables and Brooks–Corey, a
minimum liquid relative permeability."""
import numpy as np
import pytest

from coupler import CaseError, RunFailed, load_case, load_text, prepare, run
from coupler.results import open_results
from flow.constitutive import BrooksCorey, PermeabilityTable, RetentionTable, VanGenuchten
from tests.conftest import CASES

RHO, G = 1000.0, 9.81


def test_drainage_to_the_static_profile_with_benchmark_water(tmp_path):
    """cases/drainage_column.yaml: incompressible water of constant density and the
    exact van Genuchten curve, from a saturated start, drains to the static profile
    S(z) = S_vG(−ρ g z) (zero head gradient above the water table) to 1e-10, no step
    below the minimum, the water balance closed; on the pressure alone it stalls at
    its first step."""
    out = tmp_path / "d.nc"
    outcome = run(load_case(CASES / "drainage_column.yaml"), out)
    assert outcome.status == "completed"
    ds = open_results(out)
    vg = VanGenuchten(P0=5000.0, lam=0.5, S_lin=1.0, S_lr=0.05)
    z = ds.x.values[:, 2]
    np.testing.assert_allclose(ds.saturation.values[-1], vg.saturation(-RHO * G * z),
                               atol=1e-10)
    assert abs(float(ds.mass_balance_error_water.values[-1])) < 1e-8
    drained = 0.4 * RHO * float(np.sum(ds.volume.values * (1 - ds.saturation.values[-1])))
    assert -float(ds.inflow_water_table_water.values[-1]) == pytest.approx(drained, rel=1e-8)
    with pytest.raises(RunFailed, match="fell below the minimum"):
        run(load_case(CASES / "drainage_column.yaml",
                      ["flow.primary_variable=pressure", "time.end=86400"]),
            tmp_path / "p.nc")


def test_constant_water_properties_set_the_hydrostatic_gradient(tmp_path):
    """A saturated column held at its base, ρ given: P_l(z) = P_b + ρ g (z_b − z) to
    1e-9 of the pressure difference, for ρ = 1000 and 1200 kg/m³."""
    for rho in (1000.0, 1200.0):
        case = load_case(CASES / "drainage_column.yaml",
                         [f"flow.fluid.density={rho}", "flow.initial.saturation=null",
                          "flow.initial.liquid_pressure=2.0e5",
                          "flow.boundaries.water_table.liquid_pressure=2.0e5",
                          "time.end=864000"])
        setup = prepare(case)
        setup.flow.update(864000.0)
        z = setup.grid.x[:, 2]
        P = setup.flow.get_value("liquid_pressure")
        np.testing.assert_allclose(P, 2.0e5 - rho * G * z, atol=1e-9 * rho * G)


def test_brooks_corey_and_tables_invert_and_interpolate_as_stated():
    bc = BrooksCorey(P_e=2000.0, lam=2.0, S_lr=0.1)
    S = np.linspace(0.15, 0.999, 50)
    np.testing.assert_allclose(bc.saturation(bc.capillary_pressure(S)), S, rtol=1e-12)
    assert bc.saturation(np.array([-1999.0, 0.0])).tolist() == [1.0, 1.0]   # air entry
    assert float(bc.capillary_pressure(np.array([0.55]))[0]) == pytest.approx(-2000 * 0.5 ** -0.5)
    table = RetentionTable((0.2, 0.6, 1.0), (-1e5, -1e4, 0.0))
    assert float(table.capillary_pressure(np.array([0.4]))[0]) == pytest.approx(-5.5e4)
    assert float(table.saturation(np.array([-5.5e4]))[0]) == pytest.approx(0.4)
    assert table.capillary_pressure(np.array([0.0, 1.5])).tolist() == [-1e5, 0.0]  # held
    kr = PermeabilityTable((0.2, 1.0), (0.0, 1.0))
    assert float(kr.liquid(np.array([0.6]))[0]) == pytest.approx(0.5)
    assert float(kr.gas(np.array([0.6]))[0]) == pytest.approx(0.5)          # 1 − k_rl


@pytest.mark.parametrize("law, words", [
    ("capillary_pressure: {model: table, saturation: [0.2, 0.1], capillary_pressure: "
     "[-1e5, 0]}", "flow.capillary_pressure: the saturations must increase strictly"),
    ("capillary_pressure: {model: table, saturation: [0.2, 1.0], capillary_pressure: "
     "[0, -1e5]}", "flow.capillary_pressure: the capillary pressures must increase strictly"),
    ("capillary_pressure: {model: table, saturation: [0.2, 1.0], capillary_pressure: "
     "[-1e5, 10]}", "must be ≤ 0"),
    ("relative_permeability: {model: table, saturation: [0.2, 1.0], liquid: [0.5, 0.1]}",
     "flow.relative_permeability: the liquid values must increase"),
    ("relative_permeability: {model: table, saturation: [0.2, 1.0], liquid: [0.0, 1.5]}",
     "the liquid values must lie in [0, 1]")])
def test_tables_that_are_not_monotonic_are_bad_input(cli, write_case, law, words):
    code, _, err = cli("validate", write_case(_richards(law)))
    assert code == 2 and words in err, err


def _richards(law: str) -> str:
    laws = {"capillary_pressure": "capillary_pressure: {model: van_genuchten, P0: 1.0e4, "
                                  "lambda: 0.5}",
            "relative_permeability": "relative_permeability: {model: van_genuchten_mualem, "
                                     "lambda: 0.5}"}
    laws[law.split(":")[0]] = law
    return f"""
grid: {{type: column, length: 1.0, cells: 10}}
time: {{end: 3600, step: 3600}}
flow:
  model: richards
  material: {{porosity: 0.4, permeability: 1e-12}}
  {laws["capillary_pressure"]}
  {laws["relative_permeability"]}
  initial: {{saturation: 0.5}}
"""


def test_minimum_liquid_relative_permeability_floors_the_law():
    case = load_text(_richards("relative_permeability: {model: brooks_corey, lambda: 2.0, "
                               "S_lr: 0.1, minimum_liquid: 1.0e-4}"))
    setup = prepare(case)
    kr = setup.flow.relperm
    assert float(kr.liquid(np.array([0.1]))[0]) == 1.0e-4        # floored at residual
    assert float(kr.liquid(np.array([1.0]))[0]) == pytest.approx(1.0)
    with pytest.raises(CaseError, match="minimum_liquid"):
        load_text(_richards("relative_permeability: {model: corey, minimum_liquid: 1.5}"))
