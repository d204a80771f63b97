"""RBSN lattice: kernels against the NumPy reference, rigid-body modes, patch tests,
modulus, confined swelling, saw-tooth energy, fracture through softening.

References: rigid-body invariance and the RBSN patch test (Bolander and Saito 1998:
with β1 = β2 = 1 a uniform strain ε gives facet tractions E ε n and cell stresses
E ε); confined swelling σ = −E α_s ΔS (seed Eqs. 10–11, docs/theory.md §3); the fracture
energy balance W_ext = G_F × crack area (seed §2.2.2, Fig. 2).
"""
from dataclasses import dataclass

import numpy as np
import pytest

from coupler.expressions import Expression
from coupler import CaseError, RunFailed, load_case, load_text, prepare, run
from coupler.ranges import FieldRangeError
from coupler.results import open_results
from geometry import Sample, random_grid
from lattice import elements as el
from lattice._dolfinx import LatticeAssembler
from lattice.softening import SawTooth
from lattice.solver import LatticeSolver, rigid_body_modes
from tests.conftest import CASES, run_to_end


@pytest.fixture(scope="module", params=[3, 2], ids=["3d", "2d"])
def lattice(request):
    dim = request.param
    sample = Sample.box([1.0, 0.8, 0.9][:dim])
    g, _ = random_grid(sample, 0.16 if dim == 3 else 0.07, seed=4)
    R = el.frames(g)
    i, j = g.element_nodes.T
    B = el.b_matrix(R, g.facet_centroid - g.x[i], g.facet_centroid - g.x[j])
    return g, R, B, LatticeAssembler(g)


def _dense_reference(g, B, k):
    nd = el.ndof_per_node(g.dim)
    Ke = el.element_stiffness(B, k)
    N = g.n_nodes * nd
    dofs = (g.element_nodes[:, :, None] * nd + np.arange(nd)).reshape(-1, 2 * nd)
    rows = np.repeat(dofs, 2 * nd, axis=1).ravel()
    cols = np.tile(dofs, (1, 2 * nd)).ravel()
    K = np.zeros(N * N)
    np.add.at(K, rows * N + cols, Ke.ravel())
    return K.reshape(N, N)


def test_kernel_matches_numpy(lattice):
    g, R, B, asm = lattice
    rng = np.random.default_rng(0)
    k = el.spring_stiffness(g, 1e9) * rng.uniform(0.1, 1.0, (g.n_elements, 1))
    q = rng.normal(size=k.shape) * 1e3
    asm.set_element_data(k, R, q)
    A = asm.matrix().convert("dense").getDenseArray()
    P = asm.perm
    K = _dense_reference(g, B, k)
    assert np.abs(A[np.ix_(P, P)] - K).max() <= 1e-12 * np.abs(K).max()
    assert np.abs(A - A.T).max() <= 1e-14 * np.abs(A).max()
    b = asm.to_grid(asm.vector().array).ravel()
    ref = -el.internal_forces(B, q, g.element_nodes, g.n_nodes)
    assert np.abs(b - ref).max() <= 1e-12 * np.abs(ref).max()


def test_rigid_body_modes_free(lattice):
    g, R, B, asm = lattice
    k = el.spring_stiffness(g, 1e9)
    asm.set_element_data(k, R, np.zeros_like(k))
    K = asm.matrix()
    nd = el.ndof_per_node(g.dim)
    for mode in rigid_body_modes(g.x, nd):
        v = K.createVecRight()
        v.array[:] = asm.from_grid(mode.reshape(-1, nd))
        r = K.createVecLeft()
        K.mult(v, r)
        assert np.abs(r.array).max() <= 1e-12 * K.norm() * np.abs(mode).max()


def test_patch_test(lattice):
    """An affine field with consistent rotations is the solution, and gives E ε exactly."""
    g, R, B, asm = lattice
    E = 2e9
    dim, nd = g.dim, el.ndof_per_node(g.dim)
    k = el.spring_stiffness(g, E)
    asm.set_element_data(k, R, np.zeros_like(k))
    K = asm.matrix()
    rng = np.random.default_rng(1)
    G = rng.normal(size=(dim, dim)) * 1e-3
    eps, W = 0.5 * (G + G.T), 0.5 * (G - G.T)
    U = np.zeros((g.n_nodes, nd))
    U[:, :dim] = g.x @ G.T
    U[:, dim:] = [W[2, 1], W[0, 2], W[1, 0]] if dim == 3 else [W[1, 0]]
    bnodes = np.unique(g.boundary_node)
    rows = (bnodes[:, None] * nd + np.arange(nd)).ravel()
    solver = LatticeSolver("direct")
    solver.set_operator(K, asm.perm[rows])
    u = asm.to_grid(solver.solve(np.zeros(g.n_nodes * nd), U.ravel()[rows]))
    assert np.abs(u - U).max() <= 1e-10 * np.abs(U).max()
    edofs = (g.element_nodes[:, :, None] * nd + np.arange(nd)).reshape(-1, 2 * nd)
    s = k * el.element_deformation(B, u.ravel()[edofs])
    expect = E * np.einsum("ma,ab,mb->m", g.normal, eps, g.normal)
    np.testing.assert_allclose(s[:, 0] / g.area, expect, rtol=0, atol=1e-10 * np.abs(expect).max())
    sigma = el.nodal_stress(g, R, s)
    inner = np.setdiff1d(np.arange(g.n_nodes), bnodes)
    assert inner.size > 10
    assert np.abs(sigma[inner] - E * eps).max() <= 1e-10 * np.abs(E * eps).max()


