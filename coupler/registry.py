"""Components found by name: ``flow.model: prescribed``, ``mechanics.model: none``.

Entries are ``"module:Class"`` strings imported on first use (like xarray's backend
entry points), so listing the models does not import dolfinx. Tests and plug-ins add
their own with :func:`register`, or temporarily with :func:`registered`.

>>> "prescribed" in models("flow")
True
"""
from __future__ import annotations

import contextlib
import importlib
from typing import Iterator

from .interface import Component

__all__ = ["register", "unregister", "registered", "models", "get", "create", "KINDS"]

KINDS = ("flow", "mechanics")

#: kind -> model -> "module:Class", a class, or None (no component)
_ENTRIES: dict[str, dict[str, object]] = {
    "flow": {
        "prescribed": "flow.prescribed:PrescribedFlow",
        "richards": "flow.richards:RichardsFlow",
        "two-phase": "flow.twophase:TwoPhaseFlow",
    },
    "mechanics": {
        "none": None,
        "rbsn": "lattice.rbsn:RBSN",
        "continuum": "lattice.continuum:Continuum",
    },
}


def _check_kind(kind: str) -> None:
    if kind not in _ENTRIES:
        raise KeyError(f"unknown component kind {kind!r}; kinds: {', '.join(KINDS)}")


def register(kind: str, model: str, target) -> None:
    """Make ``target`` (a Component subclass or ``"module:Class"``) available as ``model``."""
    _check_kind(kind)
    _ENTRIES[kind][model] = target


def unregister(kind: str, model: str) -> None:
    _check_kind(kind)
    _ENTRIES[kind].pop(model, None)


@contextlib.contextmanager
def registered(kind: str, model: str, target) -> Iterator[None]:
    """Register a component for the duration of a ``with`` block (for tests)."""
    _check_kind(kind)
    previous = _ENTRIES[kind].get(model, _MISSING)
    register(kind, model, target)
    try:
        yield
    finally:
        if previous is _MISSING:
            unregister(kind, model)
        else:
            _ENTRIES[kind][model] = previous


_MISSING = object()


def models(kind: str) -> tuple[str, ...]:
    """The model names available for ``kind``."""
    _check_kind(kind)
    return tuple(_ENTRIES[kind])


def get(kind: str, model: str) -> type[Component] | None:
    """The component class for ``model`` (None for ``mechanics.model: none``)."""
    _check_kind(kind)
    try:
        target = _ENTRIES[kind][model]
    except KeyError:
        raise KeyError(f"unknown {kind}.model {model!r}; available: "
                       f"{', '.join(_ENTRIES[kind])}") from None
    if isinstance(target, str):
        module, _, name = target.partition(":")
        target = getattr(importlib.import_module(module), name)
        _ENTRIES[kind][model] = target
    if target is not None and not (isinstance(target, type) and issubclass(target, Component)):
        raise TypeError(f"{kind}.model {model!r} is registered as {target!r}, "
                        f"which is not a Component subclass")
    return target


def create(kind: str, model: str) -> Component | None:
    """A new, uninitialised instance of the component for ``model``."""
    cls = get(kind, model)
    return None if cls is None else cls()
