"""The coupling loop: the coupler owns the clock (seed Fig. 3, OOFEM's StaggeredProblem).

Each coupling step of length ``dt``: flow advances by ``dt``; the fields mechanics takes
(pressure, saturation, …) pass from flow to mechanics; mechanics advances, breaking
elements as needed; the fields flow takes (porosity, permeability, …) pass back. Fields
are matched by name: whatever one component outputs and the other accepts is exchanged.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from . import registry
from .case import Case, case_schema
from .cracks import CrackMonitor
from .feedback import Feedback
from .mapping import Identity, flow_grid_for
from .ranges import FieldRanges
from .schema import CaseError
from .grids import build_grid, probe_nodes
from .interface import Component, StepReport
from .results import variables_for

__all__ = ["Setup", "RunOutcome", "Progress", "SilentProgress", "prepare", "exchange",
           "coupled_step"]


@dataclass
class Setup:
    """Everything a run needs, built and checked before the first step."""

    case: Case
    grid: object
    flow: Component
    mechanics: Component | None
    probes: tuple = field(default_factory=lambda: ((), None, None))
    feedback: Feedback | None = None
    #: flow grid ↔ mechanics grid (identity unless coupling.flow_column is set)
    mapping: object = field(default_factory=Identity)
    #: the expression fields checked against their ranges as the run goes
    ranges: FieldRanges | None = None

    @property
    def components(self) -> list[Component]:
        return [c for c in (self.flow, self.mechanics) if c is not None]


@dataclass
class RunOutcome:
    """How a run ended."""

    #: ``completed``, ``stopped`` (``max_steps``), ``interrupted`` or ``failed``
    status: str
    #: why it ended, for the user
    message: str
    #: number of output times in the results file (the initial state included)
    n_outputs: int
    #: simulated time reached [s]
    time: float
    path: Path | None = None


class Progress(Protocol):
    def start(self, end: float) -> None: ...
    def step(self, t: float, dt: float, flow: StepReport, mech: StepReport,
             n_outputs: int, wrote: bool) -> None: ...
    def finish(self, outcome: RunOutcome) -> None: ...
    def note(self, t: float, text: str) -> None:
        """A component's status inside a long coupling step (simulated time ``t``)."""


class SilentProgress:
    """A progress display that shows nothing."""

    def start(self, end):
        pass

    def step(self, *args, **kwargs):
        pass

    def note(self, t, text):
        pass

    def finish(self, outcome):
        pass


def prepare(case: Case) -> Setup:
    """Build the grid and initialise the components; raises CaseError on bad input."""
    cfg = case.config
    grid = build_grid(cfg["grid"])
    ranges = FieldRanges.for_grid(cfg, case_schema(), grid)
    ranges.check()                 # before any component sees a field out of its range
    probes = probe_nodes(cfg["probes"], grid)
    flow_grid, mapping = flow_grid_for(cfg, grid)
    flow = registry.create("flow", cfg["flow"]["model"])
    flow.initialize(cfg["flow"], flow_grid)
    mech = registry.create("mechanics", cfg["mechanics"]["model"])
    if mapping.reduced and mech is None:
        raise CaseError("coupling.flow_column", "a flow column needs a mechanics model")
    if mech is not None:
        mech.initialize(cfg["mechanics"], grid)
        exchange(flow, mech, mapping)  # the initial state (t = 0) of mechanics' inputs
    fb = Feedback(cfg["coupling"], flow, mech, mapping)
    return Setup(case=case, grid=grid, flow=flow, mechanics=mech, probes=probes, feedback=fb,
                 mapping=mapping, ranges=ranges)


def coupled_step(setup: Setup, dt: float) -> tuple[StepReport, StepReport, int]:
    """One coupling step; returns the two reports and the number of passes."""
    flow, mech, fb = setup.flow, setup.mechanics, setup.feedback
    cfg = setup.case.config["coupling"]
    if mech is not None and cfg["scheme"] == "iterated" and fb.active:
        return _iterated(setup, dt, cfg)
    if mech is None:
        return flow.update(dt), StepReport(), 1
    rf, rm = _pass(setup, dt)
    fb.apply()
    return rf, rm, 1


