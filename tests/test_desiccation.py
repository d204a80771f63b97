"""Desiccation cracking (seed §4): the three disk cases at a reduced size, and their
compliant-base variant.

A laterally restrained layer with ν = 0 (the RBSN with β1 = β2 = 1 is a ν = 0 continuum
under uniform strain) carries the in-plane stress σ(S) = α_s ∫_S^1 E(s) ds of the
incremental eigenstrain (Eq. 11) while its saturation stays uniform through the
thickness; cracking starts where σ(S*) = f_t(S*). With the case files' E(S) and f_t(S)
that is the root of a quadratic, S* = 0.9213. The drying rate is Eq. 15's
J_v = D_v C_sat (1 − RH)/δ while the surface stays wet, so initiation comes at
t* ≈ φ ρ_w H (1 − S*)/J_v.

The cases (``desiccation_{16,8,4}mm``) hold a sheet of nodes 0.1 mm above the base, on
which the soil slides above τ_y: from a free edge or a crack its stress builds back over
L_s = σ h / τ_y, and on the reduced 100 mm disk τ_y × 112.5 / 50 keeps as many L_s
across as on the full one. The variant ``desiccation_{16,8,4}mm_compliant`` holds the
volume nodes below l_m / 2 through a compliant layer (k_i) whose transfer length
λ = √(E h / k_i) is tens of millimetres: on the reduced disk its restrained-layer checks
run with the base held rigidly (``interface_stiffness: null``), and the compliant base
with k_i × (112.5 / 50)².
"""
import numpy as np
import pytest

from coupler import load_case, run
from coupler.results import open_results
from flow import properties as pr
from tests.conftest import CASES

ALPHA_S, PHI = 0.358, 0.45


def _s_star() -> float:
    # α_s ∫_S^1 E ds = f_t(S), u = 1 − S ≤ 0.1: E = 2.4 (0.2 + 1.5 u) MPa,
    # f_t = 12 + 70 u kPa  ->  α_s 2.4e6 (0.2 u + 0.75 u²) = 12e3 + 70e3 u
    a, b, c = ALPHA_S * 2.4e6 * 0.75, ALPHA_S * 2.4e6 * 0.2 - 70e3, -12e3
    return 1.0 - (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)


def _evaporation_rate() -> float:
    T = 295.15
    c_sat = pr.saturated_vapour_pressure(T) * pr.M_WATER / (pr.R * T)
    return 2.83e-5 * c_sat * (1 - 0.757) / 0.37


def _run(tmp_path, thickness: str, radius: float, *extra):
    case = load_case(CASES / f"desiccation_{thickness}.yaml",
                     [f"grid.sample.radius={radius}", *extra])
    out = tmp_path / f"d{thickness}.nc"
    outcome = run(case, out)
    assert outcome.status == "completed", outcome.message
    return open_results(out), case


RIGID = "mechanics.supports.base.interface_stiffness=null"
_K_I = float(load_case(CASES / "desiccation_16mm_compliant.yaml").config["mechanics"]
             ["supports"]["base"]["interface_stiffness"])
SCALED = f"mechanics.supports.base.interface_stiffness={_K_I * (0.1125 / 0.05) ** 2}"


@pytest.fixture(scope="module")
def disk16(tmp_path_factory):
    """The 16 mm compliant-base variant on a 100 mm disk, the base held rigidly."""
    return _run(tmp_path_factory.mktemp("d16"), "16mm_compliant", 0.05, "time.end=2.0e6",
                RIGID)


@pytest.fixture(scope="module")
def disk16_compliant(tmp_path_factory):
    """The 16 mm compliant-base variant on a 100 mm disk, its base scaled to the disk."""
    return _run(tmp_path_factory.mktemp("d16c"), "16mm_compliant", 0.05, SCALED)


