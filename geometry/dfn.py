"""Discrete fracture networks mapped onto the Voronoi grid (seed §2.4.2, Fig. 4).

A reference fracture, a segment in 2-D or a planar polygon or disk in 3-D, is represented
by the facets of every connection whose node–node segment crosses it within its extent.
Repeating this for each fracture gives the network; intersections need no special
treatment: a connection may cross several fractures.

Fractures come from a case file (``grid.fractures``) or from a CSV or JSON file
(:func:`read_fractures`).

>>> from geometry import regular_grid
>>> g = regular_grid([1.0, 1.0], [4, 4])
>>> marks = map_fractures(g, [Segment([0.5, 0.0], [0.5, 1.0])])
>>> int(marks.fracture.max()), int((marks.fracture == 0).sum())
(0, 4)
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

__all__ = ["Segment", "Polygon", "Disk", "FractureMarks", "map_fractures", "read_fractures",
           "facet_adjacency", "facet_edges", "fracture_surface"]


@dataclass(frozen=True)
class Segment:
    """A 2-D fracture trace from ``a`` to ``b`` [m]."""

    a: Sequence[float]
    b: Sequence[float]

    def crossing(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        a, b = np.asarray(self.a, float), np.asarray(self.b, float)

        def orient(u, v, w):
            return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - \
                   (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])
        d1, d2 = orient(a, b, p), orient(a, b, q)
        d3, d4 = orient(p, q, a), orient(p, q, b)
        # proper crossing, with a node exactly on the trace counted on its positive side
        return ((d1 > 0) != (d2 > 0)) & ((d3 > 0) != (d4 > 0))

    @property
    def size(self) -> float:
        """Length [m]."""
        return float(np.linalg.norm(np.subtract(self.b, self.a)))


@dataclass(frozen=True)
class Polygon:
    """A planar 3-D fracture polygon with vertices ``(k, 3)`` [m] in order."""

    vertices: Sequence[Sequence[float]]

    def __post_init__(self):
        v = np.asarray(self.vertices, float)
        if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 3:
            raise ValueError(f"a fracture polygon needs at least 3 vertices in 3-D, got shape {v.shape}")
        c = v.mean(0)
        _, sv, vt = np.linalg.svd(v - c)
        if sv[-1] > 1e-9 * sv[0]:
            raise ValueError("fracture polygon vertices are not coplanar")

    def _frame(self):
        v = np.asarray(self.vertices, float)
        c = v.mean(0)
        _, _, vt = np.linalg.svd(v - c)
        return v, c, vt[0], vt[1], vt[2]

    @property
    def normal(self) -> np.ndarray:
        return self._frame()[4]

    @property
    def size(self) -> float:
        """Area [m²]."""
        v, c, u, w, _ = self._frame()
        xy = np.stack([(v - c) @ u, (v - c) @ w], 1)
        x, y = xy[:, 0], xy[:, 1]
        return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))

    def crossing(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        v, c, u, w, n = self._frame()
        out = np.zeros(p.shape[0], bool)
        idx, x = _plane_crossing(p, q, c, n)
        if idx.size == 0:
            return out
        xy = np.stack([(x - c) @ u, (x - c) @ w], 1)
        poly = np.stack([(v - c) @ u, (v - c) @ w], 1)
        out[idx] = _inside_polygon(xy, poly)
        return out


@dataclass(frozen=True)
class Disk:
    """A 3-D disk fracture: ``centre`` [m], ``normal``, ``radius`` [m]."""

    centre: Sequence[float]
    normal: Sequence[float]
    radius: float

    @property
    def size(self) -> float:
        return float(np.pi * self.radius ** 2)

    def crossing(self, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        c = np.asarray(self.centre, float)
        n = np.asarray(self.normal, float)
        n = n / np.linalg.norm(n)
        out = np.zeros(p.shape[0], bool)
        idx, x = _plane_crossing(p, q, c, n)
        out[idx] = np.linalg.norm(x - c, axis=1) <= self.radius
        return out


def _plane_crossing(p: np.ndarray, q: np.ndarray, c: np.ndarray, n: np.ndarray):
    """Segments p→q that cross the plane through c with normal n (a node exactly on the
    plane counts on its negative side): their indices and crossing points."""
    sp, sq = (p - c) @ n, (q - c) @ n
    idx = np.flatnonzero((sp > 0) != (sq > 0))
    t = sp[idx] / (sp[idx] - sq[idx])
    return idx, p[idx] + t[:, None] * (q[idx] - p[idx])


def _inside_polygon(xy: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule for points ``(k, 2)`` in a simple polygon ``(v, 2)``."""
    x, y = xy[:, 0:1], xy[:, 1:2]
    x0, y0 = poly[:, 0][None], poly[:, 1][None]
    x1, y1 = np.roll(poly[:, 0], -1)[None], np.roll(poly[:, 1], -1)[None]
    straddle = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (np.count_nonzero(straddle & (x < xc), axis=1) % 2) == 1


