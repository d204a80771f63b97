"""Two-way coupling: staggered schemes, component swaps, the swelling case.

References: Terzaghi's consolidation series (with Biot's undrained pressure and
consolidation coefficient); the confined-column stress ``E α_s ⟨ΔS⟩ + σ₀ + α_p ⟨ΔP⟩``;
linear elasticity for a confined isotropic eigenstrain, ``σ = −E ε_s / (1 − 2ν)``.
"""
import numpy as np
import pytest

from coupler import load_case, prepare, run
from coupler.post import probe_series
from coupler.results import open_results
from coupler.runner import coupled_step
from flow import properties as pr
from flow.analytic import terzaghi as analytic_terzaghi
from tests.conftest import CASES, run_to_end

# ------------------------------------------------------------- consolidation
PHI, CW, E, K, H, SIGMA = 0.3, 4.5e-10, 1.5e9, 1e-14, 1.0, 1e5


def terzaghi(depth, t):
    """Pore-pressure rise [Pa] below the drained top (flow.analytic.terzaghi)."""
    out = analytic_terzaghi(depth, t, SIGMA, E, 1 / (PHI * CW), K,
                            float(pr.liquid_viscosity(298.15)), H)
    return out


def _consolidate(scheme, steps=40):
    setup = prepare(load_case(CASES / "consolidation.yaml", [f"coupling.scheme={scheme}"]))
    z = setup.grid.x[:, 2]
    errs, passes = [], []
    for n in range(1, steps + 1):
        try:
            _, _, it = coupled_step(setup, 0.5)
        except RuntimeError:
            return errs, passes, False, None
        p = setup.flow.get_value("liquid_pressure") - 101325.0
        exact, p0 = terzaghi(H - z, 0.5 * n)
        errs.append(np.max(np.abs(p - exact)) / p0)
        passes.append(it)
    return np.array(errs), passes, True, setup.flow.mass_balance_error()


def test_iterated_coupling_reproduces_terzaghi():
    """Coupling strength τ = α²M/E = 4.9: the iterated scheme converges every step and
    follows Terzaghi within 2 % of p0 once the drained boundary layer is resolved
    (t ≥ 4 s, √(c_v t) ≥ 4 cells)."""
    errs, passes, ok, balance = _consolidate("iterated")
    assert ok
    assert np.all(np.abs(balance) < 1e-8)   # porosity changes keep the water
    assert np.all(errs[7:] < 0.02), errs
    assert max(passes) <= 12 and passes[-1] <= 4


def test_explicit_coupling_diverges_where_iterated_converges():
    """The explicit (drained) split is unstable for τ > 1: the pressure overshoots
    (p ≈ (1 + τ) p0 at the second step) and the run fails within a few steps."""
    errs, _, ok, _ = _consolidate("explicit", steps=6)
    assert not ok or errs[-1] > 1.0
    assert errs[0] == pytest.approx(1.0, abs=0.02)      # first step: pressure lags, p = 0
    assert errs[1] > 3.0                                 # then overshoots


# ------------------------------------------------------------------- swelling
def _p1(path, name):
    ds = open_results(path)
    if name == "stress_zz":
        node = int(ds["probe_node"].values[list(ds["probe"].values).index("P1")])
        return ds["time"].values, ds["stress"].values[:, node, 2, 2], ds
    return ds["time"].values, probe_series(ds, "P1", name), ds


@pytest.mark.slow
def test_swelling_case_reproduces_the_seed(tmp_path):
    """cases/swelling.yaml: P1 saturates (above 0.99) before 10 days, the trapped air
    over-pressure rises and falls, and the final stress is 5.12 MPa within 0.5 %."""
    assert run(load_case(CASES / "swelling.yaml"), tmp_path / "s.nc").status == "completed"
    t, S, ds = _p1(tmp_path / "s.nc", "saturation")
    _, pg, _ = _p1(tmp_path / "s.nc", "gas_pressure")
    _, szz, _ = _p1(tmp_path / "s.nc", "stress_zz")
    assert S[0] == pytest.approx(0.65) and S[-1] > 0.99
    t99 = t[np.argmax(S > 0.99)] / 86400
    assert 8.0 <= t99 <= 10.0
    k = int(np.argmax(pg))
    assert pg[k] > 3 * pg[0] and 0 < k < len(pg) - 1 and pg[-1] < 0.6 * pg[k]
    assert -szz[-1] == pytest.approx(5.12e6, rel=0.005)
    # a confined column carries one force: E α_s <ΔS> + σ0 over its elements
    Sn = ds["saturation"].values[-1]
    mean = (0.5 * (Sn[1:] + Sn[:-1])).mean()
    assert -szz[-1] == pytest.approx(18e6 * 0.794 * (mean - 0.65) + 0.12e6, rel=1e-9)


