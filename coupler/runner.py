"""The coupling loop: the coupler owns the clock (seed Fig. 3, OOFEM's StaggeredProblem).

Each coupling step of length ``dt``: flow advances by ``dt``; the fields mechanics takes
(pressure, saturation, …) pass from flow to mechanics; mechanics advances, breaking
elements as needed; the fields flow takes (porosity, permeability, …) pass back. Fields
are matched by name: whatever one component outputs and the other accepts is exchanged.
"""
from __future__ import annotations

import os
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from . import registry, restart
from .case import Case, case_schema
from .cracks import CRACK_SCALARS, CrackMonitor
from .feedback import Feedback
from .mapping import Identity, flow_grid_for
from .outputs import OutputLock, check_output
from .ranges import FieldRanges
from .schema import CaseError, keys_of_type
from .grids import build_grid, probe_nodes
from .interface import Component, StepReport
from .results import ResultsWriter, variables_for

__all__ = ["Setup", "RunOutcome", "Progress", "SilentProgress", "prepare", "run", "exchange",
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


def _write_crack_measures(writer, monitor, wall: float) -> None:
    """Scalars and the plan view of the final crack pattern (kept for any run status)."""
    scalars, summary = monitor.finish()
    scalars["wall_time"] = wall
    for name, value in scalars.items():
        units, long_name = CRACK_SCALARS[name]
        writer.write_scalar(name, value, units, long_name)
    writer.write_image("crack_plan", summary["crack"], summary["extent"],
                       "plan view of the final crack pattern (1: crack)")


_STOP = threading.Event()


def request_stop() -> None:
    """Ask the running :func:`run` to stop at the end of its coupling step (as Ctrl-C)."""
    _STOP.set()


def clear_stop() -> None:
    _STOP.clear()


def _finish_step(setup, dt):
    """The rest of a coupling step that a restart file caught inside mechanics' update:
    flow has advanced; mechanics finishes its step, the fields go back."""
    rm = setup.mechanics.update(dt)
    exchange(setup.mechanics, setup.flow, setup.mapping)
    if setup.feedback is not None:
        setup.feedback.apply()
    return StepReport(), rm


def case_inputs(case: Case) -> list[Path]:
    """The files a case reads: the case file and every ``file`` key's path."""
    files = [case.path] if case.path is not None else []
    files += [Path(v) for _, _, v in keys_of_type(case.config, case_schema(), "file")]
    return files


def run(case: Case, output: Path | str, progress: Progress | None = None,
        setup: Setup | None = None, resume: bool = False,
        lock: OutputLock | None = None, max_steps: int | None = None,
        max_wall: float | None = None) -> RunOutcome:
    """Run a case to its end time (or to its first crack, ``post.stop_at_initiation``),
    writing results as it goes.

    Bad input raises :class:`~coupler.schema.CaseError` before anything is written, and
    so does an output another run holds (``lock``: the caller's, already held; else the
    run takes its own, :class:`~coupler.outputs.OutputLock`). A component failure,
    Ctrl-C or :func:`request_stop` (at the end of the coupling step, or between two
    fracture events of a long one) ends the run with the results up to that point
    kept, and its restart file (:mod:`coupler.restart`); with ``resume`` the run goes on
    from the restart file of ``output``. ``max_steps`` ends the run after that many
    coupling steps (a trial run, TOUGH's MCYC), and ``max_wall`` after that many seconds
    of wall time (at the next point it can stop at: a batch job's limit), as status
    ``stopped``, with its restart file.
    """
    output = Path(output)
    own = lock is None
    if own:
        check_output(output, case_inputs(case))
        lock = OutputLock(output).acquire()
    try:
        return _run_locked(case, output, progress or SilentProgress(),
                           setup or prepare(case), resume, max_steps, max_wall)
    finally:
        if own:
            lock.release()


def _limit_reached(restarts, n_steps: int, max_steps: int | None) -> str | None:
    """Why a run stops here (``max_wall``, ``max_steps``), or None."""
    if restarts.out_of_time():
        return "the wall-time limit (--max-wall)"
    if max_steps is not None and n_steps >= max_steps:
        return f"{n_steps} coupling step(s) (--max-steps)"
    return None


def _ended(exc: BaseException, t: float, restarts, writer) -> tuple[str, str]:
    """The status and message of a run that an exception ended at time ``t``: a stop
    (Ctrl-C, SIGTERM, the wall-time limit) or a component's failure."""
    kept = f"{writer.n_times} output time(s) kept in {writer.path}"
    if isinstance(exc, KeyboardInterrupt):
        status = "stopped" if isinstance(exc, restart.OutOfTime) else "interrupted"
        where = (f"at t = {t:g} s" if restarts.stopped_inside is None else
                 f"inside the coupling step from t = {t:g} s, after its fracture event "
                 f"{restarts.stopped_inside}")
        limit = " at the wall-time limit (--max-wall)" if status == "stopped" else ""
        return status, f"{status} {where}{limit}; {kept}"
    what = str(exc) if isinstance(exc, (RuntimeError, ValueError, ArithmeticError)) \
        else f"{type(exc).__name__}: {exc}"
    return "failed", f"failed at t = {t:g} s: {what}; {kept}"


def _start_results(output, setup, variables, attrs, state, rpath):
    """The results writer of a run: a fresh file, or for a resumed run a new file that
    gets the output times the restart file counts and then replaces the old one, so
    that ``output`` holds them at every instant (a resume killed early loses nothing)."""
    if state is None:
        try:
            return ResultsWriter(output, setup.grid, variables, setup.probes, attrs=attrs)
        except OSError as exc:
            raise CaseError("-o", f"cannot write {output}: {exc.strerror or exc}") from None
    attrs["resumed"] = (f"from {rpath.name} at t = {state['t']:g} s"
                        f"{' (inside a coupling step)' if state['step_dt'] else ''}, "
                        f"{state['wall']:.0f} s of wall time before")
    legacy = output.with_name(output.name + ".before-resume")   # older versions' copy
    source = legacy if legacy.exists() else output
    restart.resumable(source, [v.name for v in variables], state["n_times"])
    fresh = output.with_name(output.name + ".resuming")
    writer = ResultsWriter(fresh, setup.grid, variables, setup.probes, attrs=attrs)
    try:
        writer.copy_times(source, state["n_times"])
    except BaseException:
        writer.close("interrupted while copying for --resume")
        fresh.unlink(missing_ok=True)
        raise
    os.replace(fresh, output)        # the open file keeps being written under its new name
    writer.path = output
    legacy.unlink(missing_ok=True)
    return writer


def _run_locked(case, output, progress, setup, resume, max_steps, max_wall) -> RunOutcome:
    cfg = case.config
    monitor = _crack_monitor(cfg, setup)       # refuses bad post input before writing
    variables = _output_variables(setup, cfg["output"]["variables"])
    rpath = restart.restart_path(output)
    state = restart.load(rpath, case) if resume else None
    if state is None:
        rpath.unlink(missing_ok=True)    # an earlier run's: this one starts afresh
    attrs = {"case_name": case.name, "case": case.resolved_text,
             "case_source": case.source_text, "overrides": " ".join(case.overrides)}
    writer = _start_results(output, setup, variables, attrs, state, rpath)
    end = cfg["time"]["end"]
    step = cfg["time"]["step"]
    outputs = case.output_times()
    restarts = restart.Keeper(rpath, case, setup, monitor, cfg["output"]["restart_every"],
                             0.0 if state is None else state["wall"], max_wall, _STOP)
    t, k_out, pending = 0.0, 0, None
    if state is None:
        writer.write(t, _values(setup, variables))
    else:
        restarts.resume(state)
        t, k_out, pending = state["t"], state["k_out"], state["step_dt"]
    progress.start(end)
    for comp in setup.components:        # status lines from inside long steps
        comp.heartbeat = getattr(progress, "note", None)
        comp.safe_point = restarts.safe_point
    status, message = "completed", f"reached t = {end:g} s"
    n_steps = 0
    try:
        while k_out < len(outputs):
            target = outputs[k_out]
            if pending is not None:      # the step a restart file caught inside
                dt, pending = pending, None
                rf, rm = _finish_step(setup, dt)
            else:
                dt = min(step, target - t)
                if target - (t + dt) < 1e-9 * step:  # land exactly on the output time
                    dt = target - t
                restarts.clock.update(t=t, k_out=k_out, n_times=writer.n_times, dt=dt)
                rf, rm, _ = coupled_step(setup, dt)
            if monitor is not None:
                monitor.after_step(t, dt)
            t = target if abs(target - (t + dt)) <= 1e-9 * step else t + dt
            if setup.ranges is not None:
                setup.ranges.check_at(t)
            stopped = monitor is not None and monitor.stopped   # post.stop_at_initiation
            wrote = t >= target or stopped       # the first crack is the last output
            if wrote:
                writer.write(t, _values(setup, variables))
                k_out += 1
            restarts.clock.update(t=t, k_out=k_out, n_times=writer.n_times, dt=None)
            progress.step(t, dt, rf, rm, writer.n_times, wrote)
            if stopped:
                message = (f"stopped at crack initiation, t = "
                           f"{monitor.result['crack_initiation_time']:g} s "
                           f"(post.stop_at_initiation)")
                break
            if _STOP.is_set():           # asked to stop (request_stop): a safe point
                restarts.save()
                raise KeyboardInterrupt
            n_steps += 1
            why = _limit_reached(restarts, n_steps, max_steps) if k_out < len(outputs) \
                else None
            if why is not None:
                restarts.save()
                status = "stopped"
                message = (f"stopped at t = {t:g} s after {why}; {writer.n_times} output "
                           f"time(s) in {writer.path}")
                break
            if wrote or restarts.due():
                restarts.save()
    except (Exception, KeyboardInterrupt) as exc:   # a failure or a stop: results kept
        status, message = _ended(exc, t, restarts, writer)
    finally:
        if monitor is not None and writer.n_times:
            _write_crack_measures(writer, monitor, restarts.wall)
        writer.close(status if status != "failed" else f"failed: {message}")
        for comp in setup.components:
            comp.heartbeat = None
            comp.safe_point = None
            comp.finalize()
    if status == "completed":
        rpath.unlink(missing_ok=True)
    elif rpath.exists():
        message += f"; `coupler run … --resume` goes on from {rpath.name}"
    outcome = RunOutcome(status, message, writer.n_times, t, writer.path)
    progress.finish(outcome)
    return outcome