def test_modulus_from_compression(tmp_path):
    """A random prism compressed between its end layers of nodes: E within 2 %."""
    case = load_text("""
grid:
  type: voronoi
  sample: {shape: box, size: [0.04, 0.04, 0.08]}
  l_m: 0.006
  seed: 2
time: {end: 1, step: 1}
flow: {model: prescribed}
mechanics:
  model: rbsn
  material: {youngs_modulus: 20.0e9}
  supports:
    base: {surface: bottom, fix: [uz]}
    pin: {nodes: "(z < 0.006) * (x < 0.008) * (y < 0.008)", fix: [ux, uy, rx, ry, rz]}
    top: {surface: top, fix: [uz], displacement: {uz: "-8.0e-5 * t"}}
  load_support: top
""")
    setup = prepare(case)
    run_to_end(case, tmp_path / "comp.nc", setup=setup)
    g, m = setup.grid, setup.mechanics
    gauge = g.x[g.boundary_nodes("top"), 2].mean() - g.x[g.boundary_nodes("bottom"), 2].mean()
    E_app = -m.get_value("load") / (0.04 * 0.04) / (8e-5 / gauge)
    assert E_app == pytest.approx(20e9, rel=0.02)


def test_confined_swelling_stress(tmp_path):
    """20 mm cube, S 0.65 → 1, α_s = 0.794, E = 18 MPa, held on every face:
    σ = −E α_s ΔS = −5.0022 MPa in every element and every interior cell."""
    case = load_text("""
grid:
  type: voronoi
  sample: {shape: box, size: [0.02, 0.02, 0.02]}
  l_m: 0.004
time: {end: 864000, step: 172800}
flow: {model: prescribed, fields: {saturation: "0.65 + 0.35 * t / 864000"}}
mechanics:
  model: rbsn
  material: {youngs_modulus: 18.0e6}
  coupling: {swelling_coefficient: 0.794}
  supports: {walls: {surface: boundary}}
""")
    setup = prepare(case)
    run_to_end(case, tmp_path / "sw.nc", setup=setup)
    m, g = setup.mechanics, setup.grid
    target = -18e6 * 0.794 * 0.35
    np.testing.assert_allclose(m.get_value("normal_stress"), target, rtol=1e-6)
    inner = np.setdiff1d(np.arange(g.n_nodes), g.boundary_node)
    sigma = m.get_value("stress")[inner]
    np.testing.assert_allclose(np.einsum("nii->ni", sigma), target, rtol=1e-6)
    # cells whose boundary facets lie in one face carry the support reactions exactly
    faces = [np.unique(g.boundary_surface[g.boundary_node == n]).size for n in range(g.n_nodes)]
    flat = np.flatnonzero(np.array(faces) == 1)
    np.testing.assert_allclose(np.einsum("nii->ni", m.get_value("stress")[flat]), target,
                               rtol=1e-6)


@pytest.mark.parametrize("form", ["secant", "incremental"])
def test_confined_swelling_with_saturation_dependent_modulus(form, tmp_path):
    """E = E0 (1 + 2 (S − 0.65)), S 0.65 → 1 in n = 5 equal steps, confined (the law
    held above 1 MPa, as a modulus must be positive over S in [0, 1]).

    Secant: σ = −α_s E(S_1) ΔS. Incremental (Eq. 11, Δσ = E Δε_s with E at each step's
    end, the staggered scheme): σ = −α_s Σ_k E(S_k) ΔS/n = −α_s E0 (ΔS + ΔS² (n+1)/n),
    the right Riemann sum of −α_s ∫E dS, exactly."""
    case = load_text(f"""
grid:
  type: voronoi
  sample: {{shape: box, size: [0.02, 0.02, 0.02]}}
  l_m: 0.005
time: {{end: 5, step: 1}}
flow: {{model: prescribed, fields: {{saturation: "0.65 + 0.07 * t"}}}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: "max(18.0e6 * (1 + 2 * (S - 0.65)), 1.0e6)"}}
  coupling: {{swelling_coefficient: 0.794, eigenstrain: {form}}}
  supports: {{walls: {{surface: boundary}}}}
""")
    setup = prepare(case)
    run_to_end(case, tmp_path / f"sw_{form}.nc", setup=setup)
    dS, n = 0.35, 5
    if form == "secant":
        target = -0.794 * 18e6 * (1 + 2 * dS) * dS
    else:
        target = -0.794 * 18e6 * (dS + dS ** 2 * (n + 1) / n)
    np.testing.assert_allclose(setup.mechanics.get_value("normal_stress"), target, rtol=1e-9)


@pytest.mark.parametrize("law", ["linear", "bilinear"])
def test_sawtooth_dissipates_fracture_energy(law):
    """The teeth dissipate G_F per unit projected area for any element length."""
    st = SawTooth(law, teeth=10)
    rng = np.random.default_rng(3)
    ft = rng.uniform(1e5, 5e6, 50)
    gf = rng.uniform(5.0, 200.0, 50)
    E = rng.uniform(1e7, 5e10, 50)
    L = rng.uniform(1e-4, 0.1, 50)
    f, fac = st.table(ft, gf, E, L)
    np.testing.assert_allclose(st.dissipation(f, fac, E, L), gf, rtol=1e-9)
    assert np.all(np.diff(fac, axis=1) <= 0) and np.all(fac[:, -1] == 0)
    np.testing.assert_allclose(f[:, 0], ft)
    assert np.all(np.diff(f, axis=1) <= 0)


def _tension(case_file, l_m, tmp_path):
    case = load_case(case_file, [f"grid.l_m={l_m}"])
    setup = prepare(case)
    outcome = run(case, tmp_path / f"t{l_m}.nc", setup=setup)
    assert outcome.status == "completed"
    m, g = setup.mechanics, setup.grid
    path = np.array(m.path)
    u, F = path[:, 1], path[:, 2]
    work = float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(u)))
    # the results file carries the same work (what `coupler study` reads)
    ds = open_results(tmp_path / f"t{l_m}.nc")
    assert float(ds["load_work"][-1]) == pytest.approx(work, rel=1e-12)
    return m, g, u, F, work


