# An open slit (2a = 60 mm, a DFN fracture with dfn_strength 0) at the centre of a 2-D
# plate, 240 × 240 mm, E = 1 GPa, held at its base, its faces pushed apart by 1 MPa of
# fluid (flow.fields.fracture_pressure, gauged against the 0.1 MPa pores): the crack
# volume against Sneddon's 2π p a² / E' (ν = 0 for the lattice, β1 = β2 = 1) times
# Feddersen's width factor for a/W = 1/8, 1.040 (scripts/conforming_figures.py
# computes it). grid.conforming_fractures: true places node pairs across the slit (the
# seed's Case 2); cases/studies/conforming_slit.yaml compares the two.
case:
  name: pressurised_slit
  description: an open slit under internal pressure against Sneddon

grid:
  type: voronoi
  sample: {shape: box, size: [0.24, 0.24]}
  l_m: 0.004
  seed: 4
  fractures:
    slit: {type: segment, a: [0.09, 0.12], b: [0.15, 0.12]}

time: {end: 1.0, step: 1.0}

flow:
  model: prescribed
  fields: {saturation: 1.0, liquid_pressure: 1.0e5, gas_pressure: 1.0e5,
           fracture_pressure: 1.1e6}

mechanics:
  model: rbsn
  material: {youngs_modulus: 1.0e9, dfn_strength: 0.0}
  supports:
    base: {surface: bottom}