@pytest.mark.slow
def test_biot_coefficient_adds_the_pore_pressure_history(tmp_path):
    """α_p = 0.5 and 1 shift the stress by α_p × the element mean of Δmax(P_g, P_l)."""
    base = None
    for a in (0.0, 0.5, 1.0):
        case = load_case(CASES / "swelling.yaml",
                         [f"mechanics.coupling.biot_coefficient={a}", "time.end=432000"])
        assert run(case, tmp_path / f"a{a}.nc").status == "completed"
        t, szz, ds = _p1(tmp_path / f"a{a}.nc", "stress_zz")
        P = np.maximum(ds["gas_pressure"].values, ds["liquid_pressure"].values)
        dP = (0.5 * (P[:, 1:] + P[:, :-1])).mean(axis=1)
        dP -= dP[0]
        if base is None:
            base = szz
        np.testing.assert_allclose(szz, base - a * dP, rtol=1e-9, atol=1e-3)
    assert np.max(np.abs(szz - base)) > 0.1e6        # the gas over-pressure shows


def test_lattice_driven_by_prescribed_flow_gives_the_coupled_stress(tmp_path):
    """Swap the two-phase flow for the prescribed component reading the coupled run's
    fields (one-way coupling: flow does not see mechanics): the same stresses."""
    case = load_case(CASES / "swelling.yaml", ["time.end=259200"])
    assert run(case, tmp_path / "c.nc").status == "completed"
    replay = load_case(CASES / "swelling.yaml",
                       ["time.end=259200", f"flow={{model: prescribed, from_file: {tmp_path / 'c.nc'}}}"])
    assert run(replay, tmp_path / "r.nc").status == "completed"
    a, b = open_results(tmp_path / "c.nc"), open_results(tmp_path / "r.nc")
    np.testing.assert_allclose(b["stress"].values, a["stress"].values, rtol=1e-12,
                               atol=1e-6)
    assert np.all(np.abs(a["mass_balance_error_water"].values) < 1e-8)


def test_iterated_equals_explicit_without_feedback(tmp_path):
    """With nothing fed back from mechanics, the iterated scheme is the explicit one."""
    over = ["time.end=172800"]
    run_to_end(load_case(CASES / "swelling.yaml", over), tmp_path / "e.nc")
    run_to_end(load_case(CASES / "swelling.yaml", over + ["coupling.scheme=iterated"]),
        tmp_path / "i.nc")
    np.testing.assert_array_equal(open_results(tmp_path / "e.nc")["stress"].values,
                                  open_results(tmp_path / "i.nc")["stress"].values)


# ----------------------------------------------------------------- continuum
@pytest.mark.slow
def test_continuum_and_lattice_are_interchangeable(tmp_path):
    """The same case with mechanics.model: continuum (ν = 0): stress at P1 within 2 %
    of the lattice's at every output time."""
    assert run(load_case(CASES / "swelling.yaml"), tmp_path / "l.nc").status == "completed"
    out = run(load_case(CASES / "swelling_continuum.yaml"), tmp_path / "c.nc")
    assert out.status == "completed", out.message
    _, sl, _ = _p1(tmp_path / "l.nc", "stress_zz")
    _, sc, _ = _p1(tmp_path / "c.nc", "stress_zz")
    assert np.all(np.abs(sc - sl) <= 0.02 * np.abs(sl)), np.abs(sc - sl) / np.abs(sl)


@pytest.mark.slow
def test_continuum_poisson_effect_under_confinement(tmp_path):
    """Lateral rollers, ends held: σ_zz is uniform and equals −(3λ + 2μ)⟨ε_s⟩ =
    −E⟨ε_s⟩/(1 − 2ν). So ν = 0.3 gives 2.5 times the ν = 0 stress, which is the
    lattice's (β1 = β2 = 1 has no Poisson effect)."""
    szz = {}
    for nu in (0.0, 0.3):
        case = load_case(CASES / "swelling_continuum.yaml",
                         [f"mechanics.material.poissons_ratio={nu}",
                          "mechanics.initial_stress=0", "time.end=86400"])
        assert run(case, tmp_path / f"p{nu}.nc").status == "completed"
        szz[nu] = _p1(tmp_path / f"p{nu}.nc", "stress_zz")[1][1:]
    # to 0.5 %: each tetrahedron samples ε_s at its own midpoint, so within one box the
    # field is not exactly one-dimensional
    np.testing.assert_allclose(szz[0.3], szz[0.0] / (1 - 2 * 0.3), rtol=5e-3)


