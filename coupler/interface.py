"""The one interface that flow and mechanics components implement.

A subset of the CSDMS Basic Model Interface (bmipy's ``Bmi``), without its grid-id API
and C-style buffers: the grid is a :class:`geometry.Grid` shared by all components.

Life cycle, driven by the coupler, which owns the clock::

    comp = Model()                       # found by name through coupler.registry
    comp.initialize(config, grid)        # config: the validated case section
    comp.set_value("saturation", s)      # fields from the other component; values set
                                         # before the first update are the state at t = 0
    report = comp.update(dt)             # advance by the dt the coupler chose
    s = comp.get_value("saturation")     # fields for the other component
    state = comp.checkpoint(); comp.restore(state)
    ds = comp.snapshot()                 # xarray.Dataset of the output variables
    comp.finalize()
"""
from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Mapping, Protocol, runtime_checkable

import numpy as np

__all__ = ["Variable", "StepReport", "Component", "FractureCells", "CrackCompliance",
           "FractureEvents"]


@dataclass(frozen=True)
class Variable:
    """Metadata of an exchanged or output field.

    Parameters
    ----------
    name : str
        Name used in ``get_value`` / ``set_value`` and in the results file.
    units : str
        SI unit (``"1"`` for dimensionless).
    long_name : str
        Description written to the results file.
    location : str
        ``"node"`` (one value per cell), ``"element"`` (per connection) or ``"global"``
        (one value for the whole model, such as the load of a displacement-controlled
        test).
    components : tuple of str
        Extra dimensions after the location: ``("dim",)`` for a vector,
        ``("dim", "dim2")`` for a tensor.
    """

    name: str
    units: str
    long_name: str
    location: str = "node"
    components: tuple[str, ...] = ()

    def __post_init__(self):
        if self.location not in ("node", "element", "global"):
            raise ValueError(f"Variable {self.name!r}: location must be 'node', 'element' or "
                             f"'global', got {self.location!r}")

    @property
    def dims(self) -> tuple[str, ...]:
        if self.location == "global":
            return tuple(self.components)
        return (self.location, *self.components)

    def shape(self, grid) -> tuple[int, ...]:
        sizes = {"node": grid.n_nodes, "element": grid.n_elements,
                 "dim": grid.dim, "dim2": grid.dim}
        return tuple(sizes[d] for d in self.dims)


@dataclass
class StepReport:
    """What a component did in one ``update``: shown in the progress bar."""

    #: Newton iterations in all internal steps
    newton_iterations: int = 0
    #: internal time steps taken
    substeps: int = 0
    #: time-step cuts after failed Newton solves
    cuts: int = 0
    #: lattice elements broken
    broken_elements: int = 0
    #: last internal step [s]
    last_dt: float = 0.0


