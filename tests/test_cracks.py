"""Colina–Roux crack spacing on plan views of known crack patterns."""
import numpy as np
import pytest

from coupler.cracks import mean_crack_spacing, plan_view
from geometry import regular_grid
from tests.conftest import CASES, run_to_end


def _pattern(families, pair: bool = False):
    g = regular_grid([0.2, 0.2, 0.02], [40, 40, 4])
    fc, s = g.facet_centroid, 0.025
    broken = np.zeros(g.n_elements, bool)
    for axis in families:       # facets on the planes x (or y) = k s, k = 1 … 7
        for shift in (0.0, 0.005) if pair else (0.0,):    # (and one 5 mm cell beyond)
            k = np.round((fc[:, axis] - shift) / s)
            on = np.abs((fc[:, axis] - shift) / s - k) < 1e-6
            broken |= (np.abs(g.normal[:, axis]) > 0.5) & on & (k >= 1) & (k <= 7)
    crack, inside, ext = plan_view(g, broken, 800)
    return crack, inside, (ext[1] - ext[0]) / 800


def test_parallel_cracks():
    """Seven cracks across a 200 mm plan: lines normal to them find 200/7 mm."""
    crack, inside, pix = _pattern([0])
    r = mean_crack_spacing(crack, inside, pix, directions=(0.0,))
    assert r["spacing"] == pytest.approx(0.2 / 7, rel=0.02)
    assert inside.mean() == pytest.approx(1.0, abs=0.01)


def test_merge_counts_cracks_one_cell_apart_once():
    """Seven pairs of cracks, each pair on the two faces of one 5 mm cell: 14 cracks,
    200/14 mm apart; merged within two cells (10 mm) they are seven, 200/7 mm apart, and
    seven single cracks stay seven."""
    crack, inside, pix = _pattern([0], pair=True)
    plain = mean_crack_spacing(crack, inside, pix, directions=(0.0,))["spacing"]
    merged = mean_crack_spacing(crack, inside, pix, directions=(0.0,), merge=0.01)["spacing"]
    assert plain == pytest.approx(0.2 / 14, rel=0.02)
    assert merged == pytest.approx(0.2 / 7, rel=0.02)
    crack, inside, pix = _pattern([0])
    single = mean_crack_spacing(crack, inside, pix, directions=(0.0,), merge=0.01)["spacing"]
    assert single == pytest.approx(0.2 / 7, rel=0.02)


def test_square_pattern_counts_each_crack_once():
    """Cracks through all four cells of the thickness project onto one trace: the
    spacing along both axes is 200/7 mm (3 %: a few lines run along a crack), and lines
    at 45° see both families, s/√2 in an infinite plan (20 %: near the corners the
    diagonal lines are short and cross fewer cracks per length)."""
    crack, inside, pix = _pattern([0, 1])
    r = mean_crack_spacing(crack, inside, pix, directions=(0.0, 90.0, 45.0))
    for deg in (0.0, 90.0):
        assert r["directions"][deg]["spacing"] == pytest.approx(0.2 / 7, rel=0.03)
    assert r["directions"][45.0]["spacing"] == pytest.approx(0.025 / np.sqrt(2), rel=0.2)


@pytest.fixture(scope="module")
def voronoi_box():
    from geometry import Sample, random_grid

    g, _ = random_grid(Sample.box([0.1, 0.1, 0.02]), 0.008, seed=3)
    return g


def _side(g, f):
    """Elements whose two nodes lie on different sides of the partition ``f``."""
    lab = f(g.x)
    i, j = g.element_nodes.T
    return lab[i] != lab[j]


def test_crack_network_two_separate_planes(voronoi_box):
    """Two parallel through-cracks: two networks of about equal size, and no triple
    junction (a plane cut leaves two of the three facets around any Voronoi edge)."""
    from coupler.cracks import crack_network

    g = voronoi_box
    broken = _side(g, lambda x: np.digitize(x[:, 0], [0.03, 0.07]))
    r = crack_network(g, broken)
    assert r["segments"] == broken.sum()
    assert r["triple_junctions"] == 0
    assert 0.4 < r["largest_fraction"] < 0.6


def test_crack_network_t_junction(voronoi_box):
    """A T of cracks (x = 0.05, and y = 0.05 on one side): one network, and triple
    junctions along the line where the three regions meet (every Voronoi edge there
    has its three facets broken)."""
    from coupler.cracks import crack_network

    g = voronoi_box
    broken = _side(g, lambda x: np.where(x[:, 0] < 0.05, 0, 1 + (x[:, 1] > 0.05)))
    r = crack_network(g, broken)
    assert r["largest_fraction"] == 1.0
    assert r["triple_junctions"] >= 2