# ---------------------------------------------------------------- flow column
_BOX = "grid={type: regular, size: [0.02, 0.02, 0.02], cells: [2, 2, 20]}"
_BOX_SUPPORTS = ("mechanics.supports={column: {nodes: '1', fix: [ux, uy, rx, ry, rz]}, "
                 "ends: {nodes: '(z < 0.001) + (z > 0.019)', fix: [uz]}}")


@pytest.mark.slow
def test_flow_column_under_a_3d_lattice_equals_3d_flow(tmp_path):
    """A laterally uniform scene: flow on a 20-cell column mapped by depth onto an
    80-node lattice gives the fields and stresses of flow on the 80 cells."""
    common = ["time.end=172800", _BOX, _BOX_SUPPORTS, "probes.P1=[0.005, 0.005, 0.0175]"]
    run_to_end(load_case(CASES / "swelling.yaml", common), tmp_path / "full.nc")
    run_to_end(load_case(CASES / "swelling.yaml", common + ["coupling.flow_column.cells=20"]),
        tmp_path / "col.nc")
    a, b = open_results(tmp_path / "full.nc"), open_results(tmp_path / "col.nc")
    assert b.sizes["node"] == 80 and "permeability" not in b
    np.testing.assert_allclose(b["saturation"].values, a["saturation"].values, atol=1e-12)
    np.testing.assert_allclose(b["stress"].values, a["stress"].values, rtol=1e-9, atol=1e-3)


def test_flow_column_carries_the_porosity_feedback():
    """Two-way coupling through the column: consolidation on a 2 × 2 × 20 lattice with
    the 20-cell flow column gives the pressures of the full-grid flow (1e-5 of the rise)."""
    box = ["grid={type: regular, size: [0.2, 0.2, 1.0], cells: [2, 2, 20]}", "probes={}",
           "mechanics.supports={column: {nodes: '1', fix: [ux, uy, rx, ry, rz]}, "
           "base: {surface: bottom, fix: [uz]}}"]
    p = {}
    for name, extra in (("full", []), ("column", ["coupling.flow_column.cells=20"])):
        setup = prepare(load_case(CASES / "consolidation.yaml", box + extra))
        for _ in range(10):
            coupled_step(setup, 0.5)
        p[name] = setup.mapping.to_mechanics(setup.flow.get_value("liquid_pressure"))
        assert np.all(np.abs(setup.flow.mass_balance_error()) < 1e-8)
    rise = p["full"].max() - 101325.0
    assert rise > 5e4
    np.testing.assert_allclose(p["column"], p["full"], atol=1e-5 * rise)


def _explicit_error(E_modulus, dt, t_end):
    """Explicit consolidation at another stiffness: (completed?, error/p0 at t_end)."""
    setup = prepare(load_case(CASES / "consolidation.yaml",
                              ["coupling.scheme=explicit",
                               f"mechanics.material.youngs_modulus={E_modulus}"]))
    z = setup.grid.x[:, 2]
    M = 1 / (PHI * CW)
    for k in range(1, int(round(t_end / dt)) + 1):
        try:
            coupled_step(setup, dt)
        except RuntimeError:
            return False, np.inf
    p = setup.flow.get_value("liquid_pressure") - 101325.0
    exact, p0 = analytic_terzaghi(H - z, t_end, SIGMA, E_modulus, M, K,
                                  float(pr.liquid_viscosity(298.15)), H)
    err = np.max(np.abs(p - exact)) / p0
    return bool(np.isfinite(err) and err < 1.0), err


@pytest.mark.parametrize("tau, stable", [(0.82, True), (1.23, False)])
def test_explicit_scheme_is_stable_only_below_unit_coupling_strength(tau, stable):
    """The drained split is stable for τ = α²M/E < 1 at any step, unstable above
    (Kim, Tchelepi and Juanes 2011): at τ = 0.82 the explicit scheme converges to
    Terzaghi with the step (first order: ten times smaller step, error at least five
    times smaller), at τ = 1.23 it diverges at both steps."""
    E_modulus = 1 / (PHI * CW * tau)
    ok1, e1 = _explicit_error(E_modulus, 0.5, 2.0)
    ok2, e2 = _explicit_error(E_modulus, 0.05, 2.0)
    assert ok1 == ok2 == stable
    if stable:
        assert e2 < e1 / 5 and e2 < 0.02
