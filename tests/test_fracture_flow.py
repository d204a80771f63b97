"""Fracture cells on Voronoi facets: the cubic law, exchange with the
matrix, intersections.

Every number comes from an analytical solution: the cubic law ``Q = b³ W Δp / (12 μ L)``
for a planar fracture; a resistor network for two intersecting fractures; 1-D
pressure diffusion from a plane held at a pressure for the leak-off; and the identity
that a fracture cell in series with its two matrix cells gives back the matrix
connection it replaces.
"""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from coupler import load_case, load_text, prepare
from flow import properties as pr
from geometry.fracture_flow import EXCHANGE, FRACTURE, MATRIX
from tests.conftest import CASES

MU = float(pr.liquid_viscosity(298.15))

def _case(overrides=(), edit=None):
    """cases/dfn_flow.yaml, edited as a mapping, with overrides."""
    data = yaml.safe_load((CASES / "dfn_flow.yaml").read_text())
    if edit is not None:
        edit(data)
    return load_text(yaml.safe_dump(data), overrides, path=CASES / "dfn_flow.yaml")


def _only_fracture_a(data):
    del data["grid"]["fractures"]["B"]
    for b in ("out_xmin", "out_xmax"):
        del data["flow"]["boundaries"][b]


def _single(l_m, extra=()):
    """Fracture A of cases/dfn_flow.yaml alone, inlet ymin, outlet ymax."""
    return prepare(_case([f"grid.l_m={l_m}", "flow.fractures.aperture=1.0e-4", *extra],
                         _only_fracture_a))


def _steady(setup, t=100.0):
    setup.flow.update(t)
    return setup.flow


@pytest.mark.slow
def test_single_fracture_follows_the_cubic_law():
    """Flow rate b³ W Δp / (12 μ L) within 3 % at the finest of three random grids,
    the error shrinking with density; outflow = inflow to 1e-8."""
    errors = []
    for l_m in (0.01, 0.007, 0.005):
        f = _steady(_single(l_m))
        rho = float(pr.liquid_density(1.7e5, 298.15))
        exact = rho * (1e-4) ** 3 * 0.05 * 1e5 / (12 * MU * 0.1)
        q_in = float(f.get_value("rate_inlet_water"))
        q_out = -float(f.get_value("rate_out_ymax_water"))
        assert q_out == pytest.approx(q_in, rel=1e-8)
        errors.append(abs(q_in / exact - 1))
        assert abs(f.mass_balance_error()[0]) < 1e-8
    assert errors[-1] < 0.03, errors
    assert errors[0] > errors[1] > errors[2], errors


def test_exchange_in_series_is_the_matrix_connection_it_replaces():
    """Across a fracture facet, ``a–f`` and ``f–b`` in series have exactly the
    transmissibility of the matrix connection ``a–b`` they replace (the gap itself
    costs nothing), for any aperture and a permeability varying in space."""
    s = _single(0.01, ["flow.material.permeability=1.0e-14 * (1 + 10 * x)"])
    f = s.flow
    fc = f.fractures
    ref = _single(0.01, ["flow.material.permeability=1.0e-14 * (1 + 10 * x)",
                         "flow.fractures.facets=none"]).flow
    T = f.eq.trans
    ex = np.flatnonzero(fc.kind == EXCHANGE)
    cell = f.flow_grid.element_nodes[ex, 1] - fc.n_matrix
    t_a = np.zeros(fc.n_fracture)
    t_b = np.zeros(fc.n_fracture)
    first = np.arange(ex.size) < fc.n_fracture          # a–f first, then b–f
    t_a[cell[first]], t_b[cell[~first]] = T[ex[first]], T[ex[~first]]
    series = t_a * t_b / (t_a + t_b)
    np.testing.assert_allclose(series, ref.eq.trans[fc.element], rtol=1e-12)
    keep = fc.kind == MATRIX
    np.testing.assert_allclose(T[keep], ref.eq.trans[fc.source[keep]], rtol=1e-14)


