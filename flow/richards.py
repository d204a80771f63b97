"""Richards flow (``flow.model: richards``): liquid water only, gas at a constant pressure.

The liquid-phase part of docs/theory.md §2 with ``P_g`` fixed: mass of water per volume
``φ S_l(P_l − P_g) ρ_l(P_l)``, flux by Darcy with upstream relative permeability and
gravity. For scenes that need no gas phase: a fraction of the cost of the two-phase
model, on the same grid and interface.

Primary variable (``primary_variable``): ``switching`` (the default) takes, as TOUGH's
EOS9 does, the liquid pressure ``P_l`` in saturated cells and the saturation ``S_l`` in
unsaturated ones, switching between Newton iterations (a step converges only when no
cell switched in its last iteration): a saturated cell of incompressible water has no
storage in ``P_l`` and the retention curve no slope at full saturation, where a
pressure-only Newton stalls; ``pressure`` takes ``P_l`` in every cell.

>>> from geometry import column
>>> from coupler.case import load_text
>>> case = load_text('''
... grid: {type: column, length: 1.0, cells: 10}
... time: {end: 3600, step: 3600}
... flow:
...   model: richards
...   material: {porosity: 0.4, permeability: 1e-12}
...   capillary_pressure: {model: van_genuchten, P0: 1e4, lambda: 0.5}
...   relative_permeability: {model: van_genuchten_mualem, lambda: 0.5}
...   initial: {saturation: 0.5}
...   gravity: 0
... ''')
>>> f = RichardsFlow(); f.initialize(case.config["flow"], column(1.0, 10))
>>> _ = f.update(3600.0)          # closed, no gravity: nothing moves
>>> bool(abs(f.get_value("saturation") - 0.5).max() < 1e-12)
True
"""
from __future__ import annotations

import numpy as np

from coupler.schema import CaseError, Key, Section

from . import properties as props
from .component import EVAPORATION, FIXED, FLUX, FiniteVolumeFlow, _field, common_schema
from .equations import MassBalance, phase_flux
from .fv import take

__all__ = ["RichardsFlow", "RichardsEquations", "PRESSURE", "SATURATION"]

#: cell states: the primary variable is the liquid pressure [Pa], or the saturation
PRESSURE, SATURATION = 1, 2
#: a saturation cell whose S passes 1 + _TO_PRESSURE becomes a pressure cell, and a
#: pressure cell whose S falls below 1 − _TO_SATURATION a saturation cell: between them
#: a cell keeps its state (hysteresis against chattering)
_TO_PRESSURE = 1e-9
_TO_SATURATION = 1e-6
#: a pressure cell that turns unsaturated starts at no less than 1 − this: Newton's
#: first pressure drop in a saturated region is hydrostatic, far past the new state
_FIRST_DRYING = 1e-3
#: the largest change of a cell's saturation in one Newton iteration
_MAX_DS = 0.2


