# Example of a track given by a logged lap. THE SPEED TRACE IS SYNTHETIC, not logged
# from a car: a point-mass lap of an invented 3.3 km circuit at 10 Hz, written by
# scripts/make_measured_examples.py. Replace it with your own logger export, e.g.
#   speed_trace: {file: my-lap.csv, time_column: Time, speed_column: GPS Speed, speed_unit: m/s}
# Without speed_range the range is the trace's lowest to highest speed (here 70-213.8
# km/h); pmi, sweep and batch then also report the lap-time-weighted
# pmi_time_weighted, abi_time_weighted, cpl_variation_front_time_weighted and
# cpl_variation_rear_time_weighted.
name: example lap (synthetic trace)
speed_trace: example-lap-trace.csv   # columns time_s, speed_kmh; relative to this file
road_class: C
downforce: high         # informational
bump_level: medium      # informational