def test_flow_grid_connections():
    """Kinds and counts: two exchange connections per fracture cell, one matrix
    connection fewer per fracture facet, fracture cells at the facet centroids with
    volume b A, and every cubic-law connection between two fracture cells."""
    s = _single(0.01)
    f, g = s.flow, s.grid
    fc, fg = f.fractures, f.flow_grid
    n = g.n_nodes
    assert fc.n_matrix == n and fg.n_nodes == n + fc.n_fracture
    assert (fc.kind == MATRIX).sum() == g.n_elements - fc.n_fracture
    assert (fc.kind == EXCHANGE).sum() == 2 * fc.n_fracture
    ff = fg.element_nodes[fc.kind == FRACTURE]
    assert ff.size and ff.min() >= n
    np.testing.assert_allclose(fg.volume[n:], 1e-4 * g.area[fc.element])
    np.testing.assert_allclose(fg.x[n:], g.facet_centroid[fc.element])
    # fracture cells of a plane spanning the block are one connected network
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    a = coo_matrix((np.ones(len(ff)), (ff[:, 0] - n, ff[:, 1] - n)),
                   shape=(fc.n_fracture,) * 2)
    assert connected_components(a, directed=False)[0] == 1
    # outputs on the shared grid: matrix cells only, fracture values on facets
    assert f.get_value("liquid_pressure").shape == (n,)
    pf = f.get_value("fracture_liquid_pressure")
    assert pf.shape == (g.n_elements,) and np.isfinite(pf).sum() == fc.n_fracture


def test_intersecting_fractures_partition_the_flow():
    """cases/dfn_flow.yaml (reduced): mass balance to 1e-8; outflows split as the
    resistor network of the two fractures' conductances, C_A : C_B : C_B, and the
    junction pressure is the network's, within 5 %."""
    s = prepare(load_case(CASES / "dfn_flow.yaml", ["grid.l_m=0.007"]))
    f = _steady(s)
    q = {b: float(f.get_value(f"rate_{b}_water"))
         for b in ("inlet", "out_ymax", "out_xmin", "out_xmax")}
    assert sum(q.values()) == pytest.approx(0.0, abs=1e-8 * q["inlet"])
    assert abs(f.mass_balance_error()[0]) < 1e-8
    cA, cB = 1e-4 ** 3, 0.8e-4 ** 3          # C ∝ b³ (same W, L)
    split = np.array([-q["out_ymax"], -q["out_xmin"], -q["out_xmax"]]) / q["inlet"]
    np.testing.assert_allclose(split, np.array([cA, cB, cB]) / (cA + 2 * cB), rtol=0.05)
    pj = (cA * 2.2e5 + (cA + 2 * cB) * 1.2e5) / (2 * cA + 2 * cB)
    pf = f.get_value("fracture_liquid_pressure")
    g = s.grid
    near = np.flatnonzero(np.isfinite(pf) & (np.linalg.norm(g.facet_centroid[:, :2] - 0.05,
                                                            axis=1) < 0.006))
    assert near.size
    assert np.mean(pf[near]) - 1.2e5 == pytest.approx(pj - 1.2e5, rel=0.05)