def test_surface_view_sees_the_cracks_that_reach_the_face():
    """Seven cracks x = k s through the thickness and seven buried ones y = k s in the
    lowest cell layer: the projection sees both families, the top face only the first
    (200/7 mm along x, none along y but where a line runs along a trace); the connectivity counts every broken facet."""
    from coupler.cracks import crack_summary, surface_elements

    g = regular_grid([0.2, 0.2, 0.02], [40, 40, 4])
    fc, s = g.facet_centroid, 0.025
    on = lambda a: np.abs(fc[:, a] / s - np.round(fc[:, a] / s)) < 1e-6   # noqa: E731
    through = (np.abs(g.normal[:, 0]) > 0.5) & on(0)
    buried = (np.abs(g.normal[:, 1]) > 0.5) & on(1) & (fc[:, 2] < 0.005)
    top = surface_elements(g, "top")
    assert top.any() and (fc[top, 2] > 0.015).all()
    both = crack_summary(g, through | buried)
    face = crack_summary(g, through | buried, surface="top")
    r = mean_crack_spacing(face["crack"], face["inside"], 0.2 / 800, directions=(0.0, 90.0))
    assert r["directions"][0.0]["spacing"] == pytest.approx(0.2 / 7, rel=0.03)
    # lines along y meet no crack but where one runs along an x-crack's trace
    assert r["directions"][90.0]["crossings"] < 0.05 * r["directions"][0.0]["crossings"]
    assert face["spacing"] > 1.5 * both["spacing"]
    assert face["segments"] == both["segments"] == int((through | buried).sum())


def _weak_corner_layer(surface, post="", overrides=()):
    """A layer held at its base and shrinking, with a weak patch low in one corner;
    ``post`` more keys of its post section."""
    from coupler import load_text

    return load_text(f"""
grid: {{type: regular, size: [0.08, 0.08, 0.015], cells: [16, 16, 3]}}
time: {{end: 6.0, step: 1.0}}
flow: {{model: prescribed, fields: {{saturation: "1 - 1.0e-3 * t"}}}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: 1.0e6, fracture_energy: 1.0,
              tensile_strength: "2.0e3 - 1.0e3 * (z < 0.01) * (x < 0.02) * (y < 0.02)"}}
  coupling: {{swelling_coefficient: 0.358}}
  supports:
    base: {{nodes: "z < 0.003", bond: unbreakable}}
post: {{cracks: true, crack_surface: {surface}{post}}}
""", overrides)


@pytest.mark.slow
def test_initiation_on_the_observed_surface(tmp_path):
    """A layer held at its base and shrinking, with a weak patch low in one corner: it
    first cracks there, out of sight. With ``crack_surface: top`` the initiation is the
    first fracture event on the top face, later; without it, the first event anywhere."""
    from coupler import prepare
    from coupler.cracks import surface_elements

    first = {}
    for surface in ("null", "top"):
        setup = prepare(_weak_corner_layer(surface))
        run_to_end(setup.case, tmp_path / f"{surface}.nc", setup=setup)
        m, g = setup.mechanics, setup.grid
        top = surface_elements(g, "top")
        times = np.array([e[0] for e in m.events])
        on_top = top[[e[1] for e in m.events]]
        assert on_top.any() and not on_top[0]       # the first crack is out of sight
        first[surface] = m.initiation[0]
        expected = times[0] if surface == "null" else times[on_top][0]
        assert first[surface] == pytest.approx(expected, rel=1e-12)
    assert first["top"] > first["null"] + 1.0


