# Desiccation cracking of a mining waste: a 225 mm disk, 8 mm thick, dried from its top,
# held as the seed states it by a sheet of nodes 0.1 mm above the base on which the soil
# slides above τ_y. A prediction: the scene and every value of
# cases/desiccation_16mm.yaml (the calibration case; its header gives
# each assumed value with its source or reasoning), unchanged but for the thickness, the
# finer node spacing and times scaled with the thickness. Full-size figures:
# docs/desiccation.md.
#
# Node spacing: l_m = 5 mm, the coarser of two densities at which both the spacing and the
# initiation agree (the 16 mm case likewise: 6 and 4.8 mm): five random grids crack
# 34.2 mm apart on average, four at l_m = 4 mm 36.4 mm (6.2 %), and initiate at 8.60 and
# 8.49 d (1.3 %). One grid against another moves this disk's spacing by 10-20 % (the
# cascade's path), more than the two densities differ; l_m = 4 mm costs 3.3 times the
# wall time (1125 against 342 s, the two run at once).
#
# Flow runs on a 1-D column mapped by depth onto the 3-D lattice: drying is laterally
# uniform and cracks do not carry flow in the seed's model (tests/test_desiccation.py
# compares column flow with full 3-D flow on a reduced disk).

extends: desiccation_16mm.yaml

case:
  name: desiccation_8mm
  description: desiccation cracking of a 225 mm mining-waste disk, 8 mm thick, on a sliding base
grid:
  sample: {height: 0.008}
  l_m: 0.005
time:
  end: 1.3e6            # s, about 15 days
  step: 21600
  output_interval: 86400
