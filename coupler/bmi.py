"""CSDMS Basic Model Interface (bmipy 2.0) adapters for every registered component.

:class:`FlowBmi` wraps the case's flow component (``flow.model``: prescribed, richards,
two-phase, or any registered), :class:`MechanicsBmi` its mechanics (rbsn, continuum).
``initialize(config_file)`` reads a YAML file with ``grid``, ``time`` and the
component's own section (a whole case file will do: the other component's section is
not used), validated as a case file is; ``update()`` advances one coupling step
(``time.step``), ``update_until(t)`` to ``t``. As for the components themselves, the inputs set before
the first ``update`` or ``get_value`` are the state at t = 0: set them, read a value (as
a coupler writing its first output does), then set each step's inputs and update.

Variables are float64 on the shared grid, an ``unstructured`` BMI grid (id 0): its
nodes are the grid's nodes (the Voronoi cells' nodes), its edges the connections, which
are the lattice elements; it has no faces. Node fields have location ``node``, element
fields ``edge``, whole-model values ``none``; vector and tensor fields are flattened in C
order, each node's (or edge's) components together. ``get_value_ptr`` returns an array
the adapter refreshes in place after every ``update`` and ``set_value``.

    $ bmi-test coupler.bmi:FlowBmi --root-dir cases --config-file swelling.yaml
    $ bmi-test coupler.bmi:MechanicsBmi --root-dir cases --config-file swelling.yaml
"""
from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np
import yaml
from bmipy import Bmi

__all__ = ["ComponentBmi", "FlowBmi", "MechanicsBmi"]

GRID = 0                                   # the one grid of every variable on one
_LOCATION = {"node": "node", "element": "edge", "global": "none"}
#: a section for the component the adapter does not wrap, so that the file validates
#: as a case file
_PLACEHOLDER = {"flow": {"model": "prescribed"}, "mechanics": {"model": "none"}}