@pytest.mark.slow
def test_uniaxial_tension_2d_energy(tmp_path):
    """Energy dissipated = G_F × cross-section within 5 % on three node densities; the
    crack crosses the specimen (the load returns to zero); one element per event."""
    area = 0.05 * 1.0
    for l_m in (0.004, 0.003, 0.0025):
        m, g, u, F, work = _tension(CASES / "uniaxial_tension_2d.yaml", l_m, tmp_path)
        assert work / (100.0 * area) == pytest.approx(1.0, abs=0.05)
        assert abs(F[-1]) < 1e-6 * F.max()
        assert F.max() == pytest.approx(3e6 * 0.75 * area, rel=0.15)
        broken = m.get_value("damage") >= 1.0
        assert broken.any()
        reached = {}                                 # one tooth per event, in order
        for _, e, tooth, *_ in m.events:
            assert tooth == reached.get(e, 0) + 1
            reached[e] = tooth
        assert set(reached) == set(np.flatnonzero(m.get_value("damage") > 0))


@pytest.mark.slow
def test_uniaxial_tension_3d_energy(tmp_path):
    """3-D prism: energy = G_F × cross-section within 5 % on three node densities."""
    area = 0.03 * 0.03
    for l_m in (0.0075, 0.0065, 0.0055):
        m, g, u, F, work = _tension(CASES / "uniaxial_tension_3d.yaml", l_m, tmp_path)
        assert work / (100.0 * area) == pytest.approx(1.0, abs=0.05), l_m
        assert abs(F[-1]) < 1e-6 * F.max()
        broken = np.flatnonzero(m.get_value("damage") >= 1.0)
        z = g.facet_centroid[broken, 2]
        assert np.median(np.abs(z - 0.03)) < 0.01   # the crack runs through the weak band


@pytest.mark.slow
def test_crack_plot_and_export(tmp_path, cli):
    """A small 3-D run: crack pattern PNG, broken facets as an XDMF surface, contract."""
    import subprocess
    import sys

    from tests.test_results import CHECK

    out = tmp_path / "t.nc"
    code, _, err = cli("run", CASES / "uniaxial_tension_3d.yaml", "-o", out, "--progress", "none",
                       "--set", "grid.l_m=0.009", "--set", "time.output_interval=30")
    assert code == 0, err
    assert cli("plot", out, "--kind", "cracks", "-o", tmp_path / "c.png")[0] == 0
    assert cli("plot", out, out, "-o", tmp_path / "l.png")[0] == 0
    assert cli("export", out, "-o", tmp_path / "t.xdmf")[0] == 0
    assert (tmp_path / "t_cracks.xdmf").exists()
    if CHECK.is_file():
        r = subprocess.run([sys.executable, CHECK, out], capture_output=True, text=True)
        assert r.returncode == 0, r.stdout



def test_progress_reports_the_fracture_events_inside_a_step(cli, monkeypatch, tmp_path):
    """A step with many fracture events reports them as it goes (``--progress plain``):
    with a heartbeat every event and no rate limit, one status line per event, as many
    as the run's total of broken elements, at simulated times that never go back."""
    import coupler.progress
    import lattice.step

    monkeypatch.setattr(lattice.step, "BEAT_EVERY", 1)
    monkeypatch.setattr(coupler.progress.PlainProgress, "note_interval", 0.0)
    code, _, err = cli("run", CASES / "uniaxial_tension_3d.yaml", "-o", tmp_path / "t.nc",
                       "--progress", "plain", "--set", "grid.l_m=0.009",
                       "--set", "time.output_interval=30")
    assert code == 0, err
    notes = [ln for ln in err.splitlines() if "fracture events in this step" in ln]
    total = int(err.split("broken = ")[-1].split(",")[0])
    assert total > 0 and len(notes) == total
    times = [float(ln.split()[2]) for ln in notes]
    assert times == sorted(times)


MECH_CASE = """
grid: {type: regular, size: [0.02, 0.02, 0.04], cells: [2, 2, 4]}
time: {end: 2, step: 1}
flow: {model: prescribed, fields: {saturation: "0.6 + 0.1 * t"}}
mechanics:
  model: rbsn
  material: {youngs_modulus: 1.0e7}
  coupling: {swelling_coefficient: 0.1}
  supports:
    base: {surface: bottom}
"""


def test_free_rigid_body_fails_clearly(write_case, cli, tmp_path):
    """Only uz held: the lattice can slide and spin; the run stops with exit 1."""
    case = write_case(MECH_CASE.replace("base: {surface: bottom}",
                                        "base: {surface: bottom, fix: [uz]}"))
    code, _, err = cli("run", case, "-o", tmp_path / "r.nc", "--progress", "none")
    assert code == 1
    assert "singular (3 null pivots)" in err and "rigid body" in err
    assert open_results_status(tmp_path / "r.nc").startswith("failed")


def open_results_status(path):
    from coupler.results import open_results

    return open_results(path).attrs["status"]


@pytest.mark.parametrize("override, path, words", [
    ("mechanics.supports.base.fix=[uq]", "mechanics.supports.base.fix", "unknown DOF 'uq'"),
    ("mechanics.supports.base.nodes=z - 1", "mechanics.supports.base", "selects no node"),
    ("mechanics.supports.base.surface=lid", "mechanics.supports.base.surface",
     "unknown boundary surface 'lid'"),
    ("mechanics.load_support=top", "mechanics.load_support", "unknown support 'top'"),
    ("mechanics.material.tensile_strength=1e6", "mechanics.material.fracture_energy",
     "required when tensile_strength is given"),
    ("mechanics.supports.base.displacement={rz: 1e-3}", "mechanics.supports.base.displacement.rz",
     "not in fix"),
    ("mechanics.material.youngs_modulus=-1", "mechanics.material.youngs_modulus", "outside > 0"),
    ("mechanics.coupling.pore_pressure=mean", "mechanics.coupling.pore_pressure",
     "not allowed"),
    ("mechanics.supports={}", "mechanics.supports", "needs supports"),
])
def test_mechanics_validation(write_case, cli, override, path, words):
    case = write_case(MECH_CASE.replace("base: {surface: bottom}",
                                        "base: {surface: bottom, fix: [ux, uy, uz]}"))
    code, _, err = cli("validate", case, "--set", override)
    assert code == 2, err
    assert f"{path}:" in err and words in err, err