@pytest.mark.slow
def test_leak_off_from_a_fracture_held_at_a_pressure():
    """A fracture held at p0 + Δp in a saturated matrix at p0: the mass the matrix
    gains is 1-D diffusion from a plane, ``2 A φ ρ c Δp √(D t / π)`` on each side,
    ``D = k / (μ φ c)`` with c the water's compressibility, within 3 %."""
    def edit(data):
        _only_fracture_a(data)
        data["grid"]["sample"]["size"] = [0.1, 0.03, 0.03]
        data.pop("probes")
        held = {"type": "fixed", "liquid_pressure": 3.0e5, "cells": "fracture"}
        data["flow"]["boundaries"] = {f"held_{s}": {**held, "surface": s}
                                      for s in ("ymin", "ymax", "zmin", "zmax")}

    p0, dp, phi, k, t = 2.0e5, 1.0e5, 0.2, 1.0e-18, 16.0
    s = prepare(_case(["grid.l_m=0.003", f"flow.material.permeability={k}",
                       f"flow.material.porosity={phi}", "flow.fractures.aperture=1.0e-3",
                       f"flow.initial.liquid_pressure={p0}",
                       "flow.time_stepping.initial=0.001",
                       "flow.time_stepping.maximum=0.1"], edit))
    f = s.flow
    n = s.grid.n_nodes
    V = f.conn.volume[:n]
    m0 = V @ f.stepper.m[:n, 0]
    f.update(t)
    gained = V @ f.stepper.m[:n, 0] - m0
    rho0 = float(pr.liquid_density(p0, 298.15))
    c = (float(pr.liquid_density(p0 + dp, 298.15)) / rho0 - 1) / dp
    D = k / (MU * phi * c)
    exact = 2 * (2 * 0.03 * 0.03 * phi * rho0 * c * dp * np.sqrt(D * t / np.pi))  # 2 sides
    assert 2 * np.sqrt(D * t) < 0.05         # the front stays clear of the end walls
    pf = f.get_value("fracture_liquid_pressure")
    assert np.nanmin(pf) > p0 + 0.99 * dp     # the fracture is held
    assert gained == pytest.approx(exact, rel=0.03)


def test_growing_network_conserves_mass_and_reaches_the_dfn_solution():
    """Fracture cells added mid-run (``flow.fractures.facets: cracks``, then
    ``set_fractures``): the mass is the same just before and after each change, the
    balance holds to 1e-8 through the run, a new cell starts empty and fills, and the
    steady state equals that of the network present from the start."""
    over = ["grid.l_m=0.01", "flow.fractures.facets=cracks"]
    s = prepare(_case(over))
    f, g = s.flow, s.grid
    A = np.flatnonzero(g.fracture == 0)
    both = np.flatnonzero(g.fracture >= 0)
    assert f.fracture_apertures() is None and np.isnan(f.get_value("fracture_liquid_pressure")).all()
    f.update(10.0)
    m0 = f.mass()
    f.set_fractures(A, 0.5e-4)                   # fracture A opens
    assert f.mass() == pytest.approx(m0, rel=1e-14)
    assert np.all(f.stepper.m[g.n_nodes:] == 0)  # new cells start empty
    f.update(10.0)
    assert f.get_value("fracture_saturation")[A].min() > 0.99
    m1 = f.mass()
    c = g.facet_centroid[both]                   # the case's aperture expression
    aperture = np.where(abs(c[:, 0] - 0.05) < abs(c[:, 1] - 0.05), 1e-4, 0.8e-4)
    f.set_fractures(both, aperture)              # A widens, B opens
    assert f.mass() == pytest.approx(m1, rel=1e-14)
    f.update(100.0)
    assert abs(f.mass_balance_error()[0]) < 1e-8
    ref = _steady(prepare(load_case(CASES / "dfn_flow.yaml", ["grid.l_m=0.01"])))
    for b in ("inlet", "out_ymax", "out_xmin", "out_xmax"):
        assert float(f.get_value(f"rate_{b}_water")) == pytest.approx(
            float(ref.get_value(f"rate_{b}_water")), rel=1e-6)


#: saturated water in a Richards flow, the permeability left to fill in
WATER = """
  model: richards
  material: {porosity: 0.1, permeability: PERM}
  gravity: 0.0
  capillary_pressure: {model: van_genuchten, P0: 1.0e5, lambda: 0.5}
  relative_permeability: {model: power_law, n_l: 1}
  initial: {liquid_pressure: 2.0e5}
"""

