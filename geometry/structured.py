"""Structured grids for scenes that need no more: regular boxes and 1-D columns.

They are :class:`~geometry.grid.Grid` objects like the random Voronoi grids, so flow and
mechanics cannot tell them apart. A column is a 3-D box of ``1 × 1 × N`` cells: the
swelling case's 20 nodes and 19 elements over 20 mm, each facet the full cross section.

>>> g = column(length=0.02, cells=20, cross_section=4e-4)
>>> g.n_nodes, g.n_elements, float(g.area[0])
(20, 19, 0.0004)
"""
from __future__ import annotations

import numpy as np

from .grid import Grid

__all__ = ["regular_grid", "column"]

_AXES = "xyz"


def _facet_shape(h: np.ndarray, a: int, b: float) -> dict:
    """Area [m²], principal second moments about its in-plane axes [m⁴], the axes and
    the corners' offsets from the centroid [m] of a facet normal to axis ``a``."""
    dim = h.size
    eye = np.eye(dim)
    others = [o for o in range(dim) if o != a]
    if dim == 3:
        ws, wt = h[others[0]], h[others[1]]
        half = 0.5 * np.array([[-ws, -wt], [ws, -wt], [ws, wt], [-ws, wt]])
        return {"area": float(np.prod(h[others])) * b,
                "moments": [ws * wt ** 3 / 12.0, wt * ws ** 3 / 12.0],  # ∫ t² dA, ∫ s² dA
                "axes": eye[others], "corners": half @ eye[others]}       # (4, dim)
    ws = h[others[0]]
    return {"area": float(np.prod(h[others])) * b, "moments": [b * ws ** 3 / 12.0],
            "axes": eye[others], "corners": 0.5 * np.array([[-ws], [ws]]) @ eye[others]}


def _facets_along(a: int, x, idx, cells, h, b: float) -> dict:
    """The elements between neighbours along axis ``a`` (arrays over them)."""
    dim = h.size
    unit = np.eye(dim)[a]
    shape = _facet_shape(h, a, b)
    inner = np.flatnonzero(idx[:, a] < cells[a] - 1)
    k = inner.size
    c = x[inner] + 0.5 * h[a] * unit
    return {"nodes": np.stack([inner, inner + int(np.prod(cells[a + 1:]))], axis=1),
            "normal": np.tile(unit, (k, 1)), "length": np.full(k, h[a]),
            "area": np.full(k, shape["area"]), "centroid": c,
            "moments": np.tile(shape["moments"], (k, 1)),
            "axes": np.tile(shape["axes"], (k, 1, 1)),
            "vertices": (c[:, None, :] + shape["corners"][None]).reshape(-1, dim)}


def _faces_across(a: int, x, idx, cells, h, b: float) -> list[dict]:
    """The boundary facets on the min and max faces normal to axis ``a``."""
    unit = np.eye(h.size)[a]
    area = _facet_shape(h, a, b)["area"]
    faces = []
    for side, sign, at in (("min", -1.0, 0), ("max", 1.0, cells[a] - 1)):
        on = np.flatnonzero(idx[:, a] == at)
        faces.append({"name": f"{_AXES[a]}{side}", "node": on,
                      "normal": np.tile(sign * unit, (on.size, 1)),
                      "area": np.full(on.size, area),
                      "centroid": x[on] + sign * 0.5 * h[a] * unit})
    return faces


def regular_grid(size, cells, origin=None, thickness: float = 1.0) -> Grid:
    """A box of ``prod(cells)`` equal cells, nodes at the cell centres.

    Parameters
    ----------
    size : sequence of float, length 2 or 3
        Edge lengths of the box [m].
    cells : sequence of int
        Number of cells along each axis (≥ 1).
    origin : sequence of float, optional
        Lower corner [m]; zero by default.
    thickness : float
        Out-of-plane thickness of a 2-D grid [m].
    """
    size = np.asarray(size, dtype=float)
    cells = np.asarray(cells, dtype=np.int64)
    dim = size.size
    if dim not in (2, 3) or cells.shape != size.shape:
        raise ValueError(f"size and cells must both have 2 or 3 entries, got {size.tolist()} "
                         f"and {cells.tolist()}")
    if np.any(size <= 0) or np.any(cells < 1):
        raise ValueError(f"size must be > 0 and cells ≥ 1, got {size.tolist()}, {cells.tolist()}")
    origin = np.zeros(dim) if origin is None else np.asarray(origin, dtype=float)
    b = 1.0 if dim == 3 else float(thickness)
    h = size / cells
    n = int(np.prod(cells))
    idx = np.indices(cells).reshape(dim, -1).T          # (n, dim), C order
    x = origin + (idx + 0.5) * h
    inner = [_facets_along(a, x, idx, cells, h, b) for a in range(dim)]
    faces = [f for a in range(dim) for f in _faces_across(a, x, idx, cells, h, b)]

    def joined(parts, key):
        return np.concatenate([p[key] for p in parts])

    element_nodes = joined(inner, "nodes").astype(np.int64)
    m = element_nodes.shape[0]
    length = joined(inner, "length")
    kind = "column" if dim == 3 and cells[0] == cells[1] == 1 else "regular"
    return Grid(
        x=x, volume=np.full(n, float(np.prod(h)) * b), centroid=x.copy(),
        element_nodes=element_nodes, area=joined(inner, "area"),
        facet_centroid=joined(inner, "centroid"), normal=joined(inner, "normal"),
        length=length, d=np.stack([0.5 * length, 0.5 * length], axis=1),
        facet_moments=joined(inner, "moments").reshape(m, dim - 1),
        facet_axes=joined(inner, "axes").reshape(m, dim - 1, dim),
        facet_vertex_offsets=np.arange(m + 1, dtype=np.int64) * (4 if dim == 3 else 2),
        facet_vertices=joined(inner, "vertices").reshape(-1, dim),
        boundary_node=joined(faces, "node").astype(np.int64),
        boundary_area=joined(faces, "area"), boundary_normal=joined(faces, "normal"),
        boundary_centroid=joined(faces, "centroid"),
        boundary_surface=np.concatenate([np.full(f["node"].size, s)
                                         for s, f in enumerate(faces)]).astype(np.int64),
        surface_names=tuple(f["name"] for f in faces), thickness=b,
        description=f"{kind} grid, {'x'.join(map(str, cells.tolist()))} cells, "
                    f"size {'x'.join(f'{s:g}' for s in size)} m",
    )


