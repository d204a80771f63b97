"""Sliding bases as frictional contacts (``interface_yield`` c, ``interface_friction`` μ):
a block pressed onto its base and sheared slides at ``(c + μ σ_n) A``, sticks when the
shear turns back and slides the other way at the same force (the Coulomb law, exactly,
but for the hardening η = 1e-6 that keeps a sliding piece from being a mechanism)."""
import numpy as np
import pytest

from coupler import CaseError, load_text, prepare
from lattice.friction import HARDENING
from tests.conftest import StopAfterSteps, run_to_end

W, H = 0.02, 0.004            # [m] the block's side and height
C = 2000.0                    # [Pa] cohesion
#: [m] the top's shear displacement: out to 2e-5 and back to −2e-5
THERE_AND_BACK = "2.0e-6 * min(t, 10) - 2.0e-6 * max(t - 10, 0)"

BLOCK = """
grid: {{type: regular, size: [{W}, {W}, {H}], cells: [4, 4, 2]}}
time: {{end: 30, step: 0.5}}
flow: {{model: prescribed}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: 1.0e6}}
  supports:
    base: {{{where}, bond: unbreakable, interface_yield: {c},
            interface_law: coulomb{friction}}}
    top: {{surface: top, fix: [ux, rx, ry, rz], displacement: {{ux: "{ux}"}}}}
  loads:
    press: {{surface: top, traction: {{uz: "-{p}"}}}}
  load_support: top
"""


#: the base's nodes, with the contact at its elements or at its nodes
AT = {"elements": 'nodes: "z < 0.002"',
      "nodes": "surface: bottom, interface_contact: nodes"}


def _block(contact="elements", **keys) -> str:
    return BLOCK.format(W=W, H=H, where=AT[contact], **keys)


def _sheared_block(mu: float, p: float, tmp_path, contact="elements"):
    """(top displacement [m], shear load [N]) of every solve, and the component."""
    friction = f", interface_friction: {mu}" if mu else ""
    setup = prepare(load_text(_block(contact, c=C, friction=friction, p=p,
                                     ux=THERE_AND_BACK)))
    run_to_end(setup.case, tmp_path / f"block_{mu}_{p}.nc", setup=setup)
    path = np.array(setup.mechanics.path)
    return path[:, 1], path[:, 2], setup.mechanics


@pytest.mark.parametrize("contact", ["elements", "nodes"])
@pytest.mark.parametrize("mu, p", [(0.0, 5.0e3), (0.5, 5.0e3), (0.5, 1.2e4)])
def test_a_pressed_block_slides_at_the_coulomb_force_and_back(mu, p, contact, tmp_path):
    """A block on a regular grid (its 16 base elements, or base nodes, alike) pressed
    by p and sheared to and fro: elastic up to F_y = (c + μ p) W² (each element, or
    node, slides at c A + μ |N|, A its plan area or its footprint, and the normal
    forces sum to p W²), the onset exactly there (the event is placed at the root of
    |τ| = τ_c); then F_y while it slides (to η); sticking when the shear turns back,
    it unloads with the elastic slope (the slip kept) down to −F_y, and slides back at
    −F_y. Tresca (μ = 0) does not feel p. At the nodes, the hold's ground springs and
    their hardening are per unit of the node's own stiffness: the plateau is within
    1e-5 of F_y, the onset within 1e-9."""
    u, F, m = _sheared_block(mu, p, tmp_path, contact)
    Fy = (C + mu * p) * W * W
    first = np.flatnonzero(u > 0)[0]
    slope = F[first] / u[first]
    out = np.arange(u.size) <= u.argmax()
    onset = np.flatnonzero(out & (F >= Fy * (1 - 1e-9)))[0]
    # the ground springs' 1e3 stiffness ratio costs three digits
    assert F[onset] == pytest.approx(Fy, rel=1e-12 if contact == "elements" else 1e-9)
    elastic = out & (np.arange(u.size) < onset) & (u > 0)
    np.testing.assert_allclose(F[elastic], slope * u[elastic], rtol=1e-9)
    plateau = 10 * HARDENING if contact == "elements" else 1e-5
    assert F[out & (np.arange(u.size) >= onset)] == pytest.approx(Fy, rel=plateau)
    back = (np.arange(u.size) > u.argmax()) & (F > -Fy * (1 - 1e-6))
    turning = np.flatnonzero(back)
    assert turning.size > 5
    unload = np.polyfit(u[turning[1:]], F[turning[1:]], 1)[0]
    assert unload == pytest.approx(slope, rel=1e-6)
    assert F[-1] == pytest.approx(-Fy, rel=2 * plateau)
    stats = m.statistics()
    assert stats["contact_slips"] == 32 and stats["contact_sticks"] == 16


