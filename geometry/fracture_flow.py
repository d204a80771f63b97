"""Fracture nodes on Voronoi facets: the flow grid of a discrete fracture network.

Seed §2.4.2 and Fig. 3: "additional nodes and connections are introduced in TOUGH2 to
activate flow pathways associated with fracture". Every fracture facet (a connection
``a–b`` whose facet carries a fracture, from the DFN mapper or a crack) becomes a
fracture cell ``f`` with its own pressure and saturation:

- the cell: volume ``b A`` (aperture times facet area), at the facet centroid;
- fracture–matrix: ``a–f`` and ``f–b`` through the facet (area ``A``, distances
  ``d_a`` and 0: crossing the open gap costs nothing, the cubic law is for flow along
  it), replacing the matrix connection ``a–b``: the two in series give back ``a–b``'s
  matrix resistance, so a fracture of vanishing volume changes nothing;
- fracture–fracture: between facets that share a Voronoi edge (a vertex in 2-D), every
  pair of the facets on that edge (an intersection line carries four), with the
  flow section ``b̄ L`` (mean aperture times the shared edge length, the 2-D
  thickness in 2-D) and the distances of the two facet centroids to the edge line: the
  cubic law ``q = b³ L Δp / (12 μ (d_p + d_q))`` with the harmonic mean of ``b² / 12``;
- boundaries: a facet edge on a boundary surface of the grid (on the plane of a
  boundary facet of the cell ``a`` or ``b``) is a boundary facet of the fracture cell
  on that surface, of area ``b L``.

The result is an ordinary :class:`~geometry.Grid` (matrix cells first, fracture cells
after) for the finite-volume flow, with a :class:`FractureCells` index back to the
lattice elements.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dfn import facet_edges
from .grid import Grid

__all__ = ["FractureCells", "fracture_flow_grid"]

#: connection kinds of the flow grid
MATRIX, FRACTURE, EXCHANGE = 0, 1, 2


@dataclass(frozen=True, eq=False)
class FractureCells:
    """Where the fracture cells of a flow grid come from. ``nf`` fracture cells."""

    #: matrix cells (the cells of the grid the network was built on)
    n_matrix: int
    #: (nf,) lattice element (facet) of each fracture cell
    element: np.ndarray
    #: (nf,) hydraulic aperture [m]
    aperture: np.ndarray
    #: (m_flow,) MATRIX, FRACTURE or EXCHANGE for every flow connection
    kind: np.ndarray
    #: (m_flow,) the grid element a MATRIX connection is, -1 for the others
    source: np.ndarray

    @property
    def n_fracture(self) -> int:
        return int(self.element.size)


def _line_distance(p, v0, v1):
    """Distance of points ``p`` to the lines through ``v0, v1`` (to ``v0`` where they
    coincide: the 2-D case)."""
    e = v1 - v0
    n = np.linalg.norm(e, axis=1, keepdims=True)
    u = np.divide(e, n, out=np.zeros_like(e), where=n > 0)
    r = p - v0
    return np.linalg.norm(r - np.einsum("kd,kd->k", r, u)[:, None] * u, axis=1)


def _pairs_on_shared_edges(owner: np.ndarray, key: np.ndarray):
    """Index pairs (P, Q) into the facet edges sorted by ``key``: every two edges with
    the same key (one edge of the grid) that belong to different facets."""
    starts = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1]]))
    sizes = np.diff(np.concatenate([starts, [key.size]]))
    p_list, q_list = [], []
    for s, c in zip(starts[sizes > 1], sizes[sizes > 1]):
        for u in range(c):
            for w in range(u + 1, c):
                if owner[s + u] != owner[s + w]:
                    p_list.append(s + u)
                    q_list.append(s + w)
    return np.array(p_list, dtype=np.int64), np.array(q_list, dtype=np.int64)


@dataclass(frozen=True)
class _BoundaryFacets:
    """Boundary facets of the fracture cells (arrays over those facets)."""

    cell: np.ndarray       # flow-grid cell of each
    area: np.ndarray       # aperture × edge length [m²]
    normal: np.ndarray     # (k, dim) outward unit normal
    centroid: np.ndarray   # (k, dim) [m]
    surface: np.ndarray    # index into the surface names


def _fracture_boundary_facets(grid: Grid, ia, ib, fid, b, owner, v0, v1) -> _BoundaryFacets:
    """A boundary facet for each facet edge (``v0``–``v1`` of facet ``owner``) on a
    boundary plane of one of the facet's two nodes (``ia``, ``ib``), once per surface
    and facet edge."""
    dim = grid.dim
    bc, bnorm, bsurf = grid.boundary_centroid, grid.boundary_normal, grid.boundary_surface
    by_node = {}
    for k, node in enumerate(grid.boundary_node):
        by_node.setdefault(int(node), []).append(k)
    tol = 1e-7 * float(np.ptp(grid.x, axis=0).max())
    rows = []                                  # (facet edge, boundary facet) pairs
    for r in range(owner.size):
        f = owner[r]
        seen = set()
        for node in (ia[f], ib[f]):
            for k in by_node.get(int(node), ()):
                if bsurf[k] in seen:
                    continue
                off0 = abs(float((v0[r] - bc[k]) @ bnorm[k]))
                off1 = abs(float((v1[r] - bc[k]) @ bnorm[k]))
                if off0 < tol and off1 < tol:
                    seen.add(bsurf[k])
                    rows.append((r, k))
    r, k = (np.array(c, dtype=np.int64) for c in zip(*rows)) if rows else \
        (np.zeros(0, np.int64), np.zeros(0, np.int64))
    f = owner[r]
    length = np.linalg.norm(v1[r] - v0[r], axis=1) if dim == 3 else \
        np.full(r.size, grid.thickness)
    return _BoundaryFacets(cell=fid[f], area=b[f] * length, normal=bnorm[k].reshape(-1, dim),
                           centroid=(0.5 * (v0[r] + v1[r])).reshape(-1, dim),
                           surface=bsurf[k])


def fracture_flow_grid(grid: Grid, elements, aperture) -> tuple[Grid, FractureCells]:
    """The flow grid of ``grid`` with a fracture cell on each facet of ``elements``.

    Parameters
    ----------
    grid : Grid
        The shared (matrix) grid.
    elements : (nf,) int
        Lattice elements whose facets are fractures.
    aperture : float or (nf,) float
        Hydraulic aperture of each [m], > 0.
    """
    elements = np.asarray(elements, dtype=np.int64)
    nf = elements.size
    b = np.broadcast_to(np.asarray(aperture, dtype=float), (nf,)).copy()
    if nf and (not np.all(np.isfinite(b)) or b.min() <= 0):
        raise ValueError("fracture apertures must be > 0")
    if np.unique(elements).size != nf:
        raise ValueError("a facet is listed twice as a fracture")
    n, dim, m = grid.n_nodes, grid.dim, grid.n_elements
    fid = n + np.arange(nf)
    cen = grid.facet_centroid[elements]
    ia, ib = grid.element_nodes[elements].T

    keep = np.ones(m, dtype=bool)
    keep[elements] = False
    src = np.flatnonzero(keep)
    # ---- matrix–matrix connections not crossed by a fracture
    parts = {"nodes": [grid.element_nodes[src]], "area": [grid.area[src]],
             "fc": [grid.facet_centroid[src]], "d": [grid.d[src]],
             "kind": [np.full(src.size, MATRIX)], "source": [src]}
    # ---- fracture–matrix: a–f and b–f (the matrix node first: it has the lower index)
    for side, node in ((0, ia), (1, ib)):
        parts["nodes"].append(np.stack([node, fid], 1))
        parts["area"].append(grid.area[elements])
        parts["fc"].append(cen)
        # the gap is open fluid: no resistance on the fracture side (d = 0)
        parts["d"].append(np.stack([grid.d[elements, side], np.zeros(nf)], 1))
        parts["kind"].append(np.full(nf, EXCHANGE))
        parts["source"].append(np.full(nf, -1))
    # ---- fracture–fracture: every pair of network facets on a shared edge
    owner, key, v0, v1 = facet_edges(grid, elements)
    order = np.lexsort((owner, key))
    owner, key, v0, v1 = owner[order], key[order], v0[order], v1[order]
    P, Q = _pairs_on_shared_edges(owner, key)
    fp, fq = owner[P], owner[Q]
    L = np.linalg.norm(v1[P] - v0[P], axis=1) if dim == 3 else np.full(P.size, grid.thickness)
    dp = _line_distance(cen[fp], v0[P], v1[P])
    dq = _line_distance(cen[fq], v0[P], v1[P])
    floor = 1e-6 * float(np.mean(grid.length))
    parts["nodes"].append(np.stack([fid[fp], fid[fq]], 1))
    parts["area"].append(0.5 * (b[fp] + b[fq]) * L)
    parts["fc"].append(0.5 * (v0[P] + v1[P]))
    parts["d"].append(np.maximum(np.stack([dp, dq], 1), floor))
    parts["kind"].append(np.full(P.size, FRACTURE))
    parts["source"].append(np.full(P.size, -1))

    nodes = np.concatenate(parts["nodes"]).astype(np.int64)
    x = np.vstack([grid.x, cen])
    vec = x[nodes[:, 1]] - x[nodes[:, 0]]
    length = np.linalg.norm(vec, axis=1)
    normal = vec / np.maximum(length, 1e-300)[:, None]

    # ---- boundary facets of the fracture cells: facet edges on a boundary plane
    fb = _fracture_boundary_facets(grid, ia, ib, fid, b, owner, v0, v1)
    bn, bc, bnorm, bsurf = (grid.boundary_node, grid.boundary_centroid,
                            grid.boundary_normal, grid.boundary_surface)

    mf = nodes.shape[0]
    flow = Grid(
        x=x, volume=np.concatenate([grid.volume, b * grid.area[elements]]),
        centroid=np.vstack([grid.centroid, cen]), element_nodes=nodes,
        area=np.concatenate(parts["area"]), facet_centroid=np.vstack(parts["fc"]),
        normal=normal, length=length, d=np.vstack(parts["d"]),
        facet_moments=np.zeros((mf, dim - 1)), facet_axes=np.zeros((mf, dim - 1, dim)),
        facet_vertex_offsets=np.zeros(mf + 1, dtype=np.int64),
        facet_vertices=np.zeros((0, dim)),
        boundary_node=np.concatenate([bn, fb.cell]),
        boundary_area=np.concatenate([grid.boundary_area, fb.area]),
        boundary_normal=np.vstack([bnorm, fb.normal]),
        boundary_centroid=np.vstack([bc, fb.centroid]),
        boundary_surface=np.concatenate([bsurf, fb.surface]),
        surface_names=grid.surface_names, surface_aliases=grid.surface_aliases,
        thickness=grid.thickness,
        description=f"{grid.description} + {nf} fracture cells")
    cells = FractureCells(n_matrix=n, element=elements, aperture=b,
                          kind=np.concatenate(parts["kind"]),
                          source=np.concatenate(parts["source"]).astype(np.int64))
    return flow, cells
