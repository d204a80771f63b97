# Wetting of a confined 20 mm column from its base, with prescribed fields.
#
# The most complete case available until the flow and lattice components exist: the
# saturation follows the linear-diffusion solution for a column wetted at z = 0 and
# closed at the top, with an effective moisture
# diffusivity chosen so that the whole column saturates in about 9 days, as in the
# seed's bentonite swelling test (PHYSICS.md §5). Gas pressure rises while trapped air
# is compressed and relaxes as it dissolves: a smooth bump of 0.05 MPa.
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
    # Column wetted at z = 0, closed at z = L = 0.02 m: the first two modes of the
    # diffusion series (Crank 1975, Eq. 4.17 form), clipped to [S0, 1]:
    # S = S0 + (1 - S0) (1 - 4/pi sum sin((2n+1) pi z / 2L) exp(-(2n+1)^2 b t) / (2n+1))
    # with S0 = 0.65, b = pi^2 D / (4 L^2) = 5.55e-6 1/s (D = 9e-10 m2/s).
    saturation: "0.65 + 0.35 * clip(1 - 4 / pi * (sin(pi * z / 0.04) * exp(-5.55e-6 * t) + sin(3 * pi * z / 0.04) * exp(-9 * 5.55e-6 * t) / 3), 0, 1)"
    gas_pressure: "1.0e5 + 5.0e4 * (t / 259200) * exp(1 - t / 259200) * z / 0.02"
    liquid_pressure: "1.0e5"
  material:
    porosity: 0.389
    permeability: 2.0e-21

probes:
  P1: [0.01, 0.01, 0.015]
  base: [0.01, 0.01, 0.0005]
