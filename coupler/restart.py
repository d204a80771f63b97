"""Restart files: a run that was killed or stopped part-way goes on where it was.

While a run goes, the runner keeps ``<results>.restart`` beside its results file: it is
written at every output time, every ``output.restart_every`` seconds of wall time
(between two coupling steps, or inside a long one between two fracture events: the
cascade of a drying disk can take hours in one step), and when a stop is asked for
(Ctrl-C, SIGTERM: the run then stops at the next such point). A run that completes
removes it. ``coupler run CASE -o OUT --resume`` (:func:`coupler.runner.run` with
``resume=True``) builds the case again, restores the components from the file, copies
the output times it counts into a fresh results file and goes on from there.

The file holds what the components' ``checkpoint`` gives (numpy arrays and plain data:
dicts, lists, tuples, numbers, strings, None), the coupler's clock and the crack
monitor's state, as a NumPy ``.npz`` archive: the arrays as its members and the rest as
one JSON document (member ``state.json``) that names them; it is read with
``allow_pickle=False``, so a restart file that has been copied around is data, never
code. ``format`` in the document is the version of this layout. A restart file belongs
to one case: the configuration with its ``--set`` values must be the one that wrote it
(the ``output`` section aside: the variables to write must be in the results file it
goes on from).
"""
from __future__ import annotations

import hashlib
import json
import os
import threading
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from .parallel import any_of, is_first, on_first
from .schema import CaseError

__all__ = ["restart_path", "case_key", "save", "load", "read", "require", "resumable", "where",
           "stands", "RestartFileError", "Keeper", "OutOfTime"]

#: The version of the restart file's layout (1 was a pickle).
FORMAT = 2


class RestartFileError(CaseError):
    """A file given as a restart file that is not one of this version."""

    def __init__(self, path, message: str):
        super().__init__("--resume", f"{path} {message}")


def restart_path(results) -> Path:
    """The restart file of a results file: ``<results>.restart`` beside it."""
    results = Path(results)
    return results.with_name(results.name + ".restart")


def case_key(case) -> str:
    """A digest of what a case runs: its configuration without the ``output`` section
    (where the results go and how often restart files are written may change; the
    variables written are checked against the results file, :func:`resumable`)."""
    config = {k: v for k, v in case.config.items() if k != "output"}
    return hashlib.sha256(yaml.safe_dump(config, sort_keys=True).encode()).hexdigest()


def _numeric_rows(value) -> str | None:
    """The column kinds (``i`` integer, ``f`` float) of a list of equal-length tuples or
    lists of numbers (a fracture-event log, a load path), or None for anything else."""
    if not isinstance(value, list) or len(value) < 2:
        return None
    first = value[0]
    if not isinstance(first, (tuple, list)) or not first:
        return None
    width, kind = len(first), type(first)
    kinds = ["i"] * width
    for row in value:
        if type(row) is not kind or len(row) != width:
            return None
        for c, v in enumerate(row):
            if isinstance(v, (bool, np.bool_)):
                return None
            if isinstance(v, (int, np.integer)):
                if abs(int(v)) > 2 ** 53:
                    return None
            elif isinstance(v, (float, np.floating)):
                kinds[c] = "f"
            else:
                return None
    return "".join(kinds)


def _encode(value, arrays: dict):
    """``value`` as JSON data, its arrays moved to ``arrays`` (named ``a0``, ``a1``, …);
    a long list of numeric rows (the event log, the load path) goes as one array."""
    kinds = _numeric_rows(value)
    if kinds is not None:
        name = f"a{len(arrays)}"
        arrays[name] = np.array(value, dtype=float)
        return {"__rows__": name, "kinds": kinds, "tuple": isinstance(value[0], tuple)}
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            raise TypeError("a restart file takes numeric and string arrays only")
        name = f"a{len(arrays)}"
        arrays[name] = value
        return {"__array__": name}
    if isinstance(value, np.generic):
        return {"__scalar__": value.dtype.str, "value": value.item()}
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            return {"__dict__": [[_encode(k, arrays), _encode(v, arrays)]
                                 for k, v in value.items()]}
        return {"__map__": {k: _encode(v, arrays) for k, v in value.items()}}
    if isinstance(value, tuple):
        return {"__tuple__": [_encode(v, arrays) for v in value]}
    if isinstance(value, list):
        return [_encode(v, arrays) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"a restart file cannot hold a {type(value).__name__}")


