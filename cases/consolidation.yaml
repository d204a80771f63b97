# Terzaghi's one-dimensional consolidation: the coupled test of the staggered schemes.
#
# A saturated 1 m column (20 cells) on a rigid, sealed base, drained at its top, loaded
# there at t = 0 by a compressive traction of 0.1 MPa. Flow: Richards (saturated
# everywhere: water compressibility 4.5e-10 1/Pa is the only storage, M = 1/(φ c_w));
# mechanics: the RBSN column (β1 = β2 = 1, so ν = 0 and E is the constrained modulus);
# coupled both ways: Biot's effective stress in mechanics (α = 1) and porosity from
# the volumetric strain in flow (φ = φ0 + ε_v, incompressible grains).
# The coupling strength τ = α² M / E = 1 / (φ c_w E) = 4.9: the explicit staggered
# scheme (drained split) is unstable for τ > 1, and the iterated scheme converges to
# the coupled solution, Terzaghi's series with p0 = α M σ / (E + α² M) and
# c_v = (k/μ) E M / (E + α² M) (tests/test_coupling.py).
case:
  name: consolidation
  description: Terzaghi consolidation of a column, iterated coupling

grid:
  type: column
  length: 1.0
  cells: 20

time:
  end: 20.0
  step: 0.5

flow:
  model: richards
  material: {porosity: 0.3, permeability: 1.0e-14}
  capillary_pressure: {model: van_genuchten, P0: 1.0e4, lambda: 0.5}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.5}
  initial: {liquid_pressure: 101325.0}
  gravity: 0
  boundaries:
    drained: {surface: top, type: fixed, liquid_pressure: 101325.0}
  time_stepping: {initial: 0.5, tolerance: 1.0e-12}   # the drained water is a small part of the mass

mechanics:
  model: rbsn
  material:
    youngs_modulus: 1.5e9
  coupling:
    biot_coefficient: 1.0
    pore_pressure: max
  supports:
    column: {nodes: "1", fix: [ux, uy, rx, ry, rz]}
    base: {surface: bottom, fix: [uz]}
  loads:
    top: {surface: top, traction: {uz: "-1.0e5"}}

coupling:
  scheme: iterated
  porosity: {model: biot, biot_coefficient: 1.0}

probes:
  base: [0.5, 0.5, 0.025]
  middle: [0.5, 0.5, 0.475]
