"""The case keys that the Richards and two-phase components share: material, retention
and relative permeability, boundaries, sources, time stepping, solver, fracture cells
(:func:`common_schema`; each model adds its initial state)."""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from coupler.schema import Key, Section, Variants

from .constitutive import relperm_options, retention_options

__all__ = ["boundary_schema", "common_schema", "BoundaryKind", "FlowOptions", "check_range",
           "FIXED", "EVAPORATION", "FLUX"]


class BoundaryKind(IntEnum):
    """What a boundary facet does: nothing (closed), TOUGH's fixed-state cell, seed
    Eq. 15's evaporation, a given mass flux."""
    CLOSED = 0
    FIXED = 1
    EVAPORATION = 2
    FLUX = 3


FIXED, EVAPORATION, FLUX = BoundaryKind.FIXED, BoundaryKind.EVAPORATION, BoundaryKind.FLUX
_KINDS = {"fixed": FIXED, "evaporation": EVAPORATION, "flux": FLUX}


@dataclass(frozen=True)
class FlowOptions:
    """The settings of a finite-volume flow section that the physics reads during a
    run, parsed once from the case (the rest is read at set-up).

    Attributes
    ----------
    fracture_facets : ``none``, ``dfn`` or ``cracks`` (``fractures.facets``).
    fracture_porosity : porosity of the fracture cells.
    gravity : gravitational acceleration vector [m/s²] (``gravity``).
    solver, preconditioner, rtol : the linear solver (``solver``).
    maximum_step : largest time step [s] (None: the coupling step).
    """
    fracture_facets: str
    fracture_porosity: float
    gravity: object
    solver: str
    preconditioner: str
    rtol: float
    maximum_step: float | None

    @classmethod
    def read(cls, config) -> FlowOptions:
        s = config["solver"]
        return cls(config["fractures"]["facets"], float(config["fractures"]["porosity"]),
                   config["gravity"], s["type"], s["preconditioner"], s["rtol"],
                   config["time_stepping"]["maximum"])

    @property
    def growing(self) -> bool:
        """Whether fracture cells appear on cracks during the run."""
        return self.fracture_facets == "cracks"


def boundary_schema() -> Section:
    return Section("A boundary condition on a named surface of the grid.", {
        "surface": Key("string", "boundary surface or alias (bottom, top, side)"),
        "cells": Key("string", "the facets of which cells: all, matrix, or fracture (the "
                               "fracture cells' edges on the surface, flow.fractures)",
                     default="all", choices=("all", "matrix", "fracture")),
        "type": Key("string", "fixed: a boundary cell of fixed state (TOUGH's infinite-"
                              "volume cell); evaporation: vapour loss through a still-air "
                              "layer (seed Eq. 15); flux: given mass fluxes",
                    choices=tuple(_KINDS)),
        "saturation": Key("number", "fixed: liquid saturation of the boundary cell",
                          default=None, minimum=0.0, maximum=1.0),
        "liquid_pressure": Key("number", "fixed: liquid pressure of the boundary cell",
                               default=None, unit="Pa"),
        "gas_pressure": Key("number", "fixed and evaporation: gas pressure outside",
                            default=101325.0, unit="Pa", exclusive_minimum=0.0),
        "relative_humidity": Key("number", "fixed (dry cell) and evaporation: relative "
                                           "humidity outside", default=None,
                                 exclusive_minimum=0.0, maximum=1.0),
        "air_mass_fraction": Key("number", "fixed, saturated: dissolved air mass fraction "
                                           "(default: water in equilibrium with air at "
                                           "1 atm)", default=None, minimum=0.0),
        "resistance_length": Key("number", "evaporation: thickness δ of the still-air "
                                           "layer (Eq. 15)", default=0.37, unit="m",
                                 exclusive_minimum=0.0),
        "vapour_diffusivity": Key("number", "evaporation: vapour diffusivity D_v in air",
                                  default=2.83e-5, unit="m2/s", exclusive_minimum=0.0),
        "water": Key("expression", "flux: water mass flux into the domain, of t",
                     default=0.0, unit="kg/(m2 s)"),
        "air": Key("expression", "flux: air mass flux into the domain, of t (two-phase)",
                   default=0.0, unit="kg/(m2 s)"),
    })


def _source_schema() -> Section:
    return Section("A point source or sink at the node nearest to a position.", {
        "position": Key("numbers", "where", unit="m", length=(2, 3)),
        "cells": Key("string", "the nearest of which cells: all, matrix, or fracture "
                               "(flow.fractures: injection into a fracture)",
                     default="all", choices=("all", "matrix", "fracture")),
        "component": Key("string", "water or air", default="water", choices=("water", "air")),
        "rate": Key("expression", "mass rate into the domain (negative: a sink), of t",
                    unit="kg/s"),
    })


