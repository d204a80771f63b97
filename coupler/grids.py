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
                                   origin=cfg["origin"])
        if kind == "regular":
            return geometry.regular_grid(cfg["size"], cfg["cells"], origin=cfg["origin"],
                                         thickness=cfg["thickness"])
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