def test_woodbury_updates_equal_refactorisation(lattice):
    """Softening 40 random elements one by one and solving after each: the kept
    factorisation with Sherman–Morrison–Woodbury corrections gives the solution of a
    fresh factorisation of the changed matrix (to 1e-9), until max_rank forces one."""
    from petsc4py import PETSc

    from lattice.solver import LatticeSolver

    g, R, B, asm = lattice
    nd = el.ndof_per_node(g.dim)
    k = el.spring_stiffness(g, 1e9)
    asm.set_element_data(k, R, np.zeros_like(k))
    K = asm.matrix()
    rows = asm.perm[(g.boundary_nodes("bottom")[:, None] * nd + np.arange(nd)).ravel()]
    f = np.random.default_rng(1).standard_normal(g.n_nodes * nd)
    bc = np.zeros(rows.size)
    wood, fresh = LatticeSolver("direct", max_rank=60), LatticeSolver("direct")
    wood.set_operator(K, rows)
    edofs = (g.element_nodes[:, :, None] * nd + np.arange(nd)).reshape(-1, 2 * nd)
    rng = np.random.default_rng(2)
    for e in rng.choice(g.n_elements, 40, replace=False):
        dD = -0.7 * k[e]                                   # keep 30 % of the springs
        dK = el.element_stiffness(B[[e]], dD[None])[0]
        dofs = asm.perm[edofs[e]].astype(PETSc.IntType)
        K.setValues(dofs, dofs, dK.ravel(), addv=PETSc.InsertMode.ADD_VALUES)
        K.assemble()
        wood.add_update(dofs, B[e].T, dD)
        fresh.set_operator(K, rows)
        u_w, u_f = wood.solve(f, bc), fresh.solve(f, bc)
        assert np.linalg.norm(u_w - u_f) <= 1e-9 * np.linalg.norm(u_f)
    assert wood.factorisations < 40 // 2                # refactorised only at max_rank


@pytest.mark.slow
def test_woodbury_fracture_matches_refactorising_run(tmp_path):
    """2-D tension through complete fracture: the same events in the same order until
    the crack has crossed the prism, and the same work to 1e-9, with one factorisation
    per coupling step instead of one per event. (After separation the forces left are
    rounding noise and the order of the last, harmless events may differ.)"""
    out = {}
    for mode in ("refactor", "woodbury"):
        case = load_case(CASES / "uniaxial_tension_2d.yaml",
                         [f"mechanics.solver.fracture_updates={mode}"])
        setup = prepare(case)
        assert run(case, tmp_path / f"wb_{mode}.nc", setup=setup).status == "completed"
        m = setup.mechanics
        p = np.array([q[1:] for q in m.path])
        work = np.sum(0.5 * (p[1:, 1] + p[:-1, 1]) * np.diff(p[:, 0]))
        out[mode] = ([(e[1], e[2]) for e in m.events], work,
                     m.statistics()["factorisations"])
    (ea, wa, fa), (eb, wb, fb) = out["refactor"], out["woodbury"]
    # up to the last element to lose its last tooth, when the crack is complete
    last = max(k for k, e in enumerate(ea) if e[1] == 10)
    assert last > 150 and ea[:last + 1] == eb[:last + 1]
    assert wb == pytest.approx(wa, rel=1e-9)
    assert fb < fa / 2


def _shear_box(l_m, tau, slip, move='ux: "1.0e-5 * t"', failure="cohesive"):
    """A 30 × 30 × 20 mm block on a contact layer (``bond: interface``) moved by its top
    plate (by default sheared, 6 mm of slip in 600 s); the block itself stays elastic."""
    return load_text(f"""
grid:
  type: voronoi
  sample: {{shape: box, size: [0.03, 0.03, 0.02]}}
  l_m: {l_m}
  seed: 3
time: {{end: 600.0, step: 2.0}}
flow: {{model: prescribed, fields: {{saturation: 1.0}}}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: 1.0e6, min_projection: 1.0}}
  supports:
    base: {{surface: bottom, nodes: "z < {l_m / 2}", bond: interface,
            interface_strength: {tau}, interface_slip: {slip}, interface_teeth: 10,
            interface_failure: {failure}}}
    top: {{surface: top, displacement: {{{move}}}}}
  load_support: top
""")


@pytest.mark.parametrize("l_m", [0.004, 0.003])
@pytest.mark.slow
def test_contact_layer_slips_at_its_strength_and_dissipates_its_energy(l_m, tmp_path):
    """Direct shear of a block on a contact layer: every contact element (one node on
    the base, one free) carries at most τ A, so the peak shear force lies below τ Σ A;
    the saw-teeth dissipate G = τ w_c / 2 per unit area (linear softening), so the work
    done until the block slides free is G Σ A, the block's elastic energy returned."""
    tau, slip = 2.0e3, 1.0e-3
    setup = prepare(_shear_box(l_m, tau, slip))
    run_to_end(setup.case, tmp_path / f"shear{l_m}.nc", setup=setup)
    m, g = setup.mechanics, setup.grid
    contact = ~m.crack_elements()
    on = np.zeros(g.n_nodes, bool)
    on[g.boundary_nodes("bottom")] = True
    on &= g.x[:, 2] < l_m / 2
    np.testing.assert_array_equal(contact, on[g.element_nodes].sum(axis=1) == 1)
    teeth = {}                          # the contact's own 10 teeth, one per event
    for _, e, tooth, *_ in m.events:
        assert tooth == teeth.get(e, 0) + 1
        teeth[e] = tooth
    assert sorted(teeth) == list(np.flatnonzero(contact))
    assert set(teeth.values()) == {10}
    area = float(g.area[contact].sum())
    path = np.array(m.path)
    u, F = path[:, 1], path[:, 2]
    assert (m.get_value("damage")[contact] >= 1.0).all()       # slid free
    assert (m.get_value("damage")[~contact] == 0.0).all()      # the block is intact
    assert abs(F[-1]) < 1e-6 * F.max()
    assert 0.5 * tau * 0.03 ** 2 < F.max() <= tau * area * (1 + 1e-9)
    work = float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(u)))
    assert work == pytest.approx(0.5 * tau * slip * area, rel=0.05)


