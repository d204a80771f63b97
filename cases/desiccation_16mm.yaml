# Desiccation cracking of a mining waste: a 225 mm disk, 16 mm thick, dried from its top
# (seed §4, after the tests of Rodríguez et al. 2007), held as the seed states it: by a
# sheet of nodes 0.1 mm above the base, on which the soil slides above a shear stress
# τ_y. Calibration case (see below); cases/desiccation_8mm.yaml and _4mm.yaml are this
# file but for the thickness, the node spacing and the times, as predictions. Full-size
# figures: docs/desiccation.md. The variant
# cases/desiccation_16mm_compliant.yaml (_8mm_compliant, _4mm_compliant) holds the volume
# nodes below l_m / 2 through a calibrated compliant layer instead.
#
# From the seed: disk 225 mm across; initially saturated; drying from the top at 22 °C
# through a vapour-diffusion resistance δ = 0.37 m (Eq. 15, D_v = 2.83e-5 m2/s) to
# 75.7 % relative humidity; the bottom layer of nodes held, all others free; no side
# bond, no gravity, no load; cracks not coupled into flow; α_s = 0.358 (Eq. 10, from a
# mean vertical strain of 2.72 % at crack initiation at saturation 0.924, 16 mm);
# E × 2.4 for saturations 0.9–1.0 (the seed's calibration on the 16 mm test).
#
# Not in the seed (its Table 1 and Fig. 7 are lost); assumed here:
# - porosity 0.45 and permeability 1e-15 m2 (a silty, non-plastic mining waste);
#   van Genuchten P0 = 50 kPa, λ = 0.35 (Eq. 16), vG–Mualem relative permeability:
#   a silt's retention curve, air entry near 50 kPa;
# - E(S): a soft silt's suction stiffening, 0.2 MPa at S = 1, 0.35 MPa at S = 0.9 and
#   3 MPa at S = 0.6, linear in between, then × 2.4 for S ≥ 0.9 (the seed's factor);
#   the level was calibrated so that the 16 mm disk's top face cracks first near mean
#   saturation 0.924 (measured: see docs/desiccation.md);
# - tensile strength f_t(S): 12 kPa at S = 1 rising to 40 kPa at S = 0.6 (wet silts
#   and clays: a few kPa to a few tens of kPa);
# - fracture energy G_F = 1 J/m2 (wet fine soils: 0.5–5 J/m2), linear softening in
#   2 saw-teeth (with these soft, weak soils an element stores nearly G_F elastically
#   at its peak, so more teeth only add events: the element breaks through them at once);
# - the held layer is a sheet of nodes 0.1 mm above the base (`grid.sheets`), as in the
#   seed, bonded to the base plate by a bond that does not fail (`bond: unbreakable`):
#   with a breakable bond the disk first peels off the base at its rim (shear and peel
#   at the restrained free edge) and never cracks inside;
# - the soil slides on the plate above a shear stress τ_y = 5 kPa (`interface_yield`,
#   per unit plan area), calibrated on the 16 mm disk (the seed's spacing 99–101 mm;
#   at 2 and 3 kPa the disk slides without cracking, at 4-4.75 kPa the spacing is
#   134-142 mm (a crack fewer across the disk), at 5 kPa 108 mm; with the caps held
#   through each step's fracture events, as first built, 81 mm). Calibrated on 8 and
#   16 mm together there is no one value: the 8 mm disk (at l_m = 4 mm) widens about
#   as L_s (45.7 mm at 4 kPa, 36.0-38.3 mm at 4.5-5 kPa), within 15 % of the seed's
#   47.2-51.9 mm at 4 kPa only, where the 16 mm disk is 40 % over the seed's
#   98.8-101.3 mm; 5 kPa keeps the calibration case right (docs/desiccation.md,
#   desiccation_base_yield). Why a
#   sliding base: held rigidly, the layer's stress is back to its restrained value one
#   thickness from a crack and the spacing stays near one thickness whatever the
#   strength curves (15 mm through the thickness, 25 mm on the top face at 16 mm);
#   sliding, a slab of thickness h takes the length L_s = σ h / τ_y from a free edge
#   or a crack to build its stress σ back (h dσ/dx = τ_y), so the spacing scales with
#   the thickness (Groisman and Kaplan 1994: spacing per thickness grows as the
#   substrate's hold weakens); at f_t ≈ 17 kPa, L_s ≈ 55 mm at 16 mm, less than the
#   disk's radius, so the centre of each disk is held as firmly as on a rigid base when
#   it first cracks;
#   wet silt on a smooth plate: a few kPa of adhesion;
# - the strength criterion uses the resultant facet stress |F|/A (min_projection 1):
#   with the seed's projected area (Eq. 4) shear-dominated facets near the restrained
#   rim reach "strength" at half the in-plane stress and debond first;
# - the eigenstrain is incremental (Eq. 11: Δσ' = E Δε_s), so that E rising as the
#   soil dries stiffens what comes next and does not rescale the stress already there.
#
# Flow runs on a 1-D column mapped by depth onto the 3-D lattice: drying is laterally
# uniform and cracks do not carry flow in the seed's model (tests/test_desiccation.py
# compares column flow with full 3-D flow on a reduced disk).
case:
  name: desiccation_16mm
  description: desiccation cracking of a 225 mm mining-waste disk, 16 mm thick, on a sliding base

grid:
  type: voronoi
  sample: {shape: cylinder, radius: 0.1125, height: 0.016}
  l_m: 0.006
  seed: 1
  sheets:
    base: {surface: bottom, offset: 1.0e-4}   # the seed's held node layer, 0.1 mm up

time:
  end: 2.6e6            # s, about 30 days
  step: 43200.0
  output_interval: 172800.0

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
