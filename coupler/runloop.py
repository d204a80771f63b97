"""A run from its first coupling step to its last output time: results written as it
goes, a restart file kept, and every way it can end (completed, stopped, interrupted,
failed) closed with the results up to that point.

:func:`run` is the API (``coupler run`` calls it): a failure raises :class:`RunFailed`
(its ``outcome`` says what was kept), a stop asked for through the run's
:class:`StopToken` (Ctrl-C and SIGTERM in the CLI) or a limit reached returns the
outcome.
"""
from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from pathlib import Path

from . import parallel, restart
from .case import Case, case_schema
from .cracks import CRACK_SCALARS
from .interface import StepReport
from .outputs import OutputLock, check_output
from .parallel import OnFirst, first_says, on_first
from .results import ResultsWriter
from .runner import (Progress, RunOutcome, Setup, SilentProgress, _crack_monitor,
                     _output_variables, _values, coupled_step, exchange, prepare)
from .schema import CaseError, keys_of_type

__all__ = ["run", "RunFailed", "StopToken", "case_inputs"]


class StopToken:
    """Asks one run to stop at its next safe point (the end of a coupling step, or
    between two fracture events of a long one), as Ctrl-C does; thread- and
    signal-safe. Each :func:`run` has its own (given, or made for it)."""

    def __init__(self) -> None:
        self._event = threading.Event()

    def request(self) -> None:
        self._event.set()

    def is_set(self) -> bool:
        """Whether a stop was asked for (as :class:`threading.Event`, which the restart
        keeper also takes)."""
        return self._event.is_set()


class RunFailed(RuntimeError):
    """A component failed during a run; ``outcome`` says what was kept (the results up
    to that point, the restart file). The component's exception is its ``__cause__``."""

    def __init__(self, outcome: RunOutcome) -> None:
        super().__init__(outcome.message)
        self.outcome = outcome


def case_inputs(case: Case) -> list[Path]:
    """The files a case reads: the case file and every ``file`` key's path."""
    files = [case.path] if case.path is not None else []
    files += [Path(v) for _, _, v in keys_of_type(case.config, case_schema(), "file")]
    return files


def run(case: Case, output: Path | str, progress: Progress | None = None,
        setup: Setup | None = None, resume: bool = False,
        lock: OutputLock | None = None, max_steps: int | None = None,
        max_wall: float | None = None, stop: StopToken | None = None) -> RunOutcome:
    """Run a case to its end time (or to its first crack, ``post.stop_at_initiation``),
    writing results as it goes.

    Bad input raises :class:`~coupler.schema.CaseError` before anything is written, and
    so does an output another run holds (``lock``: the caller's, already held; else the
    run takes its own, :class:`~coupler.outputs.OutputLock`). A component failure raises
    :class:`RunFailed` once the results up to that point and the restart file
    (:mod:`coupler.restart`) are closed. Ctrl-C or ``stop`` (at the end of the coupling
    step, or between two fracture events of a long one) ends the run as
    ``interrupted``, with the same kept; with ``resume`` the run goes on from the
    restart file of ``output``. ``max_steps`` ends the run after that many coupling
    steps (a trial run, TOUGH's MCYC), and ``max_wall`` after that many seconds of wall
    time (at the next point it can stop at: a batch job's limit), as ``stopped``.
    """
    output = Path(output)
    own = lock is None
    if own:                           # the first process of several checks and locks
        on_first(check_output, output, case_inputs(case))
        lock = OnFirst(lambda: OutputLock(output).acquire())
    try:
        session = _Session(case, output, setup or prepare(case), resume, max_wall,
                           stop or StopToken())
        outcome, failure = session.go(progress or SilentProgress(), max_steps)
    finally:
        if own:
            lock.release()
    if failure is not None:
        raise RunFailed(outcome) from failure
    return outcome


@dataclass
class _Position:
    """Where a run is: simulated time [s], output times written, and the step a restart
    file caught inside mechanics (its length; None: none)."""
    t: float = 0.0
    k_out: int = 0
    pending: float | None = None
    n_steps: int = 0


