# Steady flow along one planar fracture (b = 100 µm) through a nearly impermeable
# random Voronoi block, 100 × 100 × 50 mm, between pressure faces 0.1 m apart (fracture
# A of cases/dfn_flow.yaml alone): the cubic law Q = ρ b³ W Δp / (12 μ L) is the
# reference. grid.conforming_fractures: false is the seed's Case 1 (the zigzag of
# facets the crossing connections own), true its Case 2 (node pairs across the
# fracture, the facets on it); cases/studies/conforming_fractures.yaml compares them.
case:
  name: single_fracture_flow
  description: flow along one fracture against the cubic law

grid:
  type: voronoi
  sample: {shape: box, size: [0.1, 0.1, 0.05]}
  l_m: 0.01
  seed: 3
  fractures:
    A: {type: polygon, vertices: [[0.05, -0.01, -0.01], [0.05, 0.11, -0.01], [0.05, 0.11, 0.06], [0.05, -0.01, 0.06]]}

time: {end: 100.0, step: 100.0}

flow:
  model: richards
  material: {porosity: 0.05, permeability: 1.0e-24}
  gravity: 0.0
  capillary_pressure: {model: van_genuchten, P0: 1.0e4, lambda: 0.5}
  relative_permeability: {model: power_law, n_l: 1}
  initial: {liquid_pressure: 1.7e5}
  boundaries:
    inlet: {surface: ymin, type: fixed, liquid_pressure: 2.2e5}
    outlet: {surface: ymax, type: fixed, liquid_pressure: 1.2e5}
  fractures: {facets: dfn, aperture: 1.0e-4}
