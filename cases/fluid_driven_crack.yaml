# A fluid-driven crack: water injected at a constant rate into an open slit
# in a 2-D plate, until the slit breaks down and a crack grows from its tips.
#
# A 300 x 300 mm plate (1 m thick, plane, nu = 0 for the lattice with beta = 1) on a
# random Voronoi grid, held along its base. The slit, 2a = 75 mm long at mid-height,
# is a DFN fracture: open and strengthless from the start (dfn_strength 0), a
# fracture cell on every facet it crosses (aperture 10 um). The water goes into the
# slit's middle fracture cell at 3.9e-6 kg/s (per metre of thickness); the matrix
# (1e-20 m2) takes almost none of it. Every facet whose crack opens past 0.2 um (a
# tenth of w_c) gets a fracture cell (coupling.crack_flow) and the fluid in it pushes
# the crack faces apart; each fracture cell stores water as the lattice says its crack
# widens (coupling.crack_flow.compliance, a fixed-stress split: the explicit coupling
# of a stiff fluid and a compliant crack diverges without it), and through a fracture
# event the fluid keeps its volume (mechanics.fracture_fluid: volume).
#
# Rock: E = 10 GPa, f_t = 2 MPa, G_F = 2 N/m (l_ch = E G_F / f_t^2 = 5 mm), linear
# softening, w_c = 2 G_F / f_t = 2 um.
# Nodes: 0.7 mm on the crack's line, 2.5 mm beyond +-25 mm of it (14 379 nodes). The
# process zone at breakdown is about 3 mm long (the cohesive estimate below): at a
# uniform 2.5 mm it has one or two elements and the breakdown comes at 1.26 x the
# estimates, at 1 mm on the line at 1.13 x, at 0.7 mm at 1.06 x.
# Classical estimates (lattice/analytic.py):
#   LEFM (Irwin, a pressurised centre crack, by superposition the K of remote
#   tension, Feddersen's width factor): p_b = sqrt(E' G_F) / (sqrt(pi a)
#   sqrt(sec(pi a / W))) = 0.396 MPa;
#   cohesive crack (Hillerborg, the lattice's linear softening, the fluid only where
#   the crack opened past 0.2 um, the same width factor): 0.395 MPa. The fluid that
#   does not reach the process zone raises it: 0.430 MPa if it entered past 1 um.
# Before breakdown the pressure rises as Q t / (rho dV/dp), dV/dp close to Sneddon's
# 2 pi a^2 / E' (the finite plate adds about 10 %).
# Measured (scripts/fluid_driven_crack.py): see docs/fluid_driven_crack.md.
case:
  name: fluid_driven_crack
  description: injection into an open slit breaks it down and drives a crack

grid:
  type: voronoi
  sample: {shape: box, size: [0.3, 0.3]}
  l_m: "0.0025 - 0.0018 * exp(-((y - 0.15) / 0.012)**2)"
  seed: 4
  fractures:
    slit: {type: segment, a: [0.1125, 0.15], b: [0.1875, 0.15]}

time: {end: 240.0, step: 2.0}

flow:
  model: richards
  material: {porosity: 0.01, permeability: 1.0e-20}
  gravity: 0.0
  capillary_pressure: {model: van_genuchten, P0: 1.0e6, lambda: 0.5}
  relative_permeability: {model: power_law, n_l: 1}
  initial: {liquid_pressure: 2.0e5}
  fractures: {facets: dfn, aperture: 1.0e-5}
  sources:
    injection: {position: [0.15, 0.15], cells: fracture, rate: 3.9e-6}

mechanics:
  model: rbsn
  material: {youngs_modulus: 1.0e10, tensile_strength: 2.0e6, fracture_energy: 2.0,
             dfn_strength: 0.0}
  supports:
    base: {surface: bottom}
  max_events: 20000

coupling:
  crack_flow: {opening: 2.0e-7}

probes:
  injection: [0.15, 0.15]

output:
  variables: [liquid_pressure, saturation, displacement, damage, crack_opening,
              fracture_liquid_pressure, fracture_saturation, fracture_aperture,
              mass_water, mass_balance_error_water]