@pytest.mark.slow
def test_stop_at_initiation_ends_the_run_at_the_first_crack(tmp_path):
    """``post.stop_at_initiation``: the run is the full run up to the first crack on the
    top face (the same events before it, the same initiation time, saturation and
    strain), then ends: the step it falls in stops there, and its last output holds the
    lattice at that moment."""
    from coupler import prepare, run
    from coupler.results import open_results

    longer = ["time.end=8.0"]                    # the top face cracks in the sixth step
    full = prepare(_weak_corner_layer("top", overrides=longer))
    run_to_end(full.case, tmp_path / "full.nc", setup=full)
    short = prepare(_weak_corner_layer("top", ", stop_at_initiation: true", longer))
    outcome = run(short.case, tmp_path / "short.nc", setup=short)
    assert outcome.status == "completed" and "stopped at crack initiation" in outcome.message
    t0, u0 = full.mechanics.initiation
    assert short.mechanics.initiation[0] == pytest.approx(t0, rel=1e-12)
    n = len(short.mechanics.events)              # the events before the first crack …
    assert [e[:3] for e in short.mechanics.events] == [e[:3] for e in full.mechanics.events[:n]]
    assert full.mechanics.events[n][0] == pytest.approx(t0, rel=1e-12)   # … and it next
    a, b = open_results(tmp_path / "full.nc"), open_results(tmp_path / "short.nc")
    for name in ("crack_initiation_time", "saturation_at_initiation",
                 "vertical_strain_at_initiation"):
        assert float(b[name]) == pytest.approx(float(a[name]), rel=1e-10)
    assert float(b.time[-1]) == np.ceil(t0) < float(a.time[-1])
    last = b.displacement.isel(time=-1).values.ravel()
    assert np.allclose(last, u0.reshape(-1, 6)[:, :3].ravel(), rtol=0, atol=1e-15)
    assert int(b.fracture_events) < int(a.fracture_events)
    # what the figure script and the benchmark read back of each run
    from coupler.cracks import run_settings

    ra, rb = run_settings(a), run_settings(b)
    assert (ra["stopped_at_initiation"], rb["stopped_at_initiation"]) == (False, True)
    assert rb["crack_surface"] == "top" and rb["slip_check_every"] == 1
    assert rb["slip_check_tolerance"] == 0.05
    assert rb["nodes"] == full.grid.n_nodes and rb["elements"] == full.grid.n_elements
    assert np.isnan(rb["thickness"])             # a regular grid: no sample to read
    assert rb["base_law"] is None and rb["base_yield"] is None      # no sliding base
    assert rb["base_stiffness"] is None and rb["base_contact"] is None
    from types import SimpleNamespace

    desiccation = (CASES / "desiccation_16mm.yaml").read_text()
    sliding = SimpleNamespace(attrs={"case": desiccation}, sizes={"node": 1, "element": 1})
    assert (run_settings(sliding)["base_law"], run_settings(sliding)["base_yield"]) == (
        "secant", 5.0e3)
    settings = run_settings(sliding)
    assert (settings["fracture_energy"], settings["strength_cap"]) == (1.0, "none")
    sliding.attrs["case"] = desiccation.replace("fracture_energy: 1.0", "fracture_energy: 3.0\n"
                                                "    strength_cap: crack_band")
    settings = run_settings(sliding)
    assert (settings["fracture_energy"], settings["strength_cap"]) == (3.0, "crack_band")
    nodes = desiccation.replace("interface_yield: 5.0e3", "interface_yield: 4.0e3, "
                                "interface_law: coulomb, interface_contact: nodes")
    sliding.attrs["case"] = nodes
    assert (run_settings(sliding)["base_law"], run_settings(sliding)["base_yield"]) == (
        "coulomb/nodes", 4.0e3)
    assert (run_settings(sliding)["base_bond"], run_settings(sliding)["interface_slip"]) == (
        "unbreakable", None)
    sliding.attrs["case"] = (CASES / "desiccation_16mm_compliant.yaml").read_text()
    assert (run_settings(sliding)["base_stiffness"], run_settings(sliding)["base_contact"]) \
        == (6.4e6, "elements")
    sliding.attrs["case"] = sliding.attrs["case"].replace(
        "interface_stiffness: 6.4e6", "interface_stiffness: 2.56e7, interface_contact: nodes")
    assert (run_settings(sliding)["base_stiffness"], run_settings(sliding)["base_contact"]) \
        == (2.56e7, "nodes")
    sliding.attrs["case"] = desiccation.replace("bond: unbreakable", "bond: interface, "
                                                "interface_slip: 0.4e-3")
    assert (run_settings(sliding)["base_bond"], run_settings(sliding)["interface_slip"]) == (
        "interface", 4.0e-4)


def test_stop_at_initiation_needs_the_crack_measures(tmp_path):
    from coupler import run
    from coupler.schema import CaseError

    with pytest.raises(CaseError, match="post.stop_at_initiation"):
        run(_weak_corner_layer("top", ", stop_at_initiation: true", ["post.cracks=false"]),
            tmp_path / "x.nc")
