"""What ``coupler run`` and ``coupler study`` show while they run, and how Ctrl-C and
SIGTERM reach a run: one line per output time on a pipe, a progress bar on a
terminal."""
from __future__ import annotations

import contextlib
import signal
import sys
import time as _time

__all__ = ["PlainProgress", "BarProgress", "signals_as_interrupt"]


@contextlib.contextmanager
def signals_as_interrupt(stop):
    """Ctrl-C (SIGINT) and SIGTERM stop a run at the end of its coupling step (or
    between two fracture events of a long one), as an interruption with its results
    file closed and a restart file written: the signal only asks (``stop``, the run's
    :class:`coupler.runloop.StopToken`), so that it never lands inside a results write
    or a progress line. A second signal interrupts at once."""
    asked = []

    def handler(signum, frame):
        asked.append(signum)
        if len(asked) > 1:
            raise KeyboardInterrupt
        stop.request()

    try:
        previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not in the main thread
        yield
        return
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


class PlainProgress:
    """One line per output time on stderr (for logs and pipes), and a component's status
    line at most every ``note_interval`` seconds of wall time in between (a coupling step
    with thousands of fracture events can take many minutes)."""

    note_interval = 30.0

    def start(self, end):
        self.end = end
        self.t0 = self._last = _time.perf_counter()
        self.newton = self.broken = self.cuts = 0

    def note(self, t, text):
        now = _time.perf_counter()
        if now - self._last >= self.note_interval:
            self._last = now
            print(f"t = {t:.6g} s of {self.end:.6g} s ({100 * t / self.end:5.1f} %), {text}, "
                  f"{now - self.t0:.1f} s wall", file=sys.stderr, flush=True)

    def step(self, t, dt, flow, mech, n_outputs, wrote):
        self.newton += flow.newton_iterations + mech.newton_iterations
        self.broken += mech.broken_elements
        self.cuts += flow.cuts + mech.cuts
        if wrote:
            print(f"t = {t:.6g} s of {self.end:.6g} s ({100 * t / self.end:5.1f} %), "
                  f"dt = {dt:.3g} s, newton = {self.newton}, cuts = {self.cuts}, "
                  f"broken = {self.broken}, output {n_outputs - 1} written, "
                  f"{_time.perf_counter() - self.t0:.1f} s wall", file=sys.stderr, flush=True)
            self._last = _time.perf_counter()

    def finish(self, outcome):
        pass


class BarProgress(PlainProgress):
    """A rich progress bar: simulated time of end time, step, Newton, broken elements."""

    def start(self, end):
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        super().start(end)
        self._bar = Progress(TextColumn("[bold]t[/] {task.completed:.4g}/{task.total:.4g} s"),
                             BarColumn(), TextColumn("{task.fields[info]}"),
                             TimeElapsedColumn(), transient=False)
        self._bar.start()
        self._task = self._bar.add_task("run", total=end, info="")

    def step(self, t, dt, flow, mech, n_outputs, wrote):
        self.newton += flow.newton_iterations + mech.newton_iterations
        self.broken += mech.broken_elements
        self.cuts += flow.cuts + mech.cuts
        self._bar.update(self._task, completed=t,
                         info=f"dt {dt:.3g} s · newton {self.newton} · cuts {self.cuts} · "
                              f"broken {self.broken} · outputs {n_outputs}")

    def note(self, t, text):
        self._bar.update(self._task, completed=t, info=text)

    def finish(self, outcome):
        self._bar.stop()
