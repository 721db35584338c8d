# Example of a car given by measured data: the aeroride F3 baseline
# (setups/f3-baseline.yaml) with its aero map fitted on load from a table and its rear
# bump stop fitted from a force-displacement curve.
#
# THE DATA ARE SYNTHETIC, not measurements: setups/measured/f3-aero-map.csv is the
# baseline's map plus a cubic diffuser-stall term and 0.3 % noise, and
# setups/measured/f3-rear-bump-stop.csv the baseline's rear bump stop plus noise
# (written by scripts/make_measured_examples.py). Replace them with your wind-tunnel,
# CFD or rig data; paths are relative to this file.
name: F3 measured-data example
sprung_mass: 506.353         # kg
pitch_inertia: 494.359       # kg m^2
wheelbase: 2800              # mm
cg_to_front_axle: 1540       # mm
static_ride_height:          # mm
  front: 27.6115
  rear: 36
front:
  unsprung_mass: 10.3741     # kg
  tyre_rate: 103.418         # N/mm
  spring_rate: 97.0177       # N/mm at the spring
  motion_ratio: 1
  damping: 2048.36           # N s/m
  bump_stop:
    gap: 0                   # mm
    coefficients: [82.6894, 0.170188, 0.00143603, 0.387847]
rear:
  unsprung_mass: 11.4861
  tyre_rate: 185.406
  spring_rate: 80.1419
  motion_ratio: 1
  damping: 4361.51
  bump_stop:
    gap: 6                   # mm at the spring, from static
    curve: measured/f3-rear-bump-stop.csv   # displacement_mm, force_n (synthetic)
aero:
  reference_area: 1          # m^2 (the table's coefficients are C_z S and C_m S)
  air_density: 1.225
  ride_height_reference: road
  map: measured/f3-aero-map.csv   # front/rear_ride_height_mm, cz, cm (synthetic)
  degree: 3                  # cubic: follows the stall better than the quadratic
  form: cm
