"""Restart files: a run that was killed or stopped part-way goes on where it was.

While a run goes, the runner keeps ``<results>.restart`` beside its results file: it is
written at every output time, every ``output.restart_every`` seconds of wall time
(between two coupling steps, or inside a long one between two fracture events: the
cascade of a drying disk can take hours in one step), and when a stop is asked for
(Ctrl-C, SIGTERM: the run then stops at the next such point). A run that completes
removes it. ``coupler run CASE -o OUT --resume`` (:func:`coupler.runner.run` with
``resume=True``) builds the case again, restores the components from the file, copies
the output times it counts into a fresh results file and goes on from there.

The file holds what the components' ``checkpoint`` gives (numpy arrays and plain data),
the coupler's clock and the crack monitor's state, pickled: load only restart files
that your own runs wrote. A restart file belongs to one case: the configuration with
its ``--set`` values must be the one that wrote it (the ``output`` section aside: the
variables to write must be in the results file it goes on from).
"""
from __future__ import annotations

import hashlib
import os
import pickle
from pathlib import Path

import yaml

from .schema import CaseError

__all__ = ["restart_path", "case_key", "save", "load", "resumable", "where", "stands"]

FORMAT = 1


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


def save(path, state: dict) -> None:
    """Write ``state`` to ``path`` whole or not at all (a temporary file, then a rename:
    a kill while writing leaves the previous restart file)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        pickle.dump({"format": FORMAT, **state}, f, protocol=pickle.HIGHEST_PROTOCOL)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def load(path, case) -> dict:
    """The state in the restart file ``path``, checked to belong to ``case``."""
    path = Path(path)
    if not path.is_file():
        raise CaseError("--resume", f"no restart file {path}: nothing to resume (a run "
                                    f"writes one at its first output time and removes it "
                                    f"when it completes)")
    with open(path, "rb") as f:
        state = pickle.load(f)
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise CaseError("--resume", f"{path} is not a restart file of this version")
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
        with open(path, "rb") as f:
            return stands(pickle.load(f))
    except (OSError, pickle.UnpicklingError, EOFError, KeyError, TypeError, ValueError) as e:
        return f"unreadable ({type(e).__name__})"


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
    with h5py.File(results, "r") as f:
        have = f["time"].shape[0] if "time" in f else 0
        missing = [name for name in variables if name not in f]
    if have < n or missing:
        raise CaseError("--resume", f"{results} holds {have} output time(s) of the "
                                    f"{n} the restart file counts"
                                    + (f", and not {', '.join(missing)}" if missing else ""))
