# A car whose nonlinear equations run away at 150 km/h even on a class A road: the
# rear ride height the aero map sees (induced angle) leaves the range where the
# quadratic map gives downforce. An earlier bundled F3 car, kept for the simulate tests.
name: F3 runaway
sprung_mass: 506.353         # kg, with driver and fuel (total fitted, 550-565)
pitch_inertia: 494.359       # kg m^2 about the sprung CG (fitted, 380-750)
wheelbase: 2800             # mm (Dallara F312)
cg_to_front_axle: 1540    # mm (a), fitted within 40-45 % front weight
static_ride_height:            # mm at the axles, at rest
  front: 27.6115         # fitted (20-40)
  rear: 36             # paper: 36 mm
front:                         # per corner
  unsprung_mass: 10.3741   # kg
  tyre_rate: 103.418       # N/mm, vertical (fitted, 100-200)
  spring_rate: 97.0177     # N/mm at the spring (fitted, 80-250)
  motion_ratio: 1       # wheel travel / spring travel
  damping: 2048.36       # N s/m at the wheel, linear (fitted, 1500-6000)
  bump_stop:
    gap: 0                 # mm at the spring, from static (paper: 0 mm, engaged from static)
    coefficients: [82.6894, 0.170188, 0.00143603, 0.387847]   # a1..a4: N/mm, N/mm^2, N/mm^3, N/mm^4
rear:                         # per corner
  unsprung_mass: 11.4861   # kg
  tyre_rate: 185.406       # N/mm, vertical (fitted, 100-200)
  spring_rate: 80.1419     # N/mm at the spring (fitted, 80-250)
  motion_ratio: 1       # wheel travel / spring travel
  damping: 4361.51       # N s/m at the wheel, linear (fitted, 1500-6000)
  bump_stop:
    gap: 6                 # mm at the spring, from static (paper: 6 mm)
    coefficients: [4.45455, 8.0e-09, 2.0e-09, 0.137463]   # a1..a4: N/mm, N/mm^2, N/mm^3, N/mm^4
aero:
  reference_area: 1          # m^2 (S); C_z below is C_z S
  air_density: 1.225         # kg/m^3
  ride_height_reference: road  # road | inertial
  # Fitted as a front-axle load map F and a rear-axle load map R with
  # C_z = F + R and C_m = -R; R peaks near the stall ride height, so below it
  # lowering the rear loses downforce (dC_z/dh_r > 0: diffuser stall).
  cz: {c0: 3.47563, hf: 0.00604599, hr: 0.030702, hf2: -0.000135922, hr2: -0.000842409, hfhr: 0}
  cm: {c0: -2.09341, hf: -0.00879669, hr: -0.0270383, hf2: 0, hr2: 0.000842409, hfhr: 0}
