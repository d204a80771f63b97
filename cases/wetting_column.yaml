# Wetting of a confined 20 mm column from its base, with prescribed fields.
#
# The most complete case available until the flow and lattice components exist: the
# saturation follows the linear-diffusion solution for a column wetted at z = 0 and
# closed at the top, with an effective moisture
# diffusivity chosen so that the whole column saturates in about 9 days, as in the
# seed's bentonite swelling test (docs/theory.md §5). Gas pressure rises while trapped air
# is compressed and relaxes as it dissolves: a smooth bump of 0.3 MPa at the top.
case:
  name: wetting_column
  description: prescribed wetting of a 20 x 20 x 20 mm column from its base

grid:
  type: column
  length: 0.02          # m
  cells: 20
  cross_section: 4.0e-4 # m2, 20 mm x 20 mm

time:
  end: 864000           # s, 10 days
  step: 3600            # s
  output_interval: 21600

flow:
  model: prescribed
  fields:
    # Column wetted at z = 0 (S = 1), closed at z = L = 0.02 m, linear diffusion with
    # D = 8e-10 m2/s, by the method of images (Carslaw and Jaeger 1959, §2.5): the
    # first four pairs of erfc terms, exact at t = 0 (S = S0 = 0.65 everywhere):
    # S = S0 + (1 - S0) sum_n (-1)^n [erfc((2nL + z)/s) + erfc((2(n+1)L - z)/s)],
    # s = 2 sqrt(D t). The whole column is above S = 0.99 after about 9 days.
    saturation: "0.65 + 0.35 * clip(erfc(z / sqrt(3.2e-9 * t)) + erfc((0.04 - z) / sqrt(3.2e-9 * t)) - erfc((0.04 + z) / sqrt(3.2e-9 * t)) - erfc((0.08 - z) / sqrt(3.2e-9 * t)) + erfc((0.08 + z) / sqrt(3.2e-9 * t)) + erfc((0.12 - z) / sqrt(3.2e-9 * t)) - erfc((0.12 + z) / sqrt(3.2e-9 * t)) - erfc((0.16 - z) / sqrt(3.2e-9 * t)), 0, 1)"
    gas_pressure: "1.0e5 + 3.0e5 * (t / 259200) * exp(1 - t / 259200) * z / 0.02"
    liquid_pressure: "1.0e5"
  material:
    porosity: 0.389
    permeability: 2.0e-21

probes:
  P1: [0.01, 0.01, 0.015]
  base: [0.01, 0.01, 0.0005]
