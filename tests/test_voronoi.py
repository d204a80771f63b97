"""Random Voronoi grids: saturation, exact tiling, closed cells, bisector facets, DFN.

References: the divergence theorem (Σ_f A_f n_f = 0 for a closed cell); the Voronoi
definition (facets are perpendicular bisectors, d_i = d_j = h/2); maximal Poisson-disk
sampling (saturation: covering radius < l_m).
"""
import numpy as np
import pytest

from geometry import Disk, Polygon, Sample, Segment, random_grid, saturated_nodes
from geometry.dfn import facet_adjacency, fracture_surface, read_fractures


@pytest.fixture(scope="module")
def box_grid():
    return random_grid(Sample.box([1.0, 0.8, 0.6]), 0.07, seed=11)


@pytest.fixture(scope="module")
def rect_grid():
    return random_grid(Sample.box([1.0, 0.5]), 0.03, seed=5, thickness=0.1)


@pytest.mark.parametrize("which", ["box_grid", "rect_grid"])
def test_box_tiled_exactly(which, request):
    grid, report = request.getfixturevalue(which)
    assert abs(report.volume_error) < 1e-10
    assert report.tessellation.stray_area == 0.0
    # every facet of the boundary lies on a face of the box, and their area is its surface
    lo, hi = grid.bounds
    size = hi - lo
    surface = 2 * sum(np.prod(np.delete(size, a)) for a in range(grid.dim))
    if grid.dim == 2:
        surface *= grid.thickness
    assert grid.boundary_area.sum() == pytest.approx(surface, rel=1e-10)


def _bisector_error(grid) -> float:
    """The largest | |v − x_i| − |v − x_j| | / |x_j − x_i| over the facets' vertices v:
    zero where every facet lies on the perpendicular bisector of its two nodes."""
    i, j = grid.element_nodes.T
    owner = np.repeat(np.arange(grid.n_elements), np.diff(grid.facet_vertex_offsets))
    v = grid.facet_vertices
    di = np.linalg.norm(v - grid.x[i[owner]], axis=1)
    dj = np.linalg.norm(v - grid.x[j[owner]], axis=1)
    return float(np.max(np.abs(di - dj) / grid.length[owner]))


@pytest.mark.parametrize("which", ["box_grid", "rect_grid"])
def test_cells_closed_and_bisectors(which, request):
    grid, _ = request.getfixturevalue(which)
    acc, tot = grid.closure()
    assert np.max(np.linalg.norm(acc, axis=1) / tot) < 1e-10
    np.testing.assert_allclose(grid.d.sum(axis=1), grid.length, rtol=1e-14)
    i, j = grid.element_nodes.T
    assert _bisector_error(grid) < 1e-9
    mid = 0.5 * (grid.x[i] + grid.x[j])
    assert np.max(np.abs(np.einsum("ij,ij->i", grid.facet_centroid - mid, grid.normal))
                  / grid.length) < 1e-9


def test_node_spacing_and_saturation(box_grid):
    grid, report = box_grid
    nodes = report.nodes
    assert nodes.min_distance >= 0.07 * (1 - 1e-12)
    assert nodes.covering_radius < 0.07
    assert grid.n_nodes == nodes.x.shape[0]


def test_reproducible_from_seed():
    s = Sample.box([1.0, 1.0])
    a = saturated_nodes(s, 0.08, seed=3).x
    b = saturated_nodes(s, 0.08, seed=3).x
    c = saturated_nodes(s, 0.08, seed=4).x
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_graded_density():
    """l_m grows from 0.04 to 0.12 along x: every pair respects the mean of its l_m."""
    from scipy.spatial import cKDTree

    s = Sample.box([1.0, 1.0])
    lm = lambda p: 0.04 + 0.08 * p[:, 0]  # noqa: E731
    x = saturated_nodes(s, lm, seed=1).x
    pairs = cKDTree(x).query_pairs(0.12, output_type="ndarray")
    d = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    lim = 0.5 * (lm(x[pairs[:, 0]]) + lm(x[pairs[:, 1]]))
    assert np.all(d >= lim * (1 - 1e-12))
    left = np.count_nonzero(x[:, 0] < 0.5)
    assert left > 2 * (x.shape[0] - left)


