# Uniaxial tension of a concrete prism through softening (seed Fig. 2), 3-D.
#
# A 30 x 30 x 60 mm prism on a random Voronoi lattice, the base held, the top pulled at
# a constant rate until the crack has crossed the specimen. E = 30 GPa, f_t = 3 MPa,
# G_F = 100 J/m2, linear softening in 10 saw-teeth; a 25 % strength dip in a 2 mm band at
# mid-height fixes where the crack forms. Check: the energy dissipated equals G_F
# times the cross-section (9e-4 m2).
case:
  name: uniaxial_tension_3d
  description: displacement-controlled uniaxial tension of a 3-D prism

grid:
  type: voronoi
  sample: {shape: box, size: [0.03, 0.03, 0.06]}
  l_m: 0.005
  seed: 2

time:
  end: 300.0          # s: top displaced 3.0e-4 m
  step: 2.0
  output_interval: 2.0

flow:
  model: prescribed
  fields: {saturation: 1.0}

mechanics:
  model: rbsn
  material:
    youngs_modulus: 30.0e9
    tensile_strength: "3.0e6 * (1 - 0.25 * exp(-((z - 0.03) / 0.002)**2))"
    fracture_energy: 100.0
    softening: linear
    teeth: 10
  supports:
    base: {surface: bottom}
    top: {surface: top, fix: [ux, uy, uz, rx, ry, rz], displacement: {uz: "1.0e-6 * t"}}
  load_support: top
