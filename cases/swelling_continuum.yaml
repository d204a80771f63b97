# The swelling case (cases/swelling.yaml) with the continuum check in place of the
# lattice: linear elasticity on tetrahedra (dolfinx), nu = 0, the same flow, the same
# eigenstrain, Biot and initial-stress loads; the sample's faces on rollers (fully
# confined). With nu = 0 both are the same one-dimensional continuum; their stress
# histories at P1 agree within 0.5 % (tests/test_coupling.py). With nu > 0 the
# continuum's lateral confinement adds a stress the lattice (beta1 = beta2 = 1) has no
# Poisson effect to carry: a confined isotropic eigenstrain gives
# sigma = -E alpha_s dS / (1 - 2 nu) on every axis (2.5 times the lattice for
# nu = 0.3).
case:
  name: swelling_continuum
  description: the swelling case with the continuum mechanics check

grid:
  type: column
  length: 0.02
  cells: 20
  cross_section: 4.0e-4
  nodes: ends          # end nodes on the faces: the lattice spans the sample

time:
  end: 864000
  step: 21600
  output_interval: 21600

flow:
  model: two-phase
  material: {porosity: 0.389, permeability: 2.0e-21}
  capillary_pressure: {model: van_genuchten, P0: 21.0e6, lambda: 0.1775}
  relative_permeability: {model: power_law, n_l: 3, n_g: 3}
  initial: {saturation: 0.65, gas_pressure: 1.0e5}
  liquid_diffusivity: 2.0e-9
  boundaries:
    base: {surface: bottom, type: fixed, saturation: 1.0, liquid_pressure: 5.0e5}
  time_stepping: {initial: 10.0, maximum: 3600.0}

mechanics:
  model: continuum
  material:
    youngs_modulus: 18.0e6
    poissons_ratio: 0.0
  coupling:
    swelling_coefficient: 0.794
    biot_coefficient: 0.0
    pore_pressure: max
  initial_stress: -0.12e6
  supports:
    xmin: {surface: xmin, fix: [ux]}
    xmax: {surface: xmax, fix: [ux]}
    ymin: {surface: ymin, fix: [uy]}
    ymax: {surface: ymax, fix: [uy]}
    base: {surface: bottom, fix: [uz]}
    top: {surface: top, fix: [uz]}

probes:
  P1: [0.01, 0.01, 0.0175]
  base: [0.01, 0.01, 0.0005]
