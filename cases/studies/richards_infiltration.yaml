# Accuracy against cost for Richards infiltration into a Gardner soil
# (cases/infiltration_column.yaml), measured against the exact solution (Ogata & Banks'
# erfc series; flow.analytic.gardner_infiltration): RMS saturation error over the
# column after 2 h. Three sweeps: space and time refined together (the convergence
# test of tests/test_flow.py), cells at a fixed fine step (space error alone), and
# the step at 400 cells (time error alone).
#   coupler study cases/studies/richards_infiltration.yaml
study:
  name: richards_infiltration
  description: Richards infiltration, error vs wall time
case: ../infiltration_column.yaml
set: [time.step=7200, time.output_interval=7200]
metric: {kind: gardner_rms}
reference:
  kind: exact
  text: "Ogata & Banks (1961) series for Gardner's soil at t = 2 h (RMS of S)"
series:
  space and time together:
    runs:
      25 cells: [grid.cells=25, flow.time_stepping.maximum=144]
      50 cells: [grid.cells=50, flow.time_stepping.maximum=72]
      100 cells: [grid.cells=100, flow.time_stepping.maximum=36]
      200 cells: [grid.cells=200, flow.time_stepping.maximum=18]
      400 cells: [grid.cells=400, flow.time_stepping.maximum=9]
  cells at dt 9 s:
    set: [flow.time_stepping.maximum=9]
    vary: grid.cells
    label: "{} cells"
    values: [25, 50, 100, 200]
  step at 400 cells:
    set: [grid.cells=400]
    vary: flow.time_stepping.maximum
    label: "dt ≤ {} s"
    values: [288, 144, 72, 36, 18]
output:
  directory: ../../results/studies/richards_infiltration
  chart: ../../docs/study_richards_infiltration.png
