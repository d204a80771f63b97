"""TOUGH decks in and out (``coupler import-tough``, ``coupler export --format tough``)."""
import numpy as np
import pytest
import toughio

from coupler import load_case
from coupler.results import open_results
from flow.constitutive import VanGenuchten
from flow.properties import liquid_density
from tests.conftest import CASES

N, DZ = 10, 0.1


def _eos9_deck(path, t_max=2.592e6, rocks=1):
    """A 1 m column of 10 elements over a fixed element (the water table), EOS9, van
    Genuchten (IRP 7, ICP 7), drying from S = 0.9."""
    labels = [f"AAA{k:02d}" for k in range(N)]
    elements = {lab: {"material": "SOIL" if k % 2 or rocks == 1 else "CLAY",
                      "volume": DZ, "center": [0.5, 0.5, (k + 0.5) * DZ]}
                for k, lab in enumerate(labels)}
    elements["BND00"] = {"material": "SOIL", "volume": 1e50, "center": [0.5, 0.5, -0.05]}
    link = {"permeability_direction": 3, "interface_area": 1.0, "gravity_cosine_angle": -1.0}
    connections = {a + b: {**link, "nodal_distances": [DZ / 2, DZ / 2]}
                   for a, b in zip(labels, labels[1:])}
    connections["BND00" + labels[0]] = {**link, "nodal_distances": [1e-9, DZ / 2]}
    rock = {"density": 2600.0, "porosity": 0.4, "permeability": 1e-11,
            "relative_permeability": {"id": 7, "parameters": [0.5, 0.05, 1.0, 0.0]},
            "capillarity": {"id": 7, "parameters": [0.5, 0.05, 2e-4, 1e9, 1.0]}}
    toughio.write_input(path, {
        "title": "EOS9 column draining to a water table", "n_component": 1,
        "rocks": {"SOIL": rock, "CLAY": {**rock, "permeability": [1e-12, 1e-12, 1e-13]}},
        "options": {"t_max": t_max, "t_steps": 1.0, "gravity": 9.81},
        "default": {"initial_condition": [0.9]}, "times": [86400.0, t_max],
        "elements": elements, "connections": connections,
        "initial_conditions": {"BND00": {"values": [101325.0]}}}, file_format="tough")
    return path


def test_an_eos9_deck_becomes_a_richards_case_that_drains_to_the_water_table(tmp_path, cli):
    """import-tough writes a case and a grid file; the case runs; after 30 days the
    column holds the static profile above the water table held by the deck's fixed
    element, S(z) = S_vG(−ρ g z) with the deck's van Genuchten parameters (P0 = 1/2e-4
    Pa, λ = 0.5, S_lr = 0.05), to 1e-6."""
    deck = _eos9_deck(tmp_path / "INFILE")
    code, out, err = cli("import-tough", deck, "-o", tmp_path / "column.yaml")
    assert code == 0, err
    case = load_case(tmp_path / "column.yaml")
    flow = case.config["flow"]
    assert flow["model"] == "richards" and flow["initial"]["saturation"] == 0.9
    assert flow["capillary_pressure"]["P0"] == pytest.approx(5000.0)
    assert case.config["time"]["end"] == 2.592e6
    code, _, err = cli("run", tmp_path / "column.yaml", "-o", tmp_path / "r.nc",
                       "--progress", "none")
    assert code == 0, err
    ds = open_results(tmp_path / "r.nc")
    z = ds.x.values[:, 2]
    rho = float(liquid_density(101325.0, 298.15))
    S = VanGenuchten(P0=5000.0, lam=0.5, S_lin=1.0, S_lr=0.05).saturation(-rho * 9.81 * z)
    np.testing.assert_allclose(ds.saturation.values[-1], S, atol=1e-6)
    np.testing.assert_allclose(ds.volume.values, DZ)


def test_what_a_case_cannot_hold_is_named(tmp_path, cli):
    """Two rock types, one of them anisotropic: one rock everywhere, said in the output
    and in the case file's header; a deck without a mesh is bad input (exit 2)."""
    deck = _eos9_deck(tmp_path / "INFILE", rocks=2)
    code, out, err = cli("import-tough", deck, "-o", tmp_path / "c.yaml")
    assert code == 0, err
    header = (tmp_path / "c.yaml").read_text()
    assert "one rock type per case" in out and "one rock type per case" in header
    (tmp_path / "bare").write_text("TITLE\nENDCY\n")
    code, _, err = cli("import-tough", tmp_path / "bare", "-o", tmp_path / "b.yaml")
    assert code == 2 and "DECK" in err and "Traceback" not in err
    for path, words in ((tmp_path, "is not a regular file"),
                        (tmp_path / "none", "file not found")):
        code, _, err = cli("import-tough", path, "-o", tmp_path / "b.yaml")
        assert code == 2 and "DECK:" in err and str(path) in err and words in err, err


def test_a_voronoi_grid_exported_as_a_tough_mesh_reads_back_equal(tmp_path, cli):
    """export --format tough: toughio reads the MESH back with the grid's volumes,
    areas and distances (to 1e-3, the precision of TOUGH's 10-character fields) and as
    many connections; with --time, an INCON of every element from the results."""
    grid_file = tmp_path / "g.nc"
    assert cli("grid", CASES / "uniaxial_tension_3d.yaml", "-o", grid_file)[0] == 0
    code, _, err = cli("export", grid_file, "--format", "tough", "-o", tmp_path / "MESH")
    assert code == 0, err
    from geometry import Grid
    import xarray as xr

    grid = Grid.from_dataset(xr.open_dataset(grid_file, engine="h5netcdf").load())
    mesh = toughio.read_input(tmp_path / "MESH", file_format="tough")
    assert len(mesh["elements"]) == grid.n_nodes
    assert len(mesh["connections"]) == grid.n_elements
    vol = np.array([e["volume"] for e in mesh["elements"].values()])
    area = np.array([c["interface_area"] for c in mesh["connections"].values()])
    d = np.array([c["nodal_distances"] for c in mesh["connections"].values()])
    np.testing.assert_allclose(vol, grid.volume, rtol=1e-3)
    np.testing.assert_allclose(area, grid.area, rtol=1e-3)
    np.testing.assert_allclose(d, grid.d, rtol=1e-3)
    code, _, err = cli("run", CASES / "infiltration_column.yaml", "-o", tmp_path / "r.nc",
                       "--set", "time.end=1800", "--progress", "none")
    assert code == 0, err
    code, _, err = cli("export", tmp_path / "r.nc", "--format", "tough", "-o",
                       tmp_path / "MESH2", "--time", "1800")
    assert code == 0, err
    incon = toughio.read_input(tmp_path / "MESH2.incon", file_format="tough")
    S = open_results(tmp_path / "r.nc").saturation.values[-1]
    got = np.array([v["values"][0] for v in incon["initial_conditions"].values()])
    np.testing.assert_allclose(got, S, rtol=1e-4)       # unsaturated: EOS9's X1 = S
