"""Mechanics → flow feedback (seed Eqs. 12–14), chosen in the case's ``coupling`` section.

The coupler owns these laws, so that any flow model and any mechanics model can be
coupled by them:

- ``porosity: {model: biot}``: ``φ = φ₀ + α_b (ε_v − ε_v,0)``, ``ε_v`` the volumetric
  strain of each cell from mechanics (incompressible grains: ``α_b = 1``); the fluid
  mass stays and the pressure responds, which is Biot's storage coupling.
- ``permeability: {model: kozeny_carman}``: ``k = k₀ (φ/φ₀)³ ((1 − φ₀)/(1 − φ))²`` per
  connection, with φ the mean of its two cells.
- ``capillary_pressure: {model: leverett}``: the capillary pressure of each cell is
  scaled by Leverett's ``√(k₀ φ / (k φ₀))`` (seed Eq. 14) as its porosity (and, with
  Kozeny–Carman, its permeability) follows the strain: a compacted cell holds its water
  harder.
- ``crack_permeability: true``: a cracked connection conducts at least as a parallel
  plate of the crack opening ``b``, ``k = b²/12`` (the seed's model).
- ``crack_flow: {opening: w}``: a facet whose crack opening passes ``w`` gets a fracture
  cell of its own (``flow.fractures``), and every fracture cell's aperture follows the
  lattice: its initial (DFN) aperture plus the crack opening, at least
  ``residual_aperture``. Once there, a cell stays (a closed crack keeps the residual).
  With ``compliance: true`` (the default) each fracture cell also stores water as the
  lattice says its crack widens under pressure, ``b(P) = b + (dw/dp) (P − P_ref)``, over
  the next flow step (a fixed-stress split): a stiff fluid in a compliant crack is a
  coupling far too strong for the explicit scheme otherwise (τ = (dV/dp)/(V c_w) ≫ 1).
"""
from __future__ import annotations

import numpy as np

from .interface import CrackCompliance, FractureCells
from .schema import CaseError, Key, Section

__all__ = ["Feedback", "feedback_schema", "feeds_back", "kozeny_carman"]


def feedback_schema() -> dict:
    return {
        "porosity": Section("Porosity from the volumetric strain of mechanics.", {
            "model": Key("string", "none, or biot: φ = φ0 + α_b (ε_v − ε_v0)", default="none",
                         choices=("none", "biot")),
            "biot_coefficient": Key("number", "α_b", default=1.0, minimum=0.0, maximum=1.0),
        }),
        "permeability": Section("Permeability from porosity.", {
            "model": Key("string", "none, or kozeny_carman", default="none",
                         choices=("none", "kozeny_carman")),
        }),
        "capillary_pressure": Section("Capillary pressure from porosity and permeability "
                                      "(Eq. 14).", {
            "model": Key("string", "none, or leverett: P_c = P_c0(S) √(k0 φ / (k φ0)) per "
                                   "cell, φ from coupling.porosity and k from "
                                   "coupling.permeability (φ0, k0: the initial values)",
                         default="none", choices=("none", "leverett")),
        }),
        "crack_permeability": Key("bool", "cracked connections get k = max(k, b²/12) from "
                                          "the crack opening b", default=False),
        "crack_flow": Section("Fracture cells on cracked facets (needs flow.fractures).", {
            "opening": Key("number", "crack opening above which a facet gets a fracture "
                                     "cell (default: off)", default=None, unit="m",
                           exclusive_minimum=0.0),
            "residual_aperture": Key("number", "smallest hydraulic aperture of a "
                                               "fracture cell", default=1.0e-6, unit="m",
                                     exclusive_minimum=0.0),
            "compliance": Key("bool", "fracture cells store water as their crack widens "
                                      "under pressure (the lattice's dw/dp, fixed-stress "
                                      "split); needed for injection into cracks",
                              default=True),
        }),
    }


def feeds_back(cfg) -> bool:
    """Whether the ``coupling`` section asks for any mechanics → flow law."""
    return (cfg["porosity"]["model"] != "none" or cfg["permeability"]["model"] != "none"
            or cfg["capillary_pressure"]["model"] != "none"
            or cfg["crack_permeability"] or cfg["crack_flow"]["opening"] is not None)


def kozeny_carman(phi, phi0):
    """``k / k₀ = (φ/φ₀)³ ((1 − φ₀)/(1 − φ))²`` (Eq. 13)."""
    return (phi / phi0) ** 3 * ((1 - phi0) / (1 - phi)) ** 2


