"""Restricted evaluator for expressions in case files.

Case files may give fields as functions of space and time, e.g.
``saturation: "0.65 + 0.35 * exp(-z / 0.005) * (1 - exp(-t / 86400))"``.
They are parsed with :mod:`ast` into a tree of whitelisted nodes and evaluated with
numpy on arrays; Python's ``eval`` is never called.

Allowed: numbers, the variables ``x``, ``y``, ``z``, ``t`` (and any extra names the
caller declares), the constants ``pi`` and ``e``, ``+ - * / ** %``, unary ``-``/``+``,
comparisons (giving 0/1), ``a if cond else b`` (element-wise), the functions in
:data:`FUNCTIONS`, and tables: ``interp(v, [x0, x1, …], [y0, y1, …])`` interpolates
linearly in a table with increasing ``x`` (constant beyond its ends), e.g. a Young's
modulus measured at a few saturations, ``interp(S, [0.6, 0.8, 1.0], [9e7, 4e7, 1e7])``.
Lists of numbers are allowed there only.

>>> f = Expression("1 + 2 * x")
>>> f(x=3.0)
7.0
>>> Expression("__import__('os')")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
coupler.expressions.ExpressionError: function '__import__' is not allowed; allowed: abs, arccos, ...
"""
from __future__ import annotations

import ast
import math
import operator
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

__all__ = ["Expression", "ExpressionError", "FUNCTIONS", "VARIABLES"]


class ExpressionError(ValueError):
    """An expression that does not parse or uses something outside the whitelist."""


#: Whitelisted functions, all element-wise on numpy arrays.
FUNCTIONS: dict[str, Callable] = {
    "abs": np.abs, "sqrt": np.sqrt, "exp": np.exp, "log": np.log, "log10": np.log10,
    "sin": np.sin, "cos": np.cos, "tan": np.tan, "arcsin": np.arcsin,
    "arccos": np.arccos, "arctan": np.arctan, "arctan2": np.arctan2,
    "sinh": np.sinh, "cosh": np.cosh, "tanh": np.tanh, "erf": None, "erfc": None,
    "min": np.minimum, "max": np.maximum, "clip": np.clip, "where": np.where,
    "heaviside": lambda a: np.heaviside(a, 0.5), "floor": np.floor, "ceil": np.ceil,
    "sign": np.sign, "interp": np.interp,
}


def _erf(a):
    from scipy.special import erf

    return erf(a)


def _erfc(a):
    from scipy.special import erfc

    return erfc(a)


FUNCTIONS["erf"] = _erf
FUNCTIONS["erfc"] = _erfc

#: How many arguments each function takes (``interp`` is checked on its own).
ARITY: dict[str, tuple[int, ...]] = {name: (1,) for name in FUNCTIONS}
ARITY.update({"min": (2,), "max": (2,), "arctan2": (2,), "clip": (3,), "where": (3,),
              "interp": (3,)})

#: The longest expression text, and the deepest nesting of its tree: beyond these a case
#: file holds something other than a field's formula (and Python's parser and this
#: evaluator would run out of stack).
MAX_LENGTH = 10_000
MAX_DEPTH = 100

#: Variables every expression may use: position [m] and time [s].
VARIABLES = ("x", "y", "z", "t")
_CONSTANTS = {"pi": math.pi, "e": math.e}

_BINARY = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: operator.truediv, ast.Pow: operator.pow, ast.Mod: operator.mod,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_COMPARE = {
    ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
    ast.GtE: operator.ge, ast.Eq: operator.eq, ast.NotEq: operator.ne,
}


