# Two fractures on a random Voronoi grid of a 100 × 100 × 50 mm block, discretised as
# the seed's Case 2 (§2.4, Fig. 4b): node pairs across each fracture, so that the
# facets between them lie exactly on it (grid.conforming_fractures). A vertical disk and
# a horizontal plane through the block's mid-height, crossing at a right angle (the
# crossings conforming fractures take); cases/fractured_block.yaml is Case 1 (the
# facets of the connections crossing the fractures) with an inclined plane.
case:
  name: fractured_block_conforming
  description: two perpendicular fractures on a fracture-conforming Voronoi grid

grid:
  type: voronoi
  sample: {shape: box, size: [0.1, 0.1, 0.05]}
  l_m: 0.005
  seed: 7
  conforming_fractures: true
  fractures:
    vertical_disk: {type: disk, centre: [0.05, 0.05, 0.025], normal: [1, 0.3, 0], radius: 0.035}
    horizontal_plane:
      type: polygon
      vertices: [[-0.01, -0.01, 0.025], [0.11, -0.01, 0.025], [0.11, 0.11, 0.025], [-0.01, 0.11, 0.025]]

time: {end: 3600, step: 3600}

flow:
  model: prescribed
  fields:
    saturation: 1.0
    liquid_pressure: "2.0e5 - 1.0e6 * x"
    gas_pressure: 1.0e5
  material: {porosity: 0.05, permeability: 1.0e-18}

probes:
  centre: [0.05, 0.05, 0.025]
