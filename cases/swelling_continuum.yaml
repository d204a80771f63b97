# The swelling case (cases/swelling.yaml) with the continuum check in place of the
# lattice: linear elasticity on tetrahedra (dolfinx), nu = 0, the same flow, the same
# eigenstrain, Biot and initial-stress loads; the sample's faces on rollers (fully
# confined). With nu = 0 both are the same one-dimensional continuum; their stress
# histories at P1 agree within 0.5 % (tests/test_coupling.py). With nu > 0 the
# continuum's lateral confinement adds a stress the lattice (beta1 = beta2 = 1) has no
# Poisson effect to carry: a confined isotropic eigenstrain gives
# sigma = -E alpha_s dS / (1 - 2 nu) on every axis (2.5 times the lattice for
# nu = 0.3).

extends: swelling.yaml

case:
  name: swelling_continuum
  description: the swelling case with the continuum mechanics check
mechanics:
  model: continuum
  material: {youngs_modulus: 18.0e6, poissons_ratio: 0.0}
  coupling: {swelling_coefficient: 0.794, biot_coefficient: 0.0, pore_pressure: max}
  initial_stress: -0.12e6
  supports:
    xmin:
      surface: xmin
      fix: [ux]
    xmax:
      surface: xmax
      fix: [ux]
    ymin:
      surface: ymin
      fix: [uy]
    ymax:
      surface: ymax
      fix: [uy]
    base:
      surface: bottom
      fix: [uz]
    top:
      surface: top
      fix: [uz]