def _pass(setup, dt):
    """Flow, then mechanics, over one coupling step (fields exchanged between)."""
    rf = setup.flow.update(dt)
    exchange(setup.flow, setup.mechanics, setup.mapping)
    rm = setup.mechanics.update(dt)
    exchange(setup.mechanics, setup.flow, setup.mapping)
    return rf, rm


def _iterated(setup, dt, cfg):
    """Repeat the step until the fed-back fields settle (Aitken-relaxed fixed point).

    The unknown is the set of fields mechanics gives flow (porosity, permeability),
    each scaled by its size; pass k runs flow and mechanics from the start of the step
    with the relaxed iterate, and the step is accepted when a pass changes the fields
    by less than ``coupling.tolerance`` (relative, maximum norm).
    """
    flow, mech, fb = setup.flow, setup.mechanics, setup.feedback
    x = fb.fields()
    names = list(x)
    scale = {n: max(float(np.abs(x[n]).max()), 1e-300) for n in names}
    sizes = np.cumsum([0] + [x[n].size for n in names])

    def pack(d):
        return np.concatenate([d[n] / scale[n] for n in names])

    def unpack(v):
        return {n: v[sizes[k]:sizes[k + 1]] * scale[n] for k, n in enumerate(names)}

    cf, cm = flow.checkpoint(), mech.checkpoint()
    xv, r_old, omega, r = pack(x), None, cfg["relaxation"], None
    for it in range(1, cfg["max_iterations"] + 1):
        if it > 1:
            flow.restore(cf)
            mech.restore(cm)
            fb.apply(unpack(xv))
        rf, rm = _pass(setup, dt)
        new = pack(fb.fields())
        r = new - xv
        if np.max(np.abs(r)) <= cfg["tolerance"] * max(np.max(np.abs(new)), 1e-300):
            fb.apply(unpack(new))
            return rf, rm, it
        if r_old is not None:
            dr = r - r_old
            omega = -omega * float(r_old @ dr) / max(float(dr @ dr), 1e-300)
        r_old = r
        xv = xv + omega * r
    raise RuntimeError(f"iterated coupling did not converge in {cfg['max_iterations']} "
                       f"passes (change {np.max(np.abs(r)):.2e}); shorten time.step or raise "
                       f"coupling.max_iterations")


def exchange(source: Component, target: Component, mapping=None) -> list[str]:
    """Copy every field ``source`` outputs and ``target`` accepts; return their names.

    Flow → mechanics fields pass through ``mapping`` when flow runs on a reduced grid
    (mechanics → flow fields go through the feedback laws, which map them).
    """
    names = [n for n in target.input_var_names if n in source.output_var_names]
    for name in names:
        value = source.get_value(name)
        if mapping is not None and source.kind == "flow":
            value = mapping.to_mechanics(value)
        elif mapping is not None and mapping.reduced:
            continue          # only the feedback laws carry mechanics fields to a column
        target.set_value(name, value)
    return names


def _values(setup: Setup, variables) -> dict[str, np.ndarray]:
    out = {}
    for v in variables:
        for comp in setup.components:
            if v.name in comp.output_var_names:
                value = comp.get_value(v.name)
                if comp is setup.flow and v.location == "node":
                    value = setup.mapping.to_mechanics(value)
                out[v.name] = value
                break
    return out


def _output_variables(setup: Setup, selected) -> list:
    """What the results file holds; on a flow column, flow's per-connection fields
    have no place on the mechanics grid and are left out."""
    variables = variables_for(setup.components, selected)
    if setup.mapping.reduced:
        flow_elem = {v.name for v in setup.flow.variables if v.location == "element"}
        variables = [v for v in variables if v.name not in flow_elem]
    return variables


def _crack_monitor(cfg, setup):
    post = cfg["post"]
    if not post["cracks"]:
        if post["stop_at_initiation"]:
            raise CaseError("post.stop_at_initiation", "needs post.cracks: true (the crack "
                                                       "measures find the initiation)")
        return None
    if setup.mechanics is None or "damage" not in setup.mechanics.output_var_names:
        raise CaseError("post.cracks", "needs a mechanics model with fracture (rbsn)")
    if post["crack_surface"] is not None:
        try:
            setup.grid.boundary_nodes(post["crack_surface"])
        except KeyError as exc:
            raise CaseError("post.crack_surface", str(exc.args[0])) from None
    return CrackMonitor(post, setup)