def test_a_block_on_a_compliant_base_at_its_nodes_yields_at_the_coulomb_force(tmp_path):
    """With ``interface_stiffness`` k_i the node contacts hold through springs
    k_i A_f instead of the stiff ones: the sheared block's elastic compliance grows by
    1/(k_i W²) (springs in series; W² the footprints of the base's nodes), less the
    stiff hold's own, 1/(10³ κ W²) with κ = 7.4e8 Pa/m the base's stiffness per unit
    area (1.4e-3 of the difference at k_i = 1e9 Pa/m), within 1e-9, and it still slides
    at c W², the onset within 1e-9."""
    k_i, p = 1.0e9, 5.0e3
    slopes, onsets = {}, {}
    for keys in ("", f", interface_stiffness: {k_i}"):
        setup = prepare(load_text(_block("nodes", c=C, friction=keys, p=p,
                                         ux=THERE_AND_BACK)))
        run_to_end(setup.case, tmp_path / f"compliant{bool(keys)}.nc", setup=setup)
        path = np.array(setup.mechanics.path)
        u, F = path[:, 1], path[:, 2]
        first = np.flatnonzero(u > 0)[0]
        slopes[keys] = F[first] / u[first]
        onsets[keys] = F[np.flatnonzero(F >= C * W * W * (1 - 1e-9))[0]]
    added = 1.0 / slopes[f", interface_stiffness: {k_i}"] - 1.0 / slopes[""]
    # κ: the normal springs E A/l of the base nodes' elements (each end's), per unit of
    # their footprints: 16 up (A = (W/4)², l = H/2), 24 among them, counted at both
    # ends (A = (W/4) (H/2), l = W/4)
    kappa = 1.0e6 * (16 * (W / 4) ** 2 / (H / 2) + 2 * 24 * (H / 2)) / W ** 2
    assert added * k_i * W * W == pytest.approx(1.0 - k_i / (1e3 * kappa), rel=1e-9)
    for F in onsets.values():
        assert F == pytest.approx(C * W * W, rel=1e-9)


def test_a_block_lifted_past_its_cohesion_slides_free_and_holds_again(tmp_path):
    """Sheared steadily while its pressure turns to a pull past c/μ (the Coulomb cap at
    zero: the block slides with no force) and back to a 5 kPa push, held there: once
    pressed again the contacts hold, load elastically and slide at (c + μ p) W² again
    (to η); without holding again they would slide on with no force."""
    c, mu = 500.0, 0.5
    pull = "-5000 + 4000 * min(t, 5) - 4000 * min(max(t - 5, 0), 5)"   # [Pa] on the top
    text = _block(c=c, friction=f", interface_friction: {mu}", p="0",
                  ux="1.0e-6 * t").replace('uz: "-0"', f'uz: "{pull}"').replace(
        "time: {end: 30, step: 0.5}", "time: {end: 20, step: 0.5}")
    setup = prepare(load_text(text))
    run_to_end(setup.case, tmp_path / "lifted.nc", setup=setup)
    path = np.array(setup.mechanics.path)
    t, F = path[:, 0], path[:, 2]
    lifted = (t > 2.0) & (t < 7.5)                  # the pull past c / μ = 1 kPa
    assert np.abs(F[lifted]).max() < 10 * HARDENING * (c + mu * 5000) * W * W   # η M Δs
    assert F[-1] == pytest.approx((c + mu * 5000) * W * W, rel=10 * HARDENING)
    assert setup.mechanics.statistics()["contact_sticks"] >= 16


