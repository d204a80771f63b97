"""Leverett's scaling of the capillary pressure (seed Eq. 14,
``coupling.capillary_pressure: {model: leverett}``): ``P_c = P_c0(S) √(k₀ φ / (k φ₀))``."""
import numpy as np
import pytest

from coupler import load_case, load_text, prepare
from flow.constitutive import VanGenuchten
from tests.conftest import CASES, run_to_end

VG = VanGenuchten(P0=1.0e4, lam=0.5)


def test_cells_scaled_apart_come_to_one_pressure_with_their_own_saturations():
    """A closed column, uniformly at S = 0.7, its upper half's capillary pressure
    doubled: water moves until the liquid pressure is one (to 1e-6 of the suction),
    each half at its own saturation, 2 P_c0(S_upper) = P_c0(S_lower), the water mass
    unchanged (1e-10)."""
    setup = prepare(load_text("""
grid: {type: column, length: 0.1, cells: 10}
time: {end: 1.0e5, step: 1.0e5}
flow:
  model: richards
  material: {porosity: 0.3, permeability: 1.0e-13}
  capillary_pressure: {model: van_genuchten, P0: 1.0e4, lambda: 0.5, S_lin: 1.0}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.5}
  initial: {saturation: 0.7}
  gravity: 0
"""))
    flow = setup.flow
    z = flow.grid.x[:, 2]
    scale = np.where(z > 0.05, 2.0, 1.0)
    mass0 = float(flow.get_value("mass_water"))
    flow.set_value("capillary_scale", scale)
    for _ in range(20):
        flow.update(5.0e4)
    P = flow.get_value("liquid_pressure")
    S = flow.get_value("saturation")
    Pc = flow.get_value("capillary_pressure")
    assert np.ptp(P) < 1e-6 * abs(Pc).max()
    np.testing.assert_allclose(Pc, scale * VG.capillary_pressure(S), rtol=1e-9)
    upper, lower = S[z > 0.05], S[z < 0.05]
    assert upper.min() > 0.7 > lower.max()                    # water moved up
    assert float(flow.get_value("mass_water")) == pytest.approx(mass0, rel=1e-10)


def test_compacted_cells_hold_their_water_by_leverett(tmp_path):
    """The consolidation column, unsaturated (20 kPa of suction), with Leverett's
    coupling: as the load compacts it (Biot's porosity), each cell's capillary
    pressure is √(φ/φ0) times the curve's at its saturation."""
    case = load_case(CASES / "consolidation.yaml", [
        "flow.initial.liquid_pressure=81325", "flow.boundaries.drained.liquid_pressure=81325",
        "coupling.capillary_pressure.model=leverett", "time.end=4"])
    setup = prepare(case)
    phi0 = setup.flow.get_value("porosity")
    run_to_end(case, tmp_path / "leverett.nc", setup=setup)
    flow = setup.flow
    phi = flow.get_value("porosity")
    assert phi.max() < phi0.min()                             # compacted
    scale = flow.get_value("capillary_scale")
    np.testing.assert_allclose(scale, np.sqrt(phi / phi0), rtol=1e-12)
    S = flow.get_value("saturation")
    np.testing.assert_allclose(flow.get_value("capillary_pressure"),
                               scale * VG.capillary_pressure(S), rtol=1e-9)


def test_leverett_needs_a_porosity_law():
    from coupler import CaseError

    case = load_case(CASES / "consolidation.yaml",
                     ["coupling.porosity.model=none", "coupling.capillary_pressure.model=leverett"])
    with pytest.raises(CaseError, match="coupling.capillary_pressure"):
        prepare(case)
