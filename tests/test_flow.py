"""Richards and two-phase flow against analytical solutions, equilibria and balances.

References: Ogata and Banks (1961) for Gardner-soil infiltration (Richards' equation
is linear for Gardner's exponential soil); McWhorter and Sunada (1990), solved as in
Fučík et al. (2007), for counter-current imbibition; Henry's and Kelvin's laws for
equilibria; seed Eq. 15 for evaporation; IAPWS-IF97 and Kell (1975) for water.
"""
import numpy as np
import pytest
from scipy.optimize import fsolve

from coupler import RunFailed, load_case, prepare, run
from coupler.case import load_text
from coupler.results import open_results
from flow import properties as pr
from flow.analytic import gardner_infiltration, mcwhorter_sunada
from flow.constitutive import Corey, Exponential, PowerLaw, VanGenuchten, VanGenuchtenMualem
from tests.conftest import CASES

T25 = 298.15


def assert_balanced(flow, tol=1e-8):
    """Mass change = boundary inflow + sources, per component (the flow issue)."""
    err = flow.mass_balance_error()
    assert np.all(np.abs(err) < tol), err


# ------------------------------------------------------------------ properties
def test_water_properties_match_tables():
    # IAPWS-IF97: boiling at 1 atm at 373.124 K; 3.1699 kPa at 25 °C (IAPWS tables)
    assert pr.saturated_vapour_pressure(373.124) == pytest.approx(101325.0, rel=1e-4)
    assert pr.saturated_vapour_pressure(298.15) == pytest.approx(3169.9, rel=2e-4)
    # Kell (1975): maximum density 999.972 kg/m3 near 4 °C; 997.05 at 25 °C
    assert pr.liquid_density(101325.0, 277.13) == pytest.approx(999.972, abs=2e-3)
    assert pr.liquid_density(101325.0, 298.15) == pytest.approx(997.05, abs=0.02)
    # viscosities at 25 °C: water 0.890 mPa s (IAPWS 2008), air 18.4 µPa s
    assert pr.liquid_viscosity(298.15) == pytest.approx(8.90e-4, rel=0.01)
    assert pr.air_viscosity(298.15) == pytest.approx(1.84e-5, rel=0.01)
    # Wilke's rule returns each pure gas at its ends
    assert pr.gas_viscosity(0.0, T25) == pytest.approx(pr.air_viscosity(T25), rel=1e-12)
    assert pr.gas_viscosity(1.0, T25) == pytest.approx(pr.vapour_viscosity(T25), rel=1e-12)


def test_retention_laws_invert_and_stay_continuous():
    S = np.linspace(0.12, 0.999, 200)
    for law in (VanGenuchten(P0=2e4, lam=0.4, S_lr=0.1), VanGenuchten(2e4, 0.4, 0.1, S_lin=1.0),
                Exponential(alpha=1e-4, S_lr=0.1)):
        np.testing.assert_allclose(law.saturation(law.capillary_pressure(S)), S, rtol=1e-10)
        pc = law.capillary_pressure(S)
        assert np.all(np.diff(pc) > 0) and pc.max() <= 0
    vg = VanGenuchten(P0=2e4, lam=0.4, S_lr=0.1)
    s_lin = 0.1 + 0.9 * 0.99            # the linear end meets the curve there
    assert vg.capillary_pressure(s_lin - 1e-12) == pytest.approx(
        vg.capillary_pressure(s_lin + 1e-12), rel=1e-8)
    assert vg.capillary_pressure(1.0) == 0.0
    assert VanGenuchten(1e6, 0.3, P_max=5e7).capillary_pressure(1e-9) == -5e7


def test_relative_permeabilities_end_points():
    for law in (VanGenuchtenMualem(lam=0.5, S_lr=0.1), Corey(S_lr=0.1, S_gr=0.05),
                PowerLaw(n_l=3, n_g=2, S_lr=0.1)):
        assert law.liquid(1.0) == pytest.approx(1.0) and law.liquid(0.1) == 0.0
        assert law.gas(1.0) == pytest.approx(0.0, abs=1e-15)
        assert law.gas(0.1) == pytest.approx(1.0)
    assert VanGenuchtenMualem(lam=0.5, gas_law="complement").gas(0.6) == pytest.approx(
        1 - VanGenuchtenMualem(lam=0.5).liquid(0.6))