@dataclass(frozen=True)
class Expression:
    """A parsed, whitelisted expression of ``x, y, z, t`` and declared extra names.

    Parameters
    ----------
    text : str or number
        The expression. A plain number is accepted and gives a constant.
    names : tuple of str
        Extra variable names allowed besides ``x, y, z, t`` (e.g. ``("S",)`` for a
        function of saturation).
    """

    text: str
    names: tuple[str, ...] = ()
    _tree: ast.AST = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        text = self.text
        if isinstance(text, bool) or not isinstance(text, (str, int, float)):
            raise ExpressionError(f"expected an expression string or a number, got {type(text).__name__}")
        if isinstance(text, float) and not math.isfinite(text):
            raise ExpressionError(f"expected a finite number, got {text!r}")
        src = str(text).strip()
        if not src:
            raise ExpressionError("empty expression")
        if len(src) > MAX_LENGTH:
            raise ExpressionError(f"expression of {len(src)} characters; at most "
                                  f"{MAX_LENGTH} are allowed")
        try:
            tree = ast.parse(src, mode="eval").body
        except SyntaxError as exc:
            raise ExpressionError(f"cannot parse {_short(src)!r}: {exc.msg}") from None
        except (ValueError, RecursionError, MemoryError) as exc:   # NUL bytes, nesting
            raise ExpressionError(f"cannot parse {_short(src)!r}: "
                                  f"{exc or type(exc).__name__}") from None
        depth = _depth(tree)
        if depth > MAX_DEPTH:
            raise ExpressionError(f"expression nested {depth} levels deep; at most "
                                  f"{MAX_DEPTH} are allowed (a long sum nests one level "
                                  f"per term: use a table, interp(...))")
        allowed = set(VARIABLES) | set(self.names)
        _check(tree, allowed)
        object.__setattr__(self, "text", src)
        object.__setattr__(self, "_tree", tree)

    @property
    def variables(self) -> frozenset[str]:
        """The variable names the expression uses."""
        funcs = {id(n.func) for n in ast.walk(self._tree) if isinstance(n, ast.Call)}
        return frozenset(n.id for n in ast.walk(self._tree)
                         if isinstance(n, ast.Name) and n.id not in _CONSTANTS
                         and id(n) not in funcs)

    @property
    def is_constant(self) -> bool:
        return not self.variables

    def __call__(self, **values) -> np.ndarray | float:
        """Evaluate; missing variables are an error, arrays broadcast."""
        missing = self.variables - set(values)
        if missing:
            raise ExpressionError(f"{self.text!r} needs {', '.join(sorted(missing))}")
        values = {k: np.asarray(v, dtype=float) for k, v in values.items()}
        with np.errstate(all="ignore"):
            out = _eval(self._tree, values)
        if np.ndim(out) == 0:
            return float(out)
        return np.asarray(out, dtype=float)

    def on_points(self, points: np.ndarray, t: float, **extra) -> np.ndarray:
        """Evaluate at points ``(n, dim)`` [m] and time ``t`` [s]; returns ``(n,)``."""
        points = np.asarray(points, dtype=float)
        n = points.shape[0]
        coords = {name: (points[:, k] if k < points.shape[1] else np.zeros(n))
                  for k, name in enumerate(("x", "y", "z"))}
        value = self(**coords, t=t, **extra)
        return np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()


def _short(text: str, n: int = 60) -> str:
    return text if len(text) <= n else text[:n] + "…"


def _depth(tree: ast.AST) -> int:
    """The depth of ``tree``, counted without recursion."""
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        stack.extend((child, d + 1) for child in ast.iter_child_nodes(node))
    return deepest


