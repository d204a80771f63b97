"""Fracture-conforming grids (the seed's Case 2): node pairs across each fracture, so
that the Voronoi facets between them lie on it."""
import numpy as np
import pytest

import yaml

from coupler import CaseError, load_case, load_text, prepare
from coupler.grids import build_grid
from coupler.runner import coupled_step
from lattice.analytic import feddersen_volume_factor, sneddon_compliance
from flow import properties as pr
from tests.conftest import CASES
from tests.test_fracture_flow import MU, _single, _steady

BOX_2D = """
grid:
  type: voronoi
  sample: {{shape: box, size: [0.1, 0.06]}}
  l_m: {l_m}
  seed: 2
  conforming_fractures: true
  fractures:
{fractures}
time: {{end: 1.0, step: 1.0}}
flow: {{model: prescribed}}
"""


def _marked(grid):
    m = np.flatnonzero(grid.fracture >= 0)
    return grid.facet_centroid[m], grid.normal[m], grid.area[m]


@pytest.mark.parametrize("l_m", [0.005, 0.0035])
def test_a_2d_trace_is_tiled_by_the_facets_between_the_pairs(l_m):
    """A trace across a 2-D box: every marked facet on the trace (centroid to 1e-10
    l_m, normal to 1e-10), their length the trace's to 1e-6, the box tiled to 1e-15."""
    text = BOX_2D.format(l_m=l_m, fractures="    F: {type: segment, a: [-0.01, 0.025], "
                                            "b: [0.11, 0.025]}")
    grid = build_grid(load_text(text).config["grid"])
    c, n, a = _marked(grid)
    assert np.abs(c[:, 1] - 0.025).max() <= 1e-10 * l_m
    assert np.abs(np.abs(n[:, 1]) - 1.0).max() <= 1e-10
    assert a.sum() == pytest.approx(0.1, rel=1e-6)
    assert grid.volume.sum() == pytest.approx(0.006, rel=1e-15)


def test_an_inclined_plane_in_a_box_is_exact():
    """A vertical plane at 18° to the box's faces: on the plane to 1e-10 l_m, its
    normal to 1e-10, its area in the box to 1e-6."""
    text = BOX_2D.format(l_m=0.008, fractures="    F: {type: polygon, vertices: "
                         "[[0.03, -0.01, -0.01], [0.07, 0.11, -0.01], [0.07, 0.11, 0.06], "
                         "[0.03, -0.01, 0.06]]}").replace("size: [0.1, 0.06]",
                                                          "size: [0.1, 0.1, 0.05]")
    grid = build_grid(load_text(text).config["grid"])
    c, n, a = _marked(grid)
    normal = np.array([0.12, -0.04, 0.0]) / np.hypot(0.12, 0.04)
    assert np.abs((c - [0.05, 0.05, 0.0]) @ normal).max() <= 1e-10 * 0.008
    assert np.abs(np.abs(n @ normal) - 1.0).max() <= 1e-10
    assert a.sum() == pytest.approx(0.05 * np.hypot(0.1, 0.04 / 1.2), rel=1e-6)
    assert grid.volume.sum() == pytest.approx(0.1 * 0.1 * 0.05, rel=1e-15)


def test_the_cubic_law_through_a_conforming_fracture():
    """The single fracture of cases/dfn_flow.yaml at l_m = 10 mm: Case 1 (the facets the
    crossing connections own) is 5.0 % low, Case 2 within 0.5 % of b³ W Δp / (12 μ L);
    the marked area is the fracture's, 0.1 × 0.05 m², to 1e-6."""
    rho = float(pr.liquid_density(1.7e5, 298.15))
    exact = rho * (1e-4) ** 3 * 0.05 * 1e5 / (12 * MU * 0.1)
    errors = {}
    for conforming in (False, True):
        setup = _single(0.01, [f"grid.conforming_fractures={str(conforming).lower()}"])
        if conforming:
            c, n, a = _marked(setup.grid)
            assert a.sum() == pytest.approx(0.005, rel=1e-6)
            assert np.abs(c[:, 0] - 0.05).max() <= 1e-10 * 0.01
        f = _steady(setup)
        errors[conforming] = float(f.get_value("rate_inlet_water")) / exact - 1
    assert errors[False] == pytest.approx(-0.05, abs=0.01)
    assert abs(errors[True]) < 0.005, errors


def _network_split(q):
    """Outflow shares of cases/dfn_flow.yaml's outlets (ymax, xmin, xmax) against the
    resistor network of the fractures' b³ conductances, C_A : C_B : C_B."""
    cA, cB = 1e-4 ** 3, 0.8e-4 ** 3
    split = np.array([-q["out_ymax"], -q["out_xmin"], -q["out_xmax"]]) / q["inlet"]
    return split / (np.array([cA, cB, cB]) / (cA + 2 * cB)) - 1


def _rates(setup):
    f = _steady(setup)
    assert abs(f.mass_balance_error()[0]) < 1e-8
    return {b: float(f.get_value(f"rate_{b}_water"))
            for b in ("inlet", "out_ymax", "out_xmin", "out_xmax")}


@pytest.mark.parametrize("l_m", [0.01, 0.005])
def test_two_fractures_crossing_at_right_angles_stay_exact(l_m):
    """cases/dfn_flow.yaml's two perpendicular fractures, conforming: each tiled
    exactly (on its plane to 1e-10 l_m, its area 0.005 m² to 1e-6) through their
    crossing, and the outflows split as the resistor network within 1 % (Case 1 at
    l_m = 10 mm: 7–10 %)."""
    setup = prepare(load_case(CASES / "dfn_flow.yaml", [f"grid.l_m={l_m}",
                                                        "grid.conforming_fractures=true"]))
    g = setup.grid
    for fid, axis in ((0, 0), (1, 1)):
        m = g.fracture_crossings[g.fracture_crossings[:, 1] == fid, 0]
        assert g.area[m].sum() == pytest.approx(0.005, rel=1e-6)
        assert np.abs(g.facet_centroid[m, axis] - 0.05).max() <= 1e-10 * l_m
    assert np.abs(_network_split(_rates(setup))).max() < 0.01