# ---------------------------------------------------------------- Jacobian
_JAC_GRID = "grid: {type: voronoi, sample: {shape: box, size: [0.1, 0.05]}, l_m: 0.01, seed: 3}\n"


@pytest.mark.parametrize("flow_text", [
    """flow:
  model: richards
  material: {porosity: 0.35, permeability: "1e-13 * (1 + 10 * x)"}
  capillary_pressure: {model: van_genuchten, P0: 1.0e4, lambda: 0.45, S_lr: 0.05}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.45, S_lr: 0.05}
  initial: {saturation: "0.3 + 0.5 * x / 0.1"}
  boundaries:
    left: {surface: xmin, type: fixed, saturation: 0.95}
    top: {surface: top, type: evaporation, relative_humidity: 0.5}
""",
    """flow:
  model: two-phase
  material: {porosity: 0.35, permeability: "1e-13 * (1 + 10 * x)"}
  capillary_pressure: {model: van_genuchten, P0: 1.0e4, lambda: 0.45, S_lr: 0.05}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.45, S_lr: 0.05}
  initial: {saturation: "0.3 + 0.5 * x / 0.1", gas_pressure: "1.0e5 + 2e4 * y / 0.05"}
  boundaries:
    left: {surface: xmin, type: fixed, saturation: 0.95, gas_pressure: 1.2e5}
    top: {surface: top, type: evaporation, relative_humidity: 0.5}
"""])
def test_jacobian_is_the_derivative_of_the_residual(flow_text):
    """The differenced Jacobian agrees with central differences of the residual along
    random directions (the assembly of cell, connection and boundary blocks)."""
    case = load_text(_JAC_GRID + "time: {end: 100, step: 100}\n" + flow_text)
    f = prepare(case).flow
    sysm, st = f.system, f.stepper
    x, state, h = st.x, st.state, 50.0
    R, cache = sysm.residual(x, state, st.m, h, h)
    J = sysm.jacobian(x, state, cache, h, h)
    rng = np.random.default_rng(0)
    scale = np.abs(sysm.eq.perturbation(x, state)) * 1e3
    for _ in range(3):
        v = rng.standard_normal(x.shape) * scale
        rp, _ = sysm.residual(x + v, state, st.m, h, h)
        rm, _ = sysm.residual(x - v, state, st.m, h, h)
        fd = (rp - rm).ravel() / 2
        np.testing.assert_allclose(J @ v.ravel(), fd, rtol=1e-4,
                                   atol=1e-4 * np.abs(fd).max())


# ---------------------------------------------------------------- Richards
def gardner_exact(depth, t):
    return gardner_infiltration(depth, t)


def test_richards_infiltration_converges_to_the_exact_solution():
    """Error falls with refinement (space and time together) at the fitted order ≥ 0.8;
    mass balance to 1e-8 in each run."""
    errors, sizes = [], []
    for n in (25, 50, 100, 200):
        case = load_case(CASES / "infiltration_column.yaml",
                         [f"grid.cells={n}", f"flow.time_stepping.maximum={3600.0 / n}",
                          "time.step=7200", "time.output_interval=7200"])
        setup = prepare(case)
        setup.flow.update(7200.0)
        z = setup.grid.x[:, 2]
        S = setup.flow.get_value("saturation")
        errors.append(np.sqrt(np.mean((S - gardner_exact(2.0 - z, 7200.0)) ** 2)))
        sizes.append(2.0 / n)
        assert_balanced(setup.flow)
    order = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert np.all(np.diff(errors) < 0), errors
    assert order >= 0.8, (order, errors)
    assert errors[-1] < 3e-3


