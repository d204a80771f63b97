"""The lattice material: spring constants (Eq. 1), tensile strength and fracture energy,
each an expression of saturation and position, with the layers at supports.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coupler.expressions import Expression
from coupler.schema import CaseError

from . import elements as el
from .softening import SawTooth
from .supports import CompliantLayer, ContactLayer, LayerMembership

__all__ = ["Material", "weakened"]


def weakened(ft: np.ndarray, factor: np.ndarray) -> np.ndarray:
    """Tensile strengths times the DFN factors (an infinite strength stays infinite)."""
    out = np.array(ft, dtype=float)
    sel = (factor < 1.0) & np.isfinite(out)
    out[sel] *= factor[sel]
    return out


def _optional(text) -> Expression | None:
    return None if text is None else Expression(text, names=("S",))


@dataclass(frozen=True)
class Material:
    """``mechanics.material``: E [Pa], f_t [Pa] (None: no fracture), G_F [J/m²], the
    saw-tooth law, c_min of Eq. 4 and the spring ratios β1, β2 of Eq. 1."""
    youngs_modulus: Expression
    tensile_strength: Expression | None
    fracture_energy: Expression | None
    sawtooth: SawTooth
    min_projection: float
    beta1: float
    beta2: float
    dfn_strength: float
    strength_cap: str = "none"

    @classmethod
    def read(cls, config) -> Material:
        mat = config["material"]
        if mat["tensile_strength"] is not None and mat["fracture_energy"] is None:
            raise CaseError("mechanics.material.fracture_energy",
                            "required when tensile_strength is given")
        return cls(Expression(mat["youngs_modulus"], names=("S",)),
                   _optional(mat["tensile_strength"]), _optional(mat["fracture_energy"]),
                   SawTooth(mat["softening"], mat["teeth"]), mat["min_projection"],
                   mat["beta1"], mat["beta2"], mat["dfn_strength"], mat["strength_cap"])

    def springs(self, grid, saturation, t: float, layers: list[CompliantLayer],
                members: LayerMembership) -> np.ndarray:
        """Undamaged spring constants (m, ndof) (Eq. 1) with E at the element
        saturations ``saturation``; the elements through a compliant layer
        (``interface_stiffness`` k_i, per unit of the layer's plan area) in series with
        it: with a the ratio of the plan to the facets' area (1 for a flat layer), an
        element of facet area A adds the compliance ``1 / (k_i a A)`` to every spring,
        i.e. they are × ``1 / (1 + E / (h k_i a))``, and a rigid translation δ of the
        layer's far side costs the traction k_i δ per unit plan along the elements'
        axes, β1 k_i across them (exact for a flat layer)."""
        S = saturation
        E = self.youngs_modulus.on_points(grid.facet_centroid, t, S=S)
        k = el.spring_stiffness(grid, E, self.beta1, self.beta2)
        for n, layer in enumerate(layers):
            sel = members.layer == n
            if sel.any():
                k_i = np.broadcast_to(layer.stiffness.on_points(grid.facet_centroid[sel], t,
                                                                S=S[sel]),
                                      (int(sel.sum()),))
                if not np.all(k_i > 0):
                    raise CaseError(f"{layer.path}.interface_stiffness",
                                    f"must be positive; it is {k_i.min():g} Pa/m somewhere")
                E_sel = np.broadcast_to(E, S.shape)[sel]
                k[sel] /= (1.0 + E_sel / (grid.length[sel] * k_i
                                          * members.share[sel]))[:, None]
        return k

    def strengths(self, grid, saturation, t: float, excluded, dfn_factor,
                  contacts: list[ContactLayer], contact_of, springs):
        """Tensile strength (m,) [Pa], fracture energy (m,) [J/m²] (None: no fracture
        energy given) of every element at the element saturations ``saturation``, and
        how many elements are longer than 2 l_ch (their strengths capped with
        ``strength_cap: crack_band``):
        infinite where ``excluded``, times the DFN factors, capped by the crack-band
        rule (:meth:`crack_band`) on the normal springs ``springs[:, 0]``; the contact
        layers' elements take their layer's strength τ and ``τ w_c / 2`` (linear
        softening)."""
        x = grid.facet_centroid
        ft = (self.tensile_strength.on_points(x, t, S=saturation)
              if self.tensile_strength else np.full(grid.n_elements, np.inf))
        ft = np.where(excluded, np.inf, weakened(ft, dfn_factor))
        gf = self.fracture_energy.on_points(x, t, S=saturation) if self.fracture_energy \
            else None
        capped = 0
        if gf is not None:
            ft, capped = self.crack_band(grid, ft, np.broadcast_to(gf, ft.shape), springs,
                                         contact_of < 0)
        if not contacts:
            return ft, gf, capped
        ft = np.array(ft, dtype=float)
        gf = np.full(ft.shape, np.nan) if gf is None else np.array(gf, dtype=float)
        for k, layer in enumerate(contacts):
            sel = (contact_of == k) & ~excluded
            if sel.any():
                tau = layer.strength.on_points(x[sel], t, S=saturation[sel])
                ft[sel] = tau
                gf[sel] = 0.5 * tau * layer.slip
        return ft, gf, capped

    def crack_band(self, grid, ft, gf, springs, material) -> tuple[np.ndarray, int]:
        """The strengths ``ft`` with the crack-band rule on the ``material`` elements:
        an element of length h stores ``f_t² h / (2 E)`` per unit area at its peak; where
        that passes G_F (h > 2 l_ch, l_ch = E G_F / f_t²) its strength is capped at
        ``√(2 E G_F / h)`` (E of its normal spring, ``k_n h / A``), so that its
        saw-teeth can dissipate G_F (``strength_cap: crack_band``), or the grid is
        refused (``refuse``). Returns the strengths and how many were over the cap."""
        E = springs[:, 0] * grid.length / grid.area
        with np.errstate(invalid="ignore", divide="ignore"):
            cap = np.sqrt(2.0 * E * gf / grid.length)
        over = material & np.isfinite(ft) & (ft > cap)
        if not over.any() or self.strength_cap == "none":
            return ft, int(over.sum())
        if self.strength_cap == "refuse":
            l_ch = float(np.min((E * gf / ft ** 2)[over]))
            raise CaseError("mechanics.material.strength_cap",
                            f"{int(over.sum())} elements are longer than 2 l_ch (l_ch = E "
                            f"G_F / f_t² down to {l_ch:.3g} m; they are up to "
                            f"{float(grid.length[over].max()):.3g} m long): refine the "
                            f"grid below 2 l_ch or cap them (strength_cap: crack_band)")
        return np.where(over, cap, ft), int(over.sum())
