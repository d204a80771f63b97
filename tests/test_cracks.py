"""Colina–Roux crack spacing on plan views of known crack patterns."""
import numpy as np
import pytest

from coupler.cracks import mean_crack_spacing, plan_view
from geometry import regular_grid


def _pattern(families):
    g = regular_grid([0.2, 0.2, 0.02], [40, 40, 4])
    fc, s = g.facet_centroid, 0.025
    broken = np.zeros(g.n_elements, bool)
    for axis in families:       # facets on the planes x (or y) = k s, k = 1 … 7
        on = np.abs(fc[:, axis] / s - np.round(fc[:, axis] / s)) < 1e-6
        broken |= (np.abs(g.normal[:, axis]) > 0.5) & on
    crack, inside, ext = plan_view(g, broken, 800)
    return crack, inside, (ext[1] - ext[0]) / 800


def test_parallel_cracks():
    """Seven cracks across a 200 mm plan: lines normal to them find 200/7 mm."""
    crack, inside, pix = _pattern([0])
    r = mean_crack_spacing(crack, inside, pix, directions=(0.0,))
    assert r["spacing"] == pytest.approx(0.2 / 7, rel=0.02)
    assert inside.mean() == pytest.approx(1.0, abs=0.01)


def test_square_pattern_counts_each_crack_once():
    """Cracks through all four cells of the thickness project onto one trace: the
    spacing along both axes is 200/7 mm (3 %: a few lines run along a crack), and lines
    at 45° see both families, s/√2 in an infinite plan (20 %: near the corners the
    diagonal lines are short and cross fewer cracks per length)."""
    crack, inside, pix = _pattern([0, 1])
    r = mean_crack_spacing(crack, inside, pix, directions=(0.0, 90.0, 45.0))
    for deg in (0.0, 90.0):
        assert r["directions"][deg]["spacing"] == pytest.approx(0.2 / 7, rel=0.03)
    assert r["directions"][45.0]["spacing"] == pytest.approx(0.025 / np.sqrt(2), rel=0.2)