class ComponentBmi(Bmi):
    """A BMI over one component of the project (``kind``: ``flow`` or ``mechanics``)."""

    kind: ClassVar[str] = ""

    def __init__(self) -> None:
        self._comp = None
        self._grid = None
        self._step = self._end = 0.0
        self._pointers: dict[str, np.ndarray] = {}
        self._inputs: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------ life cycle
    def initialize(self, config_file: str) -> None:
        """Set up from ``config_file`` (YAML: ``grid``, ``time`` and the component's
        section); bad input raises :class:`coupler.schema.CaseError`."""
        from . import registry
        from .case import load_text
        from .grids import build_grid
        from .schema import CaseError

        path = Path(config_file)
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if not isinstance(data, dict) or self.kind not in data:
            raise CaseError(self.kind, f"{path}: the {self.kind} section is missing")
        for other, section in _PLACEHOLDER.items():
            if other != self.kind:
                data[other] = section
        data.pop("coupling", None)
        data.pop("post", None)
        case = load_text(yaml.safe_dump(data), path=path.resolve())
        cfg = case.config
        self._grid = build_grid(cfg["grid"])
        comp = registry.create(self.kind, cfg[self.kind]["model"])
        if comp is None:
            raise CaseError(f"{self.kind}.model", "none: nothing to wrap")
        comp.initialize(cfg[self.kind], self._grid)
        self._comp = comp
        self._step, self._end = float(cfg["time"]["step"]), float(cfg["time"]["end"])

    def update(self) -> None:
        """One coupling step (``time.step``, shorter to land on the end time; past the
        end time a whole step)."""
        left = self._end - self._comp.time
        self._advance(min(self._step, left) if left > 1e-12 * self._step else self._step)

    def update_until(self, time: float) -> None:
        while self._comp.time < time * (1 - 1e-12):
            self._advance(min(self._step, time - self._comp.time))

    def _advance(self, dt: float) -> None:
        self._comp.update(dt)
        self._refresh()

    def finalize(self) -> None:
        if self._comp is not None:
            self._comp.finalize()

    # ------------------------------------------------------------- metadata
    def get_component_name(self) -> str:
        return f"tough-rbsn-py {self.kind}: {self._comp.model}"

    def get_input_item_count(self) -> int:
        return len(self.get_input_var_names())

    def get_output_item_count(self) -> int:
        return len(self.get_output_var_names())

    def get_input_var_names(self) -> tuple[str, ...]:
        return tuple(self._comp.input_var_names)

    def get_output_var_names(self) -> tuple[str, ...]:
        return tuple(self._comp.output_var_names)

    def _variable(self, name: str):
        if name not in self.get_input_var_names() + self.get_output_var_names():
            raise KeyError(f"{self._comp.model}: no variable {name!r}")
        return self._comp.variable(name)

    def get_var_grid(self, name: str) -> int:
        return GRID if self.get_var_location(name) != "none" else -1

    def get_var_type(self, name: str) -> str:
        self._variable(name)
        return "float64"

    def get_var_units(self, name: str) -> str:
        return self._variable(name).units

    def get_var_itemsize(self, name: str) -> int:
        self._variable(name)
        return np.dtype("float64").itemsize

    def get_var_nbytes(self, name: str) -> int:
        shape = self._variable(name).shape(self._grid)
        return int(np.prod(shape, dtype=np.int64)) * self.get_var_itemsize(name)

    def get_var_location(self, name: str) -> str:
        return _LOCATION[self._variable(name).location]

    # ----------------------------------------------------------------- time
    def get_current_time(self) -> float:
        return float(self._comp.time)

    def get_start_time(self) -> float:
        return 0.0

    def get_end_time(self) -> float:
        return self._end

    def get_time_units(self) -> str:
        return "s"

    def get_time_step(self) -> float:
        return self._step

    # --------------------------------------------------------------- values
    def _current(self, name: str) -> np.ndarray:
        """The variable's value now, flat (an input: as last set)."""
        if name in self.get_output_var_names():
            return np.asarray(self._comp.get_value(name), dtype=float).ravel()
        if name not in self._inputs:
            try:
                self._inputs[name] = np.asarray(self._comp.get_value(name), float).ravel()
            except KeyError:
                size = self.get_var_nbytes(name) // 8
                self._inputs[name] = np.full(size, np.nan)
        return self._inputs[name]

    def get_value(self, name: str, dest: np.ndarray) -> np.ndarray:
        dest[:] = self._current(name)
        return dest

    def get_value_ptr(self, name: str) -> np.ndarray:
        if name not in self._pointers:
            self._pointers[name] = self._current(name).copy()
        return self._pointers[name]

    def get_value_at_indices(self, name: str, dest: np.ndarray,
                             inds: np.ndarray) -> np.ndarray:
        dest[:] = self._current(name)[np.asarray(inds, dtype=np.int64)]
        return dest

    def set_value(self, name: str, src: np.ndarray) -> None:
        shape = self._variable(name).shape(self._grid)
        value = np.asarray(src, dtype=float).reshape(shape)
        self._comp.set_value(name, value)
        self._inputs[name] = value.ravel().copy()
        self._refresh()

    def set_value_at_indices(self, name: str, inds: np.ndarray, src: np.ndarray) -> None:
        value = self._current(name).copy()
        value[np.asarray(inds, dtype=np.int64)] = src
        self.set_value(name, value)

    def _refresh(self) -> None:
        for name, ptr in self._pointers.items():
            ptr[:] = self._current(name)

    # ----------------------------------------------------------------- grid
    def _check_grid(self, grid: int) -> None:
        if grid != GRID:
            raise KeyError(f"no grid {grid}; the variables are on grid {GRID}")

    def get_grid_type(self, grid: int) -> str:
        self._check_grid(grid)
        return "unstructured"

    def get_grid_rank(self, grid: int) -> int:
        self._check_grid(grid)
        return int(self._grid.dim)

    def get_grid_size(self, grid: int) -> int:
        return self.get_grid_node_count(grid)

    def get_grid_node_count(self, grid: int) -> int:
        self._check_grid(grid)
        return int(self._grid.n_nodes)

    def get_grid_edge_count(self, grid: int) -> int:
        self._check_grid(grid)
        return int(self._grid.n_elements)

    def get_grid_face_count(self, grid: int) -> int:
        self._check_grid(grid)
        return 0

    def _coordinate(self, grid: int, axis: int, dest: np.ndarray) -> np.ndarray:
        self._check_grid(grid)
        if axis >= self._grid.dim:
            raise ValueError(f"a {self._grid.dim}-D grid has no axis {axis}")
        dest[:] = self._grid.x[:, axis]
        return dest

    def get_grid_x(self, grid: int, x: np.ndarray) -> np.ndarray:
        return self._coordinate(grid, 0, x)

    def get_grid_y(self, grid: int, y: np.ndarray) -> np.ndarray:
        return self._coordinate(grid, 1, y)

    def get_grid_z(self, grid: int, z: np.ndarray) -> np.ndarray:
        return self._coordinate(grid, 2, z)

    def get_grid_edge_nodes(self, grid: int, edge_nodes: np.ndarray) -> np.ndarray:
        self._check_grid(grid)
        edge_nodes[:] = self._grid.element_nodes.ravel()
        return edge_nodes

    def get_grid_face_edges(self, grid: int, face_edges: np.ndarray) -> np.ndarray:
        self._check_grid(grid)
        return face_edges                     # no faces

    def get_grid_face_nodes(self, grid: int, face_nodes: np.ndarray) -> np.ndarray:
        self._check_grid(grid)
        return face_nodes

    def get_grid_nodes_per_face(self, grid: int, nodes_per_face: np.ndarray) -> np.ndarray:
        self._check_grid(grid)
        return nodes_per_face

    def _not_structured(self, what: str):
        raise NotImplementedError(f"{what}: the grid is unstructured")

    def get_grid_shape(self, grid: int, shape: np.ndarray) -> np.ndarray:
        self._not_structured("get_grid_shape")

    def get_grid_spacing(self, grid: int, spacing: np.ndarray) -> np.ndarray:
        self._not_structured("get_grid_spacing")

    def get_grid_origin(self, grid: int, origin: np.ndarray) -> np.ndarray:
        self._not_structured("get_grid_origin")


class FlowBmi(ComponentBmi):
    """BMI of the case's flow component (``flow.model``)."""

    kind = "flow"


class MechanicsBmi(ComponentBmi):
    """BMI of the case's mechanics component (``mechanics.model``)."""

    kind = "mechanics"