@pytest.mark.slow
def test_richards_voronoi_column_matches_the_1d_column():
    """A 3-D Voronoi column (l_m = 10 mm) and the 1-D column of 10 mm cells give the
    same saturation profile along depth within 1 % at every node."""
    vor = prepare(load_case(CASES / "infiltration_voronoi.yaml"))
    vor.flow.update(900.0)
    col = prepare(load_case(CASES / "infiltration_voronoi.yaml",
                            ["grid={type: column, length: 0.6, cells: 60}"]))
    col.flow.update(900.0)
    z1, S1 = col.grid.x[:, 2], col.flow.get_value("saturation")
    z3, S3 = vor.grid.x[:, 2], vor.flow.get_value("saturation")
    ref = np.interp(z3, z1, S1)
    assert np.max(np.abs(S3 - ref) / ref) < 0.01
    assert S3.max() > 0.8 and S3.min() < 0.15          # the front is inside the column
    assert_balanced(vor.flow)
    assert_balanced(col.flow)


def test_porosity_change_between_steps_conserves_mass():
    """Mechanics may change porosity between steps: the water stays, the pressure
    moves (a closed column, no gravity)."""
    case = load_case(CASES / "infiltration_column.yaml",
                     ["grid.cells=10", "flow.boundaries={}", "flow.gravity=0"])
    f = prepare(case).flow
    f.update(60.0)
    m0, p0 = f.mass().copy(), f.get_value("liquid_pressure")
    f.set_value("porosity", f.get_value("porosity") * 0.98)
    f.update(60.0)
    np.testing.assert_allclose(f.mass(), m0, rtol=1e-12)
    assert np.all(f.get_value("liquid_pressure") > p0)      # less pore space: wetter
    # zero permeability stops the flow through the connections
    f.set_value("permeability", np.zeros(f.grid.n_elements))
    s = f.get_value("saturation")
    f.update(600.0)
    np.testing.assert_allclose(f.get_value("saturation"), s, rtol=1e-9)


# --------------------------------------------------------------- two-phase
def mcwhorter_front(t, s_mid, P0=5e3, lam=0.5):
    """Position of saturation ``s_mid`` in McWhorter–Sunada's q_t = 0 solution."""
    S, x = mcwhorter_sunada(t, VanGenuchten(P0=P0, lam=lam, S_lin=1.0),
                            VanGenuchtenMualem(lam=lam), 0.2, 0.9, 0.3, 1e-12,
                            float(pr.liquid_viscosity(T25)), float(pr.gas_viscosity(0.0, T25)))
    return float(np.interp(s_mid, S, x))


def _front(z, S, s_mid):
    i = int(np.flatnonzero(S < s_mid)[0])
    return z[i - 1] + (s_mid - S[i - 1]) * (z[i] - z[i - 1]) / (S[i] - S[i - 1])


@pytest.mark.slow
def test_two_phase_imbibition_matches_mcwhorter_sunada():
    """Front (S = 0.55) within 2 % at 1 mm cells, the error falling with refinement."""
    exact = mcwhorter_front(3600.0, 0.55)
    errs = []
    for n in (75, 150, 300):
        case = load_case(CASES / "imbibition_column.yaml",
                         [f"grid.cells={n}", f"flow.time_stepping.maximum={18.0 * 300 / n}",
                          "time.step=3600"])
        setup = prepare(case)
        setup.flow.update(3600.0)
        errs.append(abs(_front(setup.grid.x[:, 2], setup.flow.get_value("saturation"), 0.55)
                        / exact - 1))
        assert_balanced(setup.flow)
    assert errs[0] > errs[1] > errs[2]
    assert errs[-1] < 0.02, errs


_CLOSED_CELL = """
grid: {type: column, length: 0.02, cells: 2, cross_section: 4.0e-4}
time: {end: 4000, step: 1000}
flow:
  model: two-phase
  material: {porosity: 0.4, permeability: 1.0e-12}
  capillary_pressure: {model: none}
  relative_permeability: {model: corey}
  initial: {saturation: 0.6, gas_pressure: 1.0e5}
  gravity: 0
  sources:
    pump: {position: [0.01, 0.01, 0.005], component: water, rate: "where(t < 1000, RATE, 0)"}
"""


def _closed_cell(rate):
    setup = prepare(load_text(_CLOSED_CELL.replace("RATE", repr(rate))))
    f = setup.flow
    m_w, m_a = f.mass()
    for _ in range(4):
        f.update(1000.0)
    return f, m_w + rate * 1000.0, m_a, 0.4 * setup.grid.volume.sum()