@pytest.mark.slow
def test_peeling_contact_lifts_off_at_its_strength_and_holds_under_compression(tmp_path):
    """interface_failure: peel. Lifted by its top plate the block peels off: peak
    below τ Σ A, work G Σ A within 5 % (as a cohesive contact). Pressed down (0.1 mm)
    and sheared, a cohesive contact slides free but a peeling one holds: the shear force
    climbs far beyond τ Σ A."""
    tau, slip = 2.0e3, 1.0e-3
    setup = prepare(_shear_box(0.004, tau, slip, 'uz: "1.0e-5 * t"', "peel"))
    run_to_end(setup.case, tmp_path / "peel.nc", setup=setup)
    m, g = setup.mechanics, setup.grid
    contact = ~m.crack_elements()
    area = float(g.area[contact].sum())
    path = np.array(m.path)
    u, F = path[:, 1], path[:, 2]
    assert (m.get_value("damage")[contact] >= 1.0).all()
    assert F.max() <= tau * area * (1 + 1e-9) and abs(F[-1]) < 1e-6 * F.max()
    work = float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(u)))
    assert work == pytest.approx(0.5 * tau * slip * area, rel=0.05)
    peaks = {}
    for failure in ("cohesive", "peel"):
        setup = prepare(_shear_box(0.004, tau, slip, 'ux: "1.0e-5 * t", uz: -1.0e-4',
                                   failure))
        run_to_end(setup.case, tmp_path / f"press_{failure}.nc", setup=setup)
        path = np.array(setup.mechanics.path)
        peaks[failure] = (path[:, 2].max(), path[-1, 2])
    assert abs(peaks["cohesive"][1]) < 1e-6 * peaks["cohesive"][0]    # slid free
    assert peaks["peel"][1] > 3 * tau * area                          # held


def test_contact_layer_input_is_checked(tmp_path):
    def base(support):
        return load_text(f"""
grid: {{type: voronoi, sample: {{shape: box, size: [0.02, 0.02, 0.01]}}, l_m: 0.004}}
time: {{end: 1.0, step: 1.0}}
flow: {{model: prescribed, fields: {{saturation: 1.0}}}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: 1.0e6}}
  supports: {{base: {{surface: bottom, {support}}}}}
""")

    with pytest.raises(CaseError, match="interface_slip"):
        prepare(base("bond: interface, interface_strength: 1.0e3"))
    with pytest.raises(CaseError, match="only with bond: interface"):
        prepare(base("interface_strength: 1.0e3"))
    with pytest.raises(CaseError, match="interface_stiffness"):
        prepare(base("interface_stiffness: -1.0e6"))
    with pytest.raises(CaseError, match="interface_stiffness"):   # negative for S < 0.5
        prepare(base("interface_stiffness: '1.0e6 * (S - 0.5)'"))
    setup = prepare(base("interface_stiffness: '1.0e6 * (0.5 - t)'"))   # from t = 0.5 s
    with pytest.raises(RunFailed, match="interface_stiffness") as failed:
        run(setup.case, tmp_path / "negative_layer.nc", setup=setup)
    assert isinstance(failed.value.__cause__, FieldRangeError)
    assert failed.value.outcome.n_outputs == 1       # the initial state kept


def test_a_prescribed_displacement_that_is_not_finite_fails_the_run(tmp_path):
    """An expression without a range of its own (a support's displacement) must still be
    finite: ``1e-6 * t / (t - 1)`` is infinite at t = 1 s, the end of the first step,
    and the run fails there naming the key, with nothing but the initial state written
    (the step's non-finite fields are not)."""
    setup = prepare(load_text("""
grid: {type: voronoi, sample: {shape: box, size: [0.02, 0.02, 0.01]}, l_m: 0.004}
time: {end: 2.0, step: 1.0}
flow: {model: prescribed, fields: {saturation: 1.0}}
mechanics:
  model: rbsn
  material: {youngs_modulus: 1.0e6}
  supports:
    base: {surface: bottom}
    top: {surface: top, fix: [uz], displacement: {uz: "1.0e-6 * t / (t - 1)"}}
"""))
    with pytest.raises(RunFailed, match=r"supports\.top\.displacement\.uz: .* gives inf") \
            as failed:
        run(setup.case, tmp_path / "infinite.nc", setup=setup)
    assert isinstance(failed.value.__cause__, FieldRangeError)
    assert "at t = 1 s" in str(failed.value)
    assert failed.value.outcome.n_outputs == 1


def _pressed_block(grid, bottom, k_i=None):
    """A block held on its bottom layer of nodes and pressed 10 µm by its top plate; with
    ``k_i`` through a compliant layer (``interface_stiffness``)."""
    layer = "" if k_i is None else f", interface_stiffness: {k_i}"
    return load_text(f"""
grid: {grid}
time: {{end: 1.0, step: 1.0}}
flow: {{model: prescribed, fields: {{saturation: 1.0}}}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: 1.0e6}}
  supports:
    base: {{nodes: "{bottom}", bond: unbreakable{layer}}}
    top: {{surface: top, displacement: {{uz: "-1.0e-5 * t"}}}}
  load_support: top
""")


@pytest.mark.parametrize("grid, bottom", [
    ("{type: regular, size: [0.02, 0.02, 0.04], cells: [4, 4, 8]}", "z < 0.005"),
    ("{type: voronoi, sample: {shape: box, size: [0.03, 0.03, 0.02]}, l_m: 0.004, seed: 3}",
     "z < 0.002"),
    ("{type: voronoi, sample: {shape: box, size: [0.03, 0.03, 0.02]}, l_m: 0.003, seed: 3}",
     "z < 0.0015")], ids=["regular", "voronoi-4mm", "voronoi-3mm"])
