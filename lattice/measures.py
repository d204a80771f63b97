"""Measures of the lattice's deformation: the volume change of the Voronoi cells."""
from __future__ import annotations

import numpy as np

__all__ = ["volumetric_strain"]


def volumetric_strain(geometry, u: np.ndarray) -> np.ndarray:
    """ΔV/V of each Voronoi cell, ``∮ u·n dA / V`` (divergence theorem).

    On a facet between two nodes ``u`` is the mean of the two rigid-body motions at
    the facet centroid. On a boundary facet it is the cell's rigid-body motion plus
    the stretch of the half cell between node and boundary, ``d ε_nn``, with
    ``ε_nn`` the normal strain of the cell's elements weighted by ``A (n_e·n_b)²``
    (elements across the facet's direction): without it a boundary cell would
    deform by half, its outer half being rigid in the lattice.
    """
    g = geometry.grid
    dim, nd = g.dim, geometry.ndof
    U = u.reshape(-1, nd)
    disp, rot = U[:, :dim], U[:, dim:]

    def at(nodes, points):
        arm = points - g.x[nodes]
        if dim == 3:
            return disp[nodes] + np.cross(rot[nodes], arm)
        return disp[nodes] + rot[nodes, :1] * np.stack([-arm[:, 1], arm[:, 0]], 1)

    i, j = g.element_nodes.T
    uc = 0.5 * (at(i, g.facet_centroid) + at(j, g.facet_centroid))
    flux = g.area * np.einsum("md,md->m", uc, g.normal)
    eps_n = geometry.normal_opening(u) / g.length
    nn = g.normal[:, :, None] * g.normal[:, None, :]
    W = np.zeros((g.n_nodes, dim, dim))
    Te = np.zeros((g.n_nodes, dim, dim))
    for a in range(dim):
        for b in range(dim):
            w = g.area * nn[:, a, b]
            W[:, a, b] = np.bincount(i, w, g.n_nodes) + np.bincount(j, w, g.n_nodes)
            Te[:, a, b] = (np.bincount(i, w * eps_n, g.n_nodes)
                           + np.bincount(j, w * eps_n, g.n_nodes))
    bn, nb = g.boundary_node, g.boundary_normal
    bd = np.abs(np.einsum("bd,bd->b", g.boundary_centroid - g.x[bn], nb))
    den = np.einsum("ka,kab,kb->k", nb, W[bn], nb)
    num = np.einsum("ka,kab,kb->k", nb, Te[bn], nb)
    scale = np.maximum(np.einsum("kaa->k", W[bn]), 1e-300)
    eps_b = np.where(den > 1e-9 * scale, num / np.where(den > 0, den, 1.0), 0.0)
    bflux = g.boundary_area * (np.einsum("bd,bd->b", at(bn, g.boundary_centroid), nb)
                               + bd * eps_b)
    dv = (np.bincount(i, flux, g.n_nodes) - np.bincount(j, flux, g.n_nodes)
          + np.bincount(bn, bflux, g.n_nodes))
    return dv / g.volume