def test_gas_dissolution_reaches_henry_equilibrium():
    """Water pumped into a closed cell compresses the gas and dissolves air in it: the
    end state solves the two mass balances with Henry's law, solved here apart."""
    f, m_w, m_a, pore = _closed_cell(1.0e-6)
    RT, K = pr.R * T25, 1e10
    p_sat = pr.saturated_vapour_pressure(T25)

    def balance(v):
        P_g, S_g = v[0] * 1e5, v[1]
        rho_l = pr.liquid_density(P_g, T25)
        X = pr.dissolved_air_mass_fraction(P_g - p_sat, K)
        w = pore * ((1 - S_g) * rho_l * (1 - X) + S_g * p_sat * pr.M_WATER / RT)
        a = pore * ((1 - S_g) * rho_l * X + S_g * (P_g - p_sat) * pr.M_AIR / RT)
        return [w / m_w - 1, a / m_a - 1]

    P_g, S_g = fsolve(balance, [4.0, 0.09], xtol=1e-13)
    np.testing.assert_allclose(f.get_value("gas_pressure"), P_g * 1e5, rtol=1e-6)
    # without capillarity any split of the gas between the two cells is at rest
    assert 1 - f.get_value("saturation").mean() == pytest.approx(S_g, rel=1e-5)
    x_air = P_g * 1e5 - p_sat
    np.testing.assert_allclose(f.get_value("air_mass_fraction"),
                               pr.dissolved_air_mass_fraction(x_air, K), rtol=1e-6)
    assert np.all(f.get_value("phase_state") == 1)
    assert_balanced(f)


@pytest.mark.slow
def test_gas_disappears_when_all_air_dissolves():
    """Pump in more water: the gas phase disappears (switch to liquid-only) and the
    dissolved air fraction is the cell's air over its fluid mass."""
    f, m_w, m_a, pore = _closed_cell(1.3e-6)
    assert np.all(f.get_value("phase_state") == 0)
    # liquid of one density in both cells (equal pressure): the mean fraction is exact
    assert f.get_value("air_mass_fraction").mean() == pytest.approx(m_a / (m_a + m_w),
                                                                    rel=1e-6)
    assert_balanced(f)


def test_dry_column_reaches_kelvin_equilibrium():
    """A dry column open to air at 75.7 % RH takes up vapour until every cell has
    P_v = 0.757 P_sat: P_c = ρ_l(P_l) R T / M_w ln 0.757 (Kelvin), solved here."""
    case = load_text("""
grid: {type: column, length: 0.02, cells: 10, cross_section: 4.0e-4}
time: {end: 8.64e7, step: 8.64e7}
flow:
  model: two-phase
  material: {porosity: 0.4, permeability: 1.0e-18}
  capillary_pressure: {model: van_genuchten, P0: 1.0e6, lambda: 0.4}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.4}
  initial: {saturation: 0.05, gas_pressure: 101325}
  gravity: 0
  boundaries:
    room: {surface: top, type: fixed, saturation: 0, relative_humidity: 0.757}
""")
    f = prepare(case).flow
    f.update(8.64e7)
    pc = -3.8e7
    for _ in range(60):
        pc = np.log(0.757) * pr.liquid_density(101325 + pc, T25) * pr.R * T25 / pr.M_WATER
    np.testing.assert_allclose(f.get_value("relative_humidity"), 0.757, rtol=1e-6)
    np.testing.assert_allclose(f.get_value("capillary_pressure"), pc, rtol=1e-6)
    np.testing.assert_allclose(f.get_value("saturation"),
                               VanGenuchten(1e6, 0.4).saturation(pc), rtol=1e-5)
    assert f.get_value("saturation")[0] > 0.08            # it did take up water
    assert_balanced(f)