def test_compliant_layer_adds_its_compliance(grid, bottom, tmp_path):
    """A layer of stiffness k_i per unit plan area in series with the block adds the
    compliance 1 / (k_i A_plan) to it (a spring in series): exact on a regular grid (the
    contacts are normal to the layer), within 2 % on random grids, where A_plan is the
    plan of the held cells, |Σ A n| over the contact facets, and the block above the
    layer is not quite rigid."""
    k_i = 1.0e7
    compliance = {}
    for key in (None, k_i):
        setup = prepare(_pressed_block(grid, bottom, key))
        run_to_end(setup.case, tmp_path / "pressed.nc", setup=setup)
        compliance[key] = 1.0e-5 / -setup.mechanics.get_value("load")
    g = setup.grid
    held = Expression(bottom).on_points(g.x, 0.0) > 0        # the base's nodes
    contact = held[g.element_nodes].sum(axis=1) == 1          # the layer's elements
    i, j = g.element_nodes[contact].T
    axis = (g.x[j] - g.x[i]) * np.where(held[i], 1.0, -1.0)[:, None]
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    plan = np.linalg.norm((g.area[contact, None] * axis).sum(axis=0))
    added = (compliance[k_i] - compliance[None]) * k_i * plan
    assert added == pytest.approx(1.0, rel=1e-9 if "regular" in grid else 0.02)


def _bar_on_a_base(L, width, H, nz, E, alpha_s, dS, end, step, base, material="",
                   solver="", plane=False, across=2, bond="unbreakable"):
    """A bar 2L long (x), ``width`` wide, H high in ``nz`` cells (2 mm cells along x),
    its bottom row of nodes held by ``base`` (extra support keys), drying uniformly by
    dS up to t = 1 s, then held; ``plane``: every node held in y (no shrinkage across
    the bar: its base slides along x only), but for the base's with ``plane="above"``
    (a base with its contact at its nodes holds their y itself)."""
    held_in_y = ""
    if plane:
        which = "1" if plane is True else f"z > {H / nz}"
        held_in_y = f'\n    plane: {{nodes: "{which}", fix: [uy]}}'
    return prepare(load_text(f"""
grid: {{type: regular, size: [{2 * L}, {width}, {H}], cells: [200, {across}, {nz}], origin: [{-L}, 0, 0]}}
time: {{end: {end}, step: {step}}}
flow: {{model: prescribed, fields: {{saturation: "1 - {dS} * min(t, 1.0)"}}}}
mechanics:
  model: rbsn
  material: {{youngs_modulus: {E}{material}}}
  coupling: {{swelling_coefficient: {alpha_s}}}
  supports:
    base: {{nodes: "z < {H / nz}", bond: {bond}{base}}}{held_in_y}
  {solver}
"""))


#: where the compliance sits: (support keys, cells across, whether the base's row of
#: cells is a part of the shearing layer, the tolerance)
COMPLIANCE_AT = {"elements": ("", 2, False, 0.02),
                 "nodes": (", surface: bottom, interface_contact: nodes", 1, True, 0.005)}


@pytest.mark.parametrize("at", list(COMPLIANCE_AT))
def test_layer_on_a_compliant_base_follows_the_shear_lag_solution(at, tmp_path):
    """A bar 2L long, h thick above its held bottom row of cells, shrinking uniformly
    (α_s ΔS) on a compliant layer k_i: the one-dimensional shear-lag (membrane on an
    elastic foundation, ν = 0) gives σ(x) = E α_s ΔS (1 − cosh(x/λ) / cosh(L/λ)),
    λ = √(E h / k_i); its own shear adds h / (3G) ≪ 1/k_i here. Along the bar, the
    section-mean stress of the facets normal to x follows it within 2 % of E α_s ΔS
    up to λ/2 from the free ends (closer to them the stress varies through h). With
    the compliance at the base's nodes (``interface_contact: nodes``: each bottom node
    on a spring k_i A_f in the plan, held along z) the bottom row is a part of the
    layer (h = H; one cell across, so that no spring across the bar shrinks on the
    base), and it follows the solution within 0.5 %."""
    E, alpha_s, dS = 1.0e6, 0.358, 0.05
    L, H, nz = 0.2, 0.012, 6
    dz = H / nz
    keys, across, row_shears, tol = COMPLIANCE_AT[at]
    h = H if row_shears else H - dz
    k_i = E * h / 0.1 ** 2                          # λ = 0.1 m
    setup = _bar_on_a_base(L, 0.01, H, nz, E, alpha_s, dS, 1.0, 1.0,
                           f", interface_stiffness: {k_i}{keys}", across=across)
    run_to_end(setup.case, tmp_path / "shear_lag.nc", setup=setup)
    g = setup.grid
    sigma = setup.mechanics.get_value("normal_stress") / (E * alpha_s * dS)
    along = (np.abs(g.normal[:, 0]) > 0.99) & (g.facet_centroid[:, 2] > (0 if row_shears
                                                                         else dz))
    x = g.facet_centroid[along, 0]
    lam = np.sqrt(E * h / k_i)
    exact = 1 - np.cosh(x / lam) / np.cosh(L / lam)
    assert lam == pytest.approx(0.1) and exact.min() < 0.1 and exact.max() > 0.7
    columns = np.round(x / 0.002).astype(int)        # one per column of cells
    for c in np.unique(columns[np.abs(x) <= L - lam / 2]):
        sel = columns == c
        assert sigma[along][sel].mean() == pytest.approx(exact[sel].mean(), abs=tol)
    if row_shears:      # held along z: the bottom nodes do not move up or down
        uz = setup.mechanics.get_value("displacement").reshape(-1, 3)[:, 2]
        assert np.abs(uz[g.x[:, 2] < dz]).max() == 0.0


@dataclass(frozen=True)
class BaseLaw:
    """A sliding base's law in the bars below: its support keys, whether the bar is held
    in y (``"above"``: but for the base's nodes, whose contacts hold them), its cells
    across, and whether its bottom row of cells is a part of the sliding layer (a
    contact at the base's nodes: the row's own springs carry the layer's stress, so
    the layer is H thick, and it must break with the rest of the section: a breakable
    bond; one cell across, so that no spring across the row spends the contacts' cap on
    the shrinkage across the bar)."""
    keys: str
    plane: bool | str = False
    across: int = 2
    row_slides: bool = False

    def thickness(self, H: float, dz: float) -> float:
        """The sliding layer's thickness h [m]."""
        return H if self.row_slides else H - dz

    @property
    def bond(self) -> str:
        return "breakable" if self.row_slides else "unbreakable"


