# The sweep benchmark: 1,000 variants x the four cycles (make bench-sweep).
vehicle: malibu
description: 1,000-variant benchmark sweep
cycles: [udds, hwfet, us06, la92]
batch_size: 125
factors:
  test_weight: [emissions, fuel_economy]
  road_load_scale: [0.85, 0.9, 0.95, 1.0, 1.05]
  displacement_scale: [0.8, 0.9, 1.0, 1.1, 1.2]
  final_drive_ratio: [2.5, 2.6, 2.7, 2.8, 2.89, 3.0, 3.1, 3.2, 3.3, 3.4]
  shift_strategy: [alphashift, table]
