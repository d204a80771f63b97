# Accuracy against cost for fracture through softening: the 2-D uniaxial tension prism
# (cases/uniaxial_tension_2d.yaml), the work of the loading plate until the crack has
# crossed the specimen against the energy balance W = G_F A = 100 J/m2 x 0.05 m2 = 5 J.
# Sweeps: node spacing (Woodbury updates, the default), the same with refactorisation
# after every event (same answer, more time), CG with GAMG instead of the direct
# solver, and the coupling step (the displacement increment between steps).
#   coupler study cases/studies/uniaxial_tension.yaml
study:
  name: uniaxial_tension
  description: 2-D uniaxial tension, dissipated energy vs wall time
  warm_up: true
case: ../uniaxial_tension_2d.yaml
metric: {kind: final_value, variable: load_work, unit: J}
reference:
  kind: value
  value: 5.0
  text: "energy balance W = G_F A = 5 J (100 J/m2 over the 0.05 m2 section)"
series:
  node spacing (woodbury):
    vary: grid.l_m
    label: "l_m {} m"
    values: [0.006, 0.005, 0.004, 0.003, 0.0025]
  node spacing (refactor):
    set: [mechanics.solver.fracture_updates=refactor]
    vary: grid.l_m
    label: "l_m {} m"
    values: [0.006, 0.004, 0.003]
  CG + GAMG:
    set: [mechanics.solver.type=cg]
    vary: grid.l_m
    label: "l_m {} m"
    values: [0.006, 0.004]
  coupling step (l_m 4 mm):
    set: [grid.l_m=0.004]
    vary: time.step
    label: "{} s"
    values: [10, 5, 1]
output:
  directory: ../../results/studies/uniaxial_tension
  chart: ../../docs/study_uniaxial_tension.png
