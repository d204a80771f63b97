# Accuracy against cost for desiccation cracking: the Colina-Roux mean crack spacing
# of the 16 mm layer (cases/desiccation_16mm_compliant.yaml) on a reduced
# 100 mm disk against node spacing; the reference is the finest 16 mm run (no exact
# value exists). The held base layer follows l_m (z < l_m / 2) and is held rigidly
# (the case's compliant layer has a transfer length of about 43 mm, too long for a
# 100 mm disk), the spacing measured through the thickness. This chart is where the
# rigidly held lattice's mesh sensitivity shows (G_F at the brittle limit); the full
# disks on their compliant base: scripts/desiccation_mesh_study.py.
#   coupler study cases/studies/desiccation_spacing.yaml
study:
  name: desiccation_spacing
  description: desiccation crack spacing (100 mm disk) vs node density
  warm_up: true
set: [grid.sample.radius=0.05, mechanics.supports.base.interface_stiffness=null,
      post.crack_surface=null]
metric: {kind: final_value, variable: mean_crack_spacing, unit: m}
reference:
  kind: finest
  run: "16 mm layer/l_m 4 mm"
  text: "the finest 16 mm run (l_m 4 mm); no exact spacing exists"
series:
  16 mm layer:
    case: ../desiccation_16mm_compliant.yaml
    runs:
      l_m 8 mm: [grid.l_m=0.008, "mechanics.supports.base.nodes=z < 0.004"]
      l_m 7 mm: [grid.l_m=0.007, "mechanics.supports.base.nodes=z < 0.0035"]
      l_m 6 mm: [grid.l_m=0.006, "mechanics.supports.base.nodes=z < 0.003"]
      l_m 5 mm: [grid.l_m=0.005, "mechanics.supports.base.nodes=z < 0.0025"]
      l_m 4 mm: [grid.l_m=0.004, "mechanics.supports.base.nodes=z < 0.002"]
output:
  directory: ../../results/studies/desiccation_spacing
  chart: ../../docs/study_desiccation_spacing.png