@dataclass(frozen=True)
class FractureMarks:
    """Which connections cross which fractures."""

    #: (m,) the lowest id of the fractures a connection crosses, -1 where none
    fracture: np.ndarray
    #: (k, 2) every (connection, fracture id) crossing, including the second fracture
    #: of connections near an intersection
    crossings: np.ndarray


def map_fractures(grid, fractures: Sequence) -> FractureMarks:
    """Mark the connections whose node–node segment crosses each fracture."""
    p = grid.x[grid.element_nodes[:, 0]]
    q = grid.x[grid.element_nodes[:, 1]]
    pairs = []
    for fid, f in enumerate(fractures):
        if isinstance(f, Segment) != (grid.dim == 2):
            raise ValueError(f"fracture {fid}: {type(f).__name__} does not fit a {grid.dim}-D grid")
        hit = np.flatnonzero(f.crossing(p, q))
        pairs.append(np.stack([hit, np.full(hit.size, fid)], 1))
    crossings = np.concatenate(pairs) if pairs else np.zeros((0, 2), np.int64)
    crossings = crossings[np.lexsort((crossings[:, 1], crossings[:, 0]))].astype(np.int64)
    fracture = np.full(grid.n_elements, -1, np.int64)
    if crossings.size:
        first = np.concatenate([[True], crossings[1:, 0] != crossings[:-1, 0]])
        fracture[crossings[first, 0]] = crossings[first, 1]
    return FractureMarks(fracture=fracture, crossings=crossings)


def _fracture_from_mapping(spec: dict, where: str):
    kind = spec.get("type")
    try:
        if kind == "segment":
            return Segment(spec["a"], spec["b"])
        if kind == "polygon":
            return Polygon(spec["vertices"])
        if kind == "disk":
            return Disk(spec["centre"], spec["normal"], float(spec["radius"]))
    except KeyError as exc:
        raise ValueError(f"{where}: missing {exc.args[0]!r}") from None
    raise ValueError(f"{where}: unknown fracture type {kind!r} (segment, polygon, disk)")


def read_fractures(path) -> list:
    """Fractures from a JSON list of mappings (as in a case file) or a CSV file.

    CSV columns: ``type`` (segment, disk, polygon) and, by type, ``ax, ay, bx, by``;
    ``cx, cy, cz, nx, ny, nz, radius``; or ``vertices`` as ``x y z; x y z; …``.
    """
    path = Path(path)
    if path.suffix.lower() == ".json":
        data = json.loads(path.read_text())
        if not isinstance(data, list):
            raise ValueError(f"{path}: expected a JSON list of fractures")
        return [_fracture_from_mapping(d, f"{path}[{k}]") for k, d in enumerate(data)]
    out = []
    with path.open(newline="") as fh:
        for k, row in enumerate(csv.DictReader(fh)):
            where = f"{path}, row {k + 2}"
            kind = (row.get("type") or "").strip()
            try:
                if kind == "segment":
                    out.append(Segment([float(row["ax"]), float(row["ay"])],
                                       [float(row["bx"]), float(row["by"])]))
                elif kind == "disk":
                    out.append(Disk([float(row[c]) for c in ("cx", "cy", "cz")],
                                    [float(row[c]) for c in ("nx", "ny", "nz")],
                                    float(row["radius"])))
                elif kind == "polygon":
                    verts = [[float(v) for v in item.split()]
                             for item in row["vertices"].split(";") if item.strip()]
                    out.append(Polygon(verts))
                else:
                    raise ValueError(f"{where}: unknown fracture type {kind!r}")
            except (KeyError, TypeError) as exc:
                raise ValueError(f"{where}: missing or bad column {exc}") from None
    return out


