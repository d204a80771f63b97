# Desiccation cracking of a mining waste: a 225 mm disk, 4 mm thick, dried from its top,
# held as the seed states it by a sheet of nodes 0.1 mm above the base on which the soil
# slides above τ_y. A prediction: the scene and every value of
# cases/desiccation_16mm.yaml (the calibration case; its header gives
# each assumed value with its source or reasoning), unchanged but for the thickness, the
# finer node spacing and times scaled with the thickness. Full-size figures:
# docs/desiccation.md.
#
# Node spacing: l_m = 2.8 mm (1.4 cells through the thickness), the coarsest at which both
# the spacing and the initiation agree with another density's: three random grids crack
# 13.1 mm apart on average, three at 3.2 mm 12.7 mm (3.6 %), and the vertical strain at
# initiation is 2.23 % on average against 2.27 and 2.26 % on two grids at 2.5 mm (2 %),
# where at 3.2 mm it falls to 2.08 % (8 %). At 2.5 mm the wall time is 2.4-6.4 h and one
# grid cracks with cells cut loose between paired cracks (7.4 mm), another 14.6 mm apart.
#
# Flow runs on a 1-D column mapped by depth onto the 3-D lattice: drying is laterally
# uniform and cracks do not carry flow in the seed's model (tests/test_desiccation.py
# compares column flow with full 3-D flow on a reduced disk).

extends: desiccation_16mm.yaml

case:
  name: desiccation_4mm
  description: desiccation cracking of a 225 mm mining-waste disk, 4 mm thick, on a sliding base
grid:
  sample: {height: 0.004}
  l_m: 0.0028
time:
  end: 6.5e5            # s, about 7.5 days
  step: 10800
  output_interval: 43200