LAWS = {"secant": BaseLaw("interface_law: secant"),
        "coulomb": BaseLaw("interface_law: coulomb", plane=True),
        "coulomb-nodes": BaseLaw("interface_law: coulomb, surface: bottom, "
                                 "interface_contact: nodes", across=1, row_slides=True)}


@pytest.mark.parametrize("law", list(LAWS))
@pytest.mark.slow
def test_layer_on_a_slip_limited_base_follows_the_frictional_shear_lag(law, tmp_path):
    """A bar 2L long shrinking (α_s ΔS) on a base that it slides on under the shear
    stress τ_y (``interface_yield``): force balance over the slipping end zones,
    h dσ/dx = τ_y, gives σ = τ_y d / h at a distance d from a free end, up to the
    restrained value E α_s ΔS past the slip length L_s = E α_s ΔS h / τ_y (here L/2);
    held rigidly elsewhere. The section-mean stress follows it within 3 % of E α_s ΔS
    from h to L_s − 3h from the ends, and within 1 % of the restrained value past
    L_s + 5h (the elastic transfer through the bar's thickness rounds the corner
    over about 2h, as it does at the free end of the bar held rigidly: restrained
    within 2 % past 4h of its ends). The drying comes in 20 steps and two more hold
    it; the secant caps are iterated on each step's end state; the Coulomb contacts
    begin to slide as events of the step (the bar held in y: with a free width its
    base slides across first, which takes the whole cap of an isotropic contact), at
    the elements or at the base's nodes (there the bottom row of cells is a part of the
    sliding layer, h = H; :class:`BaseLaw`)."""
    E, alpha_s, dS = 1.0e6, 0.358, 0.05
    L, H, nz = 0.2, 0.012, 6
    dz = H / nz
    base = LAWS[law]
    h = base.thickness(H, dz)
    L_s = L / 2
    tau = E * alpha_s * dS * h / L_s

    def bar(extra):
        sliding = "interface" in extra
        setup = _bar_on_a_base(L, 0.01 * base.across / 2, H, nz, E, alpha_s, dS, 1.1, 0.05,
                               extra, plane=base.plane if sliding else False,
                               across=base.across if sliding else 2,
                               bond=base.bond if sliding else "unbreakable")
        run_to_end(setup.case, tmp_path / "slip_bar.nc", setup=setup)
        g = setup.grid
        sigma = setup.mechanics.get_value("normal_stress") / (E * alpha_s * dS)
        along = (np.abs(g.normal[:, 0]) > 0.99) & (g.facet_centroid[:, 2] > dz)
        x = g.facet_centroid[along, 0]
        columns = np.round(x / 0.002).astype(int)
        d = np.array([L - abs(x[columns == c].mean()) for c in np.unique(columns)])
        s = np.array([sigma[along][columns == c].mean() for c in np.unique(columns)])
        return d, s, setup.mechanics

    d, s, _ = bar(f", interface_yield: {tau}, {base.keys}")
    exact = np.minimum(d / L_s, 1.0)
    zone = (d > h) & (d < L_s - 3 * h)
    assert zone.sum() > 20
    np.testing.assert_allclose(s[zone], exact[zone], atol=0.03)
    assert s[d > L_s + 5 * h].min() == pytest.approx(1.0, abs=0.01)
    d0, s0, _ = bar("")
    assert s0[d0 > 4 * h].min() == pytest.approx(1.0, abs=0.02)


@pytest.mark.parametrize("law, updates, teeth, every, tolerance", [
    ("secant", "woodbury", 1, 1, 0.05), ("secant", "refactor", 1, 1, 0.05),
    ("secant", "woodbury", 2, 1, 0.05), ("secant", "woodbury", 2, 2, 0.05),
    ("secant", "woodbury", 1, 1, 0.2), ("coulomb", "woodbury", 1, 1, 0.05),
    ("coulomb", "refactor", 1, 1, 0.05), ("coulomb", "woodbury", 2, 1, 0.05),
    ("coulomb-nodes", "woodbury", 1, 1, 0.05), ("coulomb-nodes", "refactor", 1, 1, 0.05)])
@pytest.mark.slow
def test_layer_sliding_on_its_base_cracks_into_segments_one_to_two_slip_lengths_long(
        law, updates, teeth, every, tolerance, tmp_path):
    """A brittle bar (f_t = E α_s ΔS / 2) shrinking on a base it slides on above τ_y:
    next to a crack or a free end the stress builds back as τ_y d / h, so it reaches
    f_t only L_s = f_t h / τ_y away (here 40 mm) and no crack forms nearer; a segment
    longer than 2 L_s has f_t at its middle and cracks again. So the bar ends in
    segments L_s to 2 L_s long (the frictional shear-lag bound; Hu and Evans 1989 for
    films on substrates). The cracks come in one step, one section after another, and
    each must see the slip that the cracks before it caused: the caps are checked
    again after every element that breaks (held where they were through the step, the
    segments came out 0.55 L_s); with two saw-teeth, once the element is through both
    (the second follows the first at once), or after every second such element
    (``slip_check_every: 2``), or lowering at those checks only the caps that drop by
    more than 20 % (``slip_check_tolerance: 0.2``). With the Coulomb contacts (the bar held in y) the slips
    are events of the same loop as the fracture events; held in y, the bar also cracks
    along its middle, between its two columns of cells (the sections across are what
    is measured); with the contacts at the base's nodes, the bottom row of cells (one
    across) slides with the layer and cracks with its sections. Woodbury updates and
    refactorisation give the same cracks."""
    E, alpha_s, dS = 1.0e6, 0.358, 0.05
    L, H, nz = 0.2, 0.006, 3
    dz = H / nz
    base = LAWS[law]
    h = base.thickness(H, dz)
    ft, L_s = 0.5 * E * alpha_s * dS, 0.04
    setup = _bar_on_a_base(L, 0.002 * base.across, H, nz, E, alpha_s, dS, 1.1, 0.05,
                           f", interface_yield: {ft * h / L_s}, {base.keys}",
                           f", tensile_strength: {ft}, fracture_energy: 1.0e-3, teeth: {teeth}",
                           f"solver: {{fracture_updates: {updates}, "
                           f"slip_check_every: {every}, "
                           f"slip_check_tolerance: {tolerance}}}", plane=base.plane,
                           across=base.across, bond=base.bond)
    run_to_end(setup.case, tmp_path / f"slip_cracks_{law}_{updates}_{teeth}_{every}"
                                      f"_{tolerance}.nc",
               setup=setup)
    g, m = setup.grid, setup.mechanics
    along = (np.abs(g.normal[:, 0]) > 0.99) & (g.facet_centroid[:, 2] > dz)
    x = g.facet_centroid[along, 0]
    broken = m.get_value("damage")[along] > 0.999
    sections = np.unique(np.round(x, 6))
    cracks = [c for c in sections if broken[np.isclose(x, c)].all()]
    assert not broken[~np.isin(np.round(x, 6), cracks)].any()    # whole sections only
    segments = np.diff(np.concatenate([[-L], cracks, [L]])) / L_s
    assert segments.size >= 5
    # the bounds themselves are reached (a regular grid: sections L_s apart), to the
    # rounding of the coordinates
    assert segments.min() >= 1.0 - 1e-9 and segments.max() <= 2.0 + 1e-9


