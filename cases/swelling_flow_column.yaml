# Two-phase wetting of the 20 mm bentonite column of the swelling case (docs/theory.md §5),
# flow only, with coupling steps of one day.
#
# Seed data: φ = 0.389, k = 2e-21 m2, initial S = 0.65 and P_g = 0.1 MPa, base held
# saturated at 0.5 MPa, 25 °C, 10 days; closed elsewhere, so the air is trapped: it is
# compressed, dissolves (Henry) and diffuses out dissolved. The retention and relative
# permeability are placeholders of the order used for compacted bentonite (van
# Genuchten P0 = 10 MPa, λ = 0.3; k_r = S^3): this case checks that the flow model
# converges at one-day steps; cases/swelling.yaml carries the calibrated data.
case:
  name: swelling_flow_column
  description: two-phase wetting of a bentonite column, one-day coupling steps

grid:
  type: column
  length: 0.02
  cells: 20
  cross_section: 4.0e-4

time:
  end: 864000.0
  step: 86400.0

flow:
  model: two-phase
  material: {porosity: 0.389, permeability: 2.0e-21}
  capillary_pressure: {model: van_genuchten, P0: 1.0e7, lambda: 0.3}
  relative_permeability: {model: power_law, n_l: 3, n_g: 3}
  initial: {saturation: 0.65, gas_pressure: 1.0e5}
  boundaries:
    base: {surface: bottom, type: fixed, saturation: 1.0, liquid_pressure: 5.0e5}
  time_stepping: {initial: 10.0, maximum: 86400.0}

probes:
  P1: [0.01, 0.01, 0.015]