def _gather(offsets: np.ndarray, items: np.ndarray):
    """Indices of the ragged rows ``items`` of an offsets array, and their lengths."""
    counts = offsets[items + 1] - offsets[items]
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    idx = np.arange(counts.sum()) - np.repeat(first - offsets[items], counts)
    return idx.astype(np.int64), counts


def facet_edges(grid, elements: np.ndarray):
    """The edges of the facets ``elements``: one row per (facet, edge).

    Returns
    -------
    owner : (k,) position in ``elements`` of the facet
    key : (k,) an id of the edge, the same for every facet on it
    v0, v1 : (k, dim) its end points [m] (in 2-D the facet's end vertex, twice)
    """
    elements = np.asarray(elements, dtype=np.int64)
    idx, counts = _gather(grid.facet_vertex_offsets, elements)
    owner = np.repeat(np.arange(elements.size), counts)
    v = grid.facet_vertices[idx]
    scale = float(np.ptp(grid.x, axis=0).max())
    key = np.round(v / (1e-9 * scale)).astype(np.int64)
    _, vid = np.unique(key, axis=0, return_inverse=True)
    vid = vid.ravel()
    if grid.dim == 2:
        return owner, vid.astype(np.int64), v, v
    start = np.repeat(np.concatenate([[0], np.cumsum(counts)[:-1]]), counts)
    local = np.arange(vid.size) - start
    nxt = np.where(local + 1 == np.repeat(counts, counts), start, np.arange(vid.size) + 1)
    e0, e1 = np.minimum(vid, vid[nxt]), np.maximum(vid, vid[nxt])
    good = e0 != e1
    ekey = e0[good].astype(np.int64) * (vid.max() + 1) + e1[good]
    return owner[good], ekey, v[good], v[nxt[good]]


def facet_adjacency(grid, elements: np.ndarray | None = None, return_edges: bool = False):
    """Pairs of facets sharing a Voronoi edge (3-D) or vertex (2-D).

    Returns
    -------
    pairs : (k, 2) element indices of adjacent facets (an edge shared by three facets
        gives two pairs)
    length : (k,) length of the shared edge [m] (the thickness in 2-D)
    edges : (k,) an id of the shared edge (vertex in 2-D), with ``return_edges``
    """
    elements = np.arange(grid.n_elements) if elements is None else np.asarray(elements)
    owner, key, v0, v1 = facet_edges(grid, elements)
    own = elements[owner]
    order = np.argsort(key, kind="stable")
    key, own, v0, v1 = key[order], own[order], v0[order], v1[order]
    same = np.flatnonzero((key[1:] == key[:-1]) & (own[1:] != own[:-1]))
    pairs = np.stack([own[same], own[same + 1]], 1)
    length = (np.full(pairs.shape[0], grid.thickness) if grid.dim == 2
              else np.linalg.norm(v1[same] - v0[same], axis=1))
    return (pairs, length, key[same]) if return_edges else (pairs, length)


def fracture_surface(grid, elements: np.ndarray | None = None):
    """Triangles of the marked facets, for drawing and export (seed Fig. 4c).

    Returns points ``(p, 3)``, triangles ``(t, 3)`` and the element of each triangle.
    """
    if grid.dim != 3:
        raise ValueError("fracture surfaces are 3-D; in 2-D the facets are segments")
    elements = np.flatnonzero(grid.fracture >= 0) if elements is None else np.asarray(elements)
    idx, counts = _gather(grid.facet_vertex_offsets, elements)
    verts = grid.facet_vertices[idx]
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    # fan triangulation from each facet's first vertex: k - 2 triangles per k-gon
    ntri = np.maximum(counts - 2, 0)
    owner = np.repeat(np.arange(elements.size), ntri)
    local = np.arange(owner.size) - np.repeat(np.concatenate([[0], np.cumsum(ntri)[:-1]]), ntri)
    s = starts[owner]
    tris = np.stack([s, s + local + 1, s + local + 2], 1)
    return verts, tris.astype(np.int64), elements[owner]