@pytest.mark.slow
def test_initiation_matches_the_restrained_layer_criterion(disk16):
    ds, case = disk16
    s_star = _s_star()
    assert abs(float(ds.saturation_at_initiation) - s_star) < 0.003
    H = 0.016
    t_star = PHI * 997.8 * H * (1 - float(ds.saturation_at_initiation)) / _evaporation_rate()
    assert float(ds.crack_initiation_time) == pytest.approx(t_star, rel=0.03)
    # vertical shrinkage: free, α_s (1 − S) in the layer; measured between the node
    # layers, whose held bottom nodes sit at random heights, it comes out lower
    free = ALPHA_S * (1 - float(ds.saturation_at_initiation))
    assert 0.75 * free < float(ds.vertical_strain_at_initiation) < 1.0 * free


@pytest.mark.parametrize("which", ["rigid", "compliant"])
@pytest.mark.slow
def test_cracks_bound_islands(disk16, disk16_compliant, which):
    ds, _ = disk16 if which == "rigid" else disk16_compliant
    assert float(ds.crack_network_fraction) >= 0.8
    assert int(ds.crack_triple_junctions) > 0
    assert 0.01 < float(ds.mean_crack_spacing) < 0.1
    assert ds["crack_plan"].values.any()


def test_compliant_base_widens_the_islands(disk16, disk16_compliant):
    """A base that holds the layer less firmly lets the stress build up again over a
    longer distance from each crack, so the islands are wider (Groisman and Kaplan
    1994, cited by the seed): clearly wider (1.9× on the reduced disk, here at least
    1.5×); and as the layer is held less, it cracks later, when drier."""
    rigid, compliant = disk16[0], disk16_compliant[0]
    assert float(compliant.mean_crack_spacing) > 1.5 * float(rigid.mean_crack_spacing)
    assert (float(compliant.saturation_at_initiation)
            < float(rigid.saturation_at_initiation) - 0.01)


@pytest.mark.parametrize("thickness", ["8mm", "4mm"])
@pytest.mark.slow
def test_thinner_compliant_disks_predict_the_trends(disk16, thickness, tmp_path):
    """The 8 and 4 mm compliant-base variants, unchanged but for the disk size and, as
    for the 16 mm reference, the rigidly held base: initiation at the same saturation (so its time
    scales with the thickness: 1.5–2.5× per doubling), the same vertical strain within
    15 %, smaller crack spacing. (The full disks on their compliant base: the README's
    table and benchmarks/results/desiccation_compliant.json.)"""
    ref, _ = disk16
    ds, _ = _run(tmp_path, f"{thickness}_compliant", 0.05, RIGID)
    ratio = 2.0 if thickness == "8mm" else 4.0
    t16, t = float(ref.crack_initiation_time), float(ds.crack_initiation_time)
    assert 1.5 ** np.log2(ratio) <= t16 / t <= 2.5 ** np.log2(ratio)
    assert float(ds.vertical_strain_at_initiation) == pytest.approx(
        float(ref.vertical_strain_at_initiation), rel=0.15)
    assert float(ds.mean_crack_spacing) < float(ref.mean_crack_spacing)


# The cases: the disk held as the seed states it (a sheet of nodes 0.1 mm above the
# base), on which the soil slides above τ_y: from a free edge or a crack its stress
# builds back over L_s = σ h / τ_y. On the reduced disk τ_y × 112.5 / 50 keeps as many
# L_s across.
_TAU = float(load_case(CASES / "desiccation_16mm.yaml").config["mechanics"]
             ["supports"]["base"]["interface_yield"])
SLIDING = f"mechanics.supports.base.interface_yield={_TAU * 0.1125 / 0.05}"


@pytest.fixture(scope="module")
def sheet16(tmp_path_factory):
    """The 16 mm case on a 100 mm disk, its sheet held rigidly (no sliding)."""
    return _run(tmp_path_factory.mktemp("s16"), "16mm", 0.05, "time.end=2.0e6",
                "mechanics.supports.base.interface_yield=null")


@pytest.fixture(scope="module")
def sliding16(tmp_path_factory):
    """The 16 mm case on a 100 mm disk, τ_y scaled to the disk."""
    return _run(tmp_path_factory.mktemp("l16"), "16mm", 0.05, SLIDING)


