"""TOUGH-style two-phase flow of water and air (``flow.model: two-phase``), isothermal.

docs/theory.md §2, after TOUGH2's EOS3/EOS4: components water and air, phases liquid and
gas; vapour in the gas with Kelvin's vapour-pressure lowering, air dissolved in the
liquid by Henry's law, vapour–air diffusion in the gas and dissolved-air diffusion in
the liquid (Millington–Quirk tortuosity ``τ = φ^(1/3) S^(7/3)``), gravity.

Each cell is in one of three phase states, with TOUGH's primary variables:

======  ==============  ============================  =======================
state   phases          primary variables             leaves it when
======  ==============  ============================  =======================
0       liquid          ``P_l``, air mass fraction    ``P_air(X) + P_v > P_l``
1       liquid and gas  ``P_g``, ``S_g``              ``S_g < 0`` or ``S_g > 1``
2       gas             ``P_g``, relative humidity    ``P_v > P_v(S_l = 0)``
======  ==============  ============================  =======================

The switch happens between Newton iterations, as in TOUGH; a step counts as converged
only when no cell switched in its last iteration.
"""
from __future__ import annotations

import numpy as np

from coupler.interface import Variable
from coupler.schema import CaseError, Key, Section

from . import properties as pr
from .component import EVAPORATION, FIXED, FLUX, FiniteVolumeFlow, _field, common_schema
from .equations import MassBalance, phase_flux, series_conductance
from .fv import take

__all__ = ["TwoPhaseFlow", "TwoPhaseEquations", "LIQUID", "TWO_PHASE", "GAS"]

LIQUID, TWO_PHASE, GAS = 0, 1, 2
_S_NEW = 1e-6          # saturation of a phase when it appears


