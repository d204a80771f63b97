"""The field contract: the fields every flow component offers and mechanics reads, under
the results contract's names. Part of the base layer that components import."""
from __future__ import annotations

from .interface import Variable

SATURATION = Variable("saturation", "1", "liquid saturation")
GAS_PRESSURE = Variable("gas_pressure", "Pa", "gas pressure")
LIQUID_PRESSURE = Variable("liquid_pressure", "Pa", "liquid pressure")
POROSITY = Variable("porosity", "1", "porosity")
PERMEABILITY = Variable("permeability", "m2", "absolute permeability of the connection",
                        location="element")

#: the fields of the results contract and the two that mechanics feeds back
CONTRACT = (SATURATION, GAS_PRESSURE, LIQUID_PRESSURE, POROSITY, PERMEABILITY)

__all__ = ["SATURATION", "GAS_PRESSURE", "LIQUID_PRESSURE", "POROSITY", "PERMEABILITY",
           "CONTRACT"]
