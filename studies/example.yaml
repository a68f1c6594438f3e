# A small study of the Malibu: mpg against road load, engine size, final drive and shift strategy.
#   snakemake reports/studies/example/summary.html
vehicle: malibu
description: road load, displacement, final drive and shift strategy around the Malibu
cycles: [udds, hwfet]
batch_size: 25
factors:
  test_weight: [emissions]
  road_load_scale: [0.9, 1.0, 1.1]
  displacement_scale: [0.8, 1.0, 1.2]
  final_drive_ratio: [2.6, 2.89, 3.2]
  shift_strategy: [alphashift, table]
