"""Fracture-conforming node sets: the seed's "Case 2" (§2.4, Fig. 4b).

For each planar fracture (a segment in 2-D, a polygon or disk in 3-D) a saturated set of
sites is thrown on the fracture within the sample (at least ``l_m`` apart, ``margin ×
l_m`` from the sample's faces and the fracture's edge), and each site ``p`` gives the
node pair ``p ± d n`` (``d = offset × l_m``, ``n`` the fracture's normal). The random
volume nodes then keep out of a slab around the fracture of half-width

    H = 1.02 √(R² + d²),

``R`` the largest distance from a point of the fracture in the sample (the band along
the faces included) to its nearest site: every point of the fracture is then nearer to a
pair than to any volume node, and the pair set is mirror-symmetric about the fracture,
so the Voronoi facets between the two nodes of each pair tile the fracture exactly
(their centroids on its plane, their normals its normal, their areas its area). The
usual mapper (:func:`geometry.dfn.map_fractures`) marks them, as it marks the zigzag of
facets of Case 1.

A 2-D trace that ends inside the sample gets a node on its line beyond each such end,
placed so that the last pair's facet ends exactly there; in 3-D a fracture's rim inside
the sample is cut at the nearest pair cells (exact away from it). Two fractures may cross at a right angle:
the sites of each are then mirror-symmetric about the other's plane (the sample
symmetric about it too), those at ±d from the crossing line shared, so that the node
set is symmetric about both planes and both stay exact. Fractures that meet at another
angle, or a fracture met by two others, are refused with a message naming them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .dfn import Disk, Polygon, Segment
from .nodes import saturated_nodes

__all__ = ["FractureSurface", "conforming_pairs", "ConformingNodes"]

#: safety factor on the exclusion half-width √(R_c² + d²)
_SLAB_FACTOR = 1.02


@dataclass(frozen=True)
class FractureSurface:
    """A planar fracture: its plane (``origin``, unit ``normal``, in-plane ``basis``
    (dim − 1, dim)) and its extent in plane coordinates: a segment ``[0, length]``, a
    polygon ``vertices_uv`` (k, 2) or a disk of ``radius`` about the origin."""
    name: str
    origin: np.ndarray
    normal: np.ndarray
    basis: np.ndarray
    length: float | None = None
    vertices_uv: np.ndarray | None = None
    radius: float | None = None

    @classmethod
    def of(cls, fracture, name: str) -> FractureSurface:
        if isinstance(fracture, Segment):
            a, b = np.asarray(fracture.a, float), np.asarray(fracture.b, float)
            t = (b - a) / np.linalg.norm(b - a)
            return cls(name, a, np.array([-t[1], t[0]]), t[None], length=fracture.size)
        if isinstance(fracture, Disk):
            n = np.asarray(fracture.normal, float)
            n = n / np.linalg.norm(n)
            return cls(name, np.asarray(fracture.centre, float), n, _basis(n),
                       radius=float(fracture.radius))
        if isinstance(fracture, Polygon):
            v = np.asarray(fracture.vertices, float)
            n = fracture.normal
            c = v.mean(0)
            basis = _basis(n)
            return cls(name, c, n, basis, vertices_uv=(v - c) @ basis.T)
        raise ValueError(f"fracture {name}: {type(fracture).__name__} is not planar")

    def lift(self, uv: np.ndarray) -> np.ndarray:
        return self.origin + np.atleast_2d(uv) @ self.basis

    def extent_distance(self, uv: np.ndarray) -> np.ndarray:
        """Signed distance [m] of in-plane points to the fracture's edge (> 0 inside)."""
        uv = np.atleast_2d(uv)
        if self.length is not None:
            return np.minimum(uv[:, 0], self.length - uv[:, 0])
        if self.radius is not None:
            return self.radius - np.linalg.norm(uv, axis=1)
        return _polygon_distance(uv, self.vertices_uv)

    def distance(self, p: np.ndarray) -> np.ndarray:
        """Distance [m] from points ``p`` (k, dim) to the fracture (its extent)."""
        rel = np.atleast_2d(p) - self.origin
        h = rel @ self.normal
        outside = np.maximum(-self.extent_distance(rel @ self.basis.T), 0.0)
        return np.hypot(h, outside)


def _basis(n: np.ndarray) -> np.ndarray:
    e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, np.cross(n, e1)])