def test_a_force_passing_through_zero_is_not_critical():
    """Facets whose force runs along a line through zero (F = (λ − λ0) ΔF, a billionth
    of their strength force or a hundredth of it): ρ = F_R² / (σ̂ A F_n) stays far below
    1 on the whole path (its maximum, at λ = 1, is checked), so none is critical;
    F = 0, a root of the squared criterion, is not a crossing of ρ = 1."""
    from types import SimpleNamespace

    from lattice.fracture import FractureState, next_critical

    rng = np.random.default_rng(0)
    m = 2000
    d = rng.normal(size=(m, 3))
    d[:, 0] = np.abs(d[:, 0]) + 0.5                 # pointing into tension
    d /= np.linalg.norm(d, axis=1)[:, None]
    scale = np.where(np.arange(m) % 2, 1e-9, 1e-2)[:, None] * 3e6 * 1e-4
    through = rng.uniform(0.05, 0.95, size=(m, 1))  # where F is zero
    sa = np.zeros((m, 6))
    sb = np.zeros((m, 6))
    sa[:, :3] = -through * d * scale
    sb[:, :3] = (1 - through) * d * scale
    grid = SimpleNamespace(dim=3, area=np.full(m, 1e-4))
    state = FractureState.intact(m, 10, np.full(m, -1), [])
    rho_end = el.resultant_stress(sb, grid.area, 3, 0.5) / 3e6
    assert rho_end.max() < 0.03
    lam, who = next_critical(sa, sb, np.full(m, 3e6), 0.0, grid, 0.5, state)
    assert who == -1 and lam == 1.0


def test_ties_go_to_the_smaller_element_index_whatever_the_rounding():
    """Two elements that reach their strength at the same λ but for rounding (1e-14
    apart, either way round), or whose stress ratios tie so: the smaller index goes
    first, so that the event sequence does not depend on the rounding of the solve."""
    from types import SimpleNamespace

    from lattice.fracture import FractureState, most_stressed, next_critical

    grid = SimpleNamespace(dim=2, area=np.full(3, 1e-4))
    state = FractureState.intact(3, 10, np.full(3, -1), [])
    strength = np.full(3, 3e6)
    sa = np.zeros((3, 3))
    for nudge in (1e-14, -1e-14):
        sb = np.zeros((3, 3))
        sb[:, 0] = 3e6 * 1e-4 / np.array([0.5, 0.5 * (1 + nudge), 0.8])  # ρ = 1 at ½, ½, 0.8
        sb[0, 0], sb[1, 0] = sb[1, 0], sb[0, 0]
        lam, who = next_critical(sa, sb, strength, 0.0, grid, 0.5, state)
        assert who == 0 and lam == pytest.approx(0.5, rel=1e-12)
        rho = np.array([1.0 + nudge, 1.0, 0.3])
        assert most_stressed(rho) == (0, 1.0 + max(nudge, 0.0))
    assert most_stressed(np.array([1.0, 1.0 + 1e-6, 0.3]))[0] == 1  # no tie: the largest


def test_a_facet_in_shear_whose_normal_force_is_rounding_is_not_in_tension():
    """Eqs. 3–4 jump at F_n = 0 (σ_R from 0 to F_R / A c_min): a sheared facet whose
    normal force is rounding (±1e-12 of its shear) has σ_R = 0 for either sign, and no
    root of ρ = 1 however far it is sheared; with a real tension (1e-3 of the shear) it
    is judged on c_min."""
    from types import SimpleNamespace

    from lattice.fracture import FractureState, next_critical

    area = np.full(3, 1e-4)
    F = np.zeros((3, 3))
    F[:, 1] = 1e3                               # shear [N]: F_R / (A c_min) = 20 MPa
    F[:, 0] = [1e-9, -1e-9, 1.0]
    sigma = el.resultant_stress(F, area, 2, 0.5)
    assert sigma[0] == sigma[1] == 0.0
    assert sigma[2] == pytest.approx(np.hypot(1e3, 1.0) / (1e-4 * 0.5), rel=1e-12)
    grid = SimpleNamespace(dim=2, area=area)
    state = FractureState.intact(3, 10, np.full(3, -1), [])
    lam, who = next_critical(np.zeros((3, 3)), F, np.full(3, 3e6), 0.0, grid, 0.5, state)
    assert who == 2 and lam == pytest.approx(3e6 * 1e-4 * 0.5 / np.hypot(1e3, 1.0),
                                             rel=1e-9)
