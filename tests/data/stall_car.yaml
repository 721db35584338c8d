# A car with a root on the stability limit: at 62.5 km/h a root of the linear model
# sits at -5.4e-7 +/- 35.3j 1/s (damping ratio about -1.5e-8). It is an earlier
# bundled F3 car with a 1 mm rear bump-stop gap and a 184 N/mm rear spring, kept
# here so the test does not depend on the current bundled car.
name: F3 stall
sprung_mass: 506.353
pitch_inertia: 494.359
wheelbase: 2800.0
cg_to_front_axle: 1540.0
static_ride_height:
  front: 27.6115
  rear: 36.0
front:
  unsprung_mass: 10.3741
  tyre_rate: 103.418
  spring_rate: 97.0177
  motion_ratio: 1.0
  damping: 2048.36
  bump_stop:
    gap: 0.0
    coefficients:
    - 82.6894
    - 0.170188
    - 0.00143603
    - 0.387847
rear:
  unsprung_mass: 11.4861
  tyre_rate: 185.406
  spring_rate: 184.0
  motion_ratio: 1.0
  damping: 4361.51
  bump_stop:
    gap: 1.0
    coefficients:
    - 4.45455
    - 8.0e-09
    - 2.0e-09
    - 0.137463
aero:
  reference_area: 1.0
  air_density: 1.225
  ride_height_reference: road
  cz:
    c0: 3.47563
    hf: 0.00604599
    hr: 0.030702
    hf2: -0.000135922
    hr2: -0.000842409
    hfhr: 0.0
  cm:
    c0: -2.09341
    hf: -0.00879669
    hr: -0.0270383
    hf2: 0.0
    hr2: 0.000842409
    hfhr: 0.0