def _polygon_distance(uv: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Signed distance of points to a polygon's boundary (> 0 inside)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("pkd,kd->pk", uv[:, None] - a[None], ab)
                / np.einsum("kd,kd->k", ab, ab), 0.0, 1.0)
    near = a[None] + t[..., None] * ab[None]
    d = np.linalg.norm(uv[:, None] - near, axis=2).min(axis=1)
    x, y = uv[:, 0:1], uv[:, 1:2]
    crosses = ((a[:, 1] > y) != (b[:, 1] > y)) & (
        x < a[:, 0] + (y - a[:, 1]) * ab[:, 0] / np.where(ab[:, 1] == 0, 1e-300, ab[:, 1]))
    inside = crosses.sum(axis=1) % 2 == 1
    return np.where(inside, d, -d)


class _OnFracture:
    """The fracture inside the sample as a (dim − 1)-D sample for the dart thrower."""

    def __init__(self, sample, surface: FractureSurface):
        self.sample, self.surface = sample, surface
        self.dim = sample.dim - 1
        corners = np.array(np.meshgrid(*np.asarray(sample.bbox).T)).reshape(sample.dim, -1).T
        uv = (corners - surface.origin) @ surface.basis.T
        self.bbox = np.stack([uv.min(0), uv.max(0)])
        self.volume = float(np.prod(self.bbox[1] - self.bbox[0]))   # a bound, for sizing

    def signed_distance(self, uv) -> np.ndarray:
        uv = np.atleast_2d(np.asarray(uv, float))
        inside = self.sample.signed_distance(self.surface.lift(uv))
        return np.minimum(inside, self.surface.extent_distance(uv))


class _AwayFrom:
    """The sample less a slab about each fracture, for the volume nodes."""

    def __init__(self, sample, surfaces, half_widths):
        self.sample, self.surfaces, self.half_widths = sample, surfaces, half_widths
        self.dim, self.bbox, self.volume = sample.dim, sample.bbox, sample.volume

    def signed_distance(self, p) -> np.ndarray:
        out = self.sample.signed_distance(p)
        for s, h in zip(self.surfaces, self.half_widths):
            out = np.minimum(out, s.distance(p) - h)
        return out


def _coverage(region: _OnFracture, sites: np.ndarray, l_m: float, seed: int) -> float:
    """Largest distance [m] from a point of the fracture in the sample, its border band
    included (where the sites keep ``margin × l_m`` away), to the nearest site."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    lo, hi = region.bbox
    step = l_m / 12.0
    axes = [np.arange(lo[a] + 0.5 * step, hi[a], step) for a in range(region.dim)]
    test = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, region.dim)
    test = test + (rng.random(test.shape) - 0.5) * step
    test = test[region.signed_distance(test) >= 0.0]
    if test.shape[0] == 0:
        return float(l_m)
    dist, _ = cKDTree(sites).query(test)
    return float(dist.max()) + step


@dataclass(frozen=True)
class ConformingNodes:
    """Node pairs on the fractures and the volume nodes' admissible region."""
    pairs: np.ndarray            # (2k, dim): the + nodes, then the − nodes
    surfaces: list
    half_widths: list
    region: object               # the sample less the slabs (a sample for the darts)


class _Band:
    """A part of a fracture's plane (a :class:`_OnFracture`) near a crossing
    fracture ``partner``: ``lo ≤ w ≤ hi`` and within ``hi`` of the partner, ``w = (p −
    c)·axis`` the coordinate across the crossing line; with ``outside`` the part
    farther than ``lo`` from the partner."""

    def __init__(self, region: _OnFracture, partner: FractureSurface, centre, axis,
                 lo: float, hi: float = np.inf, outside: bool = False):
        self.region, self.partner, self.centre, self.axis = region, partner, centre, axis
        self.lo, self.hi, self.outside = lo, hi, outside
        self.dim, self.bbox, self.volume = region.dim, region.bbox, region.volume

    def signed_distance(self, uv) -> np.ndarray:
        uv = np.atleast_2d(np.asarray(uv, float))
        p = self.region.surface.lift(uv)
        near = self.partner.distance(p)
        if self.outside:
            band = near - self.lo
        else:
            w = (p - self.centre) @ self.axis
            band = np.minimum(np.minimum(w - self.lo, self.hi - w), self.hi - near)
        return np.minimum(self.region.signed_distance(uv), band)


