# Desiccation cracking of a mining waste: a 225 mm disk, 4 mm thick, dried from its top,
# held as the seed states it by a sheet of nodes 0.1 mm above the base on which the soil
# slides above τ_y. A prediction: the scene and every value of
# cases/desiccation_16mm.yaml (the calibration case; its header gives
# each assumed value with its source or reasoning), unchanged but for the thickness, the
# finer node spacing and times scaled with the thickness. Full-size figures:
# docs/desiccation.md.
#
# Node spacing: the coarser of two densities whose mean spacings over three random grids
# agree within 10 % (l_m = 3.2 mm: 12.7 mm; 2.8 mm: 13.1 mm, 3.6 % apart), as the 16 mm
# case (6 and 4.8 mm) and the 8 mm case (5 and 4 mm). Through the thickness that is 1.25
# cells; the drying is uniform through it (docs/desiccation.md). At l_m = 2.5 mm one grid
# cracks with cells cut loose between paired cracks (7.4 mm) where another gives 14.6 mm,
# at 6-16 times the wall time.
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
  l_m: 0.0032
time:
  end: 6.5e5            # s, about 7.5 days
  step: 10800
  output_interval: 43200