def test_two_traces_crossing_in_2d_split_as_the_network():
    """The 2-D variant (two perpendicular traces across a 0.1 m square, the same
    boundaries) at l_m = 5 mm: within 1 % of the resistor network (Case 1: up to 15 %)."""
    data = yaml.safe_load((CASES / "dfn_flow.yaml").read_text())
    data["grid"].update(sample={"shape": "box", "size": [0.1, 0.1]}, l_m=0.005,
                        conforming_fractures=True, fractures={
                            "A": {"type": "segment", "a": [0.05, -0.01], "b": [0.05, 0.11]},
                            "B": {"type": "segment", "a": [-0.01, 0.05], "b": [0.11, 0.05]}})
    data["probes"] = {"junction": [0.05, 0.05]}
    setup = prepare(load_text(yaml.safe_dump(data), path=CASES / "dfn_flow.yaml"))
    assert np.abs(_network_split(_rates(setup))).max() < 0.01


def test_oblique_or_graded_conforming_fractures_are_refused():
    """Two fractures crossing at 63°, and a graded l_m: bad input naming what is wrong."""
    text = BOX_2D.format(l_m=0.005, fractures=(
        "    F: {type: segment, a: [-0.01, 0.025], b: [0.11, 0.025]}\n"
        "    G: {type: segment, a: [0.03, -0.01], b: [0.07, 0.07]}"))
    with pytest.raises(CaseError, match="fractures F and G meet .* at right angles"):
        build_grid(load_text(text).config["grid"])
    graded = BOX_2D.format(l_m='"0.004 + 0.01 * x"', fractures=(
        "    F: {type: segment, a: [-0.01, 0.025], b: [0.11, 0.025]}"))
    with pytest.raises(CaseError, match="constant l_m"):
        build_grid(load_text(graded).config["grid"])


def test_the_conforming_fractured_block():
    """cases/fractured_block_conforming.yaml: a vertical disk crossing a horizontal
    plane at a right angle; the plane tiled exactly (its area 0.01 m² to 1e-6, on its
    plane to 1e-10 l_m), the disk exact away from its rim (facets more than l_m inside
    it on its plane to 1e-10 l_m; its rim is cut at the nearest pair cells, here 10 %
    short of π r²), the block tiled to 1e-15."""
    l_m = 0.005
    g = build_grid(load_case(CASES / "fractured_block_conforming.yaml").config["grid"])
    assert g.volume.sum() == pytest.approx(0.1 * 0.1 * 0.05, rel=1e-15)
    crossed = g.fracture_crossings
    plane = np.isin(np.arange(g.n_elements), crossed[crossed[:, 1] == 1, 0])
    assert g.area[plane].sum() == pytest.approx(0.01, rel=1e-6)
    assert np.abs(g.facet_centroid[plane, 2] - 0.025).max() <= 1e-10 * l_m
    disk = np.isin(np.arange(g.n_elements), crossed[crossed[:, 1] == 0, 0])
    n = np.array([1.0, 0.3, 0.0]) / np.hypot(1.0, 0.3)
    rel = g.facet_centroid - [0.05, 0.05, 0.025]
    inner = disk & (np.linalg.norm(rel, axis=1) < 0.035 - l_m)
    assert inner.sum() > 50
    assert np.abs(rel[inner] @ n).max() <= 1e-10 * l_m
    assert 0.85 * np.pi * 0.035 ** 2 < g.area[disk].sum() < np.pi * 0.035 ** 2


def _slit(l_m: float, conforming: bool) -> tuple[float, float]:
    """cases/pressurised_slit.yaml run: its crack volume over Sneddon's and the length
    of the slit's facets."""
    case = load_case(CASES / "pressurised_slit.yaml",
                     [f"grid.l_m={l_m}", f"grid.conforming_fractures={str(conforming).lower()}"])
    setup = prepare(case)
    coupled_step(setup, 1.0)
    m, g = setup.mechanics, setup.grid
    slit = np.flatnonzero(g.fracture >= 0)
    w = m.get_value("crack_opening")
    assert np.abs(np.delete(w, slit)).max() == 0.0          # only the slit opens
    return float(np.sum(w * g.area)) / sneddon_compliance(0.03, 1.0e9) / 1.0e6, \
        float(g.area[slit].sum())


def test_the_open_slit_opens_as_sneddon_on_both_discretisations():
    """cases/pressurised_slit.yaml (an open slit, a = 30 mm, under 1 MPa): conforming,
    its facets are the slit to 1e-6 (a tip node beyond each end closes the last pair's
    facet there), and its crack volume is 1.0–1.08 × Sneddon's at three node densities
    (Feddersen's width factor for this plate: 1.0403), spreading less over them than
    Case 1's (cases/studies/conforming_slit.yaml charts five)."""
    assert feddersen_volume_factor(0.03, 0.24) == pytest.approx(1.0403, abs=1e-4)
    ratios = {}
    for conforming in (False, True):
        rows = [_slit(l_m, conforming) for l_m in (0.004, 0.003, 0.0025)]
        ratios[conforming] = [r for r, _ in rows]
        if conforming:
            assert all(length == pytest.approx(0.06, rel=1e-6) for _, length in rows)
    assert all(1.0 <= r <= 1.08 for r in ratios[True]), ratios
    assert np.ptp(ratios[True]) <= np.ptp(ratios[False]), ratios