def _finish_step(setup, dt):
    """The rest of a coupling step that a restart file caught inside mechanics' update:
    flow has advanced; mechanics finishes its step, the fields go back."""
    rm = setup.mechanics.update(dt)
    exchange(setup.mechanics, setup.flow, setup.mapping)
    if setup.feedback is not None:
        setup.feedback.apply()
    return StepReport(), rm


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


class _Session:
    """One run's results writer, restart keeper and crack monitor, and its loop."""

    def __init__(self, case, output, setup, resume, max_wall, stop: StopToken) -> None:
        cfg = case.config
        self.case, self.setup, self.stop = case, setup, stop
        self.monitor = _crack_monitor(cfg, setup)   # refuses bad post input before writing
        self.variables = _output_variables(setup, cfg["output"]["variables"])
        self.rpath = restart.restart_path(output)
        state = restart.load(self.rpath, case) if resume else None
        if state is None:             # an earlier run's: this one starts afresh
            on_first(self.rpath.unlink, missing_ok=True)
        for comp in setup.components:      # MPI and solver libraries before any file
            comp.start()
        attrs = {"case_name": case.name, "case": case.resolved_text,
                 "case_source": case.source_text, "overrides": " ".join(case.overrides),
                 "processes": parallel.size()}    # of this run (the last, if resumed)
        self.writer = OnFirst(_start_results, output, setup, self.variables, attrs, state,
                              self.rpath)
        self.outputs = case.output_times()
        self.step = cfg["time"]["step"]
        self.restarts = restart.Keeper(self.rpath, case, setup, self.monitor,
                                       cfg["output"]["restart_every"],
                                       0.0 if state is None else state["wall"], max_wall,
                                       stop)
        self.pos = _Position()
        if state is None:
            self.writer.write(0.0, _values(setup, self.variables))
        else:
            self.restarts.resume(state)
            self.pos = _Position(state["t"], state["k_out"], state["step_dt"])

    def go(self, progress, max_steps) -> tuple[RunOutcome, BaseException | None]:
        """Run to the end; the outcome, and the exception of a failure (None: none)."""
        progress.start(self.case.config["time"]["end"])
        for comp in self.setup.components:        # status lines from inside long steps
            comp.heartbeat = getattr(progress, "note", None)
            comp.safe_point = self.restarts.safe_point
        status, message, failure = "failed", "ended by an exit", None
        try:
            status, message = self._loop(progress, max_steps)
        except (Exception, KeyboardInterrupt) as exc:   # a failure or a stop: results kept
            status, message = self._ended(exc)
            failure = exc if status == "failed" else None
        finally:
            self._close(status, message)
        if status == "completed":
            on_first(self.rpath.unlink, missing_ok=True)
        elif first_says(self.rpath.exists()):
            message += f"; `coupler run … --resume` goes on from {self.rpath.name}"
        outcome = RunOutcome(status, message, self.writer.n_times, self.pos.t,
                             self.writer.path)
        progress.finish(outcome)
        return outcome, failure

    def _advance(self, target: float) -> tuple[float, StepReport, StepReport]:
        """One coupling step towards the output time ``target``."""
        pos, step = self.pos, self.step
        if pos.pending is not None:      # the step a restart file caught inside
            dt, pos.pending = pos.pending, None
            rf, rm = _finish_step(self.setup, dt)
            return dt, rf, rm
        dt = min(step, target - pos.t)
        if target - (pos.t + dt) < 1e-9 * step:  # land exactly on the output time
            dt = target - pos.t
        self.restarts.clock.update(t=pos.t, k_out=pos.k_out, n_times=self.writer.n_times,
                                   dt=dt)
        rf, rm, _ = coupled_step(self.setup, dt)
        return dt, rf, rm

    def _loop(self, progress, max_steps) -> tuple[str, str]:
        pos, writer, monitor = self.pos, self.writer, self.monitor
        while pos.k_out < len(self.outputs):
            target = self.outputs[pos.k_out]
            dt, rf, rm = self._advance(target)
            if monitor is not None:
                monitor.after_step(pos.t, dt)
            pos.t = target if abs(target - (pos.t + dt)) <= 1e-9 * self.step else pos.t + dt
            if self.setup.ranges is not None:
                self.setup.ranges.check_at(pos.t)
            stopped = monitor is not None and monitor.stopped   # post.stop_at_initiation
            wrote = pos.t >= target or stopped       # the first crack is the last output
            if wrote:
                writer.write(pos.t, _values(self.setup, self.variables))
                pos.k_out += 1
            self.restarts.clock.update(t=pos.t, k_out=pos.k_out, n_times=writer.n_times,
                                       dt=None)
            progress.step(pos.t, dt, rf, rm, writer.n_times, wrote)
            if stopped:
                return "completed", (f"stopped at crack initiation, t = "
                                     f"{monitor.result['crack_initiation_time']:g} s "
                                     f"(post.stop_at_initiation)")
            verdict = self.restarts.verdict()
            if verdict.stop:             # asked to stop: a safe point
                self.restarts.save()
                raise KeyboardInterrupt
            pos.n_steps += 1
            why = (self._limit_reached(max_steps, verdict.out_of_time)
                   if pos.k_out < len(self.outputs) else None)
            if why is not None:
                self.restarts.save()
                return "stopped", (f"stopped at t = {pos.t:g} s after {why}; "
                                   f"{writer.n_times} output time(s) in {writer.path}")
            if wrote or verdict.restart_due:
                self.restarts.save()
        return "completed", f"reached t = {self.case.config['time']['end']:g} s"

    def _limit_reached(self, max_steps: int | None, out_of_time: bool) -> str | None:
        """Why a run stops here (``max_wall``, ``max_steps``), or None."""
        if out_of_time:
            return "the wall-time limit (--max-wall)"
        if max_steps is not None and self.pos.n_steps >= max_steps:
            return f"{self.pos.n_steps} coupling step(s) (--max-steps)"
        return None

    def _ended(self, exc: BaseException) -> tuple[str, str]:
        """The status and message of a run that an exception ended: a stop (Ctrl-C,
        SIGTERM, the wall-time limit) or a component's failure."""
        t, restarts = self.pos.t, self.restarts
        kept = f"{self.writer.n_times} output time(s) kept in {self.writer.path}"
        if isinstance(exc, KeyboardInterrupt):
            status = "stopped" if isinstance(exc, restart.OutOfTime) else "interrupted"
            where = (f"at t = {t:g} s" if restarts.stopped_inside is None else
                     f"inside the coupling step from t = {t:g} s, after its fracture "
                     f"event {restarts.stopped_inside}")
            limit = " at the wall-time limit (--max-wall)" if status == "stopped" else ""
            return status, f"{status} {where}{limit}; {kept}"
        what = str(exc) if isinstance(exc, (RuntimeError, ValueError, ArithmeticError)) \
            else f"{type(exc).__name__}: {exc}"
        return "failed", f"failed at t = {t:g} s: {what}; {kept}"

    def _close(self, status: str, message: str) -> None:
        """Close the results (crack measures written for any status) and the components."""
        writer, monitor = self.writer, self.monitor
        try:
            if monitor is not None and writer.n_times:
                scalars, summary = monitor.finish()
                scalars["wall_time"] = self.restarts.wall
                for name, value in scalars.items():
                    units, long_name = CRACK_SCALARS[name]
                    writer.write_scalar(name, value, units, long_name)
                writer.write_image("crack_plan", summary["crack"], summary["extent"],
                                   "plan view of the final crack pattern (1: crack)")
        finally:
            writer.close(status if status != "failed" else f"failed: {message}",
                         {comp.kind: comp.statistics() for comp in self.setup.components})
            for comp in self.setup.components:
                comp.heartbeat = None
                comp.safe_point = None
                comp.finalize()