SHEET = """
grid:
  type: voronoi
  sample: {{shape: box, size: [{W}, {W}, {H}]}}
  l_m: 0.004
  seed: 3
  sheets:
    base: {{surface: bottom, offset: 1.0e-4}}
time: {{end: {end}, step: 1}}
flow: {{model: prescribed}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: 1.0e6}}
  supports:
    base: {{surface: bottom, nodes: "z < 2.0e-4", bond: unbreakable, interface_yield: {c},
            interface_law: coulomb{contact}}}
    top: {{surface: top, fix: [ux, uy, rx, ry, rz], displacement: {{ux: "{ux}"}}}}
  loads:
    press: {{surface: top, traction: {{uz: "-{p}"}}}}
  load_support: top
"""


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_a_block_on_a_random_node_sheet_slides_at_the_coulomb_force(mu, tmp_path):
    """A block on the seed's node sheet (a random sheet 0.1 mm above its base, the
    elements from it to the soil tilted every way) with its contact at the sheet's
    nodes, pressed by p and sheared: it slides at c ΣA_f + μ p W², the sum over the
    sheet nodes of their caps (each node's reaction is the interface's traction on its
    footprint A_f, whatever its elements' tilts; the sheet keeps 0.3 l_m from the
    sides, where cells of free nodes reach the base, so ΣA_f < W², while all of p
    goes through the sheet): within 0.5 % below it (each node's force keeps the
    direction of its onset, a few degrees off the shear on a random sheet: 0.24 %
    below at μ = 0) and 0.1 % above it (the hardening over 0.1 mm of slip: 2e-4)."""
    p, W_s, H_s = 5.0e3, 0.03, 0.008
    friction = f", interface_friction: {mu}" if mu else ""
    setup = prepare(load_text(SHEET.format(W=W_s, H=H_s, c=C, p=p, end=10,
                                           ux="1.0e-5 * t",
                                           contact=", interface_contact: nodes"
                                           + friction)))
    run_to_end(setup.case, tmp_path / "sheet.nc", setup=setup)
    path = np.array(setup.mechanics.path)
    F = path[:, 2]
    g = setup.grid
    facets = g.boundary_facets("bottom")
    assert g.boundary_area[facets].sum() == pytest.approx(W_s * W_s, rel=1e-12)
    on_sheet = g.x[g.boundary_node[facets], 2] < 2e-4
    footprints = g.boundary_area[facets][on_sheet].sum()
    assert 0.5 * W_s * W_s < footprints < W_s * W_s
    Fy = C * footprints + mu * p * W_s * W_s
    assert F.max() < Fy * (1 + 1e-3)
    assert Fy * (1 - 5e-3) < F[-1] < Fy * (1 + 1e-3)
    stats = setup.mechanics.statistics()
    assert stats["contact_slips"] == np.unique(g.boundary_node[facets][on_sheet]).size


SHRINKING_SHEET = """
grid:
  type: voronoi
  sample: {{shape: box, size: [{W}, {W}, {H}]}}
  l_m: {l_m}
  seed: 3
  sheets:
    base: {{surface: bottom, offset: 1.0e-4}}
time: {{end: 1, step: 1}}
flow: {{model: prescribed, fields: {{saturation: "1 - {dS} * t"}}}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: {E}}}
  coupling: {{swelling_coefficient: {alpha_s}}}
  supports:
    base: {{surface: bottom, nodes: "z < 2.0e-4", bond: unbreakable, interface_yield: 1.0e9,
            interface_law: coulomb, interface_contact: nodes}}
"""


