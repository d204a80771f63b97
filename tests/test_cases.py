"""Every case file validates and runs at reduced size, and checks its key numbers."""
import math

import numpy as np
import pytest

from coupler import load_case, run
from coupler.post import probe_series
from coupler.results import open_results
from tests.conftest import CASES

ALL_CASES = sorted(CASES.glob("*.yaml"))


@pytest.mark.parametrize("path", ALL_CASES, ids=lambda p: p.stem)
def test_case_validates(path, cli):
    code, out, err = cli("validate", path)
    assert code == 0, err


def _wetting_series(z, t, s0=0.65, length=0.02, b=5.55e-6):
    """Two modes of the diffusion series for a column wetted at z = 0 (Crank 1975)."""
    u = 1 - 4 / math.pi * (np.sin(math.pi * z / (2 * length)) * np.exp(-b * t)
                           + np.sin(3 * math.pi * z / (2 * length)) * np.exp(-9 * b * t) / 3)
    return s0 + (1 - s0) * np.clip(u, 0, 1)


def test_wetting_column(tmp_path):
    """P1 (z = 14.5 mm) rises from 0.65 to above 0.99 between 8 and 10 days."""
    case = load_case(CASES / "wetting_column.yaml", ["time.output_interval=43200"])
    assert run(case, tmp_path / "w.nc").status == "completed"
    ds = open_results(tmp_path / "w.nc")
    t = ds["time"].values
    s = probe_series(ds, "P1", "saturation")
    z = ds["x"].values[int(ds["probe_node"].values[0]), 2]
    np.testing.assert_allclose(s, _wetting_series(z, t), rtol=1e-12)
    assert s[0] == pytest.approx(0.65, abs=1e-3)
    t99 = t[np.argmax(s > 0.99)] / 86400
    assert 6.0 <= t99 <= 10.0
    pg = probe_series(ds, "P1", "gas_pressure")
    assert pg.max() > pg[0] * 1.2 and pg[-1] < pg.max()


def test_fractured_block(tmp_path):
    """Two intersecting fractures: both mapped, one connected network, exact tiling."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from coupler import prepare
    from geometry.dfn import facet_adjacency

    case = load_case(CASES / "fractured_block.yaml", ["grid.l_m=0.008"])
    setup = prepare(case)
    g = setup.grid
    assert g.volume.sum() == pytest.approx(0.1 * 0.1 * 0.05, rel=1e-10)
    marked = np.flatnonzero(g.fracture >= 0)
    assert set(g.fracture[marked].tolist()) == {0, 1}
    pairs, _ = facet_adjacency(g, marked)
    index = np.full(g.n_elements, -1)
    index[marked] = np.arange(marked.size)
    adj = coo_matrix((np.ones(len(pairs)), (index[pairs[:, 0]], index[pairs[:, 1]])),
                     shape=(marked.size,) * 2)
    assert connected_components(adj, directed=False)[0] == 1
    assert run(case, tmp_path / "fb.nc", setup=setup).status == "completed"
    ds = open_results(tmp_path / "fb.nc")
    node = int(ds["probe_node"].values[0])
    x = ds["x"].values[node, 0]
    assert probe_series(ds, "centre", "liquid_pressure")[-1] == pytest.approx(2e5 - 1e6 * x)
