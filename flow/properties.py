"""Water, air and vapour properties, isothermal (docs/theory.md §2), vectorised.

Every function takes arrays of pressure [Pa] and a temperature ``T`` [K] and returns
arrays. The correlations are the documented ones below; TOUGH2 uses IAPWS steam tables
for water, which these match to well under 0.1 % for 0–100 °C and pressures below a
few tens of MPa.

>>> round(float(saturated_vapour_pressure(298.15)), 1)   # IAPWS-IF97, 25 °C
3169.7
>>> round(float(liquid_density(101325.0, 277.13)), 2)   # Kell (1975), 4 °C
999.97
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "R", "M_WATER", "M_AIR", "saturated_vapour_pressure", "liquid_density",
    "liquid_viscosity", "air_viscosity", "vapour_viscosity", "gas_viscosity",
    "vapour_air_diffusivity", "kelvin_factor", "dissolved_air_mass_fraction",
    "WATER_COMPRESSIBILITY", "Water",
]

#: universal gas constant [J mol⁻¹ K⁻¹]
R = 8.314462618
#: molar mass of water [kg mol⁻¹]
M_WATER = 0.018015268
#: molar mass of dry air [kg mol⁻¹]
M_AIR = 0.0289647
#: isothermal compressibility of liquid water [Pa⁻¹], about 25 °C
WATER_COMPRESSIBILITY = 4.5e-10

# IAPWS-IF97 region 4, saturation-pressure equation (Wagner et al. 2000, Eq. 30)
_N = (0.11670521452767e4, -0.72421316703206e6, -0.17073846940092e2,
      0.12020824702470e5, -0.32325550322333e7, 0.14915108613530e2,
      -0.48232657361591e4, 0.40511340542057e6, -0.23855557567849,
      0.65017534844798e3)


def saturated_vapour_pressure(T) -> np.ndarray:
    """Saturated vapour pressure of water [Pa] at ``T`` [K], IAPWS-IF97 Eq. 30."""
    n = _N
    T = np.asarray(T, dtype=float)
    th = T + n[8] / (T - n[9])
    A = th * th + n[0] * th + n[1]
    B = n[2] * th * th + n[3] * th + n[4]
    C = n[5] * th * th + n[6] * th + n[7]
    return 1e6 * (2.0 * C / (-B + np.sqrt(B * B - 4.0 * A * C))) ** 4


def liquid_density(P, T, compressibility: float = WATER_COMPRESSIBILITY) -> np.ndarray:
    """Density of liquid water [kg m⁻³]: Kell (1975) at 1 atm, times ``exp(c (P − P_atm))``."""
    t = np.asarray(T, dtype=float) - 273.15
    rho0 = ((999.83952 + 16.945176 * t - 7.9870401e-3 * t**2 - 46.170461e-6 * t**3
             + 105.56302e-9 * t**4 - 280.54253e-12 * t**5) / (1.0 + 16.879850e-3 * t))
    return rho0 * np.exp(compressibility * (np.asarray(P, dtype=float) - 101325.0))


@dataclass(frozen=True)
class Water:
    """Liquid water: Kell's density and the Vogel viscosity in T (None), or constants,
    as benchmarks take them (OpenGeoSys and most: ρ = 1000 kg m⁻³, μ = 1e-3 Pa s).

    ``compressibility`` [Pa⁻¹] makes ``ρ = ρ(T) exp(c (P − P_atm))``; 0 is
    incompressible water.
    """
    density_value: float | None = None
    viscosity_value: float | None = None
    compressibility: float = WATER_COMPRESSIBILITY

    @classmethod
    def read(cls, config) -> Water:
        """From a flow section's ``fluid`` keys."""
        c = config["compressibility"]
        return cls(config["density"], config["viscosity"],
                   WATER_COMPRESSIBILITY if c is None else float(c))

    def density(self, P, T) -> np.ndarray:
        """[kg m⁻³] at pressure ``P`` [Pa] and ``T`` [K]."""
        if self.density_value is None:
            return liquid_density(P, T, self.compressibility)
        return self.density_value * np.exp(self.compressibility
                                           * (np.asarray(P, dtype=float) - 101325.0))

    def viscosity(self, T) -> np.ndarray:
        """[Pa s] at ``T`` [K]."""
        if self.viscosity_value is None:
            return liquid_viscosity(T)
        return np.full(np.shape(T), self.viscosity_value)