class _OnLine:
    """The intersection line of two fractures inside the sample, as a 1-D sample."""

    def __init__(self, sample, a: FractureSurface, b: FractureSurface, centre, direction):
        self.sample, self.a, self.b = sample, a, b
        self.centre, self.direction = centre, direction
        corners = np.array(np.meshgrid(*np.asarray(sample.bbox).T)).reshape(sample.dim, -1).T
        u = (corners - centre) @ direction
        self.dim, self.bbox = 1, np.array([[u.min()], [u.max()]])
        self.volume = float(u.max() - u.min())

    def lift(self, u) -> np.ndarray:
        return self.centre + np.atleast_2d(u)[:, :1] * self.direction

    def signed_distance(self, u) -> np.ndarray:
        p = self.lift(u)
        ext = [s.extent_distance((p - s.origin) @ s.basis.T) for s in (self.a, self.b)]
        return np.minimum(self.sample.signed_distance(p), np.minimum(*ext))


def _crossing(a: FractureSurface, b: FractureSurface):
    """A point of the line where two perpendicular fracture planes cross, and its
    direction (3-D; in 2-D the crossing point and None)."""
    na, nb = a.normal, b.normal
    if na.size == 2:
        M = np.stack([na, nb])
        return np.linalg.solve(M, [na @ a.origin, nb @ b.origin]), None
    e = np.cross(na, nb)
    e /= np.linalg.norm(e)
    M = np.stack([na, nb, e])
    return np.linalg.solve(M, [na @ a.origin, nb @ b.origin, e @ a.origin]), e


def _meets(a: FractureSurface, b: FractureSurface, sample, reach: float) -> bool:
    """Whether ``b`` comes within ``reach`` of the part of ``a`` in the sample."""
    region = _OnFracture(sample, a)
    lo, hi = region.bbox
    step = reach / 2.0
    axes = [np.arange(lo[k] + 0.5 * step, hi[k], step) for k in range(region.dim)]
    test = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, region.dim)
    test = test[region.signed_distance(test) >= 0.0]
    return bool(test.size) and bool(np.any(b.distance(a.lift(test)) < reach))


def _partners(surfaces, sample, l_m: float) -> dict:
    """Each fracture's crossing partner; ValueError for fractures that meet at an angle
    other than 90°, parallel ones too close, or a fracture met by more than one."""
    partner = {}
    for i, a in enumerate(surfaces):
        for j in range(i + 1, len(surfaces)):
            b = surfaces[j]
            if not _meets(a, b, sample, 2.5 * l_m):
                continue
            cos = abs(float(a.normal @ b.normal))
            if cos > 1e-9:
                angle = np.degrees(np.arccos(min(cos, 1.0)))
                raise ValueError(f"fractures {a.name} and {b.name} meet or come within "
                                 f"2.5 l_m of each other at {angle:.3g}° (their normals): "
                                 f"conforming fractures may cross only at right angles "
                                 f"(use Case 1, the default, for others)")
            for k in (i, j):
                if k in partner:
                    raise ValueError(f"fracture {surfaces[k].name} meets two others: a "
                                     f"conforming fracture may cross one other at most")
            partner[i], partner[j] = j, i
    return partner


def _row_positions(sample, a, b, l_m: float, d: float, margin: float, seed: int):
    """The sites two crossing fractures share: at ±d from their crossing line, along it
    (3-D: a saturated set on the line; 2-D: the crossing point)."""
    c, e = _crossing(a, b)
    if e is None:
        return c[None], c
    line = _OnLine(sample, a, b, c, e)
    u = saturated_nodes(line, l_m, seed=seed, margin=margin).x
    return line.lift(u), c


#: sites within this many l_m of a crossing fracture are mirror-symmetric about it
#: (they are what that fracture's facets see: its slab is about 1.05 l_m wide)
_SYMMETRIC_BAND = 2.5


