# The swelling case mid-way (cases/swelling.yaml): the vertical stress at P1 after
# 4 days, while the wetting front passes, against the finest run (80 cells, 3 h
# coupling steps). At 10 days every setting gives the same stress (the study
# swelling.yaml); here the coupling step, the cells, the iterated scheme and the
# continuum check differ. Flow steps are at most 1 h in every run (the case's).
#   coupler study cases/studies/swelling_transient.yaml
study:
  name: swelling_transient
  description: bentonite swelling stress at 4 days vs wall time
  warm_up: true
case: ../swelling.yaml
set: [time.end=345600, time.output_interval=86400]
metric: {kind: final_value, variable: stress, probe: P1, component: [2, 2], scale: -1,
         unit: Pa, time: 345600}
reference:
  kind: finest
  run: "cells (lattice, 3 h)/80 cells"
  text: "the finest run (80 cells, 3 h coupling steps); stress at P1 at 4 days"
series:
  coupling step (lattice, 20 cells):
    vary: time.step
    label: "{} s"
    values: [86400, 43200, 21600, 10800]
  cells (lattice, 3 h):
    set: [time.step=10800]
    vary: grid.cells
    label: "{} cells"
    values: [5, 10, 20, 40, 80]
  iterated coupling (20 cells):
    set: [coupling.scheme=iterated]
    vary: time.step
    label: "{} s"
    values: [86400, 21600]
  continuum FEM check (20 cells):
    case: ../swelling_continuum.yaml
    set: [time.end=345600, time.output_interval=86400]
    vary: time.step
    label: "{} s"
    values: [86400, 21600]
output:
  directory: ../../results/studies/swelling_transient
  chart: ../../docs/study_swelling_transient.png
