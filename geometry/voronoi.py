"""Boundary-conforming Voronoi grids from a node set (docs/theory.md §1).

The nodes and their mirror images across the sample's boundary are triangulated by
Qhull (``scipy.spatial.Delaunay``). Voronoi vertices are the circumcentres of the
Delaunay simplices; the facet of a Delaunay edge ``i–j`` is the polygon of the
circumcentres of the simplices around that edge, ordered by angle (3-D), or the segment
between the two circumcentres of the triangles beside it (2-D). A facet between a node
and a mirror image of itself lies on the boundary: it becomes a boundary facet. Across
a planar face the image is the exact reflection, so the cells are clipped exactly; a
curved face is reflected across its tangent plane at the closest point, an
approximation whose volume error :func:`voronoi_grid` reports.

Everything is vectorised over simplices, edges and facets: no Python loop over them.

Cell volumes come from pyramids on the facets, ``V_i = (1/dim) Σ_f A_f h_f / 2``
(the node-to-facet distance is ``h/2`` on a Voronoi facet), so that the tiling error
is that of the clipping only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grid import Grid

__all__ = ["Images", "TessellationInfo", "voronoi_grid"]


@dataclass(frozen=True)
class TessellationInfo:
    """Diagnostics of a tessellation."""

    #: nodes and images triangulated
    n_points: int
    #: Delaunay simplices
    n_simplices: int
    #: facets dropped as degenerate (cospherical neighbours)
    n_dropped: int
    #: total area of facets between a node and another node's image [m²]; zero when
    #: the images close every cell inside the sample
    stray_area: float
    #: largest distance from a node to a vertex of its cell [m] (the covering radius
    #: of the node set over the sample)
    covering_radius: float


@dataclass(frozen=True)
class Images:
    """Mirror images of nodes across the boundary.

    Attributes
    ----------
    points : (k, dim) image positions [m]
    owner : (k,) index of the node each image reflects
    surface : (k,) index (into ``surface_names``) of the face it was reflected across
    """

    points: np.ndarray
    owner: np.ndarray
    surface: np.ndarray


def _best_neighbour_centre(cc, tri, p, bad, relative: bool):
    """For simplices ``bad``, the neighbour circumcentre closest to equidistant from their
    vertices, and its spread of distances (relative to their mean, or absolute)."""
    nb = tri.neighbors[bad]                                 # (b, dim+1)
    verts = p[tri.simplices[bad]]                           # (b, dim+1, dim)
    best = np.full((bad.size, p.shape[1]), np.nan)
    best_err = np.full(bad.size, np.inf)
    for k in range(nb.shape[1]):                            # the dim+1 faces
        cand = cc[nb[:, k]]
        valid = (nb[:, k] >= 0) & np.isfinite(cand[:, 0])
        r = np.linalg.norm(verts - cand[:, None, :], axis=2)
        spread = np.ptp(r, axis=1)
        if relative:
            spread = spread / np.maximum(r.mean(axis=1), 1e-300)
        err = np.where(valid, spread, np.inf)
        take = err < best_err
        best[take], best_err[take] = cand[take], err[take]
    return best, best_err


def _fix_flat(cc: np.ndarray, tri, p: np.ndarray) -> np.ndarray:
    """Give flat simplices (cospherical vertices) the circumcentre of a neighbour on the
    same sphere, which is the Voronoi vertex they share.

    A cluster of flat simplices (thin samples whose nodes and mirror images make many
    coplanar, cocircular sets) is resolved from its edge inwards, one layer of
    neighbours per pass, for as long as a pass resolves any."""
    bad = np.flatnonzero(~np.isfinite(cc[:, 0]))
    while bad.size:
        best, err = _best_neighbour_centre(cc, tri, p, bad, relative=True)
        take = err < 1e-8
        if not take.any():
            # a sliver that is nearly, not exactly, cospherical (the triangulation's
            # jitter picked it): no point is equidistant from its vertices; its dual
            # vertex sits next to its neighbours', so the best neighbour centre is used
            best, err = _best_neighbour_centre(cc, tri, p, bad, relative=False)
            take = np.isfinite(err)
            if not take.any():
                break
        cc[bad[take]] = best[take]
        bad = bad[~take]
    if bad.size:
        raise ValueError(f"{bad.size} degenerate Delaunay simplices could not be resolved "
                         f"(none of their neighbours has a circumcentre); another "
                         f"grid.seed or l_m draws other nodes")
    return cc


#: Qhull triangulates the points jittered by this fraction of their extent (a fixed
#: seed), while every circumcentre is computed from the exact points. Mirror images make
#: many cospherical sets, on which Qhull spends most of its time merging facets; any
#: triangulation of a cospherical set is a Delaunay triangulation of it, and the jitter
#: picks one without the merging (half of Qhull's time at 10k nodes). Simplices that
#: are flat in exact coordinates take the circumcentre of a neighbour on the same sphere.
#: Only a configuration within this fraction of degeneracy could come out differently,
#: and then by that much.
_JITTER = 1e-8


def _slab_incidences(pts, sel, core_lo, core_hi, axis, n, dim):
    """(edge key, circumcentre) of every simplex–edge incidence whose edge's first node
    is a real node in the core slab; None if a needed circumsphere leaves the slab."""
    from scipy.spatial import Delaunay

    from . import _kernels

    sub = pts[sel]
    if _JITTER:
        scale = np.ptp(sub, axis=0).max()
        jit = np.random.default_rng(12345).standard_normal(sub.shape) * _JITTER * scale
        tri = Delaunay(sub + jit)
    else:
        tri = Delaunay(sub)
    if tri.coplanar.size:
        raise ValueError(f"{tri.coplanar.shape[0]} points were dropped by Qhull as duplicates "
                         f"(nodes or images closer than round-off)")
    simp = tri.simplices
    cc = _kernels.circumcentres(sub, simp)
    if not np.all(np.isfinite(cc)):
        cc = _fix_flat(cc, tri, sub)
    gidx = sel[simp]                                        # global vertex indices
    x_ax = pts[:, axis]
    in_core = (gidx < n) & (x_ax[gidx] >= core_lo) & (x_ax[gidx] < core_hi)
    used = np.flatnonzero(in_core.any(axis=1))
    if sel.size < pts.shape[0]:
        # the simplices used must be Delaunay in the whole set: their circumspheres may
        # not reach past the slab, where points were left out
        r = np.linalg.norm(cc[used] - sub[simp[used, 0]], axis=1)
        lo_all, hi_all = x_ax[sel].min(), x_ax[sel].max()
        g_lo, g_hi = x_ax.min(), x_ax.max()
        reach_lo = (cc[used, axis] - r < lo_all) & (lo_all > g_lo)
        reach_hi = (cc[used, axis] + r > hi_all) & (hi_all < g_hi)
        if np.any(reach_lo | reach_hi):
            return None
    pairs = np.array([(a, b) for a in range(dim + 1) for b in range(a + 1, dim + 1)])
    gu = gidx[used]
    ei = gu[:, pairs[:, 0]].ravel()
    ej = gu[:, pairs[:, 1]].ravel()
    lo, hi = np.minimum(ei, ej), np.maximum(ei, ej)
    owner_in_core = lo < n
    if np.isfinite(core_lo) or np.isfinite(core_hi):
        owner_in_core &= (x_ax[lo] >= core_lo) & (x_ax[lo] < core_hi)
    keep = np.flatnonzero(owner_in_core)
    key = lo[keep].astype(np.int64) * pts.shape[0] + hi[keep]
    centres = cc[used[keep // pairs.shape[0]]]
    return key, centres, simp.shape[0]


def _incidences(pts, n, dim, workers):
    """Edge keys, circumcentres of all incidences and the number of simplices
    triangulated, with parallel slabs when ``workers > 1``."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    if workers is None:
        workers = (os.cpu_count() or 1) if pts.shape[0] > 8_000 else 1
    x = pts[:n]
    axis = int(np.argmax(np.ptp(x, axis=0)))
    if workers <= 1:
        return _slab_incidences(pts, np.arange(pts.shape[0]), -np.inf, np.inf, axis, n, dim)
    # slabs of equal node count along the longest axis; overlap from the node spacing
    from scipy.spatial import cKDTree

    nn = cKDTree(x[:: max(1, n // 5000)]).query(x[:: max(1, n // 5000)], k=2)[0][:, 1]
    spacing = float(np.median(nn)) * (max(1, n // 5000) ** (1 / dim))
    cuts = np.quantile(x[:, axis], np.linspace(0, 1, workers + 1))
    cuts[0], cuts[-1] = -np.inf, np.inf
    overlap = 4.0 * spacing
    x_ax = pts[:, axis]
    results = [None] * workers
    todo = list(range(workers))
    for _ in range(6):
        def one(k, overlap=overlap):
            sel = np.flatnonzero((x_ax >= cuts[k] - overlap) & (x_ax < cuts[k + 1] + overlap))
            return _slab_incidences(pts, sel, cuts[k], cuts[k + 1], axis, n, dim)
        with ThreadPoolExecutor(len(todo)) as ex:
            for k, res in zip(todo, ex.map(one, todo)):
                results[k] = res
        todo = [k for k in todo if results[k] is None]
        if not todo:
            break
        overlap *= 2.0
    if todo:  # pragma: no cover - pathological spacing
        return _incidences(pts, n, dim, 1)
    return (np.concatenate([r[0] for r in results]),
            np.concatenate([r[1] for r in results]), sum(r[2] for r in results))


@dataclass(frozen=True)
class _Edges:
    """The Delaunay edges of the nodes and images, one facet each, with the
    circumcentres around each edge (``centres[offsets[k]:offsets[k + 1]]``)."""

    a: np.ndarray          # (m,) first point of each edge (the lower index)
    b: np.ndarray          # (m,) second point
    length: np.ndarray     # (m,) |x_b - x_a| [m]
    normal: np.ndarray     # (m, dim) unit vector from a to b
    offsets: np.ndarray    # (m + 1,) into centres
    centres: np.ndarray    # (Σ counts, dim) circumcentres [m]
    n_simplices: int       # Delaunay simplices triangulated

    @property
    def counts(self) -> np.ndarray:
        return np.diff(self.offsets)


@dataclass(frozen=True)
class _Facets:
    """The Voronoi facet of each Delaunay edge."""

    vertices: np.ndarray   # (Σ counts, dim) [m], ordered around each facet
    area: np.ndarray       # (m,) [m²] (2-D: length × thickness)
    centroid: np.ndarray   # (m, dim) [m]
    moments: np.ndarray    # (m, dim - 1) second moments about the facet axes [m⁴]
    axes: np.ndarray       # (m, dim - 1, dim) in-plane principal axes


def _edges(pts: np.ndarray, n: int, dim: int, workers) -> _Edges:
    inc_edge_key, centres, n_simplices = _incidences(pts, n, dim, workers)
    order = np.argsort(inc_edge_key)        # order within an edge is set by the kernel
    key = inc_edge_key[order]
    first = np.concatenate([[True], key[1:] != key[:-1]])
    edge_key = key[first]
    a = (edge_key // pts.shape[0]).astype(np.int64)
    b = (edge_key % pts.shape[0]).astype(np.int64)
    vec = pts[b] - pts[a]
    length = np.linalg.norm(vec, axis=1)
    return _Edges(a=a, b=b, length=length, normal=vec / length[:, None],
                  offsets=np.concatenate([np.flatnonzero(first), [key.size]]),
                  centres=centres[order], n_simplices=n_simplices)


def _facets(edges: _Edges, dim: int, thickness: float) -> _Facets:
    from . import _kernels

    counts, e = edges.counts, edges.normal
    if dim == 3:
        if np.any(counts < 3):
            raise ValueError("a Voronoi facet with fewer than 3 vertices: a cell is not closed "
                             "(images missing near the boundary?)")
        verts, area, fc, moments, axes = _kernels.facets_3d(edges.centres, edges.offsets, e)
        return _Facets(vertices=verts, area=area, centroid=fc, moments=moments, axes=axes)
    if np.any(counts != 2):
        raise ValueError("a Voronoi facet is unbounded: a cell is not closed (images "
                         "missing near the boundary?)")
    verts = edges.centres
    length = np.linalg.norm(verts[1::2] - verts[0::2], axis=1)
    tangent = np.stack([-e[:, 1], e[:, 0]], axis=1)
    return _Facets(vertices=verts, area=length * thickness,
                   centroid=0.5 * (verts[0::2] + verts[1::2]),
                   moments=(thickness * length ** 3 / 12.0)[:, None], axes=tangent[:, None, :])


def _cell_volumes_and_centroids(pts, n: int, edges: _Edges, facets: _Facets, own, is_elem):
    """Volumes (n,) [m³] and centroids (n, dim) [m] of the node cells, from pyramids on
    their facets (``own``: facets of node ``a``; ``is_elem``: of node ``b`` too)."""
    dim = pts.shape[1]
    ea, eb = edges.a, edges.b
    pyr = facets.area * 0.5 * edges.length / dim
    frac = 0.75 if dim == 3 else 2.0 / 3.0
    vol = (np.bincount(ea[own], pyr[own], minlength=n)
           + np.bincount(eb[is_elem], pyr[is_elem], minlength=n))
    cen = np.zeros((n, dim))
    for sel, node in ((own, ea), (is_elem, eb)):
        wc = pyr[sel, None] * (pts[node[sel]] + frac * (facets.centroid[sel]
                                                         - pts[node[sel]]))
        for k in range(dim):
            cen[:, k] += np.bincount(node[sel], wc[:, k], minlength=n)
    cen /= np.where(vol > 0, vol, 1.0)[:, None]
    return vol, cen


def voronoi_grid(nodes: np.ndarray, images: Images, surface_names, thickness: float = 1.0,
                 description: str = "", min_facet_fraction: float = 1e-9,
                 workers: int | None = None) -> tuple[Grid, TessellationInfo]:
    """The Voronoi grid of ``nodes`` clipped by their mirror ``images``.

    Parameters
    ----------
    nodes : (n, dim) node positions [m]
    images : Images
        Mirror images across the boundary, enough to close every cell (all nodes
        within the largest cell radius of a face reflected across it).
    surface_names : sequence of str
        Names of the boundary surfaces that ``images.surface`` indexes.
    thickness : float
        Out-of-plane thickness of a 2-D grid [m].
    min_facet_fraction : float
        Facets smaller than this fraction of the mean facet area (degenerate,
        cospherical neighbours) are dropped.
    workers : int, optional
        Threads for the Delaunay triangulation (Qhull releases the GIL); by default
        the number of cores for more than 8k points, else 1.
    """
    nodes = np.asarray(nodes, dtype=float)
    n, dim = nodes.shape
    pts = np.vstack([nodes, images.points])
    owner = np.concatenate([np.arange(n), images.owner])
    surf = np.concatenate([np.full(n, -1), images.surface])
    edges = _edges(pts, n, dim, workers)
    facets = _facets(edges, dim, thickness)
    ea, eb, area = edges.a, edges.b, facets.area

    big = area > min_facet_fraction * area.mean()
    real_j = eb < n
    is_elem = big & real_j
    is_bnd = big & ~real_j & (owner[eb] == ea)             # a node and its own image
    # facets between a node and another node's image lie outside the sample when the
    # images close every cell; they must be negligible
    stray = big & ~real_j & (owner[eb] != ea)
    own = is_elem | is_bnd
    vol, cen = _cell_volumes_and_centroids(pts, n, edges, facets, own, is_elem)
    # covering radius: farthest facet vertex from its node, over all kept facets
    fv_node = np.repeat(ea, edges.counts)
    fv_keep = np.repeat(own, edges.counts)
    reach = np.linalg.norm(facets.vertices[fv_keep] - pts[fv_node[fv_keep]], axis=1)

    el, bd = np.flatnonzero(is_elem), np.flatnonzero(is_bnd)
    h, e, fc = edges.length, edges.normal, facets.centroid
    grid = Grid(
        x=nodes, volume=vol, centroid=cen,
        element_nodes=np.stack([ea[el], eb[el]], axis=1),
        area=area[el], facet_centroid=fc[el], normal=e[el], length=h[el],
        d=np.stack([0.5 * h[el], 0.5 * h[el]], axis=1),
        facet_moments=facets.moments[el].reshape(-1, dim - 1),
        facet_axes=facets.axes[el].reshape(-1, dim - 1, dim),
        facet_vertex_offsets=np.concatenate([[0], np.cumsum(edges.counts[el])]
                                            ).astype(np.int64),
        facet_vertices=facets.vertices[np.repeat(is_elem, edges.counts)],
        boundary_node=ea[bd], boundary_area=area[bd], boundary_normal=e[bd],
        boundary_centroid=fc[bd], boundary_surface=surf[eb[bd]].astype(np.int64),
        surface_names=tuple(surface_names), thickness=thickness if dim == 2 else 1.0,
        description=description,
    )
    info = TessellationInfo(n_points=pts.shape[0], n_simplices=edges.n_simplices,
                            n_dropped=int(np.count_nonzero(~big & (real_j | (owner[eb] == ea)))),
                            stray_area=float(area[stray].sum()),
                            covering_radius=float(reach.max()) if reach.size else 0.0)
    return grid, info