GROWING = """
grid:
  type: voronoi
  sample: {shape: box, size: [0.05, 0.1]}
  l_m: 0.005
  seed: 1
time: {end: 200.0, step: 10.0, output_interval: 50.0}
flow:""" + WATER.replace("PERM", "1.0e-16") + """  fractures: {facets: cracks}
  boundaries:
    sides: {surface: side, type: fixed, liquid_pressure: 2.0e5, cells: fracture}
mechanics:
  model: rbsn
  material:
    youngs_modulus: 30.0e9
    tensile_strength: "3.0e6 * (1 - 0.25 * exp(-((y - 0.05) / 0.006)**2))"
    fracture_energy: 100.0
  supports:
    base: {surface: bottom}
    top: {surface: top, fix: [ux, uy, rz], displacement: {uy: "1.0e-6 * t"}}
coupling:
  crack_flow: {opening: 1.0e-6}
"""


@pytest.mark.slow
def test_a_crack_opening_mid_run_creates_fracture_cells(tmp_path):
    """The 2-D tension prism with water in its pores, the crack's ends on the sides
    held at the pore pressure: as the crack crosses the prism its facets get fracture
    cells (aperture = crack opening) during the run; the mass is the same just before
    and after every change, and the balance holds to 1e-8."""
    from coupler import run
    from coupler.runner import coupled_step

    s = prepare(load_text(GROWING))
    f, m = s.flow, s.mechanics
    jumps = []
    grow = f.set_fractures

    def recorded(elements, aperture, **storage):
        before = f.mass()
        grow(elements, aperture, **storage)
        jumps.append(abs(f.mass()[0] / before[0] - 1))
    f.set_fractures = recorded
    assert f.fracture_apertures() is None        # no crack, no fracture cell
    counts = []
    for _ in range(20):
        coupled_step(s, 10.0)
        cells = f.fracture_apertures()
        counts.append(0 if cells is None else cells[0].size)
    assert counts[-1] > 5 and np.all(np.diff(counts) >= 0), counts
    assert jumps and max(jumps) < 1e-14
    w = m.get_value("crack_opening")
    facets, aperture = f.fracture_apertures()
    assert set(np.flatnonzero(w > 1e-6)) <= set(facets.tolist())
    np.testing.assert_allclose(aperture, np.maximum(w[facets], 1e-6), rtol=1e-12)
    assert abs(f.mass_balance_error()[0]) < 1e-8
    # the same through the runner: fracture variables in the results, NaN off the crack
    assert run(load_text(GROWING), tmp_path / "g.nc").status == "completed"
    from coupler.results import open_results

    ds = open_results(tmp_path / "g.nc")
    b = ds["fracture_aperture"].values
    assert np.isnan(b[0]).all() and np.isfinite(b[-1]).sum() == counts[-1]


SLIT = """
grid:
  type: voronoi
  sample: {{shape: box, size: [0.24, 0.24]}}
  l_m: {l_m}
  seed: 4
  fractures:
    slit: {{type: segment, a: [0.09, 0.12], b: [0.15, 0.12]}}
time: {{end: 1.0, step: 1.0}}
flow:
  model: prescribed
  fields: {{saturation: 1.0, liquid_pressure: 1.0e5, gas_pressure: 1.0e5}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: 1.0e9, dfn_strength: 0.0}}
  supports:
    base: {{surface: bottom}}
"""


