# Drainage of a saturated 1 m column to a water table at its base, with the
# simplifications of code-comparison benchmarks: water of constant density (1000 kg/m3)
# and viscosity (1e-3 Pa s), incompressible, and the exact van Genuchten curve (no
# linear part near full saturation). From a fully saturated start the column drains
# until it holds the static profile P_l(z) = P_atm − ρ g z above the water table
# (zero head gradient): S(z) = S_vG(−ρ g z), the reference of tests/test_flow.py.
# A saturated cell of incompressible water has no storage in P_l, and the exact curve
# no slope at S = 1: the Richards model takes S as the primary variable in the
# unsaturated cells (primary_variable: switching, TOUGH's EOS9) and gets through.
case:
  name: drainage_column
  description: drainage of a saturated column to a water table, benchmark water

grid:
  type: column
  length: 1.0            # m
  cells: 50

time:
  end: 864000.0          # s, 10 days
  step: 86400.0

flow:
  model: richards
  material: {porosity: 0.4, permeability: 1.0e-11}
  fluid: {density: 1000.0, viscosity: 1.0e-3, compressibility: 0.0}
  capillary_pressure: {model: van_genuchten, P0: 5000.0, lambda: 0.5, S_lin: 1.0,
                       S_lr: 0.05}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.5, S_lr: 0.05}
  initial: {saturation: 1.0}
  gravity: 9.81
  boundaries:
    water_table: {surface: bottom, type: fixed, liquid_pressure: 101325.0}
  time_stepping: {initial: 1.0}

probes:
  top: [0.5, 0.5, 0.99]
  middle: [0.5, 0.5, 0.5]
