"""Build the shared grid from a case's ``grid`` section."""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from .schema import CaseError

__all__ = ["build_grid", "probe_nodes"]


def build_grid(cfg: Mapping[str, Any]):
    """A :class:`geometry.Grid` for a validated ``grid`` section."""
    import geometry

    kind = cfg["type"]
    try:
        if kind == "column":
            return geometry.column(cfg["length"], cfg["cells"], cfg["cross_section"],
                                   nodes=cfg["nodes"],
                                   origin=cfg["origin"])
        if kind == "regular":
            return geometry.regular_grid(cfg["size"], cfg["cells"], origin=cfg["origin"],
                                         thickness=cfg["thickness"])
        if kind == "voronoi":
            return _voronoi(cfg)
        if kind == "file":
            import xarray as xr

            try:
                with xr.open_dataset(cfg["path"]) as ds:
                    return geometry.Grid.from_dataset(ds.load())
            except (OSError, KeyError) as exc:
                raise CaseError("grid.path", f"not a grid file written by `coupler grid`: {exc}") from None
    except ValueError as exc:
        raise CaseError("grid", str(exc)) from None
    raise CaseError("grid.type", f"unknown grid type {kind!r}")  # unreachable after validation


def make_sample(cfg: Mapping[str, Any]):
    """A :class:`geometry.Sample` from a validated ``grid.sample`` section."""
    from geometry import Sample

    shape = cfg["shape"]
    if shape == "box":
        if cfg["origin"] is not None and len(cfg["origin"]) != len(cfg["size"]):
            raise CaseError("grid.sample.origin", "must have as many entries as grid.sample.size")
        return Sample.box(cfg["size"], cfg["origin"])
    if shape == "cylinder":
        return Sample.cylinder(cfg["radius"], cfg["height"], cfg["base"])
    if shape == "disk":
        return Sample.disk(cfg["radius"], cfg["centre"])
    try:
        return Sample.from_file(cfg["path"])
    except ValueError as exc:
        raise CaseError("grid.sample.path", str(exc)) from None


def make_fractures(cfg: Mapping[str, Any], dim: int) -> list:
    """Reference fractures from ``grid.fractures`` and ``grid.fracture_file``."""
    from geometry import Disk, Polygon, Segment, read_fractures

    out = []
    for name, f in cfg["fractures"].items():
        path = f"grid.fractures.{name}"
        if (f["type"] == "segment") != (dim == 2):
            raise CaseError(f"{path}.type", f"a {f['type']} fracture does not fit a {dim}-D sample")
        try:
            if f["type"] == "segment":
                out.append(Segment(f["a"], f["b"]))
            elif f["type"] == "disk":
                out.append(Disk(f["centre"], f["normal"], f["radius"]))
            else:
                out.append(Polygon(f["vertices"]))
        except ValueError as exc:
            raise CaseError(path, str(exc)) from None
    if cfg["fracture_file"]:
        try:
            out += read_fractures(cfg["fracture_file"])
        except (ValueError, OSError) as exc:
            raise CaseError("grid.fracture_file", str(exc)) from None
    return out


def _voronoi(cfg):
    from geometry import random_grid

    from .expressions import Expression

    sample = make_sample(cfg["sample"])
    lm = Expression(cfg["l_m"])
    if lm.is_constant:
        l_m = lm()
    else:
        def l_m(p, _e=lm):
            return _e.on_points(p, 0.0)
    fractures = make_fractures(cfg, sample.dim)
    sheets = [(v["surface"], v["offset"]) for v in cfg["sheets"].values()]
    try:
        grid, _ = random_grid(sample, l_m, seed=cfg["seed"], margin=cfg["margin"],
                              fractures=fractures, thickness=cfg["thickness"], sheets=sheets)
    except ValueError as exc:
        if not sheets or "sheet" not in str(exc):
            raise
        raise CaseError("grid.sheets", str(exc)) from None
    return grid


def probe_nodes(probes: Mapping[str, list], grid) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Names, positions ``(k, dim)`` and nearest nodes of the probes; checks they lie inside."""
    names = list(probes)
    if not names:
        return [], np.zeros((0, grid.dim)), np.zeros(0, dtype=np.int64)
    lo, hi = grid.bounds
    pts = []
    tol = 1e-9 * float(np.max(hi - lo))
    for name in names:
        p = np.asarray(probes[name], dtype=float)
        if p.size != grid.dim:
            raise CaseError(f"probes.{name}", f"has {p.size} coordinates, the grid is {grid.dim}-D")
        if np.any(p < lo - tol) or np.any(p > hi + tol):
            raise CaseError(f"probes.{name}", f"{p.tolist()} m is outside the grid "
                                              f"{lo.tolist()} … {hi.tolist()} m")
        pts.append(p)
    pts = np.array(pts)
    return names, pts, grid.nearest_node(pts)
