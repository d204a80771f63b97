"""Crack-pattern measures in plan view: the line-intersection method of Colina and
Roux (2000) for the mean crack spacing.

The broken facets (lattice elements whose damage reached a threshold) are projected
onto the x–y plane and rasterised into a plan-view image; stacked facets of one crack
through the thickness project onto the same trace, so a crack counts once. Straight
lines are then laid across the sample in several directions, a fixed distance apart;
along each line every entry into a crack is one intersection. The mean crack spacing is
the total length of the lines inside the sample divided by the number of
intersections. For parallel straight cracks a distance ``s`` apart the result is
``n s / Σ|cos θ_k|`` over the ``n`` line directions ``θ_k`` measured from the cracks'
normal (``s`` for lines normal to the cracks alone).
"""
from __future__ import annotations

import numpy as np
from matplotlib.path import Path as _Path

__all__ = ["plan_view", "mean_crack_spacing"]


def plan_view(grid, broken: np.ndarray, pixels: int = 800):
    """Rasterise the plan-view projection of the broken facets.

    Returns ``(crack, inside, extent)``: boolean images (pixels, pixels), indexed
    ``[x, y]``, of crack and of the sample's plan (the convex hull of the nodes and
    boundary-facet centroids in plan), and ``(x0, x1, y0, y1)`` [m]. Edge-on (vertical)
    facets are drawn as their traces, 1.5 pixels wide.
    """
    if grid.dim != 3:
        raise ValueError("plan views need a 3-D grid")
    lo, hi = grid.bounds
    size = max(hi[0] - lo[0], hi[1] - lo[1])
    h = size / pixels
    xs = lo[0] + (np.arange(pixels) + 0.5) * h
    ys = lo[1] + (np.arange(pixels) + 0.5) * h
    crack = np.zeros((pixels, pixels), bool)
    o = grid.facet_vertex_offsets
    for e in np.flatnonzero(broken):
        poly = grid.facet_vertices[o[e]:o[e + 1], :2]
        a, b = poly.min(axis=0), poly.max(axis=0)
        i0, i1 = np.searchsorted(xs, a[0] - h), np.searchsorted(xs, b[0] + h)
        j0, j1 = np.searchsorted(ys, a[1] - h), np.searchsorted(ys, b[1] + h)
        if i1 <= i0 or j1 <= j0:
            continue
        X, Y = np.meshgrid(xs[i0:i1], ys[j0:j1], indexing="ij")
        pts = np.stack([X.ravel(), Y.ravel()], 1)
        hit = _near_edges(pts, poly, 0.75 * h)
        if _area(poly) > h * h:            # a facet seen from above, not edge-on
            hit |= _Path(poly).contains_points(pts)
        crack[i0:i1, j0:j1] |= hit.reshape(X.shape)
    # the sample's plan: pixels covered by the projections of boundary-free cells' nodes
    from scipy.spatial import Delaunay

    tri = Delaunay(np.unique(np.round(np.vstack([grid.x[:, :2], grid.boundary_centroid[:, :2]])
                                      / h) * h, axis=0))
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    inside = tri.find_simplex(np.stack([X.ravel(), Y.ravel()], 1)).reshape(X.shape) >= 0
    return crack & inside, inside, (lo[0], lo[0] + size, lo[1], lo[1] + size)


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _near_edges(pts: np.ndarray, poly: np.ndarray, r: float) -> np.ndarray:
    """Points within ``r`` of the polygon's boundary (edge-on facets are segments)."""
    hit = np.zeros(pts.shape[0], bool)
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        ab = b - a
        L2 = float(ab @ ab)
        t = np.clip(((pts - a) @ ab) / L2, 0.0, 1.0) if L2 > 0 else np.zeros(len(pts))
        d = pts - (a + t[:, None] * ab)
        hit |= np.einsum("kd,kd->k", d, d) <= r * r
    return hit


def mean_crack_spacing(crack: np.ndarray, inside: np.ndarray, pixel: float,
                       directions=(0.0, 45.0, 90.0, 135.0), spacing: int = 8) -> dict:
    """Colina–Roux mean crack spacing [m] on a plan-view image.

    Lines in each of ``directions`` [degrees from x], ``spacing`` pixels apart; returns
    the spacing, the total line length [m] and the number of intersections, per
    direction and together.
    """
    n = crack.shape[0]
    out = {"directions": {}, "length": 0.0, "crossings": 0}
    centre = (n - 1) / 2
    t = np.arange(-n, n + 1, 0.5)                   # half-pixel steps along a line
    for deg in directions:
        th = np.radians(deg)
        d, nrm = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
        length, crossings = 0.0, 0
        for off in np.arange(-n, n + 1, spacing):
            p = centre + off * nrm[None, :] + t[:, None] * d[None, :]
            ij = np.round(p).astype(int)
            ok = (ij >= 0).all(1) & (ij < n).all(1)
            ij = ij[ok]
            if ij.size == 0:
                continue
            ins = inside[ij[:, 0], ij[:, 1]]
            c = crack[ij[:, 0], ij[:, 1]] & ins
            length += ins.sum() * 0.5 * pixel
            crossings += int(np.count_nonzero(c[1:] & ~c[:-1]) + (c[0] if c.size else 0))
        out["directions"][deg] = {"length": length, "crossings": crossings,
                                  "spacing": length / crossings if crossings else np.inf}
        out["length"] += length
        out["crossings"] += crossings
    out["spacing"] = out["length"] / out["crossings"] if out["crossings"] else np.inf
    return out
