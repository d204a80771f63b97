# Drying of an initially saturated 16 mm layer from its top (seed §4.2, Eq. 15).
#
# Vapour leaves the top surface through a still-air layer δ = 0.37 m thick to a room at
# 22 °C and 75.7 % relative humidity, J_v = D_v (C0 − C∞)/δ with D_v = 2.83e-5 m2/s;
# air from the room replaces the water. While the surface stays near saturation the
# loss rate is that of Eq. 15 with C0 the saturated vapour density, 3.61e-7 kg m-2 s-1
# (tests/test_flow.py). Soil data are placeholders of a silty mining waste until the
# desiccation case calibrates them: φ = 0.45, k = 1e-15 m2, van Genuchten P0 = 50 kPa,
# λ = 0.35.
case:
  name: evaporation_column
  description: evaporation from a saturated layer through a vapour-diffusion resistance

grid:
  type: column
  length: 0.016
  cells: 16
  cross_section: 1.0e-2

time:
  end: 864000.0          # 10 days
  step: 86400.0

flow:
  model: two-phase
  material: {porosity: 0.45, permeability: 1.0e-15, temperature: 295.15}
  capillary_pressure: {model: van_genuchten, P0: 5.0e4, lambda: 0.35}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.35}
  initial: {saturation: 1.0, liquid_pressure: 101325.0}
  gravity: 0
  boundaries:
    top: {surface: top, type: evaporation, relative_humidity: 0.757,
          resistance_length: 0.37, vapour_diffusivity: 2.83e-5}

probes:
  surface: [0.05, 0.05, 0.0155]
  base: [0.05, 0.05, 0.0005]
