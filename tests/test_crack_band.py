"""The crack-band rule (``mechanics.material.strength_cap``).

An element of length h breaking at fixed elongation dissipates what its saw-teeth were
built for, G_F per unit area, only if it stores no more than that at its peak,
``f_t² h / (2 E) ≤ G_F``, i.e. h ≤ 2 l_ch with l_ch = E G_F / f_t². One column of three
cells, the bottom row held, the top row pulled: the lower element is the soil, the upper
one 1000 times stiffer and 100 times stronger (it stores 1/1000 of the energy and never
breaks), so the lower one breaks at fixed elongation and the load's work is what it
dissipates, to 1e-3.
"""
import numpy as np
import pytest

from coupler import CaseError, load_text, prepare
from coupler.post import describe
from tests.conftest import run_to_end

E, FT, H = 30.0e9, 3.0e6, 0.005      # [Pa], [Pa], element length [m]
AREA = 0.005 * 1.0                   # [m²] the facet of a 2-D lattice 1 m deep


def _column(gf: float, cap: str, end: float):
    return prepare(load_text(f"""
grid: {{type: regular, size: [0.005, 0.015], cells: [1, 3]}}
time: {{end: {end}, step: 0.5, output_interval: {end}}}
flow: {{model: prescribed, fields: {{saturation: 1.0}}}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: "{E} * (1 + 999 * (y > 0.0075))",
              tensile_strength: "{FT} * (1 + 99 * (y > 0.0075))",
              fracture_energy: {gf}, teeth: 2, strength_cap: {cap}}}
  supports:
    base: {{surface: bottom}}
    top: {{surface: top, fix: [ux, uy, rz], displacement: {{uy: "1.0e-7 * t"}}}}
  load_support: top
"""))


def _dissipated(setup, tmp_path):
    run_to_end(setup.case, tmp_path / "column.nc", setup=setup)
    path = np.array(setup.mechanics.path)
    u, F = path[:, 1], path[:, 2]
    assert abs(F[-1]) < 1e-6 * F.max()                  # broken through
    return float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(u))), F.max()


@pytest.mark.parametrize("gf", [0.3, 30.0], ids=["h>2lch", "h<2lch"])
def test_element_dissipates_its_fracture_energy_on_either_side_of_2_lch(gf, tmp_path):
    """h = 5 mm; G_F = 0.3 J/m² gives l_ch = 1 mm (h > 2 l_ch: capped, peak at
    √(2 E G_F / h) < f_t), G_F = 30 J/m² gives 100 mm (not capped, peak f_t): the
    work is G_F A either way, to 1e-3."""
    setup = _column(gf, "crack_band", 1000.0 if gf > 1 else 100.0)
    work, peak = _dissipated(setup, tmp_path)
    assert work / (gf * AREA) == pytest.approx(1.0, abs=1.5e-3)
    capped = 2 * E * gf / H < FT ** 2
    expected = np.sqrt(2 * E * gf / H) if capped else FT
    assert peak / AREA == pytest.approx(expected, rel=1e-9)
    stats = setup.mechanics.statistics()
    assert stats["over_crack_band"] >= int(capped)
    text = describe(tmp_path / "column.nc")
    assert f"over_crack_band = {stats['over_crack_band']}" in text


def test_without_the_cap_a_long_element_dissipates_more(tmp_path):
    """strength_cap: none, h > 2 l_ch: the element snaps through at f_t and dissipates
    2.5 G_F here (its teeth cannot take the stored energy back)."""
    work, peak = _dissipated(_column(0.3, "none", 100.0), tmp_path)
    assert work / (0.3 * AREA) > 2.0
    assert peak / AREA == pytest.approx(FT, rel=1e-9)


def test_refuse_names_the_elements(tmp_path):
    setup = _column(0.3, "refuse", 1.0)
    with pytest.raises(CaseError, match="longer than 2 l_ch"):
        setup.mechanics.update(1.0)
