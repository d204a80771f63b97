# Infiltration into a dry van Genuchten soil: the stiff Richards problem used to map
# where Newton fails without step cutting (scripts/newton_map.py, docs/newton_map.png).
#
# A 1 m column at saturation 0.15 wetted at its top (S = 0.99); van Genuchten retention
# with P0 = 5 kPa and vG–Mualem relative permeability with the same λ. The smaller λ
# (the wider pore-size distribution), the sharper the wetting front and the larger the
# jump in k_r across it; with fixed steps (grow 1, minimum = initial = maximum) Newton
# fails above a λ-dependent step, while the default adaptive steps (cut × 0.25 on
# failure) always get through. Placeholder soil: a sandy loam.
case:
  name: dry_infiltration
  description: infiltration into a dry van Genuchten soil (Newton robustness)

grid: {type: column, length: 1.0, cells: 50}

time:
  end: 3600.0
  step: 3600.0

flow:
  model: richards
  primary_variable: pressure   # the map is of Newton on the pressure alone (the
  #   default, switching to saturation in unsaturated cells, converges further)
  material: {porosity: 0.4, permeability: 1.0e-12}
  capillary_pressure: {model: van_genuchten, P0: 5.0e3, lambda: 0.5}
  relative_permeability: {model: van_genuchten_mualem, lambda: 0.5}
  initial: {saturation: 0.15}
  boundaries:
    surface: {surface: top, type: fixed, saturation: 0.99}
  time_stepping: {initial: 10.0, maximum: 900.0}