class Component(abc.ABC):
    """Base class of flow and mechanics components.

    Subclasses set the class attributes and implement the abstract methods. They never
    advance time on their own: ``update(dt)`` is the only way time moves.
    """

    #: ``"flow"`` or ``"mechanics"``
    kind: ClassVar[str]
    #: the name in ``flow.model`` / ``mechanics.model``
    model: ClassVar[str]
    #: one-line description for the documentation
    summary: ClassVar[str] = ""
    #: the case-file keys of this component's section: ``{name: Key | Section}``
    schema: ClassVar[Mapping[str, Any]] = {}
    #: all variables the component knows
    variables: ClassVar[tuple[Variable, ...]] = ()
    #: names accepted by ``set_value``
    input_var_names: ClassVar[tuple[str, ...]] = ()
    #: names offered by ``get_value``
    output_var_names: ClassVar[tuple[str, ...]] = ()
    #: set by the runner while a run goes on: a long ``update`` may call it with the
    #: simulated time it has reached [s] and a short status line; the progress display
    #: decides what to show and returns at once
    heartbeat: Callable[[float, str], None] | None = None
    #: set by the runner while a run goes on: a long ``update`` may call it at points it
    #: can resume from (between two fracture events), with a function that returns its
    #: state inside the step; the runner decides whether to write a restart file there
    #: (:mod:`coupler.restart`), and may raise KeyboardInterrupt (a stop asked for, or
    #: the run's wall-time limit); called with None at points where the run may stop but
    #: not resume from (between two flow steps)
    safe_point: Callable[[Callable[[], dict]], None] | None = None

    def __init__(self):
        self.grid = None
        self.time = 0.0

    # ----------------------------------------------------------- life cycle
    @abc.abstractmethod
    def initialize(self, config: Mapping[str, Any], grid) -> None:
        """Set up from a validated case section and the shared grid."""

    @abc.abstractmethod
    def update(self, dt: float) -> StepReport:
        """Advance the state by ``dt`` [s]."""

    def start(self) -> None:
        """Acquire what the run needs that ``initialize`` leaves for later (solver
        libraries, MPI): called once before a run opens its output files, since an MPI
        start may fork helper processes that inherit open files and their locks."""

    def finalize(self) -> None:
        """Release resources; the component is not used afterwards."""

    def statistics(self) -> dict:
        """Counts of the run's work so far that a user may want to see (``coupler
        info`` prints them): name → int or float. None by default."""
        return {}

    # ---------------------------------------------------------------- values
    @abc.abstractmethod
    def get_value(self, name: str) -> np.ndarray:
        """A copy of output variable ``name`` (shape :meth:`Variable.shape`)."""

    @abc.abstractmethod
    def set_value(self, name: str, value: np.ndarray) -> None:
        """Set input variable ``name`` from an array of its shape."""

    def get_current_time(self) -> float:
        """The component's time [s]."""
        return self.time

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(f"{self.model}: no variable {name!r}; known: "
                       f"{', '.join(v.name for v in self.variables)}")

    def get_var_units(self, name: str) -> str:
        return self.variable(name).units

    def _check_input(self, name: str, value) -> np.ndarray:
        """Common checks for ``set_value``: a known input of the right shape."""
        if name not in self.input_var_names:
            raise KeyError(f"{self.model}: {name!r} is not an input; inputs: "
                           f"{', '.join(self.input_var_names) or 'none'}")
        value = np.asarray(value, dtype=float)
        shape = self.variable(name).shape(self.grid)
        if value.shape != shape:
            raise ValueError(f"{self.model}: {name} must have shape {shape}, got {value.shape}")
        return value.copy()

    # ------------------------------------------------------ state and output
    @abc.abstractmethod
    def checkpoint(self) -> dict:
        """The full state as a dict of copies, for :meth:`restore`: plain data (arrays,
        numbers, strings, lists and dicts of them), which a restart file holds
        (:mod:`coupler.restart`); called from ``safe_point``, it includes the state inside
        the step, and :meth:`restore` of it makes the next ``update`` finish that step."""

    @abc.abstractmethod
    def restore(self, state: dict) -> None:
        """Return exactly to a state from :meth:`checkpoint`."""

    def snapshot(self):
        """The output variables at the current time as an :class:`xarray.Dataset`."""
        import xarray as xr

        ds = xr.Dataset(attrs={"time": self.time, "model": self.model})
        for name in self.output_var_names:
            v = self.variable(name)
            ds[name] = xr.Variable(v.dims, self.get_value(name),
                                   {"units": v.units, "long_name": v.long_name})
        return ds


# ------------------------------------------------------------ capabilities
# What a component offers beyond the interface, declared: the coupler checks
# ``isinstance(component, FractureCells)`` and calls only these methods, never reaching
# into a component's attributes.


@runtime_checkable
class FractureCells(Protocol):
    """A flow component that carries flow in fracture cells on grid facets, which the
    coupler may grow as cracks open (``coupling.crack_flow``)."""

    def fracture_cells_enabled(self) -> bool:
        """Whether the case gave it fracture cells (``flow.fractures``)."""

    def fracture_apertures(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(elements, apertures [m])`` of the present fracture cells, or None."""

    def set_fractures(self, elements, aperture, compliance=None,
                      reference_pressure=None) -> None:
        """Fracture cells on the facets ``elements`` with hydraulic ``aperture`` [m]."""


@runtime_checkable
class CrackCompliance(Protocol):
    """A mechanics component that says how its cracks open under their fluid."""

    def crack_compliance(self, elements) -> tuple[np.ndarray, np.ndarray]:
        """``dw/dp`` [m/Pa] of the facets ``elements`` and the pressure [Pa] each
        carried in the last update."""


@runtime_checkable
class FractureEvents(Protocol):
    """A mechanics component whose elements break in events, with the crack measures'
    needs: the first crack, an initiation filter, the strains, the elements that count."""

    def fracture_event_count(self) -> int:
        """Fracture events so far."""

    def first_crack(self) -> tuple[float, np.ndarray] | None:
        """``(time [s], displacements)`` at the first crack, or None."""

    def watch_initiation(self, elements: np.ndarray | None, stop: bool) -> None:
        """Count as initiation only a break of ``elements`` (a mask; None: any), and with
        ``stop`` end the step at it."""

    def normal_strain(self, u: np.ndarray | None = None) -> np.ndarray:
        """Total normal strain of every element for the displacements ``u``."""

    def measured_elements(self) -> np.ndarray:
        """Mask of the elements that are material (not between two held nodes)."""

    def crack_elements(self) -> np.ndarray:
        """Mask of the elements whose break is a crack (not a slipped contact layer)."""