def _decode(data, arrays):
    if isinstance(data, list):
        return [_decode(v, arrays) for v in data]
    if not isinstance(data, dict):
        return data
    if "__array__" in data:
        return np.array(arrays[data["__array__"]])
    if "__rows__" in data:
        kinds, make = data["kinds"], tuple if data["tuple"] else list
        return [make(int(v) if k == "i" else float(v) for k, v in zip(kinds, row))
                for row in arrays[data["__rows__"]].tolist()]
    if "__scalar__" in data:
        return np.dtype(data["__scalar__"]).type(data["value"])
    if "__tuple__" in data:
        return tuple(_decode(v, arrays) for v in data["__tuple__"])
    if "__map__" in data:
        return {k: _decode(v, arrays) for k, v in data["__map__"].items()}
    if "__dict__" in data:
        return {_decode(k, arrays): _decode(v, arrays) for k, v in data["__dict__"]}
    raise ValueError(f"unknown entry {sorted(data)[:3]}")


def save(path, state: dict) -> None:
    """Write ``state`` to ``path`` whole or not at all (a temporary file, then a rename:
    a kill while writing leaves the previous restart file)."""
    path = Path(path)
    arrays: dict[str, np.ndarray] = {}
    doc = json.dumps({"format": FORMAT, "state": _encode(state, arrays)})
    arrays["state.json"] = np.frombuffer(doc.encode(), dtype=np.uint8)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, **arrays)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read(path) -> dict:
    """The state in the restart file ``path``, unchecked against any case.

    Raises
    ------
    RestartFileError
        For a file that is empty, truncated, of another layout or not a restart file.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as npz:
            if "state.json" not in npz.files:
                raise RestartFileError(path, "is not a restart file (no state.json)")
            doc = json.loads(npz["state.json"].tobytes().decode())
            if not isinstance(doc, dict) or doc.get("format") != FORMAT:
                raise RestartFileError(path, f"is a restart file of another version "
                                             f"(format {doc.get('format') if isinstance(doc, dict) else '?'}, "
                                             f"this one reads {FORMAT})")
            state = _decode(doc["state"], npz)
    except RestartFileError:
        raise
    except (OSError, ValueError, EOFError, KeyError, TypeError, zipfile.BadZipFile,
            UnicodeDecodeError) as exc:
        size = path.stat().st_size if path.is_file() else 0
        raise RestartFileError(path, f"is not a readable restart file ({size} bytes; "
                                     f"{type(exc).__name__}): empty, truncated, of an "
                                     f"older version or not one at all") from None
    missing = [k for k in ("case_key", "case_name", "overrides", "t", "k_out", "n_times",
                           "step_dt", "wall", "flow", "mechanics", "monitor") if k not in state]
    if missing:
        raise RestartFileError(path, f"is not a restart file of a run: it lacks "
                                     f"{', '.join(missing)}")
    return state


def require(path) -> Path:
    """``path`` as a Path; a CaseError (``--resume``) if there is no restart file."""
    path = Path(path)
    if not path.is_file():
        raise CaseError("--resume", f"no restart file {path}: nothing to resume (a run "
                                    f"writes one at its first output time and removes it "
                                    f"when it completes)")
    return path


def load(path, case) -> dict:
    """The state in the restart file ``path``, checked to belong to ``case``."""
    path = require(path)
    state = read(path)
    if state["case_key"] != case_key(case):
        raise CaseError("--resume", f"{path} was written by another case or other --set "
                                    f"values ({state['case_name']}: "
                                    f"{' '.join(state['overrides']) or 'no --set'}); resume "
                                    f"with those, or start afresh without --resume")
    return state


def where(path) -> str:
    """Where the run that wrote the restart file ``path`` stood, in words (for
    ``coupler info``, :func:`stands`), or why the file cannot be read."""
    try:
        return stands(read(path))
    except RestartFileError as exc:
        return f"unreadable: {exc.message}"


def stands(state: dict) -> str:
    """Where a run stood when it wrote the restart ``state``, in words: its time, and
    inside a coupling step the fracture events of the step so far, so that a long
    cascade's progress shows without resuming it."""
    t, wall, dt = float(state["t"]), float(state["wall"]), state["step_dt"]
    spent = f"{wall:.0f} s of wall time in all"
    if dt is None:
        return f"at t = {t:g} s, between two coupling steps, {spent}"
    text = f"inside the coupling step from t = {t:g} s ({float(dt):g} s)"
    for part in state.values():
        inside = part.get("in_step") if isinstance(part, dict) else None
        if isinstance(inside, dict) and "broken" in inside:
            events = part.get("events")
            text += (f", after its fracture event {int(inside['broken'])}"
                     + (f" ({len(events)} in the run)" if events is not None else "")
                     + (f", {float(inside['lam']):.3f} of the way through it "
                        f"(t = {t + float(inside['lam']) * float(dt):.0f} s)"
                        if "lam" in inside else ""))
    return f"{text}, {spent}"