def test_evaporation_rate_is_eq15_while_the_surface_is_wet(tmp_path):
    """Seed Eq. 15: loss rate D_v (C0 − C∞)/δ with C0 the saturated vapour density at
    22 °C, within 0.1 %, while the top cell stays above S = 0.98."""
    case = load_case(CASES / "evaporation_column.yaml", ["time.end=172800",
                                                         "time.output_interval=43200"])
    out = tmp_path / "evap.nc"
    assert run(case, out).status == "completed"
    ds = open_results(out)
    T = 295.15
    c0 = pr.saturated_vapour_pressure(T) * pr.M_WATER / (pr.R * T)
    expected = 2.83e-5 * c0 * (1 - 0.757) / 0.37 * 1e-2       # kg/s over 0.01 m2
    rate = -ds["rate_top_water"].values[1:]
    s_top = ds["saturation"].values[1:, -1]
    ph = ds["phase_state"].values
    assert np.all(ph[0] == 0) and ph[-1, -1] == 1          # gas appeared at the top
    assert np.all(s_top > 0.98)
    np.testing.assert_allclose(rate, expected, rtol=1e-3)
    # the water lost is what left through the top, and the ledger balances
    lost = ds["mass_water"].values[0] - ds["mass_water"].values[-1]
    assert lost == pytest.approx(-ds["inflow_top_water"].values[-1], rel=1e-8)
    assert np.all(np.abs(ds["mass_balance_error_water"].values) < 1e-8)
    assert np.all(np.abs(ds["mass_balance_error_air"].values) < 1e-8)


def test_swelling_column_runs_ten_days_with_day_steps(tmp_path):
    """The bentonite column (20 cells) with steps allowed up to one day: converges,
    wets from the base, traps and compresses air, balances."""
    case = load_case(CASES / "swelling_flow_column.yaml")
    setup = prepare(case)
    out = run(case, tmp_path / "s.nc", setup=setup)
    assert out.status == "completed", out.message
    ds = open_results(tmp_path / "s.nc")
    S, Pg = ds["saturation"].values, ds["gas_pressure"].values
    assert np.all(np.diff(S[:, 14]) > 0)               # P1 wets monotonically
    assert Pg[-1, -1] > 2 * Pg[0, -1]                  # trapped air compressed
    assert S[-1, 0] > 0.99
    assert np.all(np.abs(ds["mass_balance_error_water"].values) < 1e-8)
    assert np.all(np.abs(ds["mass_balance_error_air"].values) < 1e-8)


# -------------------------------------------------------------- robustness
def test_failed_newton_cuts_the_step_and_retries_from_the_converged_state():
    case = load_case(CASES / "swelling_flow_column.yaml", ["time.end=172800"])
    f = prepare(case).flow
    seen = {}

    def hook(t, h, it):
        if t >= 86400.0 and "x" not in seen and it == 2:
            seen["x"], seen["h"] = f.stepper.x.copy(), h
            return True
        if "x" in seen and "retry" not in seen and it == 0:
            seen["retry"] = (f.stepper.x.copy(), h)
        return False

    f.stepper.fail_hook = hook
    r1 = f.update(86400.0)
    r2 = f.update(86400.0)
    assert r1.cuts == 0 and r2.cuts == 1
    x_retry, h_retry = seen["retry"]
    np.testing.assert_array_equal(x_retry, seen["x"])   # the converged state, untouched
    assert h_retry == pytest.approx(0.25 * seen["h"])
    assert f.time == 172800.0
    assert_balanced(f)


def test_step_below_minimum_stops_the_run_with_results_kept(tmp_path, cli):
    case = load_case(CASES / "swelling_flow_column.yaml")
    setup = prepare(case)
    setup.flow.stepper.fail_hook = lambda t, h, it: t > 100000.0
    with pytest.raises(RunFailed, match="minimum") as failed:   # the API raises …
        run(case, tmp_path / "f.nc", setup=setup)
    out = failed.value.outcome                                    # … with what was kept
    assert out.status == "failed"
    assert "minimum" in out.message and "t = 86400" in out.message
    ds = open_results(tmp_path / "f.nc")
    assert ds.sizes["time"] == 2 and ds.attrs["status"].startswith("failed")


