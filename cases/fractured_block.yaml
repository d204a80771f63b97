# Two intersecting reference fractures mapped onto a random Voronoi grid (seed Fig. 4b/c).
#
# A 100 x 100 x 50 mm block, saturated random nodes with l_m = 5 mm, one vertical disk
# fracture and one inclined planar fracture crossing the whole block. The flow is
# prescribed (a linear pressure drop from x = 0 to x = 0.1 m) until the flow component
# can carry fluid in the fractures (crack-assisted flow issue).
case:
  name: fractured_block
  description: DFN of two intersecting fractures on a random Voronoi grid

grid:
  type: voronoi
  sample: {shape: box, size: [0.1, 0.1, 0.05]}
  l_m: 0.005
  seed: 7
  fractures:
    vertical_disk: {type: disk, centre: [0.05, 0.05, 0.025], normal: [1, 0.3, 0], radius: 0.035}
    inclined_plane:
      type: polygon
      vertices: [[-0.01, -0.01, 0.01], [0.11, -0.01, 0.01], [0.11, 0.11, 0.04], [-0.01, 0.11, 0.04]]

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
