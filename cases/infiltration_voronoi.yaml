# The Gardner infiltration of infiltration_column.yaml on a random 3-D Voronoi column.
#
# A 40 x 40 x 600 mm prism with l_m = 10 mm (about 700 cells); flow is one-dimensional,
# so the profile along depth must match the 1-D column's with the same node spacing
# (tests/test_flow.py: within 1 % at every node).
case:
  name: infiltration_voronoi
  description: Gardner infiltration on a 3-D Voronoi grid

grid:
  type: voronoi
  sample: {shape: box, size: [0.04, 0.04, 0.6]}
  l_m: 0.01
  seed: 1

time:
  end: 900.0
  step: 300.0

flow:
  model: richards
  material: {porosity: 0.4, permeability: 1.0e-12}
  capillary_pressure: {model: exponential, alpha: 2.0447785e-4, S_lr: 0.1}
  relative_permeability: {model: power_law, n_l: 1, S_lr: 0.1}
  initial: {saturation: 0.145}
  boundaries:
    surface: {surface: top, type: fixed, saturation: 0.91}
    deep: {surface: bottom, type: fixed, saturation: 0.145}
  time_stepping: {initial: 1.0, maximum: 5.0}
