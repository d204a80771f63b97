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

Exact away from the fracture's edge (a fracture that ends inside the sample has an edge
of facets cut at the nearest pair cells) and where the sample's faces it meets are
normal to it (their mirror images keep the pairs symmetric). Fractures whose slabs meet
(intersections) are refused: each would break the other's symmetry.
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


def conforming_pairs(sample, fractures, names, l_m: float, offset: float, seed: int = 0,
                     margin: float = 0.3) -> ConformingNodes:
    """The node pairs of every fracture (``offset`` × ``l_m`` from it) and the region
    left to the volume nodes; ValueError for fractures whose slabs meet."""
    if callable(l_m):
        raise ValueError("conforming fractures need a constant l_m")
    d = offset * l_m
    surfaces = [FractureSurface.of(f, n) for f, n in zip(fractures, names)]
    pairs, widths = [], []
    for k, s in enumerate(surfaces):
        sites = saturated_nodes(_OnFracture(sample, s), l_m, seed=seed + 104729 * (k + 1),
                                margin=margin)
        if sites.x.shape[0] == 0:
            raise ValueError(f"fracture {s.name}: no node pair fits in the sample")
        p = s.lift(sites.x)
        pairs.append((p + d * s.normal, p - d * s.normal))
        reach = _coverage(_OnFracture(sample, s), sites.x, l_m, seed)
        widths.append(_SLAB_FACTOR * np.hypot(reach, d))
    for a in range(len(surfaces)):
        for b in range(a + 1, len(surfaces)):
            pa = np.vstack(pairs[a])
            if np.any(surfaces[b].distance(pa) < widths[b] + d):
                raise ValueError(f"fractures {surfaces[a].name} and {surfaces[b].name} "
                                 f"meet or come within a slab's width of each other: "
                                 f"conforming fractures must keep apart (use Case 1, "
                                 f"the default, for intersecting fractures)")
    plus = np.vstack([p for p, _ in pairs])
    minus = np.vstack([m for _, m in pairs])
    # the volume nodes keep margin × l_m from the slab as from any face
    region = _AwayFrom(sample, surfaces, [max(w - margin * l_m, 0.0) for w in widths])
    return ConformingNodes(np.vstack([plus, minus]), surfaces, widths, region)
