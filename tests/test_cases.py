"""Every case file validates and runs at reduced size, and checks its key numbers."""

import numpy as np
import pytest

from coupler import load_case, run
from coupler.post import probe_series
from coupler.results import open_results
from tests.conftest import CASES

ALL_CASES = sorted(CASES.glob("*.yaml"))


@pytest.mark.parametrize("path", ALL_CASES, ids=lambda p: p.stem)
@pytest.mark.slow
def test_case_validates(path, cli):
    code, out, err = cli("validate", path)
    assert code == 0, err


def _wetting_series(z, t, s0=0.65, length=0.02, diffusivity=8e-10, pairs=4):
    """Column wetted at z = 0, closed at z = L: method of images (Carslaw and Jaeger)."""
    from scipy.special import erfc

    with np.errstate(divide="ignore", invalid="ignore"):
        s = 2 * np.sqrt(diffusivity * np.asarray(t, dtype=float))
        u = sum((-1) ** n * (erfc((2 * n * length + z) / s)
                             + erfc((2 * (n + 1) * length - z) / s)) for n in range(pairs))
    return s0 + (1 - s0) * np.clip(np.nan_to_num(u, nan=0.0), 0, 1)


def test_wetting_column(tmp_path):
    """P1 (z = 14.5 mm) rises from 0.65 to above 0.99 between 8 and 10 days.

    Reference: the diffusion series by images, computed here independently of the
    case's expression evaluator."""
    case = load_case(CASES / "wetting_column.yaml", ["time.output_interval=43200"])
    assert run(case, tmp_path / "w.nc").status == "completed"
    ds = open_results(tmp_path / "w.nc")
    t = ds["time"].values
    s = probe_series(ds, "P1", "saturation")
    z = ds["x"].values[int(ds["probe_node"].values[0]), 2]
    np.testing.assert_allclose(s, _wetting_series(z, t), rtol=1e-12)
    assert s[0] == 0.65
    t99 = t[np.argmax(s > 0.99)] / 86400
    assert 8.0 <= t99 <= 10.0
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


def test_swelling_column(tmp_path):
    """Confined column: one force, σ = −(E α_s ⟨ΔS⟩ + 0.12 MPa) − α_p ⟨ΔP⟩ (seed Eqs. 6,
    9–11; docs/theory.md §5), 5.12 MPa when saturated; α_p shifts it by the gas pressure."""
    res = {}
    for alpha in (0.0, 1.0):
        case = load_case(CASES / "swelling_column.yaml",
                         [f"mechanics.coupling.biot_coefficient={alpha}",
                          "time.output_interval=86400"])
        assert run(case, tmp_path / f"s{alpha}.nc").status == "completed"
        res[alpha] = open_results(tmp_path / f"s{alpha}.nc")
    ds = res[0.0]
    S = ds["saturation"].values
    Se = 0.5 * (S[:, 1:] + S[:, :-1])
    expect = -(18e6 * 0.794 * (Se - Se[0]).mean(axis=1) + 0.12e6)
    szz = probe_series(ds.assign(szz=ds["stress"][..., 2, 2]), "P1", "szz")
    np.testing.assert_allclose(szz, expect, rtol=1e-9)
    assert szz[0] == pytest.approx(-0.12e6, rel=1e-12)
    assert 5.0e6 < -szz[-1] < 5.13e6
    # saturated: E α_s (1 − 0.65) + 0.12 MPa = 5.1222 MPa, the seed's 5.12
    assert 18e6 * 0.794 * 0.35 + 0.12e6 == pytest.approx(5.12e6, rel=1e-3)
    P = np.maximum(ds["gas_pressure"].values, ds["liquid_pressure"].values)
    Pe = 0.5 * (P[:, 1:] + P[:, :-1])
    one = res[1.0]
    szz1 = probe_series(one.assign(szz=one["stress"][..., 2, 2]), "P1", "szz")
    np.testing.assert_allclose(szz1 - szz, -(Pe - Pe[0]).mean(axis=1), rtol=1e-9, atol=1e-3)
    assert (szz1 - szz).min() < -1e4       # the trapped-air over-pressure shows


def test_cases_that_extend_a_base_resolve_as_before():
    """The shipped cases that repeat a base say so (``extends``), and every shipped case
    resolves to the configuration it had when each was written out in full
    (``tests/data/resolved_cases.json``, recorded from those files; keys added to the
    schema since appear there with their defaults)."""
    import json

    from tests.conftest import ROOT

    recorded = json.loads((ROOT / "tests" / "data" / "resolved_cases.json").read_text())
    extending = []
    for path in sorted(CASES.glob("*.yaml")):
        config = load_case(path).config
        as_json = json.loads(json.dumps(config, sort_keys=True, default=str))
        assert as_json == recorded[path.name], path.name
        if "extends:" in path.read_text():
            extending.append(path.name)
    assert set(extending) >= {"desiccation_8mm.yaml", "desiccation_4mm.yaml",
                              "desiccation_8mm_compliant.yaml",
                              "desiccation_4mm_compliant.yaml", "swelling_continuum.yaml"}


def _left_out(config: dict, given, path: str = ""):
    """``(dotted path, value)`` of every key of the validated ``config`` that the case's
    data ``given`` leaves out (into sections filled in whole, and into the entries of
    the mappings the data gives)."""
    for name, value in config.items():
        where = f"{path}.{name}" if path else name
        inside = given.get(name) if isinstance(given, dict) else None
        if isinstance(given, dict) and name in given and not isinstance(inside, dict):
            continue                                  # set by the case
        if isinstance(value, dict) and (inside is not None or value):
            yield from _left_out(value, inside, where)
        elif inside is None:
            yield where, value


@pytest.mark.parametrize("path", ALL_CASES, ids=lambda p: p.stem)
def test_the_schema_tells_the_defaults_that_validation_fills_in(path):
    """``coupler.schema.default_at``, which reads a key's default from the schema (for a
    results file written before the key existed), gives what validation fills in for
    every key a shipped case leaves out, in the variants the case chooses."""
    import yaml

    from coupler.case import case_schema, resolve_extends
    from coupler.schema import default_at

    given = resolve_extends(yaml.safe_load(path.read_text()), path.parent, (path,))
    config, schema = load_case(path).config, case_schema()
    left_out = [(where, value) for where, value in _left_out(config, given)
                if where != "case.name"]            # the loader names a case by its file
    assert len(left_out) > 20
    for where, value in left_out:
        assert default_at(schema, where, config) == value, where
    if config["mechanics"]["model"] == "rbsn":
        with pytest.raises(KeyError, match="section"):
            default_at(schema, "mechanics.solver", config)
