"""Stress intensity of the fluid-driven crack's slit in its finite plate, by FEM.

The LEFM and cohesive estimates of ``cases/fluid_driven_crack.yaml`` take Feddersen's
width factor ``F = √sec(πa/W)`` (a centre crack in an infinitely long strip). This
script computes the factor of the actual plate (W × H, held along its base, the slit
of half-length a at mid-height with the fluid's pressure on its faces) from the
compliance: with ``C(a)`` the crack volume per unit pressure (per unit thickness),
``G = (p²/4) dC/da`` (two tips) and ``K² = E' G``, so ``F = K / (p √(πa))``. dolfinx,
P2 triangles on a gmsh mesh of the plate with the slit cut out as a 0.1 mm notch,
refined at its tips; ``dC/da`` by central differences over ±1 mm; ν = 0 (the lattice).

Usage: ``.venv/bin/python scripts/plate_stress_intensity.py [W H a]`` (defaults: the
case's 0.3 0.3 0.0375 m; about 15 s). Prints C / Sneddon and F against √sec.
"""
from __future__ import annotations

import sys

import numpy as np

from lattice.analytic import feddersen_factor

E = 1.0e10


def compliance(W: float, H: float, a: float, notch: float = 1e-4, h_tip: float = 2e-4,
               h_far: float = 6e-3) -> float:
    """Crack volume per unit pressure [m² Pa⁻¹] of the slit (unit pressure on its faces)."""
    import dolfinx
    import gmsh
    import ufl
    from dolfinx.fem.petsc import LinearProblem
    from dolfinx.io import gmshio
    from mpi4py import MPI
    from petsc4py import PETSc

    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    occ = gmsh.model.occ
    plate = occ.addRectangle(0, 0, 0, W, H)
    slit = occ.addRectangle(W / 2 - a, H / 2 - notch / 2, 0, 2 * a, notch)
    (surf,), _ = occ.cut([(2, plate)], [(2, slit)])
    tips = [occ.addPoint(W / 2 - a, H / 2, 0), occ.addPoint(W / 2 + a, H / 2, 0)]
    occ.synchronize()
    gmsh.model.addPhysicalGroup(2, [surf[1]], 1)
    base, faces = [], []
    for _, c in gmsh.model.getBoundary([surf], oriented=False):
        x, y, _ = occ.getCenterOfMass(1, c)
        if abs(y) < 1e-9:
            base.append(c)
        elif 0 < x < W and 0 < y < H and abs(y - H / 2) < notch:
            faces.append(c)
    gmsh.model.addPhysicalGroup(1, base, 1)
    gmsh.model.addPhysicalGroup(1, faces, 2)
    fld = gmsh.model.mesh.field
    fld.add("Distance", 1)
    fld.setNumbers(1, "PointsList", tips)
    fld.add("Threshold", 2)
    for k, v in (("InField", 1), ("SizeMin", h_tip), ("SizeMax", h_far),
                 ("DistMin", 5 * h_tip), ("DistMax", 0.05)):
        fld.setNumber(2, k, v)
    fld.add("Distance", 3)
    fld.setNumbers(3, "CurvesList", faces)
    fld.add("Threshold", 4)
    for k, v in (("InField", 3), ("SizeMin", 4 * h_tip), ("SizeMax", h_far),
                 ("DistMin", 0.002), ("DistMax", 0.05)):
        fld.setNumber(4, k, v)
    fld.add("Min", 5)
    fld.setNumbers(5, "FieldsList", [2, 4])
    fld.setAsBackgroundMesh(5)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.model.mesh.generate(2)
    mesh, _, facets = gmshio.model_to_mesh(gmsh.model, MPI.COMM_WORLD, 0, gdim=2)
    gmsh.finalize()
    V = dolfinx.fem.VectorFunctionSpace(mesh, ("CG", 2))
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    eps = lambda w: ufl.sym(ufl.grad(w))  # noqa: E731
    ds = ufl.Measure("ds", domain=mesh, subdomain_data=facets)
    held = dolfinx.fem.locate_dofs_topological(V, 1, facets.find(1))
    bc = dolfinx.fem.dirichletbc(np.zeros(2, dtype=PETSc.ScalarType), held, V)
    L = -ufl.inner(ufl.FacetNormal(mesh), v) * ds(2)         # unit pressure on the faces
    uh = LinearProblem(ufl.inner(E * eps(u), eps(v)) * ufl.dx, L, bcs=[bc],
                       petsc_options={"ksp_type": "preonly", "pc_type": "lu",
                                      "pc_factor_mat_solver_type": "mumps"}).solve()
    return float(dolfinx.fem.assemble_scalar(dolfinx.fem.form(ufl.action(L, uh))))


if __name__ == "__main__":
    W, H, a = (float(x) for x in sys.argv[1:4]) if len(sys.argv) > 3 else (0.3, 0.3, 0.0375)
    d = 1e-3
    Cm, C0, Cp = (compliance(W, H, x) for x in (a - d, a, a + d))
    F = np.sqrt(E * (Cp - Cm) / (2 * d) / 4.0) / np.sqrt(np.pi * a)
    print(f"W = {W} m, H = {H} m, a = {a} m: C / Sneddon = {C0 / (2 * np.pi * a * a / E):.4f}, "
          f"F = K / (p √(πa)) = {F:.4f} (Feddersen √sec(πa/W) = "
          f"{feddersen_factor(a, W):.4f})")
