"""The results contract (coupler.contract, ``coupler check``): the files the project
writes keep it, and each kind of breach is found."""
from __future__ import annotations

import numpy as np
import pytest

from coupler.contract import check, check_file
from coupler.results import open_results
from tests.conftest import CASES


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """A prescribed-flow column, the lattice under it (stress, displacement), a cracking
    2-D lattice and a grid file, each written by the CLI."""
    from coupler.cli import main

    d = tmp_path_factory.mktemp("contract")
    runs = {"column": ["run", CASES / "wetting_column.yaml", "--set", "time.end=43200"],
            "lattice": ["run", CASES / "swelling_column.yaml", "--set", "time.end=43200"],
            "cracks": ["run", CASES / "uniaxial_tension_2d.yaml", "--set", "time.end=120",
                       "--set", "grid.l_m=0.008"],
            "grid": ["grid", CASES / "fractured_block.yaml", "--set", "grid.l_m=0.012"]}
    out = {}
    for name, argv in runs.items():
        out[name] = d / f"{name}.nc"
        assert main([str(a) for a in argv] + ["-o", str(out[name])]
                    + (["--progress", "none"] if argv[0] == "run" else [])) == 0
    return out


@pytest.mark.parametrize("name", ["column", "lattice", "cracks", "grid"])
def test_written_files_keep_the_contract(written, name, cli):
    assert check_file(written[name]) == []
    code, out, _ = cli("check", written[name])
    assert code == 0 and out.strip().endswith(": ok")


def test_each_breach_is_found(written):
    ds = open_results(written["lattice"])
    assert "stress" in ds and "displacement" in ds
    bad = ds.copy(deep=True)
    bad["x"].attrs["units"] = "mm"
    del bad["saturation"].attrs["long_name"]
    bad["saturation"].values[-1, 0] = 1.5
    bad["damage"] = bad["damage"] * 0 - 0.5
    bad["volume"].values[0] = np.nan
    bad = bad.assign_coords(time=bad["time"].values[::-1])
    bad["time"].attrs["units"] = "h"
    bad["area"] = bad["area"].rename({"element": "cell"})
    found = check(bad)
    for words in ("x: units 'mm', expected 'm'", "saturation: no long_name",
                  "saturation: outside [0, 1]", "damage: outside [0, 1]",
                  "volume: contains NaN or inf", "time: not strictly increasing",
                  "time: units should be s", "area: dims ('cell',)"):
        assert any(p.startswith(words) for p in found), (words, found)
    assert check(ds) == []


def test_check_exit_codes(written, cli, tmp_path):
    ds = open_results(written["column"])
    ds["saturation"].attrs["units"] = "percent"
    broken = tmp_path / "broken.nc"
    ds.to_netcdf(broken, engine="h5netcdf")
    code, out, _ = cli("check", written["column"], broken)
    assert code == 1
    assert "saturation: units 'percent', expected '1'" in out and "1 problem(s)" in out
    (tmp_path / "empty.nc").write_bytes(b"")
    code, _, err = cli("check", tmp_path / "empty.nc")
    assert code == 2 and "is empty" in err
