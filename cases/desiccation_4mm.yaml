# Desiccation cracking of a mining waste: a 225 mm disk, 4 mm thick, dried from its top,
# held as the seed states it by a sheet of nodes 0.1 mm above the base on which the soil
# slides above τ_y. A prediction: the scene and every value of
# cases/desiccation_16mm.yaml (the calibration case; its header gives
# each assumed value with its source or reasoning), unchanged but for the thickness, the
# finer node spacing (l_m = 2.5 mm, as the 4 mm compliant-base variant) and times
# scaled with the thickness. Full-size figures: the README's desiccation section.
#
# Flow runs on a 1-D column mapped by depth onto the 3-D lattice: drying is laterally
# uniform and cracks do not carry flow in the seed's model (tests/test_desiccation.py
# compares column flow with full 3-D flow on a reduced disk).
case:
  name: desiccation_4mm
  description: desiccation cracking of a 225 mm mining-waste disk, 4 mm thick, on a sliding base

grid:
  type: voronoi
  sample: {shape: cylinder, radius: 0.1125, height: 0.004}
  l_m: 0.0025
  seed: 1
  sheets:
    base: {surface: bottom, offset: 1.0e-4}   # the seed's held node layer, 0.1 mm up

time:
  end: 6.5e+05            # s, about 7.5 days
  step: 10800
  output_interval: 43200

flow:
  model: two-phase
  material: {porosity: 0.45, permeability: 1.0e-15, temperature: 295.15}
  capillary_pressure: {model: van_genuchten, P0: 5.0e4, lambda: 0.35}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.35}
  initial: {saturation: 1.0, liquid_pressure: 101325.0}
  gravity: 0
  boundaries:
    top: {surface: top, type: evaporation, relative_humidity: 0.757,
          resistance_length: 0.37, vapour_diffusivity: 2.83e-5}

mechanics:
  model: rbsn
  material:
    youngs_modulus: "interp(S, [0.6, 0.9, 1.0], [3.0e6, 0.35e6, 0.2e6]) * (1 + 1.4 * (S >= 0.9))"
    tensile_strength: "interp(S, [0.6, 1.0], [40.0e3, 12.0e3])"
    fracture_energy: 1.0
    softening: linear
    teeth: 2
    min_projection: 1.0
  coupling: {swelling_coefficient: 0.358, eigenstrain: incremental}
  supports:
    base: {surface: bottom, nodes: "z < 2.0e-4", bond: unbreakable,   # the sheet
           interface_yield: 5.0e3}

coupling:
  flow_column: {cells: 16}

post:
  cracks: true
  crack_surface: top    # cracks as seen on the drying face: spacing and initiation
