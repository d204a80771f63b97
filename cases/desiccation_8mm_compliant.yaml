# Desiccation cracking of a mining waste: a 225 mm disk, 8 mm thick, dried from its top
# (seed §4, after the tests of Rodríguez et al. 2007). A prediction: the scene and every
# value of cases/desiccation_16mm_compliant.yaml (the calibration case of this
# compliant-base variant of cases/desiccation_8mm.yaml), unchanged but for the
# thickness, the finer node spacing (l_m = 4 mm, to resolve the thickness), and
# times scaled with the thickness.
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
# - the bottom layer of nodes is bonded to the base plate by a bond that does not fail
#   (`bond: unbreakable`): with a breakable bond the disk first peels off the base at
#   its rim (shear and peel at the restrained free edge) and never cracks inside;
# - the bond is compliant: a layer of stiffness k_i = 6.4e6 Pa/m per unit plan area
#   (`interface_stiffness`) in series with the elements from the held nodes, calibrated
#   on the 16 mm crack spacing (the seed's 99–101 mm). Held rigidly, the layer's stress
#   is back to its restrained value one thickness from a crack, and the spacing stays
#   near one thickness whatever the strength curves (15 mm through the thickness, 25 mm
#   on the top face at 16 mm); the seed's 6 thicknesses need a longer transfer length,
#   here λ = √(E h / k_i) ≈ 43 mm at 16 mm (E = 0.75 MPa at S = 0.924): the restraint of
#   a soil layer on a plate through its wet base (Groisman and Kaplan 1994: spacing per
#   thickness grows as the substrate's hold weakens);
# - the strength criterion uses the resultant facet stress |F|/A (min_projection 1):
#   with the seed's projected area (Eq. 4) shear-dominated facets near the restrained
#   rim reach "strength" at half the in-plane stress and debond first;
# - the eigenstrain is incremental (Eq. 11: Δσ' = E Δε_s), so that E rising as the
#   soil dries stiffens what comes next and does not rescale the stress already there.
#
# Flow runs on a 1-D column mapped by depth onto the 3-D lattice: drying is laterally
# uniform and cracks do not carry flow in the seed's model (tests/test_desiccation.py
# compares column flow with full 3-D flow on a reduced disk).

extends: desiccation_16mm_compliant.yaml

case:
  name: desiccation_8mm_compliant
  description: desiccation cracking of a 225 mm mining-waste disk, 8 mm thick, on a compliant base
grid:
  sample: {height: 0.008}
  l_m: 0.004
time:
  end: 1.3e6            # s, about 15 days
  step: 21600
  output_interval: 86400
mechanics:
  supports:
    base: {nodes: z < 0.002}