def common_schema(initial: Section) -> dict:
    """The keys of a finite-volume flow section; ``initial`` is the model's own."""
    return {
        "material": Section("Rock or soil properties.", {
            "porosity": Key("expression", "porosity φ, of x, y, z", unit="1",
                            exclusive_minimum=0.0, exclusive_maximum=1.0),
            "permeability": Key("expression", "absolute permeability k, of x, y, z",
                                unit="m2", exclusive_minimum=0.0),
            "temperature": Key("number", "temperature (isothermal)", default=298.15,
                               unit="K", minimum=273.16, maximum=373.0),
        }, optional=False),
        "fluid": Section("Liquid water: the laws in temperature (the defaults) or constants, "
                         "as benchmarks take them.", {
            "density": Key("number", "constant density ρ at 1 atm (default: Kell's law in "
                                     "T)", default=None, unit="kg/m3", exclusive_minimum=0.0),
            "viscosity": Key("number", "constant viscosity μ (default: the Vogel law in T)",
                             default=None, unit="Pa s", exclusive_minimum=0.0),
            "compressibility": Key("number", "compressibility c_w, ρ × exp(c_w (P − 1 "
                                             "atm)); 0: incompressible (default 4.5e-10)",
                                   default=None, unit="1/Pa", minimum=0.0),
        }),
        "capillary_pressure": Variants("Capillary pressure law.", "model", retention_options),
        "relative_permeability": Variants("Relative permeability law.", "model",
                                          relperm_options),
        "initial": initial,
        "gravity": Key("number", "gravitational acceleration, along −z (−y in 2-D)",
                       default=9.81, unit="m/s2", minimum=0.0),
        "boundaries": Key("mapping", "named boundary conditions; facets without one are "
                                     "closed; where two overlap the first listed wins",
                          default={}, item=boundary_schema()),
        "sources": Key("mapping", "named sources and sinks", default={},
                       item=_source_schema()),
        "time_stepping": Section("Adaptive time steps inside a coupling step (TOUGH's).", {
            "initial": Key("number", "first time step", default=1.0, unit="s",
                           exclusive_minimum=0.0),
            "maximum": Key("number", "largest time step (default: the coupling step)",
                           default=None, unit="s", exclusive_minimum=0.0),
            "minimum": Key("number", "the run stops if a cut takes the step below this",
                           default=1e-6, unit="s", exclusive_minimum=0.0),
            "grow": Key("number", "step growth factor", default=2.0, minimum=1.0),
            "cut": Key("number", "step reduction after a failed Newton solve",
                       default=0.25, exclusive_minimum=0.0, exclusive_maximum=1.0),
            "grow_below": Key("integer", "grow the step after at most this many Newton "
                                         "iterations", default=4, minimum=1),
            "max_iterations": Key("integer", "Newton iterations before the step is cut",
                                  default=10, minimum=1),
            "tolerance": Key("number", "Newton tolerance on |R| / (V M) per cell and "
                                       "component", default=1e-10, exclusive_minimum=0.0),
        }),
        "solver": Section("Linear solver of the Newton systems.", {
            "type": Key("string", "direct: sparse LU (scipy SuperLU up to 2000 unknowns, "
                                  "PETSc MUMPS above); iterative: PETSc GMRES",
                        default="direct", choices=("direct", "iterative")),
            "preconditioner": Key("string", "iterative: ilu or hypre (BoomerAMG)",
                                  default="ilu", choices=("ilu", "hypre")),
            "rtol": Key("number", "iterative: relative tolerance", default=1e-10,
                        exclusive_minimum=0.0),
        }),
        "fractures": Section("Fracture cells on fracture facets (seed Fig. 3): their own "
                             "pressure and saturation, the cubic law along the network, "
                             "exchange with the two cells on either side", {
            "facets": Key("string", "which facets: none; dfn (those the DFN mapper "
                                    "marked, grid.fractures); cracks (none at first: "
                                    "cells are added by set_fractures as cracks open)",
                          default="none", choices=("none", "dfn", "cracks")),
            "aperture": Key("expression", "hydraulic aperture b, of x, y, z (facet "
                                          "centroids)", default=1.0e-4, unit="m",
                            exclusive_minimum=0.0),
            "porosity": Key("number", "porosity of the fracture cells (volume b A)",
                            default=1.0, exclusive_minimum=0.0, maximum=1.0),
        }),
    }


#: the ranges of the flow's inputs from the coupler: (is out of range, what it must be)
_INPUT_RANGES = {
    "porosity": (lambda v: v.min() <= 0 or v.max() >= 1, "porosity must be in (0, 1)"),
    "permeability": (lambda v: v.min() < 0, "permeability must be >= 0"),
    "capillary_scale": (lambda v: not v.min() > 0, "the capillary scale must be > 0"),
    "cell_permeability": (lambda v: v.min() <= 0, "cell permeability must be > 0"),
}


def check_range(model: str, name: str, value: np.ndarray) -> None:
    """Refuse an input ``value`` of ``name`` out of its range (ValueError)."""
    out_of_range, must = _INPUT_RANGES[name]
    if value.size and out_of_range(value):
        raise ValueError(f"{model}: {must}")