class RichardsEquations(MassBalance):
    """Water mass balance with ``P_l`` as the primary variable."""

    nvar = ncomp = 1

    def __init__(self, owner, porosity, k_cell):
        super().__init__(owner, porosity, k_cell)
        self.P_gas = owner.P_gas
        self.ret, self.kr = owner.retention, owner.relperm
        self.switching = owner.config["primary_variable"] == "switching"
        self.mu = float(self.water.viscosity(self.T))
        self.p_sat = float(props.saturated_vapour_pressure(self.T))
        self._exterior()

    def _exterior(self) -> None:
        """States of the fixed boundary cells, and evaporation constants, per facet."""
        b = self.bset
        nb = b.kind.shape[0]
        P_ext = np.zeros(nb)
        self.evap_coef = np.zeros(nb)   # A D_v / δ [m³ s⁻¹]
        self.c_inf = np.zeros(nb)       # vapour density outside [kg m⁻³]
        c_sat = self.p_sat * props.M_WATER / (props.R * self.T)
        for k, spec in enumerate(b.specs):
            sel = b.index == k
            path = f"flow.boundaries.{b.names[k]}"
            if spec["type"] == "fixed":
                if spec["liquid_pressure"] is not None:
                    P_ext[sel] = spec["liquid_pressure"]
                elif spec["saturation"] is not None:
                    S = spec["saturation"]
                    if S <= self.ret.S_lr:
                        raise CaseError(f"{path}.saturation",
                                        f"{S:g} is at or below the residual saturation")
                    P_ext[sel] = self.P_gas + self.retention_of(
                        self.conn.b_cell[sel]).capillary_pressure(np.full(int(sel.sum()), S))
                else:
                    raise CaseError(path, "a fixed boundary needs liquid_pressure or "
                                          "saturation")
            elif spec["type"] == "evaporation":
                rh = spec["relative_humidity"]
                if rh is None:
                    raise CaseError(f"{path}.relative_humidity", "required for evaporation")
                self.evap_coef[sel] = (self.conn.b_area[sel] * spec["vapour_diffusivity"]
                                       / spec["resistance_length"])
                self.c_inf[sel] = rh * c_sat
        self.fixed = b.facets(FIXED)
        self.evap = b.facets(EVAPORATION)
        self.flux_facets = b.facets(FLUX)
        x = P_ext[self.fixed, None]
        self.ext = (self.properties(x, None, rows=self.conn.b_cell[self.fixed])
                    if self.fixed.size else None)

    def properties(self, x, state, rows=None):
        """Properties of the cells (``rows``: of those cells only, e.g. the boundary's)."""
        ret = self.retention_of(rows)
        v = x[:, 0]
        by_s = (state == SATURATION) if state is not None else np.zeros(v.shape, bool)
        if by_s.any():
            S_var = np.clip(np.where(by_s, v, 1.0), ret.S_lr + 1e-12, 1.0)
            Pc_s = ret.capillary_pressure(S_var)
            P = np.where(by_s, self.P_gas + Pc_s, v)
            Pc = P - self.P_gas
            S = np.where(by_s, np.minimum(v, 1.0), ret.saturation(Pc))
        else:
            P = v
            Pc = P - self.P_gas
            S = ret.saturation(Pc)
        rho = self.water.density(P, self.T)
        return {"P": P, "Pc": Pc, "S": S, "rho": rho, "mob": self.kr.liquid(S) * rho / self.mu}

    def accumulation(self, p):
        phi = self.porosity * self.pore_volume_factor(p["P"])
        return (phi * p["S"] * p["rho"])[:, None]

    def flux(self, pa, pb, links=None):
        """(m, 1) [kg s⁻¹] from a to b, of every connection or of those ``links``."""
        sel = slice(None) if links is None else links
        q, _ = phase_flux(self.trans[sel], self.conn.grav[sel], pa["P"], pb["P"],
                          pa["rho"], pb["rho"], pa["mob"], pb["mob"])
        return q[:, None]

    def vapour_density(self, p):
        """Vapour density in equilibrium with the liquid (Kelvin) [kg m⁻³]."""
        return (self.p_sat * props.kelvin_factor(p["Pc"], p["rho"], self.T)
                * props.M_WATER / (props.R * self.T))

    def boundary_inflow(self, pc, t):
        c = self.conn
        out = np.zeros((c.b_cell.shape[0], 1))
        f = self.fixed
        if f.size:
            q, _ = phase_flux(self.b_trans[f], c.b_grav[f], self.ext["P"], pc["P"][f],
                              self.ext["rho"], pc["rho"][f], self.ext["mob"], pc["mob"][f])
            out[f, 0] = q
        e = self.evap
        if e.size:   # seed Eq. 15: J_v = D_v (C0 − C∞) / δ
            out[e, 0] = -self.evap_coef[e] * (self.vapour_density(take(pc, e))
                                              - self.c_inf[e])
        if self.flux_facets.size:
            out[:, 0] += c.b_area * self.bset.flux_rates(t, "water")
        return out

    def perturbation(self, x, state):
        eps = 1.5e-8 * np.maximum(np.abs(x), 1e4)
        if state is not None:
            eps[state == SATURATION] = -1e-8      # towards drier: S = 1 stays inside
        return eps

    def update(self, x, state, dx):
        """The Newton update, then the switches: a saturation cell past S = 1 takes
        the pressure of full saturation, a pressure cell whose saturation falls below 1
        takes that saturation."""
        if not self.switching:
            return x + dx, state, False
        by_s = state == SATURATION
        dx = dx.copy()
        dx[by_s, 0] = np.clip(dx[by_s, 0], -_MAX_DS, _MAX_DS)
        x = x + dx
        state = state.copy()
        v = x[:, 0]
        S_lo = self.ret.S_lr + 1e-9
        v[by_s] = np.maximum(v[by_s], S_lo)
        wet = by_s & (v > 1.0 + _TO_PRESSURE)
        S_of_P = self.retention_of().saturation(np.where(by_s, 0.0, v - self.P_gas))
        dry = ~by_s & (S_of_P < 1.0 - _TO_SATURATION)
        v[wet] = self.P_gas + self.retention_of(np.flatnonzero(wet)).capillary_pressure(
            np.ones(int(wet.sum())))
        state[wet] = PRESSURE
        v[dry] = np.maximum(S_of_P[dry], max(1.0 - _FIRST_DRYING, S_lo))
        state[dry] = SATURATION
        return x, state, bool(wet.any() or dry.any())

    def output(self, p, name):
        S = p["S"]
        values = {
            "saturation": lambda: S,
            "liquid_pressure": lambda: p["P"],
            "gas_pressure": lambda: np.full_like(S, self.P_gas),
            "capillary_pressure": lambda: p["Pc"],
            "relative_humidity": lambda: props.kelvin_factor(p["Pc"], p["rho"], self.T),
        }
        return values[name]() if name in values else None


