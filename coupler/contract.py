"""The results contract, checked: the names, dimensions and units every results and
grid file this project writes holds (``coupler check FILE.nc``).

The contract (see :mod:`coupler.results`): dimensions ``time``, ``node``, ``element``,
``dim``; coordinates ``time`` [s], strictly increasing, ``x (node, dim)`` [m],
``element_nodes (element, two)``; the fields below with their dimensions and units, a
``long_name`` each, finite values, saturation and damage in [0, 1]. Fields that may be
NaN by design (fracture-cell fields off the cells) are not in the table.

>>> import xarray as xr, numpy as np
>>> ds = xr.Dataset({"x": (("node", "dim"), np.zeros((2, 3)), {"units": "km",
...                                                           "long_name": "position"})})
>>> check(ds)
["x: units 'km', expected 'm'"]
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["CONTRACT", "check", "check_file"]

#: name: (dimensions, units; None for an index without units)
CONTRACT: dict[str, tuple[tuple[str, ...], str | None]] = {
    "x": (("node", "dim"), "m"),
    "element_nodes": (("element", "two"), None),
    "saturation": (("time", "node"), "1"),
    "gas_pressure": (("time", "node"), "Pa"),
    "liquid_pressure": (("time", "node"), "Pa"),
    "displacement": (("time", "node", "dim"), "m"),
    "stress": (("time", "node", "dim", "dim2"), "Pa"),
    "normal_stress": (("time", "element"), "Pa"),
    "damage": (("time", "element"), "1"),
    "crack_opening": (("time", "element"), "m"),
    "probe_x": (("probe", "dim"), "m"),
    "load": (("time",), "N"),
    "load_displacement": (("time",), "m"),
    "volume": (("node",), "m3"),
    "area": (("element",), "m2"),
    "facet_centroid": (("element", "dim"), "m"),
    "fracture": (("element",), None),
}

#: spellings of a unit that mean the same
UNIT_SPELLINGS = {"1": {"1", "", "-", "dimensionless"}, "m3": {"m3", "m^3", "m**3"},
                  "m2": {"m2", "m^2", "m**2"}, "s": {"s", "seconds"}}

#: fields bounded to [0, 1]
UNIT_INTERVAL = ("saturation", "damage")


def _dims_match(got: tuple[str, ...], want: tuple[str, ...]) -> bool:
    # "dim2" is the second spatial axis of a tensor: any name that starts with "dim"
    return len(got) == len(want) and all(
        w == "two" or g == w or (w == "dim2" and g.startswith("dim"))
        for g, w in zip(got, want))


def check(ds) -> list[str]:
    """The contract's problems in the :class:`xarray.Dataset` ``ds`` (none: [])."""
    problems = []
    if "time" in ds.variables:
        t = np.asarray(ds["time"].values, dtype=float)
        if str(ds["time"].attrs.get("units")) not in UNIT_SPELLINGS["s"]:
            problems.append("time: units should be s")
        if t.size > 1 and np.any(np.diff(t) <= 0):
            problems.append("time: not strictly increasing")
    for name, (dims, units) in CONTRACT.items():
        if name not in ds.variables:
            continue
        v = ds[name]
        if not _dims_match(tuple(v.dims), dims):
            problems.append(f"{name}: dims {tuple(v.dims)}, expected {dims}")
        if units is not None:
            u = str(v.attrs.get("units", "<missing>"))
            if u not in UNIT_SPELLINGS.get(units, {units}):
                problems.append(f"{name}: units {u!r}, expected {units!r}")
        if "long_name" not in v.attrs:
            problems.append(f"{name}: no long_name attribute")
        if np.issubdtype(v.dtype, np.floating) and v.size \
                and not np.isfinite(v.values).all():
            problems.append(f"{name}: contains NaN or inf")
    for name in UNIT_INTERVAL:
        if name in ds.variables and ds[name].size:
            a = np.asarray(ds[name].values, dtype=float)
            if np.nanmin(a) < -1e-9 or np.nanmax(a) > 1 + 1e-9:
                problems.append(f"{name}: outside [0, 1]")
    return problems


def check_file(path) -> list[str]:
    """The contract's problems in the results or grid file ``path``; a file that is not
    one raises :class:`~coupler.results.ResultsFileError`."""
    from .results import open_results

    return check(open_results(Path(path)))
