"""RBSN element maths as vectorised NumPy functions (seed Eqs. 1–4, Fig. 1).

A lattice element joins the rigid bodies of nodes i and j through a zero-size spring set
at the facet centroid C. With the local frame R = [n; s; t] (rows), arms
``a_i = C − x_i``, ``a_j = C − x_j`` and the nodal DOFs ``[u_i, θ_i, u_j, θ_j]``,
the relative displacement and rotation at C in the local frame are (docs/theory.md §3)::

    δ = R [(u_j + θ_j × a_j) − (u_i + θ_i × a_i)],   φ = R (θ_j − θ_i)

so ``B = [[−R, R[a_i]×, R, −R[a_j]×], [0, −R, 0, R]]`` with ``[a]×`` the cross-product
matrix (``θ × a = −[a]× θ``). In 2-D the DOFs are ``(u_x, u_y, θ_z)`` and the springs
``(n, s, φ)``. The element stiffness is ``K_e = Bᵀ D B`` with D of Eq. 2.

These functions are the reference the dolfinx kernels are tested against, and they give
element forces, stress ratios and internal forces without any assembly.
"""
from __future__ import annotations

import numpy as np

__all__ = ["frames", "b_matrix", "in_tension", "SHEAR_ONLY", "spring_stiffness", "element_stiffness",
           "element_deformation", "resultant_stress", "internal_forces", "nodal_stress",
           "ndof_per_node"]


def ndof_per_node(dim: int) -> int:
    return 6 if dim == 3 else 3


def frames(grid) -> np.ndarray:
    """Local frames ``R`` (m, dim, dim): rows n (i → j), then the facet's principal axes."""
    if grid.dim == 3:
        return np.concatenate([grid.normal[:, None, :], grid.facet_axes], axis=1)
    n = grid.normal
    return np.stack([n, np.stack([-n[:, 1], n[:, 0]], axis=1)], axis=1)