class RichardsFlow(FiniteVolumeFlow):
    """Richards' equation on the shared grid, TOUGH-style (fully implicit, Newton)."""

    model = "richards"
    summary = ("Richards flow: liquid water only, gas at constant pressure; fully implicit "
               "integral finite differences, Newton, adaptive steps")
    components = ("water",)
    floors = (1.0,)
    equations_class = RichardsEquations
    schema = {
        **common_schema(Section("Initial state: saturation or liquid pressure, of x, y, z.", {
            "saturation": Key("expression", "initial liquid saturation", default=None,
                              unit="1", minimum=0.0, maximum=1.0),
            "liquid_pressure": Key("expression", "initial liquid pressure (instead of "
                                                 "saturation)", default=None, unit="Pa"),
        }, optional=False)),
        "gas_pressure": Key("number", "the constant gas pressure", default=101325.0,
                            unit="Pa", exclusive_minimum=0.0),
        "primary_variable": Key("string", "switching: liquid pressure in saturated cells, "
                                          "saturation in unsaturated ones, as TOUGH's EOS9 "
                                          "(robust at full saturation, with incompressible "
                                          "water); pressure: liquid pressure in every cell",
                                default="switching", choices=("switching", "pressure")),
    }

    def initialize(self, config, grid) -> None:
        self.P_gas = float(config["gas_pressure"])
        if config["capillary_pressure"]["model"] == "none":
            raise CaseError("flow.capillary_pressure.model",
                            "a Richards model needs a retention curve (van_genuchten or "
                            "exponential)")
        super().initialize(config, grid)

    def _initial_state(self, cfg, path):
        grid = self.flow_grid
        if (cfg["saturation"] is None) == (cfg["liquid_pressure"] is None):
            raise CaseError(path, "give exactly one of saturation and liquid_pressure")
        if cfg["liquid_pressure"] is not None:
            P = _field(cfg, "liquid_pressure", grid, path)
            S = self.retention.saturation(P - self.P_gas)
        else:
            S = _field(cfg, "saturation", grid, path)
            if S.min() <= self.retention.S_lr:
                raise CaseError(f"{path}.saturation", "at or below the residual saturation")
            P = self.P_gas + self.retention.capillary_pressure(S)
        state = np.full(grid.n_nodes, PRESSURE, dtype=np.int64)
        x = P.astype(float).copy()
        if self.config["primary_variable"] == "switching":
            dry = S < 1.0 - _TO_SATURATION
            state[dry] = SATURATION
            x[dry] = S[dry]
        return x[:, None], state