class Feedback:
    """The mechanics → flow laws of one run; :meth:`fields` gives what flow receives."""

    def __init__(self, cfg, flow, mech, mapping=None):
        from .mapping import Identity

        self.cfg = cfg
        self.flow, self.mech = flow, mech
        self.mapping = mapping or Identity()
        self.active = mech is not None and feeds_back(cfg)
        if not self.active:
            return
        needs = {"porosity": ("volumetric_strain", "porosity"),
                 "crack_permeability": ("crack_opening", "permeability")}
        for key, (out, inp) in needs.items():
            on = cfg[key] if key == "crack_permeability" else cfg[key]["model"] != "none"
            if on and out not in mech.output_var_names:
                raise CaseError(f"coupling.{key}", f"mechanics model {mech.model!r} has no "
                                                   f"output {out!r}")
            if on and inp not in flow.input_var_names:
                raise CaseError(f"coupling.{key}", f"flow model {flow.model!r} takes no "
                                                   f"{inp!r}")
        for key in ("permeability", "capillary_pressure"):
            if cfg[key]["model"] != "none" and cfg["porosity"]["model"] == "none":
                raise CaseError(f"coupling.{key}", "needs coupling.porosity (the law uses φ)")
        if (cfg["capillary_pressure"]["model"] != "none"
                and "capillary_scale" not in flow.input_var_names):
            raise CaseError("coupling.capillary_pressure",
                            f"flow model {flow.model!r} has no capillary pressure to scale")
        if cfg["crack_permeability"] and self.mapping.reduced:
            raise CaseError("coupling.crack_permeability", "cracks cannot conduct on a flow "
                                                           "column: use the full grid")
        self.crack_flow = cfg["crack_flow"]["opening"] is not None
        if self.crack_flow:
            self._check_crack_flow(cfg)
        self.phi0 = flow.get_value("porosity")
        self.k0 = flow.get_value("permeability")
        self.eps0 = (self._strain() if cfg["porosity"]["model"] != "none" else None)

    def _check_crack_flow(self, cfg):
        flow, mech = self.flow, self.mech
        if self.mapping.reduced:
            raise CaseError("coupling.crack_flow", "cracks cannot carry flow on a flow "
                                                   "column: use the full grid")
        if cfg["scheme"] != "explicit":
            raise CaseError("coupling.crack_flow", "fracture cells that appear during a "
                                                   "step need coupling.scheme: explicit")
        if "crack_opening" not in mech.output_var_names:
            raise CaseError("coupling.crack_flow", f"mechanics model {mech.model!r} has no "
                                                   f"crack_opening")
        if not isinstance(flow, FractureCells) or not flow.fracture_cells_enabled():
            raise CaseError("coupling.crack_flow", "needs flow.fractures.facets: cracks or "
                                                   "dfn (a finite-volume flow model)")
        present = flow.fracture_apertures()
        self.b0 = np.zeros(flow.grid.n_elements)          # initial (DFN) apertures
        if present is not None:
            self.b0[present[0]] = present[1]
        self.cells = self.b0 > 0
        self.compliance = cfg["crack_flow"]["compliance"]
        if self.compliance and not isinstance(mech, CrackCompliance):
            raise CaseError("coupling.crack_flow.compliance", f"mechanics model "
                                                              f"{mech.model!r} gives no "
                                                              f"crack compliance")
        if self.compliance and self.cells.any():
            self._grow()             # the DFN cells' storage before the first step

    def _grow(self) -> None:
        """Fracture cells on the facets cracked past the opening; apertures follow."""
        cfg = self.cfg["crack_flow"]
        w = self.mech.get_value("crack_opening")
        self.cells |= w > cfg["opening"]
        e = np.flatnonzero(self.cells)
        if not e.size:
            return
        b = np.maximum(self.b0[e] + w[e], cfg["residual_aperture"])
        if self.compliance:
            s, p_ref = self.mech.crack_compliance(e)
            self.flow.set_fractures(e, b, compliance=s, reference_pressure=p_ref)
            return
        present = self.flow.fracture_apertures()
        if present is not None and np.array_equal(present[0], e) \
                and np.array_equal(present[1], b):
            return
        self.flow.set_fractures(e, b)

    def _strain(self):
        return self.mapping.to_flow(self.mech.get_value("volumetric_strain"))

    def fields(self) -> dict[str, np.ndarray]:
        """The flow inputs implied by the current mechanical state."""
        if not self.active:
            return {}
        cfg, out = self.cfg, {}
        phi = self.phi0
        if cfg["porosity"]["model"] == "biot":
            eps = self._strain() - self.eps0
            phi = np.clip(self.phi0 + cfg["porosity"]["biot_coefficient"] * eps, 1e-6,
                          1 - 1e-6)
            out["porosity"] = phi
        k = self.k0
        if cfg["permeability"]["model"] == "kozeny_carman":
            i, j = self.flow.grid.element_nodes.T
            p, p0 = 0.5 * (phi[i] + phi[j]), 0.5 * (self.phi0[i] + self.phi0[j])
            k = self.k0 * kozeny_carman(p, p0)
            out["permeability"] = k
        if cfg["capillary_pressure"]["model"] == "leverett":
            ratio = phi / self.phi0                         # φ / φ0 of each cell
            if cfg["permeability"]["model"] == "kozeny_carman":
                ratio = ratio / kozeny_carman(phi, self.phi0)   # × k0 / k of the cell
            out["capillary_scale"] = np.sqrt(ratio)
        if cfg["crack_permeability"]:
            b = self.mech.get_value("crack_opening")
            out["permeability"] = np.maximum(k, b * b / 12.0)
        return out

    def apply(self, fields: dict | None = None) -> dict:
        fields = self.fields() if fields is None else fields
        for name, value in fields.items():
            self.flow.set_value(name, value)
        if self.active and self.crack_flow:
            self._grow()
        return fields
