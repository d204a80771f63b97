# The seed's bentonite swelling test (§3, Figs. 5-6): two-phase wetting of a confined
# 20 mm cube from its base, coupled to the RBSN lattice (explicit staggered).
#
# Seed data: 20 nodes and 19 lattice elements (a column), fully confined; E = 18 MPa;
# alpha_s = 0.794 (5 MPa swelling stress for S 0.65 -> 1); porosity 0.389;
# permeability 2.0e-21 m2; initial S = 0.65, gas pressure 0.1 MPa, isotropic stress
# 0.12 MPa (compression); base held saturated at 0.5 MPa; no flow elsewhere; 25 C;
# 10 days. Not in the seed, chosen here (docs/theory.md §5):
#   - retention: van Genuchten with k_rl = S^3, k_rg = (1 - S)^3, the form used for
#     FEBEX-type bentonite compacted to about 1.6 g/cm3 in TOUGH and CODE_BRIGHT
#     models (lambda near 0.18, P0 of tens of MPa). The seed's own table is lost, so
#     P0 = 21 MPa and lambda = 0.1775 are calibrated here, within that range, so that
#     P1 passes S = 0.99 after 8 days and the whole column is saturated by 10 days,
#     as the seed reports; treat them as a calibration, not as measured data;
#   - dissolved air diffuses in the liquid with 2e-9 m2/s (air in water, 25 C);
#   - P1 at z = 17.5 mm, in the upper part where the air is trapped;
#   - flow steps of at most 1 h inside the 6 h coupling steps (converged in time).
# The confined column carries one force, so the stress is the same everywhere:
# -(E alpha_s mean(dS) + 0.12 MPa) - alpha_p dP. Variants (seed Fig. 6):
#   --set mechanics.coupling.biot_coefficient=0.5 (or 1).
case:
  name: swelling
  description: two-phase wetting and swelling of confined bentonite (seed section 3)

grid:
  type: column
  length: 0.02
  cells: 20
  cross_section: 4.0e-4
  nodes: ends          # end nodes on the faces: the lattice spans the sample

time:
  end: 864000           # 10 days
  step: 21600           # 6 h coupling steps
  output_interval: 21600

flow:
  model: two-phase
  material: {porosity: 0.389, permeability: 2.0e-21}
  capillary_pressure: {model: van_genuchten, P0: 21.0e6, lambda: 0.1775}
  relative_permeability: {model: power_law, n_l: 3, n_g: 3}
  initial: {saturation: 0.65, gas_pressure: 1.0e5}
  liquid_diffusivity: 2.0e-9
  boundaries:
    base: {surface: bottom, type: fixed, saturation: 1.0, liquid_pressure: 5.0e5}
  time_stepping: {initial: 10.0, maximum: 3600.0}

mechanics:
  model: rbsn
  material:
    youngs_modulus: 18.0e6
  coupling:
    swelling_coefficient: 0.794
    biot_coefficient: 0.0
    pore_pressure: max
  initial_stress: -0.12e6
  supports:
    column: {nodes: "1", fix: [ux, uy, rx, ry, rz]}
    ends: {nodes: "(z < 0.001) + (z > 0.019)", fix: [uz]}

probes:
  P1: [0.01, 0.01, 0.0175]
  base: [0.01, 0.01, 0.0005]
