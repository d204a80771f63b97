"""The cohesive-crack estimate of the breakdown pressure (``lattice.analytic``).

Its numbers come from the plane crack's exact solutions: the Green function of the
opening reproduces Sneddon's ellipse, a fictitious crack much longer than the process
zone gives back the LEFM (Irwin) pressure with the error shrinking as √(l_ch / a), and a
pressure on the whole fictitious crack is, by superposition, the remote tension.
"""
from __future__ import annotations

import numpy as np
import pytest

from lattice.analytic import (_opening_matrix, cohesive_breakdown_pressure,
                              lefm_breakdown_pressure)

E, FT, GF, A = 1.0e10, 2.0e6, 2.0, 0.0375          # the fluid-driven crack's values
L_CH = E * GF / FT ** 2


def test_opening_green_function_is_sneddon():
    """A uniform unit pressure on every panel opens the crack as Sneddon's ellipse,
    ``w = 4 √(L² − x²) / E'`` (total opening), to 1e-5."""
    edges = np.linspace(0.0, 0.05, 81)
    x = 0.5 * (edges[1:] + edges[:-1])
    w = _opening_matrix(0.05, x, edges, E).sum(axis=1)
    np.testing.assert_allclose(w, 4.0 * np.sqrt(0.05 ** 2 - x ** 2) / E, rtol=1e-5)


def test_long_cohesive_crack_tends_to_lefm():
    """For a ≫ l_ch the peak pressure tends to LEFM's, the excess falling as
    √(l_ch / a) (a cohesive zone of fixed size ahead of a longer crack), below 1 % at
    a = 7500 l_ch."""
    excess = []
    for a in (75 * L_CH, 750 * L_CH, 7500 * L_CH):
        p, c = cohesive_breakdown_pressure(a, E, FT, GF)
        excess.append(p / lefm_breakdown_pressure(a, E, GF) - 1.0)
        assert c < 2 * L_CH                      # the process zone does not grow with a
    assert excess[-1] < 0.01
    rate = -np.polyfit(np.log([75, 750, 7500]), np.log(excess), 1)[0]
    assert rate == pytest.approx(0.5, abs=0.1)


def test_pressure_on_the_whole_fictitious_crack_is_the_remote_tension():
    """A fluid that fills the process zone however little it opens loads the whole
    fictitious crack: by superposition the remote tension's peak, to 0.5 %; that peak is
    below LEFM's (the process zone weakens a finite crack); a fluid that stays behind
    the process zone needs more pressure, the more so the later it enters."""
    remote = cohesive_breakdown_pressure(A, E, FT, GF, loading="remote")[0]
    filled = cohesive_breakdown_pressure(A, E, FT, GF, fill_opening=1e-12)[0]
    half = cohesive_breakdown_pressure(A, E, FT, GF, fill_opening=GF / FT)[0]
    behind = cohesive_breakdown_pressure(A, E, FT, GF)[0]
    assert filled == pytest.approx(remote, rel=5e-3)
    assert 0.9 < remote / lefm_breakdown_pressure(A, E, GF) < 1.0
    assert remote < half < behind


def test_cohesive_estimate_converges_with_panels():
    """30 and 120 panels agree to 1 %."""
    p30 = cohesive_breakdown_pressure(A, E, FT, GF, fill_opening=1e-6, panels=30)[0]
    p120 = cohesive_breakdown_pressure(A, E, FT, GF, fill_opening=1e-6, panels=120)[0]
    assert p30 == pytest.approx(p120, rel=0.01)


def test_cohesive_estimate_rejects_bad_input():
    with pytest.raises(ValueError, match="loading"):
        cohesive_breakdown_pressure(A, E, FT, GF, loading="shear")
    with pytest.raises(ValueError, match="positive"):
        cohesive_breakdown_pressure(-A, E, FT, GF)
