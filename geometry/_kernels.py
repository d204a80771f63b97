"""Compiled (numba) kernels of the tessellation: per-simplex and per-facet work.

Each kernel is one pass over an array of simplices or facets, with no Python-level loop;
they are the vectorised form of the formulas in :mod:`geometry.voronoi`, written out
because the facet work (ordering a handful of vertices, then integrating over them) does
not map onto whole-array numpy operations without large temporaries.
"""
from __future__ import annotations

import numba as nb
import numpy as np

__all__ = ["circumcentres", "facets_3d"]


@nb.njit(cache=True, parallel=True)
def circumcentres(p, simplices):
    """Circumcentres ``(s, dim)`` of simplices, NaN for flat ones.

    Parameters
    ----------
    p : (n, dim) float64 points
    simplices : (s, dim + 1) int vertex indices
    """
    s, k = simplices.shape
    dim = k - 1
    out = np.empty((s, dim))
    for q in nb.prange(s):
        a = p[simplices[q, 0]]
        m = np.empty((dim, dim))
        r = np.empty(dim)
        scale = 1.0
        for i in range(dim):
            nrm = 0.0
            for c in range(dim):
                m[i, c] = p[simplices[q, i + 1], c] - a[c]
                nrm += m[i, c] * m[i, c]
            r[i] = 0.5 * nrm
            scale *= np.sqrt(nrm)
        if dim == 2:
            det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
            if abs(det) <= 1e-12 * scale:
                out[q, 0] = np.nan
                out[q, 1] = np.nan
                continue
            out[q, 0] = a[0] + (r[0] * m[1, 1] - r[1] * m[0, 1]) / det
            out[q, 1] = a[1] + (m[0, 0] * r[1] - m[1, 0] * r[0]) / det
        else:
            c00 = m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]
            c01 = m[1, 2] * m[2, 0] - m[1, 0] * m[2, 2]
            c02 = m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]
            det = m[0, 0] * c00 + m[0, 1] * c01 + m[0, 2] * c02
            if abs(det) <= 1e-12 * scale:
                for c in range(3):
                    out[q, c] = np.nan
                continue
            # x = M^{-1} r via the adjugate
            c10 = m[0, 2] * m[2, 1] - m[0, 1] * m[2, 2]
            c11 = m[0, 0] * m[2, 2] - m[0, 2] * m[2, 0]
            c12 = m[0, 1] * m[2, 0] - m[0, 0] * m[2, 1]
            c20 = m[0, 1] * m[1, 2] - m[0, 2] * m[1, 1]
            c21 = m[0, 2] * m[1, 0] - m[0, 0] * m[1, 2]
            c22 = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
            out[q, 0] = a[0] + (c00 * r[0] + c10 * r[1] + c20 * r[2]) / det
            out[q, 1] = a[1] + (c01 * r[0] + c11 * r[1] + c21 * r[2]) / det
            out[q, 2] = a[2] + (c02 * r[0] + c12 * r[1] + c22 * r[2]) / det
    return out


