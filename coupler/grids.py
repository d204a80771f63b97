"""Build the shared grid from a case's ``grid`` section."""
from __future__ import annotations

import os
from typing import Any, Mapping

import numpy as np

from .schema import CaseError

__all__ = ["build_grid", "probe_nodes"]


#: Memory a run needs per node, by the grid's kind [bytes]: measured on ``coupler
#: validate`` (prescribed flow on a 10⁶-cell column: 1.2 kB per cell; the 8 mm
#: desiccation disk, two-phase flow and the lattice: 31 kB per node), doubled for the
#: factorisations and Newton work arrays a run adds.
BYTES_PER_NODE = {1: 2_500, 2: 20_000, 3: 60_000}


def machine_memory() -> int:
    """This machine's physical memory [bytes]."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):    # pragma: no cover - not POSIX
        return 2 ** 40


def check_size(n_nodes: float, dim: int, key: str, how: str) -> None:
    """Refuse a grid of about ``n_nodes`` nodes whose run would not fit in memory."""
    need = n_nodes * BYTES_PER_NODE[dim]
    have = machine_memory()
    if need > have:
        raise CaseError(key, f"{how} gives about {n_nodes:.3g} nodes, which would need "
                             f"about {need / 2 ** 30:.3g} GiB of memory; this machine has "
                             f"{have / 2 ** 30:.3g} GiB")


def build_grid(cfg: Mapping[str, Any]):
    """A :class:`geometry.Grid` for a validated ``grid`` section; refuses a grid too
    large for this machine's memory before building it (:func:`check_size`)."""
    import geometry

    kind = cfg["type"]
    if kind == "column":
        check_size(cfg["cells"], 1, "grid.cells", f"{cfg['cells']} cells")
    elif kind == "regular":
        n = float(np.prod(np.asarray(cfg["cells"], dtype=float) + 1))
        check_size(n, len(cfg["cells"]), "grid.cells", f"{cfg['cells']} cells")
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
    except CaseError:
        raise
    except ValueError as exc:
        raise CaseError("grid", str(exc)) from None
    raise CaseError("grid.type", f"unknown grid type {kind!r}")  # unreachable after validation


def make_sample(cfg: Mapping[str, Any]):
    """A :class:`geometry.Sample` from a validated ``grid.sample`` section; a sample
    that gmsh cannot build is bad input naming the sample's keys."""
    keys = ", ".join(f"grid.sample.{k}" for k in cfg if k != "shape")
    try:
        with np.errstate(invalid="raise", over="raise", divide="raise"):
            sample = _make_sample(cfg)
    except CaseError:
        raise
    except Exception as exc:          # gmsh / OpenCASCADE raise plain Exceptions
        raise CaseError("grid.sample", f"gmsh cannot build this {cfg['shape']} ({keys}): "
                                       f"{str(exc).strip() or type(exc).__name__}") from None
    if not (np.all(np.isfinite(sample.bbox)) and np.isfinite(sample.volume)
            and sample.volume > 0):
        raise CaseError("grid.sample", f"gmsh cannot build this {cfg['shape']} ({keys}): "
                                       f"its volume is {sample.volume:g}")
    return sample


def _make_sample(cfg: Mapping[str, Any]):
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
    check_size(estimate_nodes(sample, lm), sample.dim, "grid.l_m",
               f"l_m = {lm.text} m in a sample of {sample.volume:.3g} "
               f"m{'³' if sample.dim == 3 else '²'}")
    if lm.is_constant:
        l_m = lm()
    else:
        def l_m(p, _e=lm):
            return _e.on_points(p, 0.0)
    fractures = make_fractures(cfg, sample.dim)
    sheets = [(v["surface"], v["offset"]) for v in cfg["sheets"].values()]
    conforming = None
    if cfg["conforming_fractures"]:
        if not fractures:
            raise CaseError("grid.conforming_fractures", "the grid has no fractures")
        if not lm.is_constant:
            raise CaseError("grid.conforming_fractures", "needs a constant l_m")
        names = list(cfg["fractures"]) + [f"file {k}" for k in
                                          range(len(fractures) - len(cfg["fractures"]))]
        conforming = (names, cfg["conforming_offset"])
    try:
        grid, _ = random_grid(sample, l_m, seed=cfg["seed"], margin=cfg["margin"],
                              fractures=fractures, thickness=cfg["thickness"], sheets=sheets,
                              conforming=conforming)
    except ValueError as exc:
        if sheets and "sheet" in str(exc):
            raise CaseError("grid.sheets", str(exc)) from None
        if conforming and "fracture" in str(exc):
            raise CaseError("grid.conforming_fractures", str(exc)) from None
        raise
    return grid


def estimate_nodes(sample, l_m) -> float:
    """About how many nodes a saturated node set with minimum distance ``l_m`` (an
    :class:`~coupler.expressions.Expression` of x, y, z) puts in ``sample``: 1.2 V /
    l_m³ in 3-D (the 225 mm disks: 1.1–1.2, boundary nodes included), 1.2 A / l_m² in
    2-D. Checks that ``l_m`` is positive and finite over the sample."""
    lo, hi = sample.bbox
    axes = [np.linspace(a, b, 12) for a, b in zip(lo, hi)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, sample.dim)
    inside = pts[sample.inside(pts)]
    pts = inside if len(inside) else pts
    with np.errstate(all="ignore"):
        values = l_m.on_points(pts, 0.0)
    bad = ~(np.isfinite(values) & (values > 0))
    if bad.any():
        k = int(np.argmax(bad))
        raise CaseError("grid.l_m", f"l_m must be positive and finite: {l_m.text!r} gives "
                                    f"{values[k]:g} m at {np.round(pts[k], 12).tolist()} m")
    return 1.2 * sample.volume * float(np.mean(values ** -float(sample.dim)))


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
