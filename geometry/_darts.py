"""Numba kernels of the dart-throwing node insertion (:mod:`geometry.nodes`): a hash
grid of the accepted nodes and the disk tests on it. In a module of their own so that
numba loads only when nodes are thrown."""
import numba as nb
import numpy as np

__all__ = ["insert", "covered"]


@nb.njit(cache=True)
def _cell_of(p, lo, h, shape):
    idx = 0
    for a in range(p.size):
        k = int((p[a] - lo[a]) / h)
        if k < 0:
            k = 0
        if k >= shape[a]:
            k = shape[a] - 1
        idx = idx * shape[a] + k
    return idx


@nb.njit(cache=True)
def _hash_index(cell, offset, shape):
    """Flat index of hash cell ``cell + offset``, or −1 outside the grid."""
    idx = 0
    for a in range(cell.size):
        k = cell[a] + offset[a]
        if k < 0 or k >= shape[a]:
            return -1
        idx = idx * shape[a] + k
    return idx


@nb.njit(cache=True)
def _within_a_disk(corner, half, lval, pts, lpts, head, nxt, lo, h, shape, offsets):
    """True if one node q has every point of the box ``corner + [0, 2 half]`` closer than
    ``(lval + l_q) / 2`` (``half = 0``: the point itself, the insertion test)."""
    dim = corner.size
    cell = np.empty(dim, np.int64)
    for a in range(dim):
        k = int((corner[a] + half - lo[a]) / h)
        cell[a] = min(max(k, 0), shape[a] - 1)
    for o in range(offsets.shape[0]):            # neighbouring hash cells, nearest first
        idx = _hash_index(cell, offsets[o], shape)
        if idx < 0:
            continue
        q = head[idx]
        while q >= 0:
            d2 = 0.0
            for a in range(dim):
                d = abs(pts[q, a] - corner[a] - half) + half   # farthest point of the box
                d2 += d * d
            lim = 0.5 * (lval + lpts[q])
            if d2 < lim * lim:
                return True
            q = nxt[q]
    return False


@nb.njit(cache=True)
def insert(cands, lcand, pts, lpts, npts, head, nxt, lo, h, shape, offsets):
    """Accept candidates in the given order when no node is closer than (l_p + l_q) / 2."""
    accepted = 0
    for c in range(cands.shape[0]):
        p = cands[c]
        if _within_a_disk(p, 0.0, lcand[c], pts, lpts, head, nxt, lo, h, shape, offsets):
            continue
        pts[npts] = p
        lpts[npts] = lcand[c]
        idx = _cell_of(p, lo, h, shape)
        nxt[npts] = head[idx]
        head[idx] = npts
        npts += 1
        accepted += 1
    return npts, accepted


@nb.njit(cache=True, parallel=True)
def covered(cell_lo, size, lcell, pts, lpts, head, nxt, lo, h, shape, offsets):
    """True for cells lying entirely within one node's exclusion disk."""
    m, dim = cell_lo.shape
    out = np.zeros(m, np.bool_)
    for c in nb.prange(m):
        out[c] = _within_a_disk(cell_lo[c], 0.5 * size, lcell[c], pts, lpts, head, nxt, lo,
                                h, shape, offsets)
    return out
