"""The restricted evaluator: correct arithmetic, and nothing outside the whitelist."""
import math

import numpy as np
import pytest

from coupler.expressions import Expression, ExpressionError


@pytest.mark.parametrize("text, expected", [
    ("1 + 2 * 3 - 4 / 8", 6.5),
    ("2 ** 10 % 1000", 24.0),
    ("-x + +y", 1.0),
    ("exp(log(5)) + sqrt(16)", 9.0),
    ("max(x, y) + min(x, y)", 5.0),
    ("erfc(0) + erf(0)", 1.0),
    ("1 if x < y else 2", 1.0),
    ("(x < y) + (x >= y)", 1.0),
    ("pi * e", math.pi * math.e),
    ("clip(10, 0, 1)", 1.0),
    ("0.1 < x < 3", 1.0),
])
def test_values(text, expected):
    assert Expression(text)(x=2.0, y=3.0, z=0.0, t=0.0) == pytest.approx(expected, rel=1e-15)


def test_vectorised_on_points():
    pts = np.array([[0.0, 0.0, 0.5], [1.0, 2.0, 3.0]])
    v = Expression("x + 10 * y + 100 * z + 1000 * t").on_points(pts, t=2.0)
    np.testing.assert_allclose(v, [2050.0, 2321.0])
    assert Expression(0.5).on_points(pts, t=0.0).tolist() == [0.5, 0.5]


def test_extra_names():
    f = Expression("S ** 2", names=("S",))
    assert f.variables == {"S"}
    assert f(S=0.5) == 0.25
    with pytest.raises(ExpressionError, match="unknown name 'S'"):
        Expression("S ** 2")


@pytest.mark.parametrize("text, message", [
    ("__import__('os').system('true')", "not allowed"),
    ("open('/etc/passwd')", "function 'open' is not allowed"),
    ("x.__class__", "Attribute is not allowed"),
    ("[1, 2]", "List is not allowed"),
    ("lambda: 1", "Lambda is not allowed"),
    ("'text'", "only numbers"),
    ("sin(x=1)", "keyword arguments"),
    ("a + 1", "unknown name 'a'"),
    ("x ** ", "cannot parse"),
    ("", "empty expression"),
    ("x // 2", "FloorDiv is not allowed"),
])
def test_rejected(text, message):
    with pytest.raises(ExpressionError, match=message):
        Expression(text)


def test_missing_variable_at_evaluation():
    with pytest.raises(ExpressionError, match="needs t"):
        Expression("x + t")(x=1.0)


def test_interp_tables():
    """Linear interpolation in a table, constant beyond its ends (numpy.interp)."""
    f = Expression("interp(S, [0.6, 0.8, 1.0], [9e7, 4e7, 1e7])", names=("S",))
    np.testing.assert_allclose(f(S=np.array([0.5, 0.6, 0.7, 0.9, 1.0, 1.2])),
                               [9e7, 9e7, 6.5e7, 2.5e7, 1e7, 1e7])
    assert Expression("interp(x, [-1, 1], [-2, 2])")(x=0.5) == 1.0


@pytest.mark.parametrize("text, message", [
    ("interp(x, [0, 1], [1, 2, 3])", "as many x as y"),
    ("interp(x, [1, 0], [1, 2])", "increase strictly"),
    ("interp(x, [0, y], [1, 2])", "lists of numbers"),
    ("interp(x, [0, 1])", "three arguments"),
    ("sin([0, 1])", "List is not allowed"),
])
def test_interp_rejected(text, message):
    with pytest.raises(ExpressionError, match=message):
        Expression(text)
