# Infiltration into a vertical column of a Gardner soil (Richards' equation).
#
# Gardner's exponential soil, S* = exp(α P_c) and k_r = S* (retention `exponential`,
# relative permeability `power_law` with n_l = 1), makes Richards' equation linear in
# S*: an advection-diffusion equation with D = k / (μ Δθ α) and v = k ρ g / (μ Δθ),
# Δθ = φ (1 − S_lr). With the surface held at S* = 0.9 and a uniform initial S* = 0.05
# its solution is Ogata and Banks' (1961) erfc series, used by the tests as the exact
# reference (tests/test_flow.py). The base is held at the initial state, which lets
# the initial gravity drainage leave as it would from a deep column.
# α = 2 /m of head (P0 = 0.5 m of water), k = 1e-12 m2, φ = 0.4, S_lr = 0.1.
case:
  name: infiltration_column
  description: Richards infiltration into a Gardner soil, against the exact solution

grid:
  type: column
  length: 2.0            # m
  cells: 100

time:
  end: 7200.0            # s
  step: 600.0
  output_interval: 1800.0

flow:
  model: richards
  material: {porosity: 0.4, permeability: 1.0e-12}
  capillary_pressure: {model: exponential, alpha: 2.0447785e-4, S_lr: 0.1}   # 1/Pa
  relative_permeability: {model: power_law, n_l: 1, S_lr: 0.1}
  initial: {saturation: 0.145}           # S* = 0.05
  boundaries:
    surface: {surface: top, type: fixed, saturation: 0.91}      # S* = 0.9
    deep: {surface: bottom, type: fixed, saturation: 0.145}
  time_stepping: {initial: 1.0, maximum: 36.0}

probes:
  depth_0.2m: [0.5, 0.5, 1.8]
  depth_0.5m: [0.5, 0.5, 1.5]
