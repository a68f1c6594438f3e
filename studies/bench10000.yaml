# The scale benchmark: 10,000 variants x the four cycles (make bench-sweep STUDY=bench10000).
# Eight batches of 1,250: four per core on two cores, each job paying its process start once.
vehicle: malibu
description: 10,000-variant benchmark sweep
cycles: [udds, hwfet, us06, la92]
batch_size: 1250
factors:
  test_weight: [emissions, fuel_economy]
  road_load_scale: [0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25]
  displacement_scale: [0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1, 1.15, 1.2]
  final_drive_ratio: [2.4, 2.45, 2.5, 2.55, 2.6, 2.65, 2.7, 2.75, 2.8, 2.85, 2.89, 2.95, 3.0, 3.05, 3.1, 3.15, 3.2, 3.25, 3.3, 3.35, 3.4, 3.45, 3.5, 3.55, 3.6]
  shift_strategy: [alphashift, table]
