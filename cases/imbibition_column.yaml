# Counter-current imbibition of water into a gas-filled horizontal column
# (McWhorter and Sunada 1990, the zero-total-flux case).
#
# Water enters through x = 0, held at S = 0.9, and the displaced air leaves through
# the same face; the far end is closed. Without gravity, dissolution, vapour or
# diffusion the two-phase model reduces to McWhorter and Sunada's problem, whose
# semi-analytical solution x(S, t) = (2A/φ) F'(S) √t (Fučík et al. 2007) the tests
# compute independently and compare in front position (tests/test_flow.py).
# Van Genuchten P0 = 5 kPa, λ = 0.5, with van Genuchten–Mualem / Corey permeabilities.
case:
  name: imbibition_column
  description: counter-current imbibition against McWhorter and Sunada

grid:
  type: column      # along z; gravity is off, so the column is horizontal
  length: 0.3
  cells: 300

time:
  end: 3600.0
  step: 900.0

flow:
  model: two-phase
  material: {porosity: 0.3, permeability: 1.0e-12}
  capillary_pressure: {model: van_genuchten, P0: 5.0e3, lambda: 0.5}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.5}
  initial: {saturation: 0.2, gas_pressure: 1.0e5}
  gravity: 0
  air_dissolution: false
  vapour_diffusion: false
  liquid_diffusivity: 0
  boundaries:
    inlet: {surface: bottom, type: fixed, saturation: 0.9, gas_pressure: 1.0e5}
  time_stepping: {initial: 0.1, maximum: 18.0}