@pytest.mark.parametrize("change, where", [
    ("flow.capillary_pressure={model: none}", "flow.capillary_pressure.model"),
    ("flow.boundaries.deep.surface=nowhere", "flow.boundaries.deep.surface"),
    ("flow.boundaries.deep={surface: bottom, type: fixed}", "flow.boundaries.deep"),
    ("flow.sources={s: {position: [0.5, 0.5, 1], component: air, rate: 1}}",
     "flow.sources.s.component"),
    ("flow.sources={s: {position: [0.5, 0.5, 1], rate: x}}", "flow.sources.s.rate"),
    ("flow.initial={saturation: 0.05}", "flow.initial.saturation"),
    ("flow.material.porosity=1.2", "flow.material.porosity"),
])
def test_bad_flow_input_is_reported_with_its_path(change, where, cli):
    code, out, err = cli("validate", CASES / "infiltration_column.yaml", "--set", change)
    assert code == 2, (out, err)
    assert where in err and "Traceback" not in err


_DRY_CELLS = """
grid: {type: column, length: 0.01, cells: 2, cross_section: 1.0e-4}
time: {end: 3.0e7, step: 1.0e7}
flow:
  model: two-phase
  material: {porosity: 0.4, permeability: 1.0e-14}
  capillary_pressure: {model: van_genuchten, P0: 1.0e5, lambda: 0.4, P_max: 1.0e8}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.4}
  initial: INITIAL
  gravity: 0
  boundaries:
    room: {surface: top, type: fixed, saturation: 0, relative_humidity: RH}
"""


@pytest.mark.parametrize("initial, rh, state", [
    ("{saturation: 0.01, gas_pressure: 101325}", 0.001, 2),                 # dries out
    ("{saturation: 0, gas_pressure: 101325, relative_humidity: 0.1}", 0.9, 1)])  # re-wets
def test_liquid_disappears_and_reappears(initial, rh, state):
    """Two-phase cells dried by a room at 0.1 % RH switch to gas-only at the room's
    humidity; gas-only cells in a room at 90 % RH take up water (switch to two-phase)
    until Kelvin's equilibrium."""
    f = prepare(load_text(_DRY_CELLS.replace("INITIAL", initial)
                          .replace("RH", repr(rh)))).flow
    f.update(3.0e7)
    assert np.all(f.get_value("phase_state") == state)
    np.testing.assert_allclose(f.get_value("relative_humidity"), rh, rtol=1e-6)
    if state == 1:
        pc = f.get_value("capillary_pressure")
        rho = pr.liquid_density(f.get_value("liquid_pressure"), T25)
        np.testing.assert_allclose(pc, np.log(rh) * rho * pr.R * T25 / pr.M_WATER, rtol=1e-6)
    else:
        assert np.all(f.get_value("saturation") == 0.0)
    assert_balanced(f)


def _dry_infiltration_hour(lam: float, dt: float, cutting: bool):
    """One hour of cases/dry_infiltration.yaml with van Genuchten λ and steps of dt:
    (converged, cuts); without cutting the steps may not change."""
    over = [f"flow.capillary_pressure.lambda={lam}", f"flow.relative_permeability.lambda={lam}",
            f"flow.time_stepping.initial={dt}", f"flow.time_stepping.maximum={dt}"]
    if not cutting:
        over += [f"flow.time_stepping.minimum={dt * 0.999}", "flow.time_stepping.grow=1.0"]
    setup = prepare(load_case(CASES / "dry_infiltration.yaml", over))
    try:
        rf = setup.flow.update(3600.0)
    except RuntimeError:
        return False, None
    return True, rf.cuts


@pytest.mark.parametrize("dt, converges", [(100.0, True), (300.0, False)])
def test_newton_map_either_side_of_its_boundary(dt, converges):
    """docs/newton_map.png (scripts/newton_map.py) reports, at λ = 0.5, that fixed steps
    converge at 100 s and fail at 300 s; step cutting gets through both, with cuts only
    where the fixed step failed."""
    ok, cuts = _dry_infiltration_hour(0.5, dt, cutting=False)
    assert ok is converges
    if ok:
        assert cuts == 0
    ok, cuts = _dry_infiltration_hour(0.5, dt, cutting=True)
    assert ok and (cuts == 0) is converges