def _sites(sample, s: FractureSurface, l_m, d, margin, seed, partner=None, rows=None):
    """Sites on fracture ``s`` (points of its plane): a saturated set, or with a
    crossing ``partner`` the shared rows at ±d from the crossing line and a saturated
    set mirrored about the partner's plane (where the sample is not symmetric about
    it, mirrored only in a band beside the partner, free beyond)."""
    region = _OnFracture(sample, s)
    if partner is None:
        return s.lift(saturated_nodes(region, l_m, seed=seed, margin=margin).x), region
    points, c = rows
    w = partner.normal                       # in s's plane, across the crossing line
    row = np.vstack([points + d * w, points - d * w])
    gap = d + (1.0 - margin) * l_m
    half = s.lift(saturated_nodes(_Band(region, partner, c, w, gap), l_m, seed=seed,
                                  margin=margin).x)
    mirrored = half - 2.0 * ((half - c) @ w)[:, None] * w
    if np.all(region.signed_distance((mirrored - s.origin) @ s.basis.T) >= 0.0):
        out = np.vstack([row, half, mirrored])    # the sample is symmetric about partner
    else:
        # symmetric only in a band beside the partner; beyond it, free
        top = _SYMMETRIC_BAND * l_m
        band = s.lift(saturated_nodes(_Band(region, partner, c, w, gap, top), l_m,
                                      seed=seed, margin=margin).x)
        mirrored = band - 2.0 * ((band - c) @ w)[:, None] * w
        far = _Band(region, partner, c, w, top + (1.0 - 2.0 * margin) * l_m, outside=True)
        beyond = s.lift(saturated_nodes(far, l_m, seed=seed + 1, margin=margin).x)
        out = np.vstack([row, band, mirrored, beyond])
    uv = (out - s.origin) @ s.basis.T
    return out[region.signed_distance(uv) >= 0.0], region


def conforming_pairs(sample, fractures, names, l_m: float, offset: float, seed: int = 0,
                     margin: float = 0.3) -> ConformingNodes:
    """The node pairs of every fracture (``offset`` × ``l_m`` from it) and the region
    left to the volume nodes. Two fractures may cross at a right angle: the sites of
    each are then mirror-symmetric about the other, and those at ±d from the crossing
    line shared (four nodes around each point of the line, on both fractures' facets).
    ValueError for fractures that meet at another angle, or a fracture met by two."""
    if callable(l_m):
        raise ValueError("conforming fractures need a constant l_m")
    d = offset * l_m
    surfaces = [FractureSurface.of(f, n) for f, n in zip(fractures, names)]
    partner = _partners(surfaces, sample, l_m)
    rows = {}
    for i, j in partner.items():
        if i < j:
            rows[i] = rows[j] = _row_positions(sample, surfaces[i], surfaces[j], l_m, d,
                                               margin, seed + 7 * (i + 1))
    nodes, widths = [], []
    for k, s in enumerate(surfaces):
        other = surfaces[partner[k]] if k in partner else None
        sites, region = _sites(sample, s, l_m, d, margin, seed + 104729 * (k + 1), other,
                               rows.get(k))
        if sites.shape[0] == 0:
            raise ValueError(f"fracture {s.name}: no node pair fits in the sample")
        nodes += [sites + d * s.normal, sites - d * s.normal, _tip_nodes(sample, s, sites, d)]
        reach = _coverage(region, (sites - s.origin) @ s.basis.T, l_m, seed)
        widths.append(_SLAB_FACTOR * np.hypot(reach, d))
    for i, j in partner.items():
        if widths[j] > (_SYMMETRIC_BAND - margin) * l_m:
            raise ValueError(f"fracture {surfaces[j].name}'s slab ({widths[j]:.3g} m) "
                             f"reaches past the band of {surfaces[i].name}'s sites that "
                             f"is symmetric about it: the two cannot both be exact here")
    pairs = _unique(np.vstack(nodes), 1e-9 * l_m)
    # the volume nodes keep margin × l_m from the slab as from any face
    region = _AwayFrom(sample, surfaces, [max(w - margin * l_m, 0.0) for w in widths])
    return ConformingNodes(pairs, surfaces, widths, region)


def _tip_nodes(sample, s: FractureSurface, sites: np.ndarray, d: float) -> np.ndarray:
    """Nodes on the line of a 2-D trace beyond each end inside the sample, placed so
    that the facet between the last pair ends exactly at the trace's end ``e``: at
    ``e + √((e − u_p)² + d²)`` along the trace, ``u_p`` the last site."""
    if s.length is None or sites.shape[0] == 0:
        return np.zeros((0, s.origin.size))
    u = (sites - s.origin) @ s.basis[0]
    out = []
    for end, last, outward in ((0.0, u.min(), -1.0), (s.length, u.max(), 1.0)):
        tip = s.lift(np.array([[end]]))
        if float(sample.signed_distance(tip)[0]) <= 0.0:
            continue                       # the trace leaves the sample: no tip there
        out.append(s.lift(np.array([[end + outward * np.hypot(end - last, d)]])))
    return np.vstack(out) if out else np.zeros((0, s.origin.size))


def _unique(x: np.ndarray, tol: float) -> np.ndarray:
    """``x`` without repeated points (the shared nodes around a crossing line)."""
    key = np.round(x / tol).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return x[np.sort(first)]
