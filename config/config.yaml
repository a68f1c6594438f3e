# Workflow parameters. Each reaches its rule through params:, so a change reruns what depends on it.
# Kit-specific settings belong in the kit's vehicle.yaml, not here.

# Folder holding udds.csv, hwfet.csv, us06.csv, la92.csv (time_s,speed_mph) to use instead of
# downloading EPA's schedules; null downloads. `make report` sets it to ../shared/data/cycles when present.
cycles_mirror: null
cycles_download_timeout_s: 60

# Engine inputs (docs/engine.md)
engine:
  speed_step_rpm: 50.0          # fuel-map grid resolution
  torque_step_Nm: 5.0
  idle_margin_frac: 0.1       # grid starts this fraction below idle speed
  speed_margin_frac: 0.05     # ... and ends this fraction above the top mapped speed
  torque_margin_frac: 0.05    # torque axis from below the lowest motoring to above the highest max torque
  fit_degree: 2               # the loose surface fit that estimates the grid edges
  edge_points_per_side: 12
  n_neighbours: 8             # points used to extrapolate fuel onto the new max-torque curve
  throttle_tolerance_pct: 2.0 # full-load points this far below the car's full-load throttle are derated
  idle_torque_Nm: 0.0         # brake torque of the kit's idle fuel point
  wot_merge_tol_rpm: 25.0
  spindown_end_speed_rpm: 500.0
  converter_inertia_k: 0.25   # J = k m r^2 reproduces the study's converter estimate

# Driveline and vehicle inputs (docs/driveline.md)
driveline:
  rolling_radius_factor: 0.98       # rolling / unloaded tire radius when the kit gives no radius
  line_pressure_breakpoints: 10
  tc_speed_ratio_step: 0.01
  tc_extrapolation_span: 0.2        # lowest span of tested SR used to extrapolate to stall
  tc_capacity_degree: 1
  tc_torque_ratio_degree: 1
  tc_min_torque_fraction: 0.02
  tc_backdrive_torque_ratio: 0.98   # study: back-drive torque ratio
  tc_backdrive_k_gain: 1.7          # study: back-drive K = drive K mirrored about SR 1, raised 70 %
  tc_coupling_k_multiple: 7.5       # study: K at SR 1 = 7.5 x the highest drive K
  trans_speed_max_rpm: 7000.0
  trans_speed_step_rpm: 250.0
  trans_torque_max_Nm: null         # null: the highest tested input torque
  trans_torque_step_Nm: 10.0
  trans_pressure_step_bar: 1.0
  trans_efficiency_floor: 0.5
  trans_spin_speed_degree: 2
  oil_temp_C: 93.0                  # warm oil for the coastdown model
  coast_mass_factor: 1.015          # effective mass = ETW x 1.015
  coast_engine_torque_Nm: null      # null: the engine's motoring torque from engine.nc

# Simulator workflow settings (model parameters are the kit's simulation: block, docs/simulator.md)
simulate:
  closure_tol_pct: 0.01       # a run whose energy audit closes worse than this fails the job

# Report
report:
  band_pct: 3.0               # the +/- band the verdict counts phases within