class TwoPhaseEquations(MassBalance):
    """Mass balances of water and air (two equations per cell)."""

    nvar = ncomp = 2

    def __init__(self, owner, porosity, k_cell):
        super().__init__(owner, porosity, k_cell)
        o = owner.config
        self.ret, self.kr = owner.retention, owner.relperm
        self.henry = float(o["henry_constant"]) if o["air_dissolution"] else None
        self.vapour_diffusion = bool(o["vapour_diffusion"])
        self.D_l = float(o["liquid_diffusivity"])
        T = self.T
        self.mu_l = float(self.water.viscosity(T))
        self.p_sat = float(pr.saturated_vapour_pressure(T))
        self.RT = pr.R * T
        rho_ref = float(self.water.density(1e5, T))
        self.rh_max = float(pr.kelvin_factor(self.ret.capillary_pressure(np.array([0.0]))[0],
                                             rho_ref, T))
        self._exterior()

    # ------------------------------------------------------------ helpers
    def dissolved(self, P_air):
        if self.henry is None:
            return np.zeros_like(P_air)
        return pr.dissolved_air_mass_fraction(P_air, self.henry)

    def air_partial_pressure(self, X):
        """The air pressure in equilibrium with dissolved mass fraction ``X`` (Henry)."""
        if self.henry is None:
            return np.zeros_like(X)
        X = np.maximum(X, 0.0)
        x = (X / pr.M_AIR) / (X / pr.M_AIR + (1.0 - X) / pr.M_WATER)
        return x * self.henry

    def state_of(self, S, P_g, P_l, X, rh, path: str):
        """Primary variables and phase state of cells given by saturation and pressures."""
        S = np.asarray(S, dtype=float)
        state = np.where(S >= 1.0, LIQUID, np.where(S <= 0.0, GAS, TWO_PHASE))
        x = np.zeros((S.shape[0], 2))
        x[:, 0] = np.where(state == LIQUID, P_l, P_g)
        x[:, 1] = np.where(state == LIQUID, X, np.where(state == GAS, rh, 1.0 - S))
        if np.any(x[:, 0] <= 0):
            raise CaseError(path, "pressures must be > 0")
        if np.any((state == TWO_PHASE) & (P_g <= self.p_sat)):
            raise CaseError(path, f"gas pressure must exceed the vapour pressure "
                                  f"{self.p_sat:.0f} Pa")
        return x, state.astype(np.int64)

    def _exterior(self) -> None:
        b = self.bset
        nb = b.kind.shape[0]
        S = np.ones(nb)
        P_g = np.full(nb, 101325.0)
        P_l = np.full(nb, 101325.0)
        X = np.zeros(nb)
        rh = np.ones(nb)
        self.evap_coef = np.zeros(nb)
        self.c_inf = np.zeros(nb)
        X_atm = float(self.dissolved(np.array([101325.0 - self.p_sat]))[0])
        for k, spec in enumerate(b.specs):
            sel = b.index == k
            path = f"flow.boundaries.{b.names[k]}"
            P_g[sel] = spec["gas_pressure"]
            if spec["type"] == "fixed":
                s = spec["saturation"]
                if s is None:
                    if spec["liquid_pressure"] is None:
                        raise CaseError(path, "a fixed boundary needs saturation (and "
                                              "liquid_pressure if saturated)")
                    s = 1.0
                S[sel] = s
                P_l[sel] = (spec["liquid_pressure"] if spec["liquid_pressure"] is not None
                            else spec["gas_pressure"])
                X[sel] = (spec["air_mass_fraction"] if spec["air_mass_fraction"] is not None
                          else X_atm)
                if s <= 0.0:
                    if spec["relative_humidity"] is None:
                        raise CaseError(f"{path}.relative_humidity",
                                        "required for a dry (saturation 0) boundary")
                    rh[sel] = spec["relative_humidity"]
            elif spec["type"] == "evaporation":
                if spec["relative_humidity"] is None:
                    raise CaseError(f"{path}.relative_humidity", "required for evaporation")
                S[sel], rh[sel] = 0.0, spec["relative_humidity"]
                self.evap_coef[sel] = (self.conn.b_area[sel] * spec["vapour_diffusivity"]
                                       / spec["resistance_length"])
                self.c_inf[sel] = (spec["relative_humidity"] * self.p_sat * pr.M_WATER
                                   / self.RT)
        self.fixed = b.facets(FIXED)
        self.evap = b.facets(EVAPORATION)
        self.flux_facets = b.facets(FLUX)
        self.ext_fixed = self.ext_evap = None
        for name, idx in (("ext_fixed", self.fixed), ("ext_evap", self.evap)):
            if idx.size:
                x, st = self.state_of(S[idx], P_g[idx], P_l[idx], X[idx], rh[idx],
                                      "flow.boundaries")
                cells = self.conn.b_cell[idx]
                p = self.properties(x, st, porosity=self.porosity[cells], rows=cells)
                setattr(self, name, p)

    # --------------------------------------------------------- properties
    def properties(self, x, state, porosity=None, rows=None):
        """Properties of the cells (``rows``: of those cells only, with their
        ``porosity``, e.g. the boundary's)."""
        phi = self.porosity if porosity is None else porosity
        x0, x1 = x[:, 0], x[:, 1]
        liq, gas = state == LIQUID, state == GAS
        two = ~(liq | gas)
        S_g = np.where(two, x1, np.where(gas, 1.0, 0.0))
        S_l = 1.0 - S_g
        Pc = np.where(liq, 0.0, self.retention_of(rows).capillary_pressure(S_l))
        P_g = x0
        P_l = np.where(liq, x0, x0 + Pc)
        rho_l = self.water.density(P_l, self.T)
        P_v = np.where(gas, x1 * self.p_sat,
                       self.p_sat * pr.kelvin_factor(Pc, rho_l, self.T))
        P_v = np.minimum(P_v, 0.999 * P_g)
        P_a = np.maximum(P_g - P_v, 0.0)
        X_al = np.where(liq, x1, self.dissolved(P_a))
        rho_a = P_a * pr.M_AIR / self.RT
        rho_v = P_v * pr.M_WATER / self.RT
        rho_g = rho_a + rho_v
        X_vg = rho_v / rho_g
        mu_g = pr.gas_viscosity(P_v / P_g, self.T)
        p = {"S_l": S_l, "S_g": S_g, "Pc": Pc, "P_g": P_g, "P_l": P_l, "P_v": P_v,
             "rho_l": rho_l, "rho_a": rho_a, "rho_v": rho_v, "rho_g": rho_g,
             "X_al": X_al, "X_vg": X_vg, "phi": phi,
             "mob_l": self.kr.liquid(S_l) * rho_l / self.mu_l,
             "mob_g": self.kr.gas(S_l) * rho_g / mu_g}
        tort = phi ** (1.0 / 3.0)
        p["G_g"] = (phi * tort * S_g ** (7.0 / 3.0) * S_g * rho_g
                    * pr.vapour_air_diffusivity(P_g, self.T)) if self.vapour_diffusion \
            else np.zeros_like(S_g)
        p["G_l"] = phi * tort * S_l ** (7.0 / 3.0) * S_l * rho_l * self.D_l
        return p

    def accumulation(self, p):
        phi, S_l, S_g = p["phi"] * self.pore_volume_factor(p["P_l"]), p["S_l"], p["S_g"]
        liquid = S_l * p["rho_l"]
        return np.stack([phi * (liquid * (1.0 - p["X_al"]) + S_g * p["rho_v"]),
                         phi * (liquid * p["X_al"] + S_g * p["rho_a"])], axis=1)

    def _flux(self, pa, pb, trans, grav, area, d_a, d_b, liquid=True, diffusion=True):
        q_l, up_l = phase_flux(trans, grav, pa["P_l"], pb["P_l"], pa["rho_l"], pb["rho_l"],
                               pa["mob_l"], pb["mob_l"])
        if liquid is not True:
            q_l = np.where(liquid, q_l, 0.0)
        q_g, up_g = phase_flux(trans, grav, pa["P_g"], pb["P_g"], pa["rho_g"], pb["rho_g"],
                               pa["mob_g"], pb["mob_g"])
        X_al = np.where(up_l, pa["X_al"], pb["X_al"])
        X_vg = np.where(up_g, pa["X_vg"], pb["X_vg"])
        water = q_l * (1.0 - X_al) + q_g * X_vg
        air = q_l * X_al + q_g * (1.0 - X_vg)
        if diffusion:
            j_v = series_conductance(area, d_a, pa["G_g"], d_b, pb["G_g"]) * (
                pa["X_vg"] - pb["X_vg"])
            j_a = series_conductance(area, d_a, pa["G_l"], d_b, pb["G_l"]) * (
                pa["X_al"] - pb["X_al"])
            water = water + j_v - j_a
            air = air - j_v + j_a
        return np.stack([water, air], axis=1)

    def flux(self, pa, pb, links=None):
        """(m, 2) [kg s⁻¹] from a to b, of every connection or of those ``links``."""
        c, sel = self.conn, slice(None) if links is None else links
        return self._flux(pa, pb, self.trans[sel], c.grav[sel], c.area[sel], c.d_a[sel],
                          c.d_b[sel])

    def boundary_inflow(self, pc, t):
        c = self.conn
        out = np.zeros((c.b_cell.shape[0], 2))
        f = self.fixed
        if f.size:   # the exterior cell is side a, at the facet (distance 0)
            ext = self.ext_fixed
            out[f] = self._flux(ext, take(pc, f), self.b_trans[f], c.b_grav[f],
                                c.b_area[f], np.zeros(f.size), c.b_d[f],
                                liquid=ext["S_l"] > 0.0)
        e = self.evap
        if e.size:   # gas exchange with the room, and seed Eq. 15 for the vapour
            cell = take(pc, e)
            room = dict(self.ext_evap)
            room["mob_g"] = cell["mob_g"]   # the sample's gas mobility limits both ways
            out[e] = self._flux(room, cell, self.b_trans[e], c.b_grav[e],
                                c.b_area[e], np.zeros(e.size), c.b_d[e], liquid=False,
                                diffusion=False)
            out[e, 0] -= self.evap_coef[e] * (cell["rho_v"] - self.c_inf[e])
        if self.flux_facets.size:
            out[:, 0] += c.b_area * self.bset.flux_rates(t, "water")
            out[:, 1] += c.b_area * self.bset.flux_rates(t, "air")
        return out

    # ----------------------------------------------------- Newton helpers
    def perturbation(self, x, state):
        eps = np.empty_like(x)
        eps[:, 0] = 1.5e-8 * np.maximum(np.abs(x[:, 0]), 1e4)
        # X_air: relative; S_g: towards the inside of [0, 1]; RH: downwards
        eps[:, 1] = np.select(
            [state == LIQUID, state == GAS],
            [1e-8 * np.maximum(np.abs(x[:, 1]), 1e-4), -1e-8 * max(self.rh_max, 1e-6)],
            default=np.where(x[:, 1] > 0.5, -1e-8, 1e-8))
        return eps

    def update(self, x, state, dx):
        """Apply a damped Newton update, then switch phase states where needed."""
        x = x.copy()
        state = state.copy()
        dx = dx.copy()
        two = state == TWO_PHASE
        dx[:, 1] = np.where(two, np.clip(dx[:, 1], -0.2, 0.2), dx[:, 1])
        # never let a pressure fall below a fifth of its value in one iteration
        dx[:, 0] = np.maximum(dx[:, 0], -0.8 * x[:, 0])
        x += dx
        switched = np.zeros(x.shape[0], dtype=bool)
        # liquid -> two-phase: the dissolved air and vapour exceed the liquid pressure
        liq = state == LIQUID
        x[:, 1] = np.where(liq, np.maximum(x[:, 1], 0.0), x[:, 1])
        bubble = liq & (self.air_partial_pressure(x[:, 1]) + self.p_sat > x[:, 0])
        if bubble.any():
            state[bubble] = TWO_PHASE
            x[bubble, 1] = _S_NEW
            switched |= bubble
        # two-phase -> liquid or gas
        gone_g = two & (x[:, 1] < 0.0)
        if gone_g.any():
            P_g = x[gone_g, 0]
            x[gone_g, 1] = self.dissolved(P_g - self.p_sat)
            state[gone_g] = LIQUID
            switched |= gone_g
        gone_l = two & (x[:, 1] > 1.0)
        if gone_l.any():
            state[gone_l] = GAS
            x[gone_l, 1] = self.rh_max * (1.0 - _S_NEW)
            switched |= gone_l
        # gas -> two-phase: vapour above that of a dry medium
        gas = (state == GAS) & ~switched
        wet = gas & (x[:, 1] > self.rh_max)
        if wet.any():
            state[wet] = TWO_PHASE
            x[wet, 1] = 1.0 - _S_NEW
            switched |= wet
        x[:, 1] = np.where(state == GAS, np.maximum(x[:, 1], 1e-12), x[:, 1])
        return x, state, bool(switched.any())

    # ------------------------------------------------------------ output
    def output(self, p, name):
        values = {
            "saturation": lambda: p["S_l"],
            "liquid_pressure": lambda: p["P_l"],
            "gas_pressure": lambda: p["P_g"],
            "capillary_pressure": lambda: p["Pc"],
            "relative_humidity": lambda: p["P_v"] / self.p_sat,
            "air_mass_fraction": lambda: p["X_al"],
            "vapour_pressure": lambda: p["P_v"],
        }
        if name == "phase_state":
            return self.owner.stepper.state.astype(float)
        return values[name]() if name in values else None


