# Swelling of confined bentonite wetted from its base: the seed's 20-node column (§3),
# driven by prescribed flow fields until the two-phase flow component exists.
#
# 20 x 20 x 20 mm sample, 20 nodes and 19 lattice elements, fully confined: every node
# held laterally (a column), the end nodes held vertically. E = 18 MPa, alpha_s = 0.794
# (seed, from a 5 MPa swelling stress for a saturation rise 0.65 -> 1), initial
# isotropic stress 0.12 MPa (compression), pore pressure max(P_g, P_l) (Eq. 6).
# Flow fields: the saturation of cases/wetting_column.yaml (linear diffusion by the
# method of images, S = 0.65 at t = 0, whole column above 0.99 after about 9 days) and
# a trapped-air over-pressure that rises and relaxes in the upper part (a smooth bump
# of 0.3 MPa above 0.1 MPa, largest at the top).
# Expected: a confined column carries one force, so the stress is
# -(E alpha_s mean(dS) + 0.12 MPa) + alpha_p-term, about 5.09 MPa at 10 days and
# 5.12 MPa when fully saturated; with alpha_p > 0 the gas over-pressure adds
# compression while it lasts (seed Fig. 6). Variants:
#   --set mechanics.coupling.biot_coefficient=0.5 (or 1).
case:
  name: swelling_column
  description: confined bentonite column wetted from its base (prescribed flow)

grid:
  type: column
  length: 0.02
  cells: 20
  cross_section: 4.0e-4

time:
  end: 864000           # 10 days
  step: 3600
  output_interval: 21600

flow:
  model: prescribed
  fields:
    saturation: "0.65 + 0.35 * clip(erfc(z / sqrt(3.2e-9 * t)) + erfc((0.04 - z) / sqrt(3.2e-9 * t)) - erfc((0.04 + z) / sqrt(3.2e-9 * t)) - erfc((0.08 - z) / sqrt(3.2e-9 * t)) + erfc((0.08 + z) / sqrt(3.2e-9 * t)) + erfc((0.12 - z) / sqrt(3.2e-9 * t)) - erfc((0.12 + z) / sqrt(3.2e-9 * t)) - erfc((0.16 - z) / sqrt(3.2e-9 * t)), 0, 1)"
    gas_pressure: "1.0e5 + 3.0e5 * (t / 259200) * exp(1 - t / 259200) * z / 0.02"
    liquid_pressure: "1.0e5"
  material: {porosity: 0.389, permeability: 2.0e-21}

mechanics:
  model: rbsn
  material:
    youngs_modulus: 18.0e6
  coupling:
    swelling_coefficient: 0.794
    biot_coefficient: 0.0
    pore_pressure: max
  initial_stress: -0.12e6
  supports:
    column: {nodes: "1", fix: [ux, uy, rx, ry, rz]}
    ends: {nodes: "(z < 0.001) + (z > 0.019)", fix: [uz]}

probes:
  P1: [0.01, 0.01, 0.015]
