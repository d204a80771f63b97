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


class _PlacedNodes:
    """The nodes placed so far and their ``l_m``, in a hash grid of cells of side ``h``
    (a linked list per cell: ``head``, ``nxt``) for the disk tests of ``_darts``."""

    def __init__(self, lo: np.ndarray, h: float, shape: np.ndarray, offsets: np.ndarray,
                 capacity: int, max_nodes: int):
        self.lo, self.h, self.shape, self.offsets = lo, h, shape, offsets
        self.max_nodes = max_nodes
        self.x = np.empty((capacity, lo.size))
        self.l = np.empty(capacity)
        self.head = np.full(int(np.prod(shape)), -1, np.int64)
        self.nxt = np.full(capacity, -1, np.int64)
        self.count = 0

    def _make_room(self, extra: int) -> None:
        cap = self.x.shape[0]
        if self.count + extra <= cap:
            return
        grow = max(cap, self.count + extra) * 2
        if grow > 2 * self.max_nodes:
            raise ValueError(f"more than {self.max_nodes} nodes: l_m too small for the sample")
        self.x = np.concatenate([self.x, np.empty((grow - cap, self.x.shape[1]))])
        self.l = np.concatenate([self.l, np.empty(grow - cap)])
        self.nxt = np.concatenate([self.nxt, np.full(grow - cap, -1, np.int64)])

    def insert(self, cand: np.ndarray, lcand: np.ndarray) -> None:
        """Keep each candidate in turn that no node's disk covers."""
        from . import _darts

        self._make_room(cand.shape[0])
        self.count, _ = _darts.insert(cand, lcand, self.x, self.l, self.count, self.head,
                                      self.nxt, self.lo, self.h, self.shape, self.offsets)

    def covered(self, corners: np.ndarray, size: float, lval: np.ndarray) -> np.ndarray:
        """Whether each cube (lower ``corners``, side ``size``; 0 for points) lies
        inside one node's disk (radius ``(lval + l) / 2``)."""
        from . import _darts

        return _darts.covered(corners, size, lval, self.x, self.l, self.head, self.nxt,
                              self.lo, self.h, self.shape, self.offsets)

    def uncovered(self, cells: np.ndarray, size: float, lfun: Callable) -> np.ndarray:
        """The cells that no node's disk covers whole."""
        return cells[~self.covered(cells, size, lfun(cells + 0.5 * size) * (1.0 - 1e-9))]


def _drop_finished_cells(cells, size, sample, lfun, margin, admissible: Callable,
                         placed: _PlacedNodes, small: float) -> np.ndarray:
    """``cells`` less those certainly outside the admissible region (``admissible``:
    at least ``margin × l_m`` inside ``sample``) and, once their side is below
    ``small``, those across its border whose admissible corners and centre are all
    covered."""
    dim = cells.shape[1]
    centre = cells + 0.5 * size
    gap = sample.signed_distance(centre) - margin * lfun(centre)
    half_diag = 0.5 * size * np.sqrt(dim)
    cells, gap = cells[gap + half_diag >= 0], gap[gap + half_diag >= 0]
    border = np.flatnonzero(gap < half_diag)
    if border.size == 0 or size >= small:
        return cells
    corners = np.indices((2,) * dim).reshape(dim, -1).T * size
    probe = np.concatenate([cells[border, None, :] + corners[None],
                            cells[border, None, :] + 0.5 * size], axis=1).reshape(-1, dim)
    need = admissible(probe) & ~placed.covered(probe, 0.0, lfun(probe) * (1.0 - 1e-9))
    keep = np.ones(cells.shape[0], bool)
    keep[border[~need.reshape(border.size, -1).any(axis=1)]] = False
    return cells[keep]


def _throw_darts(cells, size, admissible: Callable, lfun: Callable, placed: _PlacedNodes,
                 rng) -> int:
    """One dart into each cell, the admissible ones inserted in random order; returns
    how many were thrown at the nodes."""
    cand = cells + size * rng.random(cells.shape)
    cand = cand[admissible(cand)]
    cand = cand[rng.permutation(cand.shape[0])]
    placed.insert(cand, lfun(cand))
    return cand.shape[0]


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
    lvals = lfun(lo + (hi - lo) * rng.random((4096, dim)))
    lmin, lmax = float(np.min(lvals)), float(np.max(lvals))
    if not (lmin > 0 and np.isfinite(lmax)):
        raise ValueError(f"l_m must be positive and finite, got {lmin:g} … {lmax:g}")
    h = lmin / np.sqrt(dim)
    shape = np.maximum(np.ceil((hi - lo) / h).astype(np.int64), 1)
    est = int(sample.volume / (0.3 * lmin ** dim)) + 16
    placed = _PlacedNodes(lo, h, shape, _neighbour_offsets(dim, int(np.ceil(lmax / h))),
                          min(max(est, 1024), max_nodes), max_nodes)

    def admissible(p):
        return sample.signed_distance(p) >= margin * lfun(p)

    cells = lo + np.indices(shape).reshape(dim, -1).T * h     # level 0: the hash grid
    size, darts, level = h, 0, 0
    for level in range(max_levels + 1):
        if cells.shape[0] == 0:
            break
        cells = _drop_finished_cells(cells, size, sample, lfun, margin, admissible, placed,
                                     lmin / 16)
        for _ in range(2 if level == 0 else 1):
            if cells.shape[0] == 0:
                break
            darts += _throw_darts(cells, size, admissible, lfun, placed, rng)
            cells = placed.uncovered(cells, size, lfun)
        if _DEBUG:
            print('level', level, 'size', size / lmin, 'cells', cells.shape[0],
                  'nodes', placed.count)
        if cells.shape[0] == 0 or level == max_levels:
            break
        size *= 0.5                                 # split the cells left in 2^dim
        offs = np.indices((2,) * dim).reshape(dim, -1).T * size
        cells = placed.uncovered((cells[:, None, :] + offs[None]).reshape(-1, dim), size,
                                 lfun)
    if placed.count == 0:
        raise ValueError(f"no node fits in the sample: nodes keep margin × l_m = "
                         f"{margin * lmin:.3g} m from its boundary, which leaves no room "
                         f"inside it; give a smaller l_m (or margin)")
    x = placed.x[:placed.count].copy()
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