class TwoPhaseFlow(FiniteVolumeFlow):
    """Water and air in liquid and gas phases, TOUGH-style (fully implicit, Newton)."""

    model = "two-phase"
    summary = ("TOUGH-style two-phase water-air-vapour flow (EOS3/EOS4-like, isothermal): "
               "Henry dissolution, Kelvin vapour-pressure lowering, diffusion, gravity, "
               "phase switching")
    components = ("water", "air")
    floors = (1.0, 1e-3)
    equations_class = TwoPhaseEquations
    schema = {
        **common_schema(Section(
            "Initial state, expressions of x, y, z. Cells at saturation 1 are liquid-only "
            "(liquid pressure and dissolved air given), at 0 gas-only (relative humidity "
            "given), between two-phase (gas pressure and saturation given).", {
                "saturation": Key("expression", "liquid saturation", unit="1", minimum=0.0,
                                  maximum=1.0),
                "gas_pressure": Key("expression", "gas pressure", default=101325.0,
                                    unit="Pa", exclusive_minimum=0.0),
                "liquid_pressure": Key("expression", "liquid pressure of saturated cells "
                                                     "(default: the gas pressure)",
                                       default=None, unit="Pa"),
                "air_mass_fraction": Key("expression", "dissolved air of saturated cells "
                                                       "(default: in equilibrium with air at "
                                                       "1 atm)", default=None, minimum=0.0),
                "relative_humidity": Key("expression", "relative humidity of dry cells",
                                         default=None, minimum=0.0, maximum=1.0),
            }, optional=False)),
        "air_dissolution": Key("bool", "air dissolves in the liquid (Henry's law)",
                               default=True),
        "henry_constant": Key("number", "Henry's constant K_H (x_air = P_air / K_H)",
                              default=1e10, unit="Pa", exclusive_minimum=0.0),
        "vapour_diffusion": Key("bool", "vapour-air diffusion in the gas", default=True),
        "liquid_diffusivity": Key("number", "diffusivity of dissolved air in liquid water "
                                            "(0: none)", default=2.0e-9, unit="m2/s",
                                  minimum=0.0),
    }

    def extra_variables(self):
        return (Variable("air_mass_fraction", "1", "mass fraction of air dissolved in the "
                                                   "liquid"),
                Variable("vapour_pressure", "Pa", "partial pressure of water vapour"),
                Variable("phase_state", "1", "phase state: 0 liquid, 1 two-phase, 2 gas"))

    def _initial_state(self, cfg, path):
        g = self.flow_grid
        S = _field(cfg, "saturation", g, path)
        P_g = _field(cfg, "gas_pressure", g, path)
        P_l = _field(cfg, "liquid_pressure", g, path) if cfg["liquid_pressure"] is not None \
            else P_g.copy()
        eq = self.eq
        if cfg["air_mass_fraction"] is not None:
            X = _field(cfg, "air_mass_fraction", g, path)
        else:
            X = np.full(g.n_nodes, float(eq.dissolved(np.array([101325.0 - eq.p_sat]))[0]))
        if cfg["relative_humidity"] is not None:
            rh = _field(cfg, "relative_humidity", g, path)
        else:
            rh = np.full(g.n_nodes, eq.rh_max)
        if np.any((S <= 0) & (rh > eq.rh_max)):
            raise CaseError(f"{path}.relative_humidity",
                            f"dry cells cannot be above {eq.rh_max:.3g}")
        return eq.state_of(S, P_g, P_l, X, rh, path)
