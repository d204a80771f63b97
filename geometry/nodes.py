"""Random node sets with a minimum distance, inserted until the sample is saturated.

Sequential random insertion (seed §2.4.1; Asahina and Bolander 2011): a candidate point
is kept when no node lies closer than ``l_m``. Plain dart throwing only approaches
saturation, so the insertion is organised as in maximal Poisson-disk sampling (Ebeida et
al. 2011): the sample is covered by cells of side ``l_m / √dim`` (one node at most per
cell); darts are thrown into cells not yet covered by a node's disk; covered cells and
cells outside the sample are dropped; the rest are split in ``2^dim`` children and the
throwing continues, until no uncovered cell is left. The result is saturated: no further
point of the admissible region fits.

The admissible region is the sample less a layer of ``margin × l_m`` along its boundary
(default 0.3): nodes then stay at least ``0.6 l_m`` from their mirror images, and the
boundary cells are not slivers.

``l_m`` may vary in space (graded density): two nodes p, q must be at least
``(l_m(p) + l_m(q)) / 2`` apart.

>>> from geometry.sample import Sample
>>> s = Sample.box([1.0, 1.0])
>>> r = saturated_nodes(s, 0.1, seed=1)
>>> bool(r.min_distance >= 0.1), bool(r.covering_radius < 0.1)
(True, True)
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .grid import _DEFAULT_ALIASES_3D

__all__ = ["NodeSet", "saturated_nodes", "sheet_nodes"]
_DEBUG = False


@dataclass(frozen=True)
class NodeSet:
    """A saturated random node set."""

    #: (n, dim) node positions [m]
    x: np.ndarray
    #: the minimum distance requested [m] (its smallest value if graded)
    l_m: float
    #: smallest distance between two nodes [m]
    min_distance: float
    #: largest distance from a point of the admissible region to its nearest node,
    #: estimated on a fine lattice of test points [m]
    covering_radius: float
    #: refinement levels used and darts thrown
    levels: int
    darts: int
    #: the seed
    seed: int


def _neighbour_offsets(dim: int, reach: int) -> np.ndarray:
    """Hash-cell offsets within ``reach``, nearest first."""
    off = np.indices((2 * reach + 1,) * dim).reshape(dim, -1).T - reach
    gap = np.maximum(np.abs(off) - 1, 0)
    keep = (gap ** 2).sum(1) <= reach ** 2          # cells that can hold a node in range
    off = off[keep]
    return np.ascontiguousarray(off[np.argsort((off ** 2).sum(1), kind="stable")])


def saturated_nodes(sample, l_m, seed: int = 0, margin: float = 0.3,
                    max_levels: int = 14, max_nodes: int = 5_000_000) -> NodeSet:
    """Insert random nodes with minimum distance ``l_m`` until ``sample`` is saturated.

    Parameters
    ----------
    sample : geometry.sample.Sample
        Anything with ``dim``, ``bbox`` (2, dim) and ``signed_distance(points)``.
    l_m : float or callable
        Minimum distance [m], or a function of positions ``(k, dim) -> (k,)`` for a
        graded density.
    seed : int
        Seed of the random generator: the same seed gives the same nodes.
    margin : float
        Nodes keep ``margin * l_m`` from the boundary.
    """
    rng = np.random.default_rng(seed)
    dim = sample.dim
    lfun: Callable = l_m if callable(l_m) else (lambda p, _v=float(l_m): np.full(len(p), _v))
    lo, hi = np.asarray(sample.bbox[0], float), np.asarray(sample.bbox[1], float)
    probe = lo + (hi - lo) * rng.random((4096, dim))
    lvals = lfun(probe)
    lmin, lmax = float(np.min(lvals)), float(np.max(lvals))
    if not (lmin > 0 and np.isfinite(lmax)):
        raise ValueError(f"l_m must be positive and finite, got {lmin:g} … {lmax:g}")
    h = lmin / np.sqrt(dim)
    shape = np.maximum(np.ceil((hi - lo) / h).astype(np.int64), 1)
    reach = int(np.ceil(lmax / h))
    from . import _darts

    offsets = _neighbour_offsets(dim, reach)
    ncell = int(np.prod(shape))
    est = int(sample.volume / (0.3 * lmin ** dim)) + 16
    cap = min(max(est, 1024), max_nodes)
    pts = np.empty((cap, dim))
    lpts = np.empty(cap)
    head = np.full(ncell, -1, np.int64)
    nxt = np.full(cap, -1, np.int64)
    npts = 0

    def admissible(p):
        return sample.signed_distance(p) >= margin * lfun(p)

    # level-0 cells: the hash grid itself
    idx = np.indices(shape).reshape(dim, -1).T
    cells = lo + idx * h
    size = h
    darts = 0
    level = 0
    for level in range(max_levels + 1):
        if cells.shape[0] == 0:
            break
        # drop cells certainly outside the admissible region, and cells across its
        # border whose admissible corners and centre are all covered
        centre = cells + 0.5 * size
        gap = sample.signed_distance(centre) - margin * lfun(centre)
        half_diag = 0.5 * size * np.sqrt(dim)
        cells, gap = cells[gap + half_diag >= 0], gap[gap + half_diag >= 0]
        border = np.flatnonzero(gap < half_diag)
        if border.size and size < lmin / 16:
            corners = np.indices((2,) * dim).reshape(dim, -1).T * size
            probe_pts = np.concatenate([cells[border, None, :] + corners[None],
                                        cells[border, None, :] + 0.5 * size], axis=1)
            flat = probe_pts.reshape(-1, dim)
            lp = lfun(flat) * (1.0 - 1e-9)
            pcov = _darts.covered(flat, 0.0, lp, pts, lpts, head, nxt, lo, h, shape,
                                  offsets)
            need = admissible(flat) & ~pcov
            done = ~need.reshape(border.size, -1).any(axis=1)
            keep = np.ones(cells.shape[0], bool)
            keep[border[done]] = False
            cells = cells[keep]
        for _ in range(2 if level == 0 else 1):
            if cells.shape[0] == 0:
                break
            cand = cells + size * rng.random(cells.shape)
            ok = admissible(cand)
            cand = cand[ok]
            cand = cand[rng.permutation(cand.shape[0])]
            darts += cand.shape[0]
            if npts + cand.shape[0] > cap:
                grow = max(cap, npts + cand.shape[0]) * 2
                if grow > 2 * max_nodes:
                    raise ValueError(f"more than {max_nodes} nodes: l_m too small for the sample")
                pts = np.concatenate([pts, np.empty((grow - cap, dim))])
                lpts = np.concatenate([lpts, np.empty(grow - cap)])
                nxt = np.concatenate([nxt, np.full(grow - cap, -1, np.int64)])
                cap = grow
            npts, _ = _darts.insert(cand, lfun(cand), pts, lpts, npts, head, nxt, lo, h,
                                    shape, offsets)
            if cells.shape[0]:
                lcell = lfun(cells + 0.5 * size) * (1.0 - 1e-9)
                cov = _darts.covered(cells, size, lcell, pts, lpts, head, nxt, lo, h,
                                     shape, offsets)
                cells = cells[~cov]
        if _DEBUG:
            print('level', level, 'size', size / lmin, 'cells', cells.shape[0], 'nodes', npts)
        if cells.shape[0] == 0 or level == max_levels:
            break
        # split the remaining cells
        size *= 0.5
        offs = np.indices((2,) * dim).reshape(dim, -1).T * size
        cells = (cells[:, None, :] + offs[None]).reshape(-1, dim)
        lcell = lfun(cells + 0.5 * size) * (1.0 - 1e-9)
        cov = _darts.covered(cells, size, lcell, pts, lpts, head, nxt, lo, h, shape,
                             offsets)
        cells = cells[~cov]
    if npts == 0:
        raise ValueError(f"no node fits in the sample: nodes keep margin × l_m = "
                         f"{margin * lmin:.3g} m from its boundary, which leaves no room "
                         f"inside it; give a smaller l_m (or margin)")
    x = pts[:npts].copy()
    return NodeSet(x=x, l_m=lmin, min_distance=_min_distance(x),
                   covering_radius=_covering_radius(sample, x, lfun, margin, lmin, rng),
                   levels=level, darts=darts, seed=seed)


def _min_distance(x: np.ndarray) -> float:
    from scipy.spatial import cKDTree

    if x.shape[0] < 2:
        return np.inf
    d, _ = cKDTree(x).query(x, k=2)
    return float(d[:, 1].min())


def _covering_radius(sample, x, lfun, margin, lmin, rng) -> float:
    """Largest distance from admissible test points (a fine jittered lattice) to a node."""
    from scipy.spatial import cKDTree

    dim = sample.dim
    lo, hi = sample.bbox
    n_target = min(40 * x.shape[0], 2_000_000)
    step = (np.prod(hi - lo) / n_target) ** (1.0 / dim)
    axes = [np.arange(lo[a] + 0.5 * step, hi[a], step) for a in range(dim)]
    test = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    test += (rng.random(test.shape) - 0.5) * step
    test = test[sample.signed_distance(test) >= margin * lfun(test)]
    if test.shape[0] == 0:
        return 0.0
    d, _ = cKDTree(x).query(test)
    return float(d.max())


class _PlaneSlice:
    """A plane parallel to a planar face at ``offset`` inside, seen as a 2-D sample.

    Points ``(u, v)`` are lifted to ``origin + u e1 + v e2``; their distance to the
    boundary is that of the lifted point to the sample's other faces.
    """

    dim = 2

    def __init__(self, sample, face, offset: float):
        n = np.asarray(face.normal, float)
        e1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        self.basis = np.stack([e1, np.cross(n, e1)])                 # (2, 3)
        self.origin = np.asarray(face.point, float) - offset * n
        self.others = [f for f in sample.faces if f is not face]
        corners = np.array(np.meshgrid(*sample.bbox.T)).reshape(3, -1).T
        uv = (corners - self.origin) @ self.basis.T
        self.bbox = np.stack([uv.min(0), uv.max(0)])
        self.volume = float(np.prod(self.bbox[1] - self.bbox[0]))   # a bound, for sizing

    def lift(self, uv: np.ndarray) -> np.ndarray:
        return self.origin + np.atleast_2d(uv) @ self.basis

    def signed_distance(self, uv) -> np.ndarray:
        p = self.lift(np.asarray(uv, float))
        return np.min([f.signed_distance(p) for f in self.others], axis=0)


def sheet_nodes(sample, surface: str, offset: float, l_m, seed: int = 0,
                margin: float = 0.3) -> np.ndarray:
    """A saturated random sheet of nodes ``offset`` inside a planar face (seed §4).

    The nodes lie in the plane parallel to the face ``surface`` at distance ``offset``
    [m], at least ``l_m`` apart from each other (a 2-D maximal Poisson-disk set) and
    ``margin * l_m`` from the sample's other faces. The seed's desiccation disks hold
    such a layer of nodes 0.1 mm above their base.

    Returns
    -------
    numpy.ndarray
        ``(k, 3)`` node positions [m].
    """
    faces = {f.name: f for f in sample.faces}
    if sample.dim != 3:
        raise ValueError("node sheets need a 3-D sample")
    alias = _DEFAULT_ALIASES_3D.get(surface, ())
    if surface not in faces and len(alias) == 1:       # the grid's aliases bottom, top
        surface = alias[0]
    if surface not in faces:
        raise ValueError(f"no surface {surface!r}: the sample has {sorted(faces)}")
    face = faces[surface]
    if face.kind != "plane":
        raise ValueError(f"surface {surface!r} is {face.kind}: a node sheet needs a plane")
    if not offset > 0:
        raise ValueError(f"the sheet's offset must be positive, got {offset:g} m")
    plane = _PlaneSlice(sample, face, offset)
    if callable(l_m):
        def lfun(uv, _f=l_m):
            return _f(plane.lift(uv))
    else:
        lfun = float(l_m)
    uv = saturated_nodes(plane, lfun, seed=seed, margin=margin).x
    return plane.lift(uv)