@pytest.mark.parametrize("l_m", [0.012, 0.008, 0.005])
def test_cylinder_volume(l_m):
    """A 225 mm disk, 16 mm thick: curved side clipped by tangent-plane images."""
    grid, report = random_grid(Sample.cylinder(0.1125, 0.016), l_m, seed=1)
    assert abs(report.volume_error) < 5e-3
    acc, tot = grid.closure()
    assert np.median(np.linalg.norm(acc, axis=1) / tot) < 1e-10


def test_a_thin_disk_whose_nodes_and_images_make_clusters_of_flat_simplices():
    """A disk barely thicker than l_m with its base sheet (the 4 mm desiccation disk's
    scene at l_m = 3.2 mm): its nodes, the sheet and their mirror images across the
    faces make clusters of coplanar, cocircular points, whose flat Delaunay simplices
    take their neighbours' circumcentres layer by layer. The grid is a Voronoi grid:
    every facet on its nodes' bisector, closed cells inside, the disk's volume."""
    grid, report = random_grid(Sample.cylinder(0.02, 0.004), 0.0032, seed=1,
                               sheets=[("bottom", 1.0e-4)])
    assert _bisector_error(grid) < 1e-9
    acc, tot = grid.closure()
    assert np.median(np.linalg.norm(acc, axis=1) / tot) < 1e-10
    assert abs(report.volume_error) < 5e-3


def test_moments_match_polygon_integration(box_grid):
    """The kernel's second moments equal a direct triangle-by-triangle integration."""
    grid, _ = box_grid
    rng = np.random.default_rng(0)
    for k in rng.choice(grid.n_elements, 25, replace=False):
        poly = grid.facet_polygon(k)
        n = grid.normal[k]
        s_ax, t_ax = grid.facet_axes[k]
        assert abs(s_ax @ n) < 1e-12 and abs(t_ax @ n) < 1e-12 and abs(s_ax @ t_ax) < 1e-12
        c = grid.facet_centroid[k]
        # fan triangles from the centroid, 3-point (edge midpoint) rule is exact for quadratics
        a, b = poly - c, np.roll(poly, -1, axis=0) - c
        area = 0.5 * np.linalg.norm(np.cross(a, b), axis=1)
        mids = [(a + b) / 2, a / 2, b / 2]
        i_ss = sum((m @ t_ax) ** 2 for m in mids) @ area / 3      # about s: ∫ t² dA
        i_tt = sum((m @ s_ax) ** 2 for m in mids) @ area / 3
        i_st = sum((m @ s_ax) * (m @ t_ax) for m in mids) @ area / 3
        assert area.sum() == pytest.approx(grid.area[k], rel=1e-10)
        np.testing.assert_allclose(grid.facet_moments[k], [i_ss, i_tt],
                                   rtol=1e-9, atol=1e-12 * grid.area[k] ** 2)
        assert abs(i_st) < 1e-9 * grid.area[k] ** 2      # principal axes


def test_disk_2d_volume():
    grid, report = random_grid(Sample.disk(0.5), 0.04, seed=2)
    assert abs(report.volume_error) < 5e-3
    assert grid.surface_names == ("side",)


def test_geo_file(tmp_path):
    geo = tmp_path / "s.geo"
    geo.write_text('SetFactory("OpenCASCADE");\nBox(1) = {0, 0, 0, 0.3, 0.2, 0.1};\n'
                   'Physical Surface("base") = {5};\n')
    s = Sample.from_file(geo)
    assert s.volume == pytest.approx(0.006)
    assert "base" in s.surface_names
    grid, report = random_grid(s, 0.04, seed=0)
    assert abs(report.volume_error) < 1e-10
    assert grid.boundary_facets("base").size > 0


