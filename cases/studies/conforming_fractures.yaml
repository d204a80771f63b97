# Accuracy against cost of the two fracture discretisations of the seed (§2.4): the
# flow rate along one planar fracture (cases/single_fracture_flow.yaml) against the
# cubic law Q = ρ b³ W Δp / (12 μ L), ρ = 997.08 kg/m3 at 1.7e5 Pa and 25 °C,
# μ = 8.904e-4 Pa s, b = 1e-4 m, W = 0.05 m, Δp = 1e5 Pa, L = 0.1 m.
#   coupler study cases/studies/conforming_fractures.yaml
study:
  name: conforming_fractures
  description: flow along one fracture, Case 1 (zigzag facets) and Case 2 (node pairs)
  warm_up: true
case: ../single_fracture_flow.yaml
metric: {kind: final_value, variable: rate_inlet_water, unit: kg/s}
reference:
  kind: value
  value: 0.004665656158120439
  text: "cubic law Q = ρ b³ W Δp / (12 μ L) = 4.666e-3 kg/s"
series:
  Case 1 (crossed facets):
    vary: grid.l_m
    label: "l_m {} m"
    values: [0.01, 0.007, 0.005, 0.0035]
  Case 2 (conforming):
    set: [grid.conforming_fractures=true]
    vary: grid.l_m
    label: "l_m {} m"
    values: [0.01, 0.007, 0.005, 0.0035]
output:
  directory: ../../results/studies/conforming_fractures
  chart: ../../docs/study_conforming_fractures.png