def _skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[a]×`` (m, 3, 3) with ``[a]× v = a × v``."""
    z = np.zeros(a.shape[0])
    return np.stack([np.stack([z, -a[:, 2], a[:, 1]], -1),
                     np.stack([a[:, 2], z, -a[:, 0]], -1),
                     np.stack([-a[:, 1], a[:, 0], z], -1)], axis=1)


def b_matrix(R: np.ndarray, arm_i: np.ndarray, arm_j: np.ndarray) -> np.ndarray:
    """Element B matrices: (m, 6, 12) in 3-D, (m, 3, 6) in 2-D.

    Parameters
    ----------
    R : (m, dim, dim) local frames (rows n, s[, t])
    arm_i, arm_j : (m, dim) ``C − x_i`` and ``C − x_j`` [m]
    """
    m, dim = arm_i.shape
    if dim == 3:
        B = np.zeros((m, 6, 12))
        B[:, :3, 0:3] = -R
        B[:, :3, 3:6] = R @ _skew(arm_i)
        B[:, :3, 6:9] = R
        B[:, :3, 9:12] = -(R @ _skew(arm_j))
        B[:, 3:, 3:6] = -R
        B[:, 3:, 9:12] = R
        return B
    # 2-D: θ e_z × a = θ (−a_y, a_x)
    B = np.zeros((m, 3, 6))
    perp_i = np.stack([-arm_i[:, 1], arm_i[:, 0]], axis=1)
    perp_j = np.stack([-arm_j[:, 1], arm_j[:, 0]], axis=1)
    B[:, :2, 0:2] = -R
    B[:, :2, 2] = -np.einsum("mab,mb->ma", R, perp_i)
    B[:, :2, 3:5] = R
    B[:, :2, 5] = np.einsum("mab,mb->ma", R, perp_j)
    B[:, 2, 2] = -1.0
    B[:, 2, 5] = 1.0
    return B


def spring_stiffness(grid, youngs_modulus, beta1: float = 1.0, beta2: float = 1.0) -> np.ndarray:
    """Spring constants of Eq. 1, (m, 6) in 3-D ``[k_n, k_s, k_t, k_φn, k_φs, k_φt]``,
    (m, 3) in 2-D ``[k_n, k_s, k_φ]`` [N/m, N·m/rad].

    ``youngs_modulus`` is a scalar or a per-element array [Pa].
    """
    E = np.broadcast_to(np.asarray(youngs_modulus, dtype=float), (grid.n_elements,))
    h = grid.length
    kn = beta2 * E * grid.area / h
    ks = beta1 * kn
    if grid.dim == 3:
        iss, itt = grid.facet_moments[:, 0], grid.facet_moments[:, 1]
        return np.stack([kn, ks, ks, E * (iss + itt) / h, E * iss / h, E * itt / h], axis=1)
    return np.stack([kn, ks, E * grid.facet_moments[:, 0] / h], axis=1)


def element_stiffness(B: np.ndarray, k: np.ndarray) -> np.ndarray:
    """``K_e = Bᵀ D B`` (m, 12, 12) for diagonal D = diag(k) (Eq. 2, k already damaged)."""
    return np.einsum("mai,ma,maj->mij", B, k, B)


def element_deformation(B: np.ndarray, u_elem: np.ndarray) -> np.ndarray:
    """Local relative displacements/rotations ``B u_e`` (m, 6) from element DOFs (m, 12)."""
    return np.einsum("mai,mi->ma", B, u_elem)


#: a normal force below this fraction of the resultant is none: a facet in shear whose
#: normal force is rounding is not in tension (Eqs. 3–4 jump there, from 0 to F_R / A c)
SHEAR_ONLY = 1e-9


def in_tension(fn: np.ndarray, fr: np.ndarray) -> np.ndarray:
    """(m,) bool: normal forces ``fn`` that are tensile, more than :data:`SHEAR_ONLY`
    of the resultants ``fr`` (so that rounding does not decide the regime)."""
    return fn > SHEAR_ONLY * fr


def resultant_stress(forces: np.ndarray, area: np.ndarray, dim: int,
                     min_projection: float = 0.0) -> np.ndarray:
    """``σ_R = F_R / A_P`` for ``F_n > 0``, else 0 (seed Eqs. 3–4) [Pa].

    ``A_P = A c`` is the facet area projected normal to the resultant, ``c = F_n / F_R``,
    so that ``σ_R = F_R² / (A F_n)``. With ``min_projection > 0``, ``c`` is bounded below:
    a facet loaded mostly in shear then has a finite strength instead of none.
    ``forces`` (m, 6) or (m, 3): local spring forces; only the axial ones (n, s, t) enter.
    """
    ax = forces[:, :dim]
    fn = ax[:, 0]
    fr = np.sqrt(np.einsum("ma,ma->m", ax, ax))
    out = np.zeros(forces.shape[0])
    pos = in_tension(fn, fr)
    c = np.maximum(fn[pos] / fr[pos], min_projection)
    out[pos] = fr[pos] / (area[pos] * c)
    return out


def internal_forces(B: np.ndarray, s: np.ndarray, element_nodes: np.ndarray,
                    n_nodes: int) -> np.ndarray:
    """Nodal internal forces ``Σ_e B_eᵀ s_e`` (n_nodes * ndof,) from spring forces (m, 6)."""
    fe = np.einsum("mai,ma->mi", B, s)                      # (m, 2 * ndof)
    nd = fe.shape[1] // 2
    dofs = (element_nodes[:, :, None] * nd + np.arange(nd)).reshape(-1, 2 * nd)
    return np.bincount(dofs.ravel(), fe.ravel(), minlength=n_nodes * nd)


def nodal_stress(grid, R: np.ndarray, s: np.ndarray,
                 reactions: np.ndarray | None = None) -> np.ndarray:
    """Voronoi-cell average stress tensors (n, dim, dim) [Pa], tension positive.

    ``σ_i = (1/V_i) Σ_f sym((C_f − x_i) ⊗ F_f)`` with ``F_f`` the force on cell i across
    facet f (docs/theory.md §3). ``reactions`` (n, dim), the support reactions on the nodes,
    act on each node's boundary facets in proportion to their areas (exact when a cell's
    boundary facets lie in one plane).
    """
    dim = grid.dim
    F = np.einsum("mab,ma->mb", R, s[:, :dim])              # global force on cell i
    i, j = grid.element_nodes.T
    C = grid.facet_centroid
    out = np.zeros((grid.n_nodes, dim, dim))
    for node, arm_src, sign in ((i, C - grid.x[i], 1.0), (j, C - grid.x[j], -1.0)):
        t = sign * np.einsum("ma,mb->mab", arm_src, F)
        t = 0.5 * (t + np.swapaxes(t, 1, 2))
        for a in range(dim):
            for b in range(dim):
                out[:, a, b] += np.bincount(node, t[:, a, b], minlength=grid.n_nodes)
    if reactions is not None and grid.boundary_node.size:
        bn = grid.boundary_node
        share = grid.boundary_area / np.bincount(bn, grid.boundary_area, grid.n_nodes)[bn]
        Fb = reactions[bn] * share[:, None]
        t = np.einsum("ma,mb->mab", grid.boundary_centroid - grid.x[bn], Fb)
        t = 0.5 * (t + np.swapaxes(t, 1, 2))
        for a in range(dim):
            for b in range(dim):
                out[:, a, b] += np.bincount(bn, t[:, a, b], minlength=grid.n_nodes)
    return out / grid.volume[:, None, None]