def liquid_viscosity(T) -> np.ndarray:
    """Dynamic viscosity of liquid water [Pa s], Vogel form ``2.414e-5 · 10^(247.8/(T − 140))``.

    The correlation of the IAPWS-recommended data used in TOUGH-type codes for
    0–100 °C (within about 2 %): 8.9e-4 Pa s at 25 °C.
    """
    return 2.414e-5 * 10.0 ** (247.8 / (np.asarray(T, dtype=float) - 140.0))


def air_viscosity(T) -> np.ndarray:
    """Dynamic viscosity of dry air [Pa s], Sutherland's law (μ₀ = 1.716e-5 Pa s, S = 110.4 K)."""
    T = np.asarray(T, dtype=float)
    return 1.716e-5 * (T / 273.15) ** 1.5 * (273.15 + 110.4) / (T + 110.4)


def vapour_viscosity(T) -> np.ndarray:
    """Dynamic viscosity of low-density water vapour [Pa s], a linear fit of IAPWS
    values for 0–100 °C: ``8.95e-6 + 3.64e-8 (T − 273.15)``."""
    return 8.95e-6 + 3.64e-8 * (np.asarray(T, dtype=float) - 273.15)


def gas_viscosity(x_vapour, T) -> np.ndarray:
    """Viscosity of the air–vapour mixture [Pa s] by Wilke's mixing rule.

    ``x_vapour`` is the vapour mole fraction of the gas.
    """
    x_v = np.asarray(x_vapour, dtype=float)
    x_a = 1.0 - x_v
    mu_a, mu_v = air_viscosity(T), vapour_viscosity(T)

    def phi(mi, mj, Mi, Mj):
        return (1 + np.sqrt(mi / mj) * (Mj / Mi) ** 0.25) ** 2 / np.sqrt(8 * (1 + Mi / Mj))

    f_av = phi(mu_a, mu_v, M_AIR, M_WATER)
    f_va = phi(mu_v, mu_a, M_WATER, M_AIR)
    return x_a * mu_a / (x_a + x_v * f_av) + x_v * mu_v / (x_v + x_a * f_va)


def vapour_air_diffusivity(P_g, T) -> np.ndarray:
    """Free binary diffusivity of vapour in air [m² s⁻¹], TOUGH2's form
    ``d₀ (P₀/P)(T/T₀)^θ`` with d₀ = 2.13e-5 m² s⁻¹ at P₀ = 1 bar, T₀ = 273.15 K, θ = 1.80."""
    return 2.13e-5 * (1e5 / np.asarray(P_g, dtype=float)) * (np.asarray(T) / 273.15) ** 1.80


def kelvin_factor(P_c, rho_l, T) -> np.ndarray:
    """Vapour-pressure lowering ``P_v / P_sat = exp(M_w P_c / (ρ_l R T))`` (Kelvin), ``P_c ≤ 0``."""
    return np.exp(M_WATER * np.asarray(P_c) / (np.asarray(rho_l) * R * T))


def dissolved_air_mass_fraction(P_air, henry: float) -> np.ndarray:
    """Mass fraction of air in liquid in equilibrium with air partial pressure ``P_air``
    [Pa] (Henry's law, mole fraction ``x = P_air / K_H``, ``K_H`` [Pa])."""
    x = np.maximum(np.asarray(P_air, dtype=float), 0.0) / henry
    return x * M_AIR / (x * M_AIR + (1.0 - x) * M_WATER)
