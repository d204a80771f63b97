"""Crack closure (``mechanics.crack_closure``): a crack whose faces meet carries
compression at the intact stiffness, and gives it up when it opens again."""
import numpy as np
import pytest

from coupler import load_case, prepare
from tests.conftest import CASES, StopAfterSteps, run_to_end

BACK = "1.0e-6 * min(t, 150) - 2.0e-6 * max(t - 150, 0)"   # [m] out to 1.5e-4, back to −7e-5


def _tension_then_compression(closure: bool, tmp_path):
    case = load_case(CASES / "uniaxial_tension_2d.yaml",
                     [f"mechanics.supports.top.displacement.uy={BACK}", "time.end=260",
                      f"mechanics.crack_closure={str(closure).lower()}"])
    setup = prepare(case)
    run_to_end(case, tmp_path / f"closure_{closure}.nc", setup=setup)
    path = np.array(setup.mechanics.path)
    return path[:, 1], path[:, 2], setup.mechanics


@pytest.mark.slow
def test_cracked_prism_regains_its_stiffness_in_compression(tmp_path):
    """The 2-D prism pulled until its crack crosses it (the load back to zero), then
    pushed back 0.7 × as far into compression: once the crack has closed, its
    stiffness is the intact prism's within 1 % (the slope of its first, elastic load
    step); with crack_closure false it carries nothing."""
    u, F, m = _tension_then_compression(True, tmp_path)
    first = np.flatnonzero(u > 0)[0]
    intact = F[first] / u[first]
    broken = m.get_value("damage") >= 1.0
    assert broken.any()
    assert abs(F[u.argmax()]) < 1e-6 * F.max()                 # cracked through
    compressed = u < -2.0e-5                                   # well past the closure
    slope = np.polyfit(u[compressed], F[compressed], 1)[0]
    assert slope == pytest.approx(intact, rel=0.01)
    assert m.statistics()["crack_closures"] > 0
    u0, F0, _ = _tension_then_compression(False, tmp_path)
    assert np.abs(F0[u0 < -2.0e-5]).max() < 1e-6 * F0.max()


@pytest.mark.slow
def test_closed_cracks_are_kept_through_a_restart(tmp_path):
    """Stopped between two steps while its cracks are closed (pushed back to −4e-5 m),
    the prism resumes from its restart file to the uninterrupted run's results to the
    last bit, the same closings and openings counted: the restart file holds which
    cracks are closed."""
    from coupler import restart, run
    from coupler.restart import restart_path
    from coupler.results import open_results

    overrides = [f"mechanics.supports.top.displacement.uy={BACK}", "time.end=260",
                 "mechanics.crack_closure=true"]
    full = prepare(load_case(CASES / "uniaxial_tension_2d.yaml", overrides))
    run_to_end(full.case, tmp_path / "full.nc", setup=full)
    part = prepare(load_case(CASES / "uniaxial_tension_2d.yaml", overrides))
    shows = StopAfterSteps(120)                                  # t = 240 s: u = −4e-5 m
    outcome = run(part.case, tmp_path / "part.nc", setup=part, progress=shows,
                  stop=shows.stop)
    assert outcome.status == "interrupted"
    held = restart.read(restart_path(tmp_path / "part.nc"))["mechanics"]
    assert held["closed"].any() and held["closures"] > 0
    again = prepare(load_case(CASES / "uniaxial_tension_2d.yaml", overrides))
    assert run(again.case, tmp_path / "part.nc", setup=again,
               resume=True).status == "completed"
    assert again.mechanics.events == full.mechanics.events
    assert (again.mechanics.statistics()["crack_closures"]
            == full.mechanics.statistics()["crack_closures"] > 0)
    a, b = open_results(tmp_path / "full.nc"), open_results(tmp_path / "part.nc")
    for name in a.data_vars:
        if a[name].dtype.kind == "f" and name != "wall_time":
            np.testing.assert_array_equal(b[name].values, a[name].values, err_msg=name)


# a bar held at both ends dried (S 0.9 → 0.8: it cracks through at its weakest section,
# x = 0.05 m) and wetted again (→ 0.95)
WETTED_BAR = """
grid: {type: regular, size: [0.1, 0.01], cells: [20, 2]}
time: {end: 160.0, step: 2.0}
flow:
  model: prescribed
  fields: {saturation: "0.9 - 1.0e-3 * min(t, 100) + 2.5e-3 * max(t - 100, 0)"}
mechanics:
  model: rbsn
  material:
    youngs_modulus: 1.0e6
    fracture_energy: 0.05
    tensile_strength: "1.0e3 * (1 + 0.5 * abs(x - 0.05) / 0.05)"
    teeth: 4
  coupling: {swelling_coefficient: 0.1}
  supports:
    left: {surface: xmin}
    right: {surface: xmax}
"""


def _across_the_crack(closure: bool, tmp_path):
    """(times [s], normal stress [Pa] of the elements crossing x = 0.05 m, their
    damage at the end)."""
    from coupler import load_text
    from coupler.results import open_results

    case = load_text(WETTED_BAR, [f"mechanics.crack_closure={str(closure).lower()}"])
    out = tmp_path / f"bar_{closure}.nc"
    run_to_end(case, out)
    with open_results(out) as r:
        x = r.facet_centroid.values[:, 0]
        across = np.abs(x - 0.05) < 1e-9
        return (r.time.values, r.normal_stress.values[:, across],
                r.damage.values[-1, across])


def test_a_crack_closes_on_wetting_and_carries_the_swelling_pressure(tmp_path):
    """Dried, the bar cracks through (its free pieces shrink, the crack opens
    α ΔS L); wetted, the crack closes when S is back at 0.9 (t = 140 s), and beyond
    it the bar carries the restrained swelling stress −E α (S − 0.9) across the crack,
    as an intact bar does: −5 kPa at S = 0.95. Without closure, nothing."""
    E, alpha = 1.0e6, 0.1
    t, sn, damage = _across_the_crack(True, tmp_path)
    assert damage.size == 2 and np.all(damage == 1.0)            # broken through
    S = 0.9 - 1.0e-3 * np.minimum(t, 100) + 2.5e-3 * np.maximum(t - 100, 0)
    open_ = (t > 60) & (t < 140)                                 # cracked, not closed
    assert np.abs(sn[open_]).max() < 1e-9 * E * alpha * 0.05
    closed = t > 140
    expected = -E * alpha * (S[closed] - 0.9)
    np.testing.assert_allclose(sn[closed], np.repeat(expected[:, None], 2, 1), rtol=1e-6)
    t0, sn0, _ = _across_the_crack(False, tmp_path)
    assert np.abs(sn0[t0 > 60]).max() < 1e-9 * E * alpha * 0.05
