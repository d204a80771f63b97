# Accuracy against cost for the seed's bentonite swelling test (cases/swelling.yaml):
# the vertical swelling stress at P1 after 10 days against the seed's 5.12 MPa
# (E alpha_s (1 - 0.65) + 0.12 MPa = 5.1222 MPa when the sample is saturated). Sweeps:
# the explicit coupling step (6 h is the case's), the cells of the column, the
# iterated coupling scheme, and the continuum (dolfinx FEM) check in place of the
# lattice. What is left at the finest settings is physics, not discretisation: the
# column is not quite saturated at 10 days (the trapped air).
#   coupler study cases/studies/swelling.yaml
study:
  name: swelling
  description: bentonite swelling stress at 10 days vs wall time
  warm_up: true
case: ../swelling.yaml
set: [time.output_interval=864000]
metric: {kind: final_value, variable: stress, probe: P1, component: [2, 2], scale: -1,
         unit: Pa}
reference:
  kind: value
  value: 5.12e6
  text: "the seed's 5.12 MPa swelling stress (saturated sample)"
series:
  coupling step (lattice, 20 cells):
    vary: time.step
    label: "{} s"
    values: [172800, 86400, 43200, 21600, 10800]
  cells (lattice, 6 h):
    vary: grid.cells
    label: "{} cells"
    values: [5, 10, 40, 80]
  iterated coupling (20 cells):
    set: [coupling.scheme=iterated]
    vary: time.step
    label: "{} s"
    values: [86400, 21600]
  continuum FEM check (20 cells):
    case: ../swelling_continuum.yaml
    vary: time.step
    label: "{} s"
    values: [86400, 21600]
output:
  directory: ../../results/studies/swelling
  chart: ../../docs/study_swelling.png