def test_fracture_pressure_opens_the_crack_as_sneddon():
    """Two-way: fluid at p in an open slit of half-length a = 30 mm (a DFN fracture with
    dfn_strength 0) pushes its faces apart; the crack volume is Sneddon's
    2π p a² / E' (ν = 0 for the lattice with β = 1) within the finite plate's
    compliance: at a/W = 1/8 the plate adds about 8 % (K ∝ √sec(πa/W)), so
    1.0 ≤ V / V_Sneddon ≤ 1.15 on two node densities; no pressure, no opening."""
    a, p, E = 0.03, 1.0e6, 1.0e9
    for l_m in (0.004, 0.0025):
        s = prepare(load_text(SLIT.format(l_m=l_m)))
        m, g = s.mechanics, s.grid
        slit = np.flatnonzero(g.fracture >= 0)
        assert np.all(m.get_value("damage")[slit] == 1.0)       # open from the start
        m.update(1.0)
        assert np.abs(m.get_value("crack_opening")).max() == 0.0
        pf = np.full(g.n_elements, np.nan)
        pf[slit] = 1.0e5 + p                                    # gauge: 1e5 Pa pores
        m.set_value("fracture_liquid_pressure", pf)
        m.update(1.0)
        w = m.get_value("crack_opening")
        V = float(np.sum(w[slit] * g.area[slit]))
        assert 1.0 <= V / (2 * np.pi * p * a * a / E) <= 1.15, (l_m, V)
        assert np.abs(w[np.setdiff1d(np.arange(g.n_elements), slit)]).max() == 0.0


def test_fluid_push_is_not_a_force_of_the_solid():
    """The fluid's push on the faces of a fracture facet is not carried by the solid:
    the crack opening of an open (fully broken) slit facet is the jump of its faces'
    displacements, exactly, with no elastic share of the push."""
    s = prepare(load_text(SLIT.format(l_m=0.006)))
    m, g = s.mechanics, s.grid
    slit = np.flatnonzero(g.fracture >= 0)
    m.update(1.0)
    pf = np.full(g.n_elements, np.nan)
    pf[slit] = 1.0e5 + 1.0e6
    m.set_value("fracture_liquid_pressure", pf)
    m.update(1.0)
    jump = m.normal_strain()[slit] * g.length[slit]
    np.testing.assert_allclose(m.get_value("crack_opening")[slit], np.maximum(jump, 0.0),
                               rtol=1e-12, atol=1e-12 * jump.max())


def test_an_unfilled_fracture_cell_pushes_with_its_gas():
    """A fracture cell that an opening crack has not yet filled (saturation 0.2, liquid
    suction 1.5 MPa) pushes its faces with the pore-pressure rule of its phases (Eq. 6,
    the larger of the two): exactly as a cell of liquid at that gas pressure, not with
    the suction that would pull the crack shut."""
    s = prepare(load_text(SLIT.format(l_m=0.006)))
    m, g = s.mechanics, s.grid
    slit = np.flatnonzero(g.fracture >= 0)
    m.update(1.0)
    u0 = m.checkpoint()
    pf = np.full(g.n_elements, np.nan)
    pf[slit] = 1.0e5 + 3.0e5
    m.set_value("fracture_liquid_pressure", pf)
    m.update(1.0)
    saturated = m.get_value("crack_opening")[slit]
    m.restore(u0)
    pl, pg, S = (np.full(g.n_elements, np.nan) for _ in range(3))
    pl[slit], pg[slit], S[slit] = 1.0e5 - 1.5e6, 1.0e5 + 3.0e5, 0.2
    m.set_value("fracture_liquid_pressure", pl)
    m.set_value("fracture_gas_pressure", pg)
    m.set_value("fracture_saturation", S)
    m.update(1.0)
    assert saturated.max() > 0.0
    np.testing.assert_allclose(m.get_value("crack_opening")[slit], saturated, rtol=1e-10,
                               atol=1e-12 * saturated.max())


def test_fracture_pressure_reaches_the_lattice_through_the_coupler():
    """Injection into the open slit's fracture cells: after a coupling step the lattice
    holds the flow's fracture pressures on the slit facets, and the slit opens."""
    from coupler.runner import coupled_step

    text = SLIT.format(l_m=0.006).replace("""flow:
  model: prescribed
  fields: {saturation: 1.0, liquid_pressure: 1.0e5, gas_pressure: 1.0e5}""", "flow:"
        + WATER.replace("PERM", "1.0e-20") + """  fractures: {facets: dfn, aperture: 1.0e-5}
  sources:
    well: {position: [0.12, 0.12], rate: 1.0e-7}""")
    s = prepare(load_text(text))
    coupled_step(s, 1.0)
    g = s.grid
    slit = np.flatnonzero(g.fracture >= 0)
    pf = s.flow.get_value("fracture_liquid_pressure")
    assert pf[slit].max() > 2.0e5 + 1e3                 # the injection raised it
    np.testing.assert_array_equal(s.mechanics.get_value("fracture_liquid_pressure")[slit],
                                  pf[slit])
    assert s.mechanics.get_value("crack_opening")[slit].max() > 0.0


