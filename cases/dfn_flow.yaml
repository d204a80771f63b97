# Steady flow through two intersecting fractures in a nearly impermeable block (seed
# Fig. 4b/c, with flow).
#
# A 100 x 100 x 50 mm block on a random Voronoi grid (l_m = 5 mm). Fracture A, the plane
# x = 50 mm, runs from the inlet face ymin to the outlet ymax; fracture B, the plane
# y = 50 mm, crosses it and runs to the outlets xmin and xmax. Every fracture facet is a
# fracture cell (flow.fractures): cubic law along the network, exchange with the
# matrix on either side. Water enters at 0.22 MPa, leaves at 0.12 MPa (saturated
# throughout: above the 1 atm gas pressure); no gravity.
# Apertures b_A = 100 um, b_B = 80 um; the matrix (1e-24 m2) carries nothing.
#
# Exact, as a resistor network (each half fracture is a 1-D channel 50 mm long and
# W = 50 mm wide, conductance C = b^3 W / (12 mu 50 mm)): the junction pressure is
# p_j = (C_A p_in + (C_A + 2 C_B) p_out) / (2 C_A + 2 C_B), and the outflows split as
# Q_ymax : Q_xmin : Q_xmax = C_A : C_B : C_B (tests/test_fracture_flow.py).
case:
  name: dfn_flow
  description: steady flow through two intersecting fractures

grid:
  type: voronoi
  sample: {shape: box, size: [0.1, 0.1, 0.05]}
  l_m: 0.005
  seed: 3
  fractures:
    A: {type: polygon, vertices: [[0.05, -0.01, -0.01], [0.05, 0.11, -0.01], [0.05, 0.11, 0.06], [0.05, -0.01, 0.06]]}
    B: {type: polygon, vertices: [[-0.01, 0.05, -0.01], [0.11, 0.05, -0.01], [0.11, 0.05, 0.06], [-0.01, 0.05, 0.06]]}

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
    out_ymax: {surface: ymax, type: fixed, liquid_pressure: 1.2e5}
    out_xmin: {surface: xmin, type: fixed, liquid_pressure: 1.2e5}
    out_xmax: {surface: xmax, type: fixed, liquid_pressure: 1.2e5}
  fractures:
    facets: dfn
    aperture: "1.0e-4 * (abs(x - 0.05) < abs(y - 0.05)) + 0.8e-4 * (abs(x - 0.05) >= abs(y - 0.05))"

probes:
  junction: [0.05, 0.05, 0.025]
