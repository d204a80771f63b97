"""Expression fields checked against their keys' allowed ranges, over the grid.

Every field must also be finite there (:meth:`~coupler.schema.Key.outside`), whether or
not its key has a range.

The schema checks a constant against its key's range when the case is read; an
expression of x, y, z, t (and S) can only be checked where it is evaluated. This module
finds every such key of a validated case (:func:`~coupler.schema.keys_of_type`), evaluates each over
the grid's nodes and facet centroids at t = 0 and, where it may use the saturation
``S``, over S in [0, 1] (:meth:`FieldRanges.check`, a :class:`~coupler.schema.CaseError`
naming the key, the value and the place), and again at the end of every coupling step
for those that depend on t (:meth:`FieldRanges.check_at`, a :class:`FieldRangeError`
that fails the run with the key, the time and the place).

>>> from coupler.schema import Key
>>> schema = {"E": Key("expression", "modulus", unit="Pa", exclusive_minimum=0.0)}
>>> ranges = FieldRanges.of({"E": "1e6 * (1 - x)"}, schema, np.array([[0.0], [2.0]]))
>>> ranges.check()
Traceback (most recent call last):
...
coupler.schema.CaseError: E: '1e6 * (1 - x)' gives -1e+06 Pa at x = 2 m, which is outside > 0 at t = 0 s (it must be positive)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .expressions import Expression
from .schema import CaseError, Key, _unit_text, keys_of_type

__all__ = ["FieldRangeError", "FieldRanges"]

#: Saturations at which an expression of S is checked.
SATURATIONS = np.linspace(0.0, 1.0, 21)


class FieldRangeError(RuntimeError):
    """An expression field that left its key's allowed range during a run."""


@dataclass(frozen=True)
class _Field:
    path: str
    spec: Key
    expr: Expression


class FieldRanges:
    """The non-constant expression fields of a case and the points where they are
    checked: finite everywhere, and within their key's range where it has one.

    Parameters
    ----------
    fields : list of _Field
    points : (n, dim) array
        Where the fields are evaluated [m]: the grid's nodes and facet centroids.
    """

    def __init__(self, fields: list[_Field], points: np.ndarray):
        self.fields = fields
        self.points = np.asarray(points, dtype=float)
        self.timed = [f for f in fields if "t" in f.expr.variables]

    @classmethod
    def of(cls, config: Mapping, schema: Mapping, points: np.ndarray,
           skip: tuple[str, ...] = ()) -> "FieldRanges":
        """The fields of ``config`` to check at ``points``; keys in ``skip`` (dotted
        paths) are checked elsewhere."""
        fields = []
        for path, spec, value in keys_of_type(config, schema, "expression"):
            # every field must be finite (a displacement ``1e-6 * t / (t - 100)`` at
            # t = 100 s); those of keys with a range must also keep to it
            if path in skip or isinstance(value, (int, float)):
                continue
            expr = Expression(value, names=spec.names)
            if not expr.is_constant:
                fields.append(_Field(path, spec, expr))
        return cls(fields, points)

    @classmethod
    def for_grid(cls, config: Mapping, schema: Mapping, grid) -> "FieldRanges":
        points = np.vstack([grid.x, grid.facet_centroid])
        return cls.of(config, schema, points, skip=("grid.l_m",))

    def check(self) -> None:
        """Every field at t = 0; raises CaseError for the first out of range."""
        for f in self.fields:
            problem = _out_of_range(f, self.points, 0.0)
            if problem:
                raise CaseError(f.path, problem)

    def check_at(self, t: float) -> None:
        """The fields that depend on time, at ``t`` [s]; raises FieldRangeError."""
        for f in self.timed:
            problem = _out_of_range(f, self.points, t)
            if problem:
                raise FieldRangeError(f"{f.path}: {problem}")


def _out_of_range(f: _Field, points: np.ndarray, t: float) -> str | None:
    """Why ``f`` is out of its range somewhere at time ``t``, or None."""
    extra = {}
    n = points.shape[0]
    pts = points
    if "S" in f.expr.variables:
        pts = np.repeat(points, SATURATIONS.size, axis=0)
        extra["S"] = np.tile(SATURATIONS, n)
    with np.errstate(all="ignore"):
        value = f.expr.on_points(pts, t, **extra)
    spec = f.spec
    bad = spec.outside(value)
    if not bad.any():
        return None
    k = int(np.argmax(bad))
    names = ("x", "y", "z")[:pts.shape[1]]
    coords = ", ".join(f"{c:.6g}" for c in pts[k])
    where = (f"({', '.join(names)}) = ({coords}) m" if len(names) > 1
             else f"{names[0]} = {coords} m")
    if "S" in extra:
        where += f", S = {extra['S'][k]:g}"
    v = value[k]
    shown = f"{v:g}{_unit_text(spec.unit)}" if math.isfinite(v) else repr(float(v))
    plain = {(0.0, None): " (it must be positive)", (None, 0.0): " (it must not be negative)"}
    words = plain.get((spec.exclusive_minimum, spec.minimum), "") \
        if spec.maximum is None and spec.exclusive_maximum is None else ""
    return (f"{f.expr.text!r} gives {shown} at {where}, which is outside "
            f"{spec.range_text() if math.isfinite(v) else 'the finite numbers'} at "
            f"t = {t:g} s{words}")