@pytest.mark.slow
def test_dfn_area_converges():
    """Marked facets projected on a disk fracture approach its area (seed Fig. 4)."""
    s = Sample.box([1.0, 1.0, 1.0])
    n = np.array([1.0, 0.5, 0.3]) / np.linalg.norm([1.0, 0.5, 0.3])
    f = Disk([0.5, 0.5, 0.5], n, 0.35)
    rms = []
    for l_m in (0.12, 0.07, 0.045):
        errs = []
        for seed in range(4):
            g, _ = random_grid(s, l_m, seed=seed, fractures=[f])
            m = g.fracture >= 0
            errs.append((g.area[m] * np.abs(g.normal[m] @ n)).sum() / f.size - 1)
        rms.append(float(np.sqrt(np.mean(np.square(errs)))))
    assert rms[-1] < 0.03
    assert rms[-1] < rms[0]


def test_intersecting_fractures_connected():
    """Two crossing planes: one connected marked set, facets of both near the line."""
    s = Sample.box([1.0, 1.0, 0.5])
    f1 = Polygon([[0.5, -1, -1], [0.5, 2, -1], [0.5, 2, 2], [0.5, -1, 2]])
    f2 = Disk([0.5, 0.5, 0.25], [0.3, 1.0, 0.0], 0.4)
    g, _ = random_grid(s, 0.06, seed=4, fractures=[f1, f2])
    marked = np.flatnonzero(g.fracture >= 0)
    assert {0, 1} <= set(g.fracture[marked].tolist())
    pairs, length = facet_adjacency(g, marked)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    pos = {e: k for k, e in enumerate(marked)}
    a = np.array([pos[e] for e in pairs[:, 0]])
    b = np.array([pos[e] for e in pairs[:, 1]])
    adj = coo_matrix((np.ones(a.size), (a, b)), shape=(marked.size,) * 2)
    ncomp, _ = connected_components(adj, directed=False)
    assert ncomp == 1
    assert np.all(length > 0)
    # connections crossing both fractures lie near their intersection line
    c = g.fracture_crossings
    ids, counts = np.unique(c[:, 0], return_counts=True)
    both = ids[counts == 2]
    assert both.size > 0
    mid = g.facet_centroid[both]
    d1 = np.abs(mid[:, 0] - 0.5)
    n2 = np.array([0.3, 1.0, 0.0]) / np.linalg.norm([0.3, 1.0, 0.0])
    d2 = np.abs((mid - [0.5, 0.5, 0.25]) @ n2)
    assert np.all(np.maximum(d1, d2) < 0.06 * 1.5)
    verts, tris, elem = fracture_surface(g)
    assert tris.shape[1] == 3 and set(elem.tolist()) == set(marked.tolist())


def test_dfn_2d_segment_and_files(tmp_path):
    g, _ = random_grid(Sample.box([1.0, 1.0]), 0.03, seed=2,
                       fractures=[Segment([0.1, 0.2], [0.9, 0.7])])
    m = g.fracture >= 0
    # marked facet lengths projected on the trace's normal approach its length
    t = np.array([0.8, 0.5]) / np.linalg.norm([0.8, 0.5])
    nrm = np.array([-t[1], t[0]])
    proj = (g.area[m] * np.abs(g.normal[m] @ nrm)).sum()
    assert proj == pytest.approx(np.hypot(0.8, 0.5), rel=0.05)
    (tmp_path / "f.csv").write_text("type,ax,ay,bx,by\nsegment,0,0,1,1\n")
    (tmp_path / "f.json").write_text('[{"type": "disk", "centre": [0, 0, 0], '
                                     '"normal": [0, 0, 1], "radius": 2}]')
    assert isinstance(read_fractures(tmp_path / "f.csv")[0], Segment)
    assert read_fractures(tmp_path / "f.json")[0].radius == 2
    with pytest.raises(ValueError, match="unknown fracture type"):
        (tmp_path / "g.csv").write_text("type,ax\nplane,0\n")
        read_fractures(tmp_path / "g.csv")