def test_fracture_cell_storage_follows_the_given_compliance():
    """Fracture cells whose aperture widens with pressure, ``b + s (P − P_ref)``
    (``set_fractures(compliance=s)``): water injected into a closed slit in an
    impermeable block raises its pressure by exactly what the widened slit and the
    compressed water hold, ``Q t = Σ A ((b + s Δp) ρ(P) − b ρ(P_ref))``."""
    from scipy.optimize import brentq

    text = SLIT.format(l_m=0.006).split("flow:")[0] + "flow:" + WATER.replace(
        "PERM", "1.0e-24") + """  fractures: {facets: dfn, aperture: 1.0e-5}
  sources:
    well: {position: [0.12, 0.12], cells: fracture, rate: 2.0e-6}
"""
    s = prepare(load_text(text))
    f = s.flow
    fc, n = f.fractures, s.grid.n_nodes
    area = f.flow_grid.volume[n:] / fc.aperture
    s_c, p0 = 1.0e-11, 2.0e5
    f.set_fractures(fc.element, fc.aperture, compliance=s_c, reference_pressure=p0)
    f.update(20.0)
    P = f.eq.output(f._props, "liquid_pressure")[n:]
    assert np.ptp(P) < 1e-2 * (P.max() - p0)                  # one pressure: it conducts
    rho = pr.liquid_density
    held = np.sum(area * ((fc.aperture + s_c * (P - p0)) * rho(P, 298.15)
                          - fc.aperture * rho(p0, 298.15)))
    assert abs(held / (2.0e-6 * 20.0) - 1) < 1e-5            # leak-off: 1e-24 m2 matrix
    # and the mean rise is the one a uniform pressure would have
    dp = brentq(lambda d: float(np.sum(area * ((fc.aperture + s_c * d) * rho(p0 + d, 298.15)
                                               - fc.aperture * rho(p0, 298.15))))
                - 2.0e-6 * 20.0, 0.0, 1e8)
    assert abs(P.mean() - p0 - dp) < 1e-3 * dp, (P.mean() - p0, dp)
    assert abs(f.mass_balance_error()[0]) < 1e-10


def test_lattice_crack_compliance_is_its_response_and_sneddon():
    """``crack_compliance`` of an open slit is the lattice's own linear response (the
    opening per pascal of a pressure raised on every slit facet, to 1e-8) and sums to
    Sneddon's dV/dp = 2π a²/E' within the finite plate's 0–15 %; it reports the
    pressure each facet carried."""
    a, E, p = 0.03, 1.0e9, 1.0e5
    s = prepare(load_text(SLIT.format(l_m=0.004)))
    m, g = s.mechanics, s.grid
    slit = np.flatnonzero(g.fracture >= 0)
    dwdp, p_seen = m.crack_compliance(slit)           # before any update: no load
    np.testing.assert_allclose(p_seen, 1.0e5)         # the reference pore pressure
    m.update(1.0)
    pf = np.full(g.n_elements, np.nan)
    pf[slit] = 1.0e5 + p
    m.set_value("fracture_liquid_pressure", pf)
    m.update(1.0)
    w = m.get_value("crack_opening")[slit]
    np.testing.assert_allclose(dwdp * p, w, rtol=1e-8, atol=1e-8 * w.max())
    ratio = float(np.sum(g.area[slit] * dwdp)) / (2 * np.pi * a * a / E)
    assert 1.0 <= ratio <= 1.15, ratio
    np.testing.assert_allclose(m.crack_compliance(slit)[1], 1.0e5 + p)


