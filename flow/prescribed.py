"""Flow fields given as functions of space and time (``flow.model: prescribed``).

It lets mechanics run, and be tested, without a flow solver: the case file gives
saturation and pressures as expressions of ``x, y, z`` [m] and ``t`` [s], evaluated at
the node positions.

>>> from geometry import column
>>> f = PrescribedFlow()
>>> f.initialize({"fields": {"saturation": "0.65 + 0.35 * t / 10", "gas_pressure": 1e5,
...               "liquid_pressure": 1e5}, "material": {"porosity": 0.4,
...               "permeability": 1e-20}}, column(0.02, 4))
>>> _ = f.update(10.0)
>>> f.get_value("saturation").tolist()
[1.0, 1.0, 1.0, 1.0]
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from coupler.expressions import Expression
from coupler.interface import Component, StepReport, Variable
from coupler.schema import CaseError, Key, Section

from coupler.fields import CONTRACT

__all__ = ["PrescribedFlow"]

_FIELDS = ("saturation", "gas_pressure", "liquid_pressure")
FRACTURE_PRESSURE = Variable("fracture_liquid_pressure", "Pa", "liquid pressure in the "
                             "fracture on the facet (NaN where none)", location="element")


class _FieldError(ValueError):
    """A prescribed field with values it cannot have."""

    def __init__(self, name: str, message: str):
        self.name, self.message = name, message
        super().__init__(f"flow.fields.{name}: {message}")


class PrescribedFlow(Component):
    """Saturation and pressures as given functions of position and time."""

    kind = "flow"
    model = "prescribed"
    summary = "saturation and pressures given as expressions of x, y, z, t"
    schema = {
        "fields": Section("The prescribed fields, expressions of x, y, z [m] and t [s].", {
            "saturation": Key("expression", "liquid saturation S_l", default=1.0,
                              unit="1", minimum=0.0, maximum=1.0),
            "gas_pressure": Key("expression", "gas pressure P_g", default=101325.0,
                                unit="Pa", exclusive_minimum=0.0),
            "liquid_pressure": Key("expression", "liquid pressure P_l", default=101325.0,
                                   unit="Pa"),
            "fracture_pressure": Key("expression", "liquid pressure in the fractures the "
                                                   "DFN mapper marked (grid.fractures), "
                                                   "at their facet centroids: the fluid "
                                                   "that pushes their faces apart (none "
                                                   "when absent)", default=None, unit="Pa"),
        }),
        "from_file": Key("file", "take the fields from a results file instead (linear in "
                                 "time between its output times; the grids must match): "
                                 "drives mechanics with a recorded flow history",
                         default=None),
        "material": Section("Properties reported to mechanics; mechanics may update them.", {
            "porosity": Key("number", "porosity φ", default=0.3, unit="1",
                            exclusive_minimum=0.0, exclusive_maximum=1.0),
            "permeability": Key("number", "absolute permeability k", default=1e-15,
                                unit="m2", minimum=0.0),
        }),
    }
    variables = CONTRACT
    input_var_names = ("porosity", "permeability")
    output_var_names = ("saturation", "gas_pressure", "liquid_pressure", "porosity",
                        "permeability")

    def initialize(self, config: Mapping[str, Any], grid) -> None:
        self.grid = grid
        self.time = 0.0
        self._expr = {name: Expression(config["fields"][name]) for name in _FIELDS}
        text = config["fields"].get("fracture_pressure")
        self._fracture = None if text is None else Expression(text)
        if self._fracture is not None:
            if not np.any(np.asarray(grid.fracture) >= 0):
                raise CaseError("flow.fields.fracture_pressure", "the grid has no fracture "
                                                                 "facets (grid.fractures)")
            self.variables = CONTRACT + (FRACTURE_PRESSURE,)
            self.output_var_names = type(self).output_var_names + (FRACTURE_PRESSURE.name,)
        source = config.get("from_file")
        self._table = self._read(source, grid) if source else None
        self._porosity = np.full(grid.n_nodes, float(config["material"]["porosity"]))
        self._permeability = np.full(grid.n_elements,
                                     float(config["material"]["permeability"]))
        try:
            self._evaluate()
        except _FieldError as exc:
            raise CaseError(f"flow.fields.{exc.name}", exc.message) from None

    @staticmethod
    def _read(path, grid):
        import xarray as xr

        try:
            with xr.open_dataset(path, engine="h5netcdf") as opened:
                ds = opened.load()
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise CaseError("flow.from_file", f"{path} is not a results file that can be "
                                              f"read ({type(exc).__name__})") from None
        missing = [n for n in _FIELDS if n not in ds]
        if missing:
            raise CaseError("flow.from_file", f"{path} has no {', '.join(missing)}")
        if ds.sizes.get("node") != grid.n_nodes or not np.allclose(ds["x"].values, grid.x):
            raise CaseError("flow.from_file", f"{path} was written on another grid")
        return ds["time"].values.astype(float), {n: ds[n].values.astype(float)
                                                 for n in _FIELDS}

    def _evaluate(self) -> None:
        if self._table is not None:
            t, fields = self._table
            if self.time > t[-1] * (1 + 1e-12):
                raise _FieldError("from_file", f"t = {self.time:g} s is after the file's "
                                               f"last time {t[-1]:g} s")
            k = int(np.clip(np.searchsorted(t, self.time) - 1, 0, len(t) - 2))
            w = (self.time - t[k]) / (t[k + 1] - t[k]) if len(t) > 1 else 0.0
            self._values = {n: (1 - w) * v[k] + w * v[k + 1] for n, v in fields.items()}
            return
        values = {name: e.on_points(self.grid.x, self.time) for name, e in self._expr.items()}
        for name, v in values.items():
            if not np.all(np.isfinite(v)):
                raise _FieldError(name, f"not finite at t = {self.time:g} s")
        s = values["saturation"]
        if s.min() < 0.0 or s.max() > 1.0:
            raise _FieldError("saturation", f"values {s.min():g} … {s.max():g} outside [0, 1] "
                                           f"at t = {self.time:g} s")
        if values["gas_pressure"].min() <= 0.0:
            raise _FieldError("gas_pressure", f"not positive at t = {self.time:g} s")
        self._values = values

    def update(self, dt: float) -> StepReport:
        if dt <= 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        self.time += dt
        try:
            self._evaluate()
        except _FieldError as exc:
            raise RuntimeError(f"prescribed flow: {exc}") from None
        return StepReport(substeps=1, last_dt=dt)

    def get_value(self, name: str) -> np.ndarray:
        if name == "porosity":
            return self._porosity.copy()
        if name == "permeability":
            return self._permeability.copy()
        if name == FRACTURE_PRESSURE.name and self._fracture is not None:
            out = np.full(self.grid.n_elements, np.nan)
            on = np.flatnonzero(np.asarray(self.grid.fracture) >= 0)
            out[on] = np.broadcast_to(self._fracture.on_points(
                self.grid.facet_centroid[on], self.time), on.shape)
            return out
        if name in self._values:
            return self._values[name].copy()
        raise KeyError(f"prescribed: no output {name!r}; outputs: {', '.join(self.output_var_names)}")

    def set_value(self, name: str, value) -> None:
        value = self._check_input(name, value)
        if name == "porosity":
            self._porosity = value
        else:
            self._permeability = value

    def checkpoint(self) -> dict:
        return {"time": self.time, "porosity": self._porosity.copy(),
                "permeability": self._permeability.copy()}

    def restore(self, state: dict) -> None:
        self.time = float(state["time"])
        self._porosity = state["porosity"].copy()
        self._permeability = state["permeability"].copy()
        self._evaluate()