@nb.njit(cache=True, parallel=True)
def facets_3d(centres, offsets, e):
    """Order, and integrate over, the Voronoi facets of 3-D Delaunay edges.

    Parameters
    ----------
    centres : (nv, 3) circumcentres of the simplices around each edge, grouped by edge
    offsets : (m + 1,) group boundaries in ``centres``
    e : (m, 3) unit vectors of the edges (the facet plane normals)

    Returns
    -------
    verts : (nv, 3) the same vertices, ordered counter-clockwise about ``e``
    area : (m,) facet areas
    centroid : (m, 3)
    moments : (m, 2) principal second moments about the centroid, about axes[:, 0]
        and axes[:, 1]
    axes : (m, 2, 3) principal axes (unit vectors in the facet plane)
    """
    m = offsets.size - 1
    verts = np.empty_like(centres)
    area = np.empty(m)
    centroid = np.empty((m, 3))
    moments = np.empty((m, 2))
    axes = np.empty((m, 2, 3))
    for f in nb.prange(m):
        o0 = offsets[f]
        k = offsets[f + 1] - o0
        ex, ey, ez = e[f, 0], e[f, 1], e[f, 2]
        # in-plane frame u, w with u = e × helper
        if abs(ex) < 0.9:
            ux, uy, uz = 0.0, ez, -ey
        else:
            ux, uy, uz = -ez, 0.0, ex
        nu = np.sqrt(ux * ux + uy * uy + uz * uz)
        ux, uy, uz = ux / nu, uy / nu, uz / nu
        wx, wy, wz = ey * uz - ez * uy, ez * ux - ex * uz, ex * uy - ey * ux
        mx = my = mz = 0.0
        for i in range(k):
            mx += centres[o0 + i, 0]
            my += centres[o0 + i, 1]
            mz += centres[o0 + i, 2]
        mx, my, mz = mx / k, my / k, mz / k
        s = np.empty(k)
        t = np.empty(k)
        ang = np.empty(k)
        for i in range(k):
            dx = centres[o0 + i, 0] - mx
            dy = centres[o0 + i, 1] - my
            dz = centres[o0 + i, 2] - mz
            s[i] = dx * ux + dy * uy + dz * uz
            t[i] = dx * wx + dy * wy + dz * wz
            ang[i] = np.arctan2(t[i], s[i])
        order = np.argsort(ang)
        for i in range(k):
            for c in range(3):
                verts[o0 + i, c] = centres[o0 + order[i], c]
        # fan from the mean: area, first and second moments in (s, t)
        a_sum = 0.0
        cs = ct = 0.0
        iss = itt = ist = 0.0
        for i in range(k):
            p = order[i]
            q = order[(i + 1) % k]
            s1, t1, s2, t2 = s[p], t[p], s[q], t[q]
            ar = 0.5 * (s1 * t2 - s2 * t1)
            a_sum += ar
            cs += ar * (s1 + s2) / 3.0
            ct += ar * (t1 + t2) / 3.0
            # triangle (0, p1, p2): ∫x y dA = A/12 (Σx Σy + Σ x y), vertex at the origin
            iss += ar / 12.0 * ((s1 + s2) * (s1 + s2) + s1 * s1 + s2 * s2)
            itt += ar / 12.0 * ((t1 + t2) * (t1 + t2) + t1 * t1 + t2 * t2)
            ist += ar / 12.0 * ((s1 + s2) * (t1 + t2) + s1 * t1 + s2 * t2)
        area[f] = a_sum
        if a_sum > 0.0:
            cs /= a_sum
            ct /= a_sum
        centroid[f, 0] = mx + cs * ux + ct * wx
        centroid[f, 1] = my + cs * uy + ct * wy
        centroid[f, 2] = mz + cs * uz + ct * wz
        # shift to the centroid (parallel-axis theorem)
        iss -= a_sum * cs * cs
        itt -= a_sum * ct * ct
        ist -= a_sum * cs * ct
        # principal values of [[iss, ist], [ist, itt]]: λ = mean ± radius
        mean = 0.5 * (iss + itt)
        rad = np.sqrt(0.25 * (iss - itt) * (iss - itt) + ist * ist)
        lam_lo, lam_hi = mean - rad, mean + rad
        theta = 0.5 * np.arctan2(2.0 * ist, iss - itt)   # direction of λ_hi
        c, sn = np.cos(theta), np.sin(theta)
        # axis 0 = direction of the smaller spread; the moment about it is λ_hi
        a0s, a0t = -sn, c
        a1s, a1t = c, sn
        axes[f, 0, 0] = a0s * ux + a0t * wx
        axes[f, 0, 1] = a0s * uy + a0t * wy
        axes[f, 0, 2] = a0s * uz + a0t * wz
        axes[f, 1, 0] = a1s * ux + a1t * wx
        axes[f, 1, 1] = a1s * uy + a1t * wy
        axes[f, 1, 2] = a1s * uz + a1t * wz
        moments[f, 0] = max(lam_hi, 0.0)
        moments[f, 1] = max(lam_lo, 0.0)
    return verts, area, centroid, moments, axes