def test_fluid_keeps_its_volume_through_fracture_events():
    """``mechanics.fracture_fluid: volume``: a slit pressurised past its strength in one
    step cracks on; through every event the fluid keeps its volume, so the step ends at
    a lower pressure than the flow gave, and that end state is the lattice's elastic
    state under that pressure (a second update holding it changes nothing). With
    ``pressure`` the fluid keeps the flow's pressure and the crack opens wider."""
    text = SLIT.format(l_m=0.004).replace(
        "youngs_modulus: 1.0e9,", "youngs_modulus: 1.0e10, tensile_strength: 1.0e6, "
                                  "fracture_energy: 1.0,")
    volumes, ends = {}, {}
    for mode in ("volume", "pressure"):
        s = prepare(load_text(text, [f"mechanics.fracture_fluid={mode}"]))
        m, g = s.mechanics, s.grid
        slit = np.flatnonzero(g.fracture >= 0)
        m.update(1.0)
        pf = np.full(g.n_elements, np.nan)
        pf[slit] = 1.0e5 + 4.0e5              # past breakdown (LEFM 0.31 MPa)
        m.set_value("fracture_liquid_pressure", pf)
        rep = m.update(1.0)
        assert rep.broken_elements > 0
        end = m.crack_compliance(slit)[1]
        w = m.get_value("crack_opening")
        volumes[mode] = float(np.sum(g.area[slit] * w[slit]))
        ends[mode] = end[0]
        m.set_value("fracture_liquid_pressure", np.where(np.isfinite(pf), end[0], np.nan))
        assert m.update(1.0).broken_elements == 0
        np.testing.assert_allclose(m.get_value("crack_opening"), w, rtol=1e-9,
                                   atol=1e-9 * w.max())
    assert ends["pressure"] == 1.0e5 + 4.0e5
    assert ends["volume"] < ends["pressure"]
    assert volumes["volume"] < volumes["pressure"]


@pytest.mark.slow
def test_fluid_driven_crack_case(tmp_path):
    """cases/fluid_driven_crack.yaml at a uniform l_m = 5 mm (about 15 s): before
    breakdown the injection pressure rises as Q t / (ρ dV/dp) with the slit's compliance
    within the finite plate's 0–15 % of Sneddon's 2π a²/E', one pressure along the slit;
    no crack growth (a traction-free facet beyond the slit) before the LEFM breakdown
    pressure, nor a fall of pressure; then the crack grows, the pressure falls by more
    than 5 % from its peak, and the fracture cells hold the water injected (mass
    balance 1e-10)."""
    from coupler import run
    from coupler.post import fracture_series
    from coupler.results import open_results
    from lattice.analytic import lefm_breakdown_pressure, sneddon_compliance

    case = load_case(CASES / "fluid_driven_crack.yaml", ["grid.l_m=0.005"])
    setup = prepare(case)
    fl, n = setup.flow, setup.grid.n_nodes
    m_frac0 = fl.conn.volume[n:] @ fl.stepper.m[n:, 0]
    out = run(case, tmp_path / "fdc.nc", setup=setup)
    assert out.status == "completed", out.message
    ds = open_results(tmp_path / "fdc.nc")
    f = fracture_series(ds)
    t = ds["time"].values
    p0, Q, rho = 2.0e5, 3.9e-6, float(pr.liquid_density(2.0e5, 298.15))
    a, E, W = 0.0375, 1.0e10, 0.3
    p = f["pressure"] - p0
    broken = (ds["damage"].values >= 1.0).sum(axis=1)   # the slit's and the crack's
    before = (t >= 10.0) & (t <= 100.0) & (f["cells"] == f["cells"][0])
    assert before.sum() >= 40
    ratio = Q * t[before] / (rho * p[before]) / sneddon_compliance(a, E)
    assert np.all((ratio > 1.0) & (ratio < 1.15)), ratio
    spread = f["pressure"][before] - f["pressure_min"][before]
    assert spread.max() < 0.01 * p[before].max(), spread.max()      # one pressure
    grown = np.flatnonzero(broken > broken[0])
    assert grown.size and p[grown[0] - 1] > lefm_breakdown_pressure(a, E, 2.0, W)
    drop = 1.0 - p[1:] / np.maximum.accumulate(p[1:])  # breakdown: the pressure falls
    t1 = t[1:]
    assert drop[t1 > t[grown[0]]].max() > 0.05 and drop[t1 <= t[grown[0]] - 2.0].max() < 1e-9
    assert f["extent"][-1] > 2 * a + 0.01
    # the water is in the crack: what the fracture cells gained vs what was injected
    gained = fl.conn.volume[n:] @ fl.stepper.m[n:, 0] - m_frac0
    assert 0.98 < gained / (Q * t[-1]) <= 1.0 + 1e-9       # the rest: leak-off
    assert abs(float(ds["mass_balance_error_water"].values[-1])) < 1e-10