def test_a_shrinking_layer_held_on_a_node_sheet_shears_its_base_only_near_its_sides(
        tmp_path):
    """A layer h thick on the seed's random node sheet, its contacts held (c = 1 GPa),
    shrinking uniformly (α_s ΔS): away from its sides a restrained layer's stress is
    uniform and puts no shear on its base (the continuum's shear lag dies out within a
    few h of a free edge), and each node's reaction is that traction over its footprint
    only where its cell is closed (the sum of a closed cell's facet forces cancels a
    uniform stress); the elements among the sheet's nodes close the sheet's thin cells.
    Measured: beyond 3 h from the sides the sheet nodes' in-plan tractions are below 3 %
    r.m.s. of the layer's mean in-plane stress there (1.2 % here; 17 % with those
    elements carrying nothing), while near the sides the base holds the layer in: the
    traction the base puts on the half beyond the middle balances the force across it
    (``base_traction`` × footprint against the mean stress of the cells across
    the middle × the section, within 1 %; 0.04 % here)."""
    W_s, H_s, E, alpha_s, dS = 0.08, 0.006, 1.0e6, 0.358, 0.02
    setup = prepare(load_text(SHRINKING_SHEET.format(W=W_s, H=H_s, l_m=0.003, E=E,
                                                     alpha_s=alpha_s, dS=dS)))
    run_to_end(setup.case, tmp_path / "shrinking.nc", setup=setup)
    g, mech = setup.grid, setup.mechanics
    traction = mech.get_value("base_traction")
    on = ~np.isnan(traction[:, 0])
    x = g.x
    assert on.sum() > 300 and np.all(x[on, 2] < 2e-4)
    assert np.all(np.isnan(traction[~on]))
    inner = np.all(np.abs(x[:, :2] - W_s / 2) < W_s / 2 - 3 * H_s, axis=1)
    stress = mech.get_value("stress")
    volume = g.volume
    bulk = inner & ~on
    sigma = 0.5 * np.average(stress[bulk, 0, 0] + stress[bulk, 1, 1], weights=volume[bulk])
    assert sigma > 0.5 * E * alpha_s * dS            # restrained: in tension
    rms = np.sqrt(np.mean(np.sum(traction[on & inner, :2] ** 2, axis=1) / 2))
    assert rms < 0.03 * sigma
    facets = g.boundary_facets("bottom")
    footprint = np.bincount(g.boundary_node[facets], g.boundary_area[facets], g.n_nodes)
    right = on & (x[:, 0] > W_s / 2)
    pull = -(traction[right, 0] * footprint[right]).sum()    # the plate's on the half
    middle = np.abs(x[:, 0] - W_s / 2) < 0.005              # the cells across x = W/2
    across = np.average(stress[middle, 0, 0], weights=volume[middle]) * W_s * H_s
    assert pull == pytest.approx(across, rel=0.01)


def test_a_coulomb_base_on_a_random_node_sheet_is_refused():
    """On a node sheet 0.1 mm above the base the elements from the sheet to the soil are
    tilted every way; each would carry the layer's in-plane stress across its own
    contact (a reduced 16 mm desiccation disk shattered so: 3 626 fracture events
    against 578 with the secant caps), so the Coulomb law at the elements is refused
    there, at its key, with the tilt it found and where to put the contact instead."""
    text = SHEET.format(W=0.03, H=0.008, c=C, p=0, end=1, ux="0", contact="")
    with pytest.raises(CaseError) as err:
        prepare(load_text(text))
    assert "interface_law" in str(err.value) and "off" in str(err.value)
    assert "interface_contact: nodes" in str(err.value)


