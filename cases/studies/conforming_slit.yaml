# Accuracy against cost of the two fracture discretisations of the seed (§2.4) in
# mechanics: the crack volume of an open slit under 1 MPa (cases/pressurised_slit.yaml)
# against Sneddon's 2π p a² / E' = 5.655e-6 m² per metre times Feddersen's width
# factor 1.0403 for a/W = 1/8 (lattice.analytic.feddersen_volume_factor): 5.883e-6 m².
#   coupler study cases/studies/conforming_slit.yaml
study:
  name: conforming_slit
  description: open slit under 1 MPa, Case 1 (zigzag facets) and Case 2 (node pairs)
  warm_up: true
case: ../pressurised_slit.yaml
metric: {kind: crack_volume, unit: m2}
reference:
  kind: value
  value: 5.8828e-6
  text: "Sneddon 2π p a²/E' × Feddersen's 1.0403 = 5.883e-6 m²"
series:
  Case 1 (crossed facets):
    vary: grid.l_m
    label: "l_m {} m"
    values: [0.006, 0.004, 0.003, 0.0025, 0.002]
  Case 2 (conforming):
    set: [grid.conforming_fractures=true]
    vary: grid.l_m
    label: "l_m {} m"
    values: [0.006, 0.004, 0.003, 0.0025, 0.002]
output:
  directory: ../../results/studies/conforming_slit
  chart: ../../docs/study_conforming_slit.png
