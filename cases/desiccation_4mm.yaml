# Desiccation cracking of a mining waste: a 225 mm disk, 4 mm thick, dried from its top,
# held as the seed states it by a sheet of nodes 0.1 mm above the base on which the soil
# slides above τ_y. A prediction: the scene and every value of
# cases/desiccation_16mm.yaml (the calibration case; its header gives
# each assumed value with its source or reasoning), unchanged but for the thickness, the
# finer node spacing (l_m = 2.5 mm, as the 4 mm compliant-base variant) and times
# scaled with the thickness. Full-size figures: docs/desiccation.md.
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
  l_m: 0.0025
time:
  end: 6.5e5            # s, about 7.5 days
  step: 10800
  output_interval: 43200