@pytest.mark.parametrize("suffix", [".brep", ".step"])
def test_cad_files(tmp_path, suffix):
    import gmsh

    path = tmp_path / f"c{suffix}"
    gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, 0.01, 0.05)
    gmsh.model.occ.synchronize()
    gmsh.write(str(path))
    gmsh.finalize()
    s = Sample.from_file(path)
    assert s.volume == pytest.approx(np.pi * 0.05 ** 2 * 0.01, rel=1e-9)
    assert s.surface_names == ("zmin", "zmax", "side")
    grid, report = random_grid(s, 0.006, seed=0)
    assert abs(report.volume_error) < 5e-3


VORONOI_CASE = """
grid:
  type: voronoi
  sample: {shape: box, size: [0.1, 0.1, 0.05]}
  l_m: 0.012
  seed: 3
  fractures:
    f1: {type: disk, centre: [0.05, 0.05, 0.025], normal: [1, 0, 0], radius: 0.03}
    f2: {type: polygon, vertices: [[0, 0, 0.02], [0.1, 0, 0.02], [0.1, 0.1, 0.03]]}
time: {end: 1, step: 1}
flow: {model: prescribed}
"""


def test_voronoi_grid_cli(write_case, cli, tmp_path):
    import subprocess
    import sys

    from coupler.results import open_results
    from tests.test_results import CHECK

    case = write_case(VORONOI_CASE)
    out = tmp_path / "g.nc"
    code, text, err = cli("grid", case, "-o", out)
    assert code == 0, err
    ds = open_results(out)
    assert float(ds["volume"].sum()) == pytest.approx(0.1 * 0.1 * 0.05, rel=1e-10)
    assert set(np.unique(ds["fracture"].values)) == {-1, 0, 1}
    assert ds["fracture"].dims == ("element",) and ds["area"].attrs["units"] == "m2"
    if CHECK.is_file():
        r = subprocess.run([sys.executable, CHECK, out], capture_output=True, text=True)
        assert r.returncode == 0, r.stdout
    assert cli("export", out, "-o", tmp_path / "g.xdmf")[0] == 0
    assert (tmp_path / "g_fractures.xdmf").exists()
    assert cli("plot", out, "-o", tmp_path / "g.png")[0] == 0
    # the same grid twice from the same seed
    assert cli("grid", case, "-o", tmp_path / "h.nc")[0] == 0
    np.testing.assert_array_equal(open_results(tmp_path / "h.nc")["x"].values, ds["x"].values)


@pytest.mark.parametrize("override, path, words", [
    ("grid.sample.shape=sphere", "grid.sample.shape", "unknown shape 'sphere'"),
    ("grid.l_m=-0.01", "grid.l_m", "outside > 0"),
    ("grid.l_m=0.01 - 10 * x", "grid.l_m", "l_m must be positive"),
    ("grid.fractures.f1.type=segment", "grid.fractures.f1.centre", "unknown key"),
    ("grid.fractures.f1.radius=-1", "grid.fractures.f1.radius", "outside > 0"),
    ("grid.fractures.f2.vertices=[[0, 0], [1, 1], [1, 0]]", "grid.fractures.f2.vertices[0]",
     "expected 3 coordinates"),
    ("grid.fractures.f2.vertices=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 1]]",
     "grid.fractures.f2", "not coplanar"),
    ("grid.fracture_file=none.csv", "grid.fracture_file", "file not found"),
    ("grid.margin=0.9", "grid.margin", "outside [0.05, 0.5]"),
    ("grid.sheets={s: {surface: bottom, offset: 0.01}}", "grid.sheets", "must lie in"),
    ("grid.sheets={s: {surface: bottom}}", "grid.sheets.s.offset", "missing required key"),
    ("grid.sheets={s: {surface: roof, offset: 1.0e-4}}", "grid.sheets", "no surface 'roof'"),
    ("grid.l_m=0.2", "grid", "no node fits in the sample"),      # 0.06 m of a 0.05 m box
])
def test_voronoi_validation(write_case, cli, override, path, words):
    code, _, err = cli("validate", write_case(VORONOI_CASE), "--set", override)
    assert code == 2, err
    assert f"{path}:" in err and words in err, err