def _check(node: ast.AST, allowed: set[str]) -> None:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise ExpressionError(f"only numbers are allowed as constants, not {node.value!r}")
    elif isinstance(node, ast.Name):
        if node.id not in allowed and node.id not in _CONSTANTS:
            raise ExpressionError(
                f"unknown name {node.id!r}; allowed: {', '.join(sorted(allowed | set(_CONSTANTS)))}")
    elif isinstance(node, ast.BinOp):
        if type(node.op) not in _BINARY:
            raise ExpressionError(f"operator {type(node.op).__name__} is not allowed")
        _check(node.left, allowed)
        _check(node.right, allowed)
    elif isinstance(node, ast.UnaryOp):
        if type(node.op) not in _UNARY:
            raise ExpressionError(f"operator {type(node.op).__name__} is not allowed")
        _check(node.operand, allowed)
    elif isinstance(node, ast.Compare):
        for op in node.ops:
            if type(op) not in _COMPARE:
                raise ExpressionError(f"comparison {type(op).__name__} is not allowed")
        for child in [node.left, *node.comparators]:
            _check(child, allowed)
    elif isinstance(node, ast.IfExp):
        for child in (node.test, node.body, node.orelse):
            _check(child, allowed)
    elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
            and node.func.id == "interp":
        _check_table(node, allowed)
    elif isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            name = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
            raise ExpressionError(
                f"function {name!r} is not allowed; allowed: {', '.join(sorted(FUNCTIONS))}")
        if node.keywords:
            raise ExpressionError("keyword arguments are not allowed")
        name = node.func.id
        if len(node.args) not in ARITY[name]:
            want = " or ".join(map(str, ARITY[name]))
            raise ExpressionError(f"{name} takes {want} argument{'s' * (want != '1')}, "
                                  f"got {len(node.args)}")
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                raise ExpressionError("starred arguments are not allowed")
            _check(arg, allowed)
    else:
        raise ExpressionError(f"{type(node).__name__} is not allowed in an expression")


def _number_list(node: ast.AST) -> list[float] | None:
    """The numbers of a list literal such as ``[0.6, -1, 2e3]``, or None."""
    if not isinstance(node, (ast.List, ast.Tuple)):
        return None
    out = []
    for item in node.elts:
        sign = 1.0
        if isinstance(item, ast.UnaryOp) and isinstance(item.op, (ast.USub, ast.UAdd)):
            sign = -1.0 if isinstance(item.op, ast.USub) else 1.0
            item = item.operand
        if not isinstance(item, ast.Constant) or isinstance(item.value, bool) \
                or not isinstance(item.value, (int, float)):
            return None
        out.append(sign * float(item.value))
    return out


def _check_table(node: ast.Call, allowed: set[str]) -> None:
    if node.keywords or len(node.args) != 3:
        raise ExpressionError("interp takes three arguments: interp(v, [x...], [y...])")
    _check(node.args[0], allowed)
    xs, ys = _number_list(node.args[1]), _number_list(node.args[2])
    if xs is None or ys is None:
        raise ExpressionError("interp needs lists of numbers: interp(v, [x0, x1, ...], [y0, y1, ...])")
    if len(xs) != len(ys) or len(xs) < 2:
        raise ExpressionError(f"interp tables need as many x as y values, at least 2 "
                              f"(got {len(xs)} and {len(ys)})")
    if any(b <= a for a, b in zip(xs, xs[1:])):
        raise ExpressionError("interp: the x values must increase strictly")


def _eval(node: ast.AST, values: Mapping[str, object]):
    # numpy float64 throughout: 1/0 is inf, (-1)**0.5 is nan, 10**10**10 overflows to
    # inf, where Python's floats raise or turn complex; the caller checks the result
    if isinstance(node, ast.Constant):
        return np.float64(node.value) if abs(node.value) < 2 ** 1023 else np.float64(np.inf)
    if isinstance(node, ast.Name):
        return np.float64(_CONSTANTS[node.id]) if node.id in _CONSTANTS else values[node.id]
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](_eval(node.left, values), _eval(node.right, values))
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)](_eval(node.operand, values))
    if isinstance(node, ast.Compare):
        left = _eval(node.left, values)
        result = True
        for op, comp in zip(node.ops, node.comparators):
            right = _eval(comp, values)
            result = np.logical_and(result, _COMPARE[type(op)](left, right))
            left = right
        return np.asarray(result, dtype=float)
    if isinstance(node, ast.IfExp):
        return np.where(_eval(node.test, values), _eval(node.body, values),
                        _eval(node.orelse, values))
    if isinstance(node, ast.Call):
        if node.func.id == "interp":
            return np.interp(_eval(node.args[0], values), _number_list(node.args[1]),
                             _number_list(node.args[2]))
        func = FUNCTIONS[node.func.id]
        return func(*[_eval(a, values) for a in node.args])
    raise ExpressionError(f"{type(node).__name__} is not allowed")  # unreachable after _check
