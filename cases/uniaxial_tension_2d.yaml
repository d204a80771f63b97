# Uniaxial tension of a concrete prism through softening (seed Fig. 2), 2-D.
#
# A 50 x 100 mm prism (1 m thick) on a random Voronoi lattice, the base held, the top
# pulled at a constant rate (displacement control) until the crack has crossed the
# specimen and the load has fallen to zero. Concrete-like data: E = 30 GPa,
# f_t = 3 MPa, G_F = 100 J/m2, linear softening in 10 saw-teeth. A 25 % strength
# dip in a band at mid-height fixes where the crack forms, as a notch would.
# Check: the energy dissipated equals G_F times the cross-section (0.05 m2).
case:
  name: uniaxial_tension_2d
  description: displacement-controlled uniaxial tension of a 2-D prism

grid:
  type: voronoi
  sample: {shape: box, size: [0.05, 0.1]}
  l_m: 0.004
  seed: 1

time:
  end: 300.0          # s: top displaced 3.0e-4 m (about 4.5 critical openings)
  step: 2.0
  output_interval: 2.0

flow:
  model: prescribed
  fields: {saturation: 1.0}

mechanics:
  model: rbsn
  material:
    youngs_modulus: 30.0e9
    tensile_strength: "3.0e6 * (1 - 0.25 * exp(-((y - 0.05) / 0.006)**2))"
    fracture_energy: 100.0
    softening: linear
    teeth: 10
  supports:
    base: {surface: bottom}
    top: {surface: top, fix: [ux, uy, rz], displacement: {uy: "1.0e-6 * t"}}
  load_support: top