@pytest.mark.slow
def test_fluid_driven_crack_breaks_down_at_the_classical_estimates(tmp_path):
    """The case as it stands (nodes 0.7 mm on the crack's line, about 100 s to 150 s):
    the breakdown (peak) pressure is within 15 % of the LEFM estimate and of the
    cohesive-crack one (the lattice's linear softening, the fluid where the crack
    opened past coupling.crack_flow.opening), and above both; the crack grows (a
    traction-free facet beyond the slit) only once the pressure has passed them and
    within 5 % of the peak; the fracture cells carry the injection pressure (one
    pressure, within 1 %, until process-zone facets get cells; at the peak 95 % of the
    cells within 2 % of it: the rest are process-zone cells that the fluid has not
    reached yet)."""
    from coupler import run
    from coupler.post import fracture_series
    from coupler.results import open_results
    from lattice.analytic import (cohesive_breakdown_pressure, feddersen_factor,
                                  lefm_breakdown_pressure)

    keep = "[damage, fracture_liquid_pressure, fracture_saturation, fracture_aperture]"
    case = load_case(CASES / "fluid_driven_crack.yaml",
                     ["time.end=150.0", f"output.variables={keep}"])
    out = run(case, tmp_path / "fdc.nc")
    assert out.status == "completed", out.message
    ds = open_results(tmp_path / "fdc.nc")
    f = fracture_series(ds)
    a, E, W, f_t, G_F = 0.0375, 1.0e10, 0.3, 2.0e6, 2.0
    p = f["pressure"] - 2.0e5
    k = int(np.argmax(p))
    lefm = lefm_breakdown_pressure(a, E, G_F, W)
    cohesive = cohesive_breakdown_pressure(
        a, E, f_t, G_F, fill_opening=2.0e-7, F=feddersen_factor(a, W))[0]
    assert 1.0 < p[k] / lefm < 1.15, p[k] / lefm
    assert 1.0 < p[k] / cohesive < 1.15, p[k] / cohesive
    assert k < p.size - 3 and p[-1] < 0.98 * p[k]          # a peak, then the fall
    broken = (ds["damage"].values >= 1.0).sum(axis=1)
    first = int(np.flatnonzero(broken > broken[0])[0])
    assert p[first - 1] > max(lefm, cohesive) and p[first - 1] > 0.95 * p[k]
    before = slice(5, int(np.flatnonzero(f["cells"] > f["cells"][0])[0]))
    spread = (f["pressure"] - f["pressure_min"])[before]
    assert spread.max() < 0.01 * p[before].max()
    pf = ds["fracture_liquid_pressure"].values[k]
    pf = pf[np.isfinite(pf)] - 2.0e5
    assert np.mean(np.abs(pf - p[k]) < 0.02 * p[k]) >= 0.95