@pytest.mark.parametrize("sample, l_m", [(Sample.box([1.0, 0.7, 0.5]), 0.08),
                                         (Sample.box([1.0, 2.0]), 0.06),
                                         (Sample.cylinder(0.1125, 0.016), 0.006)],
                         ids=["box", "rectangle", "disk"])
def test_pruned_images_give_the_same_grid(sample, l_m):
    """Images only for nodes whose cells reach a plane (power-diagram test) change nothing."""
    from geometry import voronoi_grid

    nodes = saturated_nodes(sample, l_m, seed=5).x
    full = sample.images(nodes, 1.4 * l_m, prune=False)
    pruned = sample.images(nodes, 1.4 * l_m, prune=True)
    assert pruned.points.shape[0] < full.points.shape[0]
    a, _ = voronoi_grid(nodes, full, sample.surface_names)
    b, _ = voronoi_grid(nodes, pruned, sample.surface_names)
    np.testing.assert_array_equal(a.element_nodes, b.element_nodes)
    np.testing.assert_allclose(b.area, a.area, rtol=1e-12, atol=1e-15 * a.area.max())
    np.testing.assert_allclose(b.volume, a.volume, rtol=1e-12)
    np.testing.assert_array_equal(np.sort(a.boundary_node), np.sort(b.boundary_node))


@pytest.mark.slow
def test_node_sheet_along_the_base():
    """A sheet of nodes 0.1 mm above a disk's base (the seed's restrained layer): the
    sheet lies in its plane, l_m apart and saturated in it (every point of the plane at
    margin × l_m from the side is within l_m of a sheet node), its cells are slabs along
    the base, on average thinner than l_m / 2 (their volume over the base
    area), and the grid still tiles the disk."""
    R, H, l_m, off = 0.03, 0.008, 0.002, 1.0e-4
    sample = Sample.cylinder(R, H)
    grid, report = random_grid(sample, l_m, seed=2, sheets=[("bottom", off)])
    plain, _ = random_grid(sample, l_m, seed=2)
    x = grid.x
    sheet = np.flatnonzero(np.abs(x[:, 2] - off) < 1e-12)
    assert sheet.size == x.shape[0] - plain.x.shape[0]
    np.testing.assert_array_equal(x[:plain.x.shape[0]], plain.x)   # volume nodes unchanged
    from scipy.spatial import cKDTree
    xy = x[sheet, :2]
    d, _ = cKDTree(xy).query(xy, k=2)
    assert d[:, 1].min() >= l_m * (1 - 1e-9)
    rng = np.random.default_rng(0)
    probe = rng.uniform(-R, R, (20000, 2))
    probe = probe[np.hypot(*probe.T) <= R - 0.3 * l_m]
    assert cKDTree(xy).query(probe)[0].max() < l_m
    assert abs(report.volume_error) < 5e-3
    height = grid.volume[sheet].sum() / (np.pi * R ** 2)
    assert off < height < 0.5 * l_m
    with pytest.raises(ValueError, match="a node sheet needs a plane"):
        random_grid(sample, l_m, seed=2, sheets=[("side", off)])
    with pytest.raises(ValueError, match="no surface 'floor'"):
        random_grid(sample, l_m, seed=2, sheets=[("floor", off)])
    with pytest.raises(ValueError, match=r"offset .* must lie in"):
        random_grid(sample, l_m, seed=2, sheets=[("bottom", 0.4 * l_m)])