def column(length: float, cells: int, cross_section: float = 1.0,
           origin=None, nodes: str = "centres") -> Grid:
    """A vertical column of ``cells`` cells along z.

    Parameters
    ----------
    length : float
        Height of the column [m].
    cells : int
        Number of cells (= nodes); ``cells - 1`` connections.
    cross_section : float
        Area of the square cross section [m²]; every facet has this area.
    origin : sequence of float, optional
        Lower corner [m].
    nodes : str
        ``centres``: equal cells, nodes at their centres (a ``1 × 1 × cells`` box, as
        TOUGH's MESHMAKER makes it). ``ends``: equally spaced nodes from the bottom to
        the top face, so that the end nodes lie on the faces and the end cells are
        half cells; a lattice on it spans the whole column, and a boundary condition
        on an end face holds the end node's cell.
    """
    if cross_section <= 0 or length <= 0:
        raise ValueError(f"length and cross_section must be > 0, got {length}, {cross_section}")
    side = float(np.sqrt(cross_section))
    if nodes == "centres":
        return regular_grid([side, side, length], [1, 1, int(cells)], origin=origin)
    if nodes != "ends":
        raise ValueError(f"nodes must be 'centres' or 'ends', got {nodes!r}")
    n = int(cells)
    if n < 2:
        raise ValueError("a column with nodes on its ends needs at least 2 cells")
    o = np.zeros(3) if origin is None else np.asarray(origin, dtype=float)
    h = length / (n - 1)
    z = o[2] + h * np.arange(n)
    lo = np.maximum(z - 0.5 * h, o[2])
    hi = np.minimum(z + 0.5 * h, o[2] + length)
    cx, cy = o[0] + 0.5 * side, o[1] + 0.5 * side
    x = np.stack([np.full(n, cx), np.full(n, cy), z], axis=1)
    centroid = np.stack([np.full(n, cx), np.full(n, cy), 0.5 * (lo + hi)], axis=1)
    m = n - 1
    fc = np.stack([np.full(m, cx), np.full(m, cy), z[:-1] + 0.5 * h], axis=1)
    half = 0.5 * side * np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], float)
    eye = np.eye(3)
    bnode, bnormal, barea, bcent, bsurf = [], [], [], [], []
    names = ("xmin", "xmax", "ymin", "ymax", "zmin", "zmax")
    for k, (a, sign) in enumerate(((0, -1), (0, 1), (1, -1), (1, 1))):
        bnode.append(np.arange(n))
        bnormal.append(np.tile(sign * eye[a], (n, 1)))
        barea.append(side * (hi - lo))
        c = centroid.copy()
        c[:, a] += sign * 0.5 * side
        bcent.append(c)
        bsurf.append(np.full(n, k))
    for k, (node, sign, zf) in enumerate(((0, -1, o[2]), (n - 1, 1, o[2] + length)), start=4):
        bnode.append(np.array([node]))
        bnormal.append(sign * eye[2][None])
        barea.append(np.array([cross_section]))
        bcent.append(np.array([[cx, cy, zf]]))
        bsurf.append(np.array([k]))
    mom = side ** 4 / 12.0
    return Grid(
        x=x, volume=cross_section * (hi - lo), centroid=centroid,
        element_nodes=np.stack([np.arange(m), np.arange(1, n)], axis=1).astype(np.int64),
        area=np.full(m, cross_section), facet_centroid=fc, normal=np.tile(eye[2], (m, 1)),
        length=np.full(m, h), d=np.full((m, 2), 0.5 * h),
        facet_moments=np.full((m, 2), mom), facet_axes=np.tile(eye[:2], (m, 1, 1)),
        facet_vertex_offsets=np.arange(m + 1, dtype=np.int64) * 4,
        facet_vertices=(fc[:, None, :] + half[None]).reshape(-1, 3),
        boundary_node=np.concatenate(bnode).astype(np.int64),
        boundary_area=np.concatenate(barea), boundary_normal=np.concatenate(bnormal),
        boundary_centroid=np.concatenate(bcent),
        boundary_surface=np.concatenate(bsurf).astype(np.int64),
        surface_names=names,
        description=f"column grid, {n} nodes on the ends and between, length {length:g} m",
    )
