"""Structured grids: exact tiling, closed cells, TOUGH distances, facet moments."""
import dataclasses

import numpy as np
import pytest

from geometry import Grid, column, regular_grid


@pytest.mark.parametrize("size, cells", [([0.02, 0.02, 0.02], [1, 1, 20]),
                                         ([1.0, 2.0, 3.0], [3, 4, 5]),
                                         ([2.0, 1.0], [5, 7])])
def test_tiling_and_closure(size, cells):
    g = regular_grid(size, cells)
    thickness = 1.0
    assert g.volume.sum() == pytest.approx(np.prod(size) * thickness, rel=1e-12)
    area_scale = np.max(g.area)
    assert np.abs(g.closure()[0]).max() <= 1e-12 * area_scale
    np.testing.assert_allclose(g.d.sum(axis=1), g.length, rtol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(g.normal, axis=1), 1.0)
    # facet centroid on the perpendicular bisector of the node pair
    i, j = g.element_nodes.T
    np.testing.assert_allclose(g.facet_centroid, 0.5 * (g.x[i] + g.x[j]), atol=1e-15)
    # number of connections of a box: Σ_a (n_a - 1) Π_{b≠a} n_b
    n = np.array(cells)
    assert g.n_elements == sum((n[a] - 1) * np.prod(np.delete(n, a)) for a in range(n.size))
    # total boundary area is the box surface
    surface = 2 * sum(np.prod(np.delete(size, a)) for a in range(len(size)))
    assert g.boundary_area.sum() == pytest.approx(surface, rel=1e-12)


def test_column_is_the_swelling_grid():
    """docs/theory.md §5: 20 nodes and 19 elements over 20 mm, facet = cross section."""
    g = column(0.02, 20, cross_section=4e-4)
    assert (g.n_nodes, g.n_elements) == (20, 19)
    np.testing.assert_allclose(g.area, 4e-4)
    np.testing.assert_allclose(g.length, 1e-3)
    np.testing.assert_allclose(g.x[:, 2], 1e-3 * (np.arange(20) + 0.5))
    # a 20 mm square facet: I_ss = I_tt = a^4 / 12, J_p = a^4 / 6
    np.testing.assert_allclose(g.facet_moments, 0.02 ** 4 / 12, rtol=1e-12)
    assert g.boundary_nodes("bottom").tolist() == [0]
    assert g.boundary_nodes("top").tolist() == [19]
    assert g.boundary_facets("side").size == 4 * 20
    verts = g.facet_polygon(0)
    assert verts.shape == (4, 3)
    np.testing.assert_allclose(verts[:, 2], 1e-3)


def test_rectangle_moments_and_2d_thickness():
    g = regular_grid([2.0, 1.0], [2, 1], thickness=0.1)
    # one connection along x; its facet is a segment of length 1 m, thickness 0.1 m
    assert g.n_elements == 1
    assert g.area[0] == pytest.approx(0.1)
    assert g.facet_moments[0, 0] == pytest.approx(0.1 * 1.0 ** 3 / 12)
    np.testing.assert_allclose(g.facet_axes[0, 0], [0.0, 1.0])
    assert g.volume.sum() == pytest.approx(0.2)
    g3 = regular_grid([1.0, 2.0, 4.0], [2, 1, 1])
    # facet normal to x: sides 2 (along y = s) and 4 (along z = t)
    np.testing.assert_allclose(g3.facet_moments[0], [2 * 4 ** 3 / 12, 4 * 2 ** 3 / 12])


def test_dataset_round_trip():
    g = regular_grid([1.0, 2.0, 3.0], [2, 3, 2])
    h = Grid.from_dataset(g.to_dataset())
    for name in ("x", "volume", "element_nodes", "area", "facet_moments", "facet_axes",
                 "facet_vertices", "boundary_surface", "fracture"):
        np.testing.assert_array_equal(getattr(h, name), getattr(g, name))
    assert h.surface_names == g.surface_names
    assert h.surface_aliases == g.surface_aliases


def test_grid_is_frozen():
    g = column(1.0, 3)
    with pytest.raises(ValueError):
        g.x[0, 0] = 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.dim = 2


def test_bad_shapes_rejected():
    g = column(1.0, 3)
    from dataclasses import replace

    with pytest.raises(ValueError, match="Grid.area has shape"):
        replace(g, area=np.ones(5))


def test_grid_cli(write_case, cli, tmp_path):
    from coupler.results import open_results

    case = write_case()
    code, out, err = cli("grid", case, "-o", tmp_path / "g.nc")
    assert code == 0, err
    ds = open_results(tmp_path / "g.nc")
    assert ds["x"].dims == ("node", "dim") and ds["volume"].attrs["units"] == "m3"
    assert float(ds["volume"].sum()) == pytest.approx(0.02 * 4e-4)
    code, text, _ = cli("info", tmp_path / "g.nc")
    assert "grid: 10 nodes, 9 connections, 3-D" in text
    assert cli("grid", case, "-o", tmp_path / "g.xdmf")[0] == 0
    assert (tmp_path / "g.h5").exists()
    assert cli("plot", tmp_path / "g.nc", "-o", tmp_path / "g.png")[0] == 0


def test_column_with_nodes_on_its_ends():
    """End nodes on the end faces, half end cells, closed cells, exact volume."""
    from geometry import column

    g = column(0.02, 20, 4e-4, nodes="ends")
    acc, _ = g.closure()
    assert np.abs(acc).max() < 1e-18
    assert g.volume.sum() == pytest.approx(0.02 * 4e-4, rel=1e-14)
    assert g.x[0, 2] == 0.0 and g.x[-1, 2] == pytest.approx(0.02)
    assert g.volume[0] == pytest.approx(0.5 * g.volume[1])
    np.testing.assert_allclose(g.length, 0.02 / 19)
    b = g.boundary_facets("bottom")
    assert g.boundary_node[b].tolist() == [0]
    assert g.boundary_centroid[b, 2] == [0.0]