@pytest.mark.slow
def test_sheet_held_rigidly_meets_the_criterion(sheet16):
    """Held by its sheet 0.1 mm up, the layer is restrained all through its thickness:
    it cracks at S* (within 0.003) and shrinks vertically by nearly the free α_s (1 − S)
    (0.9–1.0 of it)."""
    ds, _ = sheet16
    assert abs(float(ds.saturation_at_initiation) - _s_star()) < 0.003
    free = ALPHA_S * (1 - float(ds.saturation_at_initiation))
    assert 0.9 * free < float(ds.vertical_strain_at_initiation) < 1.0 * free


@pytest.mark.slow
def test_sliding_base_holds_the_centre(sheet16, sliding16):
    """Sliding above τ_y, the layer builds its stress from the rim over L_s (about
    24 mm at f_t here, with τ_y scaled to the reduced disk), less than the radius: the
    centre is held as firmly as on the rigid sheet, so the disk cracks at the same
    saturation (within 0.005), into islands. (That sliding widens the islands shows
    on the full disks: 108 mm against 34 mm; the reduced disk is two islands across
    either way: README, desiccation section.)"""
    rigid, sliding = sheet16[0], sliding16[0]
    assert float(sliding.saturation_at_initiation) == pytest.approx(
        float(rigid.saturation_at_initiation), abs=0.005)
    assert float(sliding.crack_network_fraction) >= 0.8
    assert int(sliding.crack_triple_junctions) > 0


@pytest.mark.parametrize("thickness", ["8mm", "4mm"])
@pytest.mark.slow
def test_thinner_disks_predict_the_trends(sliding16, thickness, tmp_path):
    """The 8 and 4 mm cases (``desiccation_8mm``, ``_4mm``: the 16 mm file but for
    thickness, node spacing and times), on the
    reduced disk with τ_y scaled as for the 16 mm reference: the centre is held firmly,
    so each cracks at the restrained-layer criterion S* (within 0.005), its time
    scales with the thickness (1.5–2.5× per doubling) and its vertical strain is the
    16 mm disk's within 15 %. The 8 mm disk runs through its cracking: narrower islands
    than the 16 mm disk's, one network; the 4 mm one stops at its first crack
    (``post.stop_at_initiation``: its cascade is the long part)."""
    ref, _ = sliding16
    stop = ["post.stop_at_initiation=true"] if thickness == "4mm" else []
    ds, _ = _run(tmp_path, thickness, 0.05, SLIDING, *stop)
    assert abs(float(ds.saturation_at_initiation) - _s_star()) < 0.005
    ratio = 2.0 if thickness == "8mm" else 4.0
    t16, t = float(ref.crack_initiation_time), float(ds.crack_initiation_time)
    assert 1.5 ** np.log2(ratio) <= t16 / t <= 2.5 ** np.log2(ratio)
    assert float(ds.vertical_strain_at_initiation) == pytest.approx(
        float(ref.vertical_strain_at_initiation), rel=0.15)
    if not stop:
        assert float(ds.mean_crack_spacing) < 0.75 * float(ref.mean_crack_spacing)
        assert float(ds.crack_network_fraction) >= 0.8
        assert int(ds.crack_triple_junctions) > 0


@pytest.mark.parametrize("base", ["sliding", "compliant"])
@pytest.mark.slow
def test_column_flow_matches_full_flow(base, request, tmp_path):
    """Flow on a 1-D column mapped by depth against two-phase flow on the 3-D Voronoi
    grid itself, on the reduced 16 mm disk (the cases' sliding sheet, τ_y scaled, and the
    compliant-base variant, k_i scaled): drying is laterally uniform, so initiation
    agrees within 2 % and the spacing within 5 %."""
    fixture, case, hold = {"sliding": ("sliding16", "16mm", SLIDING),
                           "compliant": ("disk16_compliant", "16mm_compliant", SCALED)}[base]
    col, _ = request.getfixturevalue(fixture)
    full, _ = _run(tmp_path, case, 0.05, hold, "coupling.flow_column.cells=null")
    assert float(full.crack_initiation_time) == pytest.approx(
        float(col.crack_initiation_time), rel=0.02)
    assert float(full.mean_crack_spacing) == pytest.approx(
        float(col.mean_crack_spacing), rel=0.05)