@pytest.mark.parametrize("contact", ["elements", "nodes"])
def test_sliding_contacts_are_kept_through_a_restart(contact, tmp_path):
    """Stopped between two steps while its contacts slide back (t = 22 s), the block
    resumes from its restart file to the uninterrupted run's results to the last bit,
    the same slips and sticks counted: the restart file holds which contacts slide,
    their slips and their held forces."""
    from coupler import restart, run
    from coupler.restart import restart_path
    from coupler.results import open_results

    text = _block(contact, c=C, friction=", interface_friction: 0.5", p=5.0e3,
                  ux=THERE_AND_BACK)
    full = prepare(load_text(text))
    run_to_end(full.case, tmp_path / "full.nc", setup=full)
    part = prepare(load_text(text))
    shows = StopAfterSteps(44)
    outcome = run(part.case, tmp_path / "part.nc", setup=part, progress=shows,
                  stop=shows.stop)
    assert outcome.status == "interrupted"
    held = restart.read(restart_path(tmp_path / "part.nc"))["mechanics"][
        {"elements": "contact", "nodes": "node_contact"}[contact]]
    assert held["sliding"].all() and held["sticks"] == 16
    again = prepare(load_text(text))
    assert run(again.case, tmp_path / "part.nc", setup=again,
               resume=True).status == "completed"
    assert again.mechanics.statistics() == full.mechanics.statistics()
    assert again.mechanics.path == full.mechanics.path
    a, b = open_results(tmp_path / "full.nc"), open_results(tmp_path / "part.nc")
    for name in a.data_vars:
        if a[name].dtype.kind == "f" and name != "wall_time":
            np.testing.assert_array_equal(b[name].values, a[name].values, err_msg=name)


@pytest.mark.parametrize("keys, where, message", [
    ("bond: unbreakable, interface_friction: 0.5", "interface_friction",
     "only with interface_yield"),
    ("bond: unbreakable, interface_yield: 1.0e3, interface_friction: 0.5",
     "interface_friction", "only with interface_law: coulomb"),
    ("bond: unbreakable, interface_yield: 1.0e3, interface_law: coulomb, "
     "interface_friction: -0.1", "interface_friction", "outside ≥ 0"),
    ("interface_yield: 1.0e3, interface_law: coulomb, bond: interface, "
     "interface_strength: 1.0e3, interface_slip: 1.0e-4", "interface_yield",
     "does not take bond: interface"),
    ("surface: bottom, bond: unbreakable, interface_contact: nodes", "interface_contact",
     "nodes needs interface_yield or interface_stiffness"),
    ("surface: bottom, bond: unbreakable, interface_stiffness: 1.0e6, "
     "interface_contact: nodes, interface_friction: 0.5", "interface_friction",
     "only with interface_yield"),
    ("bond: unbreakable, interface_stiffness: 1.0e6, interface_contact: nodes",
     "interface_contact", "planar surface"),
    ("bond: unbreakable, interface_yield: 1.0e3, interface_contact: nodes",
     "interface_contact", "nodes only with interface_law: coulomb"),
    ("bond: unbreakable, interface_yield: 1.0e3, interface_law: coulomb, "
     "interface_contact: nodes", "interface_contact", "planar surface"),
    ("surface: bottom, fix: [uy, uz, rx, ry, rz], interface_yield: 1.0e3, "
     "interface_law: coulomb, interface_contact: nodes", "interface_contact",
     "fix its nodes' in-plan translations (ux, uy)"),
    ("surface: bottom, displacement: {ux: '1.0e-6 * t'}, interface_yield: 1.0e3, "
     "interface_law: coulomb, interface_contact: nodes", "displacement.ux",
     "does not move in its plan"),
])
def test_bad_sliding_bases_are_refused(keys, where, message):
    """Friction without a cohesion, contacts at the nodes with neither a cohesion nor
    a stiffness, friction without a Coulomb
    law to go with it, a negative μ, a
    Coulomb base that would both slide and break, and contacts at the nodes of a base
    with the secant law, with no planar surface, that does not hold their in-plan
    translations or moves them, are refused before anything runs, at their key."""
    text = _block(c=C, friction="", p=1.0, ux="0")
    start = text.index("    base: {{".replace("{{", "{"))
    end = text.index("\n    top:")
    selector = "" if "surface" in keys else 'nodes: "z < 0.002", '
    text = text[:start] + f'    base: {{{selector}{keys}}}' + text[end:]
    with pytest.raises(CaseError) as err:
        prepare(load_text(text))
    assert where in str(err.value) and message in str(err.value)