def resumable(results, variables, n: int) -> None:
    """Check that the results file ``results`` holds the ``n`` output times a restart
    file counts, with every variable in ``variables`` (names), before a resumed run
    copies them into a fresh file."""
    import h5py

    results = Path(results)
    if not results.is_file():
        raise CaseError("--resume", f"{results} is not there: the restart file goes on "
                                    f"from the output times it holds")
    try:
        with h5py.File(results, "r") as f:
            have = f["time"].shape[0] if "time" in f else 0
            missing = [name for name in variables if name not in f]
    except OSError as exc:
        raise CaseError("--resume", f"{results} cannot be read ({exc}): the restart file "
                                    f"goes on from the output times it holds") from None
    if have < n or missing:
        raise CaseError("--resume", f"{results} holds {have} output time(s) of the "
                                    f"{n} the restart file counts"
                                    + (f", and not {', '.join(missing)}" if missing else ""))


class OutOfTime(KeyboardInterrupt):
    """The run's wall-time limit (``max_wall``) reached: it stops as a stop asked for
    does (components let a KeyboardInterrupt through), with status ``stopped``."""


@dataclass(frozen=True)
class Verdict:
    """What a run does at a safe point: ``stop`` (asked to), stop at the wall-time limit
    (``out_of_time``), write a restart file (``restart_due``)."""
    stop: bool
    out_of_time: bool
    restart_due: bool


class Keeper:
    """The restart files of one run (:mod:`coupler.restart`): the state at the end of a
    coupling step, or inside one (mechanics' ``safe_point``), every ``every`` seconds of
    wall time, at output times and when a stop is asked for; None: only stops."""

    def __init__(self, path, case, setup, monitor, every, wall_before=0.0, max_wall=None,
                 stop=None):
        self.path, self.setup, self.monitor, self.every = path, setup, monitor, every
        self.stop = stop if stop is not None else threading.Event()
        self.head = {"case_key": case_key(case), "case_name": case.name,
                     "overrides": list(case.overrides)}
        cfg = case.config["coupling"]
        # an iterated pass cannot be resumed inside its step
        self.inside = not (cfg["scheme"] == "iterated" and setup.feedback is not None
                           and setup.feedback.active)
        self.wall0 = time.perf_counter() - wall_before
        self.last = time.perf_counter()
        self.clock = {"t": 0.0, "k_out": 0, "n_times": 0, "dt": None}
        self.stopped_inside = None    # fracture events of the step a stop came in
        self.max_wall = max_wall      # this session's wall-time limit [s]
        self.wall_start = self.wall

    @property
    def wall(self) -> float:
        """Wall time of the run, earlier sessions included [s]."""
        return time.perf_counter() - self.wall0

    def _due(self) -> bool:
        return self.every is not None and time.perf_counter() - self.last >= self.every

    def save(self, in_step=None) -> None:
        """Write the restart file (the first process of several). What it holds is
        taken on every process: a component may put its state together from the
        processes' parts (the flow where each holds its region)."""
        if self.every is not None:
            on_first(save, self.path, self._payload(in_step))
        self.last = time.perf_counter()

    def _payload(self, in_step) -> dict:
        s, mech = self.setup, self.setup.mechanics
        m = None if mech is None else mech.checkpoint()
        if in_step is not None:
            m["in_step"] = in_step()
        return {**self.head, **self.clock, "wall": self.wall,
                "step_dt": None if in_step is None else self.clock["dt"],
                "flow": s.flow.checkpoint(), "mechanics": m,
                "monitor": None if self.monitor is None else self.monitor.state()}

    def _out_of_time(self) -> bool:
        return self.max_wall is not None and self.wall - self.wall_start >= self.max_wall

    def verdict(self) -> Verdict:
        """Whether to stop here (asked to, or the wall-time limit reached) and whether a
        restart file is due: on several processes decided together (a stop asked of
        any, the first's clock), so that every process stops at the same point."""
        stop, late, due = any_of(self.stop.is_set(), self._out_of_time(),
                                 self._due() and is_first())
        return Verdict(stop, late and not stop, due)

    def safe_point(self, in_step) -> None:
        """Mechanics between two fracture events of a long step (``in_step`` gives its
        state), or flow between two of its steps (None: no restart file there)."""
        verdict = self.verdict()
        if verdict.stop or verdict.out_of_time:
            if in_step is not None:
                if self.inside:
                    self.save(in_step)
                self.stopped_inside = in_step()["broken"]
            raise KeyboardInterrupt if verdict.stop else OutOfTime
        if in_step is not None and self.inside and verdict.restart_due:
            self.save(in_step)

    def resume(self, state) -> None:
        """Restore the components and the monitor from ``state``."""
        s = self.setup
        s.flow.restore(state["flow"])
        if s.mechanics is not None:
            s.mechanics.restore(state["mechanics"])
        if self.monitor is not None:
            self.monitor.restore(state["monitor"])
        # where the run stands: the next restart file (inside the step too) starts there
        self.clock.update(t=state["t"], k_out=state["k_out"], n_times=state["n_times"],
                          dt=state["step_dt"])
