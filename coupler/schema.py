"""Declarative schema for YAML case files, and its validator.

Every key of a case file is a :class:`Key`: its type, default, unit, allowed range or
values, and a line of documentation. Sections whose content depends on a choice
(``flow.model``, ``grid.type``) are :class:`Variants`. Validation walks the schema and
the user's data together and raises :class:`CaseError` naming the dotted path of the
first problem (``flow.material.porosity: 1.5 is outside (0, 1)``); it returns the data
with defaults filled in, so that components never see a missing key.

``docs/cases.md`` is generated from the schema (``coupler schema --markdown``,
:mod:`coupler.schema_docs`), so the documentation cannot drift from the code.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping

from .expressions import Expression, ExpressionError

__all__ = ["CaseError", "Key", "Section", "Variants", "REQUIRED", "validate",
           "keys_of_type", "default_at"]


class CaseError(ValueError):
    """A problem with a case file, located by the dotted path of the offending key."""

    def __init__(self, path: str, message: str):
        self.path = path
        self.message = message
        super().__init__(f"{path}: {message}" if path else message)


class _Required:
    def __repr__(self):
        return "required"


#: Marker for a key without a default.
REQUIRED = _Required()

_TYPES = ("number", "integer", "string", "bool", "expression", "numbers", "integers",
          "strings", "points", "file", "mapping")


@dataclass(frozen=True)
class Key:
    """One key of a case file.

    Parameters
    ----------
    type : str
        ``number``, ``integer``, ``string``, ``bool``, ``expression`` (a number or a
        restricted expression of x, y, z, t), ``numbers`` / ``integers`` / ``strings``
        (lists), ``points`` (a list of coordinate lists, each of a length in ``length``),
        ``file`` (a path, relative to the case file, that must exist) or
        ``mapping`` (names to values of type ``item``).
    doc : str
        One line for ``docs/cases.md``.
    default : object
        Default value, or :data:`REQUIRED`.
    unit : str
        SI unit, for the documentation.
    minimum, maximum : float
        Inclusive bounds; ``exclusive_minimum`` / ``exclusive_maximum`` for open ones.
    choices : tuple
        Allowed values.
    length : tuple of int
        Allowed list lengths.
    names : tuple of str
        Extra variable names an expression may use besides x, y, z, t.
    item : Key
        For ``mapping``: the key every entry must satisfy.
    """

    type: str
    doc: str
    default: Any = REQUIRED
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: float | None = None
    exclusive_maximum: float | None = None
    choices: tuple | None = None
    length: tuple[int, ...] | None = None
    names: tuple[str, ...] = ()
    item: "Key | Section | Variants | None" = None

    def __post_init__(self):
        if self.type not in _TYPES:
            raise ValueError(f"unknown key type {self.type!r}; expected one of {_TYPES}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    @property
    def bounded(self) -> bool:
        """Whether the key has a range."""
        return any(b is not None for b in (self.minimum, self.maximum,
                                           self.exclusive_minimum, self.exclusive_maximum))

    def outside(self, value):
        """Where ``value`` (a number or an array) is outside the key's range or not
        finite: a bool, or a bool array of its shape."""
        import numpy as np

        value = np.asarray(value, dtype=float)
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(value)
            for bound, op in ((self.minimum, np.less), (self.exclusive_minimum, np.less_equal),
                              (self.maximum, np.greater),
                              (self.exclusive_maximum, np.greater_equal)):
                if bound is not None:
                    bad |= op(value, bound)
        return bad if bad.ndim else bool(bad)

    def range_text(self) -> str:
        lo = hi = None
        lo_b, hi_b = "[", "]"
        if self.minimum is not None:
            lo = self.minimum
        if self.exclusive_minimum is not None:
            lo, lo_b = self.exclusive_minimum, "("
        if self.maximum is not None:
            hi = self.maximum
        if self.exclusive_maximum is not None:
            hi, hi_b = self.exclusive_maximum, ")"
        if lo is None and hi is None:
            return ""
        if hi is None:
            return f"{'>' if lo_b == '(' else '≥'} {lo:g}"
        if lo is None:
            return f"{'<' if hi_b == ')' else '≤'} {hi:g}"
        return f"{lo_b}{lo:g}, {hi:g}{hi_b}"


@dataclass(frozen=True)
class Section:
    """A nested mapping of keys. ``default=None`` makes the whole section optional."""

    doc: str
    keys: Mapping[str, "Key | Section | Variants"]
    optional: bool = True


@dataclass(frozen=True)
class Variants:
    """A section whose keys depend on the value of one selector key.

    Parameters
    ----------
    selector : str
        Name of the key that chooses the variant (``model``, ``type``).
    options : callable
        Returns ``{name: (doc, keys)}``; called at validation time so that registries
        can add variants.
    default : str or None
        Variant used when the section or its selector is absent; None means required.
    """

    doc: str
    selector: str
    options: Callable[[], Mapping[str, tuple[str, Mapping[str, Any]]]]
    default: str | None = None


@dataclass
class _Context:
    base_dir: Path = field(default_factory=Path.cwd)


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _unknown(path: str, name: str, known) -> CaseError:
    known = sorted(known)
    close = difflib.get_close_matches(str(name), known, n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    listing = f" (known keys: {', '.join(known)})" if known else ""
    return CaseError(_join(path, str(name)), f"unknown key{hint}{listing}")


def validate(data: Any, schema: Mapping[str, Any], path: str = "",
             base_dir: Path | None = None) -> dict:
    """Validate ``data`` against a mapping of keys; return it with defaults filled in.

    Raises
    ------
    CaseError
        For the first problem found, with its dotted path.
    """
    ctx = _Context(base_dir=Path(base_dir) if base_dir else Path.cwd())
    return _validate_mapping(data, schema, path, ctx)


def _validate_mapping(data, keys, path, ctx) -> dict:
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise CaseError(path, f"expected a mapping of keys, got {_describe(data)}")
    for name in data:
        if name not in keys:
            raise _unknown(path, name, keys)
    out = {}
    for name, spec in keys.items():
        sub = _join(path, name)
        present = name in data
        if isinstance(spec, Key):
            if present and data[name] is None and spec.default is None:
                present = False  # an explicit null where null is the default
            if not present:
                if spec.required:
                    raise CaseError(sub, f"missing required key ({spec.doc})")
                out[name] = spec.default
            else:
                out[name] = _validate_value(data[name], spec, sub, ctx)
        elif isinstance(spec, Section):
            if not present and not spec.optional:
                raise CaseError(sub, f"missing required section ({spec.doc})")
            out[name] = _validate_mapping(data.get(name), spec.keys, sub, ctx)
        elif isinstance(spec, Variants):
            out[name] = _validate_variants(data.get(name), spec, sub, ctx, present)
        else:  # pragma: no cover - schema programming error
            raise TypeError(f"bad schema entry at {sub}: {spec!r}")
    return out


def _validate_variants(data, spec: Variants, path, ctx, present) -> dict:
    options = spec.options()
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise CaseError(path, f"expected a mapping of keys, got {_describe(data)}")
    choice = data.get(spec.selector, spec.default)
    sel_path = _join(path, spec.selector)
    if choice is None:
        raise CaseError(sel_path, f"missing required key; one of: {', '.join(options)}")
    if not isinstance(choice, str) or choice not in options:
        close = difflib.get_close_matches(str(choice), list(options), n=1, cutoff=0.5)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise CaseError(sel_path, f"unknown {spec.selector} {choice!r}{hint} "
                                  f"(available: {', '.join(options)})")
    _, keys = options[choice]
    rest = {k: v for k, v in data.items() if k != spec.selector}
    out = _validate_mapping(rest, keys, path, ctx)
    return {spec.selector: choice, **out}


def _describe(value) -> str:
    if isinstance(value, bool):
        return f"a boolean ({value})"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    return f"{type(value).__name__} {value!r}"


#: The largest magnitude an integer key takes (a count, a seed, a size): beyond it a
#: value is a mistake, and numpy's integers overflow.
MAX_INTEGER = 2 ** 53


def _number(value, path, integer=False):
    """``value`` as a finite float (or an int for ``integer``), or a CaseError naming
    ``path``. YAML reads ``1e-21`` (no dot) and ``nan`` as strings: numeric strings are
    read as numbers, and NaN and infinities are refused however they are written."""
    kind = "an integer" if integer else "a number"
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise CaseError(path, f"expected {kind}, got {_describe(value)}") from None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CaseError(path, f"expected {kind}, got {_describe(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise CaseError(path, f"expected a finite number, got {value!r}")
    if not integer:
        value = float(value)
        if not math.isfinite(value):       # an int too large for a float
            raise CaseError(path, f"expected a finite number, got {value:.3g}")
        return value
    if abs(value) > MAX_INTEGER:
        raise CaseError(path, f"{value:g} is too large for an integer here "
                              f"(at most {MAX_INTEGER:.3g})")
    if isinstance(value, float) and value != int(value):
        raise CaseError(path, f"expected an integer, got {value!r}")
    return int(value)


def _numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _unit_text(unit: str) -> str:
    """`` Pa`` after a value; nothing for a dimensionless one (``1`` or none)."""
    return f" {unit}" if unit and unit != "1" else ""


def _check_range(value: float, spec: Key, path: str, where: str = "") -> None:
    if not math.isfinite(value):
        raise CaseError(path, f"{where}gives {value!r}, not a finite number")
    if spec.outside(value):
        raise CaseError(path, f"{where}{value:g}{_unit_text(spec.unit)} is outside "
                              f"{spec.range_text()}")


def _validate_item(value, spec, path, ctx):
    if isinstance(spec, Section):
        return _validate_mapping(value, spec.keys, path, ctx)
    if isinstance(spec, Variants):
        return _validate_variants(value, spec, path, ctx, True)
    return _validate_value(value, spec, path, ctx)


def _validate_value(value, spec: Key, path, ctx):
    t = spec.type
    if t in ("number", "integer"):
        value = _number(value, path, integer=(t == "integer"))
        _check_range(value, spec, path)
    elif t == "string":
        if not isinstance(value, str):
            raise CaseError(path, f"expected a string, got {_describe(value)}")
    elif t == "bool":
        if not isinstance(value, bool):
            raise CaseError(path, f"expected true or false, got {_describe(value)}")
    elif t == "expression":
        if isinstance(value, str) and _numeric(value):   # "1e-21", "nan", "inf"
            value = _number(value, path)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            value = _number(value, path)
            _check_range(value, spec, path)
        else:
            try:
                expr = Expression(value, names=spec.names)
                constant = float(expr()) if expr.is_constant else None
            except ExpressionError as exc:
                raise CaseError(path, str(exc)) from None
            if constant is not None:   # "1.0e6" (YAML reads it as a string) is a number too
                _check_range(constant, spec, path, where=f"{expr.text!r} ")
    elif t in ("numbers", "integers", "strings"):
        if not isinstance(value, (list, tuple)):
            raise CaseError(path, f"expected a list, got {_describe(value)}")
        if spec.length is not None and len(value) not in spec.length:
            want = " or ".join(str(n) for n in spec.length)
            raise CaseError(path, f"expected a list of {want} entries, got {len(value)}")
        items: list = []
        for k, v in enumerate(value):
            p = f"{path}[{k}]"
            if t == "strings":
                if not isinstance(v, str):
                    raise CaseError(p, f"expected a string, got {_describe(v)}")
                items.append(v)
            else:
                v = _number(v, p, integer=(t == "integers"))
                _check_range(v, spec, p)
                items.append(v)
        value = items
    elif t == "points":
        if not isinstance(value, (list, tuple)) or not value:
            raise CaseError(path, f"expected a list of points, got {_describe(value)}")
        pts = []
        for k, v in enumerate(value):
            p = f"{path}[{k}]"
            if not isinstance(v, (list, tuple)):
                raise CaseError(p, f"expected a point [x, y(, z)], got {_describe(v)}")
            if spec.length is not None and len(v) not in spec.length:
                want = " or ".join(str(n) for n in spec.length)
                raise CaseError(p, f"expected {want} coordinates, got {len(v)}")
            pts.append([_number(c, f"{p}[{i}]") for i, c in enumerate(v)])
        value = pts
    elif t == "file":
        if not isinstance(value, str):
            raise CaseError(path, f"expected a file path, got {_describe(value)}")
        resolved = (ctx.base_dir / value).resolve()
        if not resolved.is_file():
            raise CaseError(path, f"file not found: {value} (looked for {resolved})")
        value = str(resolved)
    elif t == "mapping":
        if value is None:
            value = {}
        if not isinstance(value, Mapping):
            raise CaseError(path, f"expected a mapping of names, got {_describe(value)}")
        value = {str(k): _validate_item(v, spec.item, _join(path, str(k)), ctx)
                 for k, v in value.items()}
    if spec.choices is not None and value not in spec.choices:
        close = difflib.get_close_matches(str(value), [str(c) for c in spec.choices], n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise CaseError(path, f"{value!r} is not allowed{hint} "
                              f"(allowed: {', '.join(map(str, spec.choices))})")
    return value


def keys_of_type(config: Mapping, schema: Mapping, type: str, path: str = "") \
        -> Iterator[tuple[str, Key, Any]]:
    """``(dotted path, key, value)`` of every key of type ``type`` that a validated
    ``config`` sets (``schema`` is the one it was validated with), inside sections,
    chosen variants and mappings of sections."""
    if not isinstance(config, Mapping):
        return
    for name, spec in schema.items():
        yield from _typed_item(config.get(name), spec, type, _join(path, name))


def default_at(schema: Mapping, path: str, config: Mapping | None = None) -> Any:
    """The default of the key at the dotted ``path`` of ``schema`` (the name of a
    mapping's entry stands for any entry; a variant is the one ``config``, a case's
    data, chooses, else the section's default variant).

    Raises
    ------
    KeyError
        Where ``path`` names no key of the schema.
    """
    keys, data, spec = schema, config, None
    for name in path.split("."):
        if isinstance(spec, Key) and spec.type == "mapping" and spec.item is not None:
            spec = spec.item                     # ``name`` is an entry of the mapping
        elif isinstance(spec, Variants) and name == spec.selector:
            return spec.default                  # the variant chosen where none is
        else:
            spec = keys[name]
        data = data.get(name) if isinstance(data, Mapping) else None
        if isinstance(spec, Section):
            keys = spec.keys
        elif isinstance(spec, Variants):
            choice = data.get(spec.selector) if isinstance(data, Mapping) else None
            options = spec.options()
            choice = spec.default if choice is None else choice
            if choice not in options:
                raise KeyError(f"{path}: the {spec.selector} of its section is "
                               f"{'not given' if choice is None else repr(choice)}")
            keys = options[choice][1]
    if not isinstance(spec, Key):
        raise KeyError(f"{path} is a section, not a key")
    return spec.default


def _typed_item(value, spec, type, path):
    if isinstance(spec, Key):
        if spec.type == type and value is not None:
            yield path, spec, value
        elif spec.type == "mapping" and isinstance(value, Mapping) and spec.item is not None:
            for k, v in value.items():
                yield from _typed_item(v, spec.item, type, _join(path, str(k)))
    elif isinstance(spec, Section):
        yield from keys_of_type(value, spec.keys, type, path)
    elif isinstance(spec, Variants) and isinstance(value, Mapping):
        options = spec.options()
        choice = value.get(spec.selector)
        if choice in options:
            yield from keys_of_type(value, options[choice][1], type, path)
