# Workflow settings. Every key, its unit, meaning and default lives in ONE place, the validated model
# pipeline/workflow/config.py (docs/engine.md and docs/driveline.md list them); write a key here only to
# change it. A misspelt key or a wrong value stops the workflow before any job runs.
# Each block reaches its rules through params:, so a change reruns what depends on it.
# Car-specific constants belong in the kit's vehicle.yaml (docs/kit.md), not here.

# Folder holding udds.csv, hwfet.csv, us06.csv, la92.csv (time_s,speed_mph) to use instead of
# downloading EPA's schedules; null downloads. `make report` sets it to ../shared/data/cycles when present.
cycles_mirror: null

# Engine inputs (docs/engine.md), e.g. speed_step_rpm: 50.0, gridding_method: delaunay_linear (the study's)
engine: {}

# Driveline and vehicle inputs (docs/driveline.md), e.g. line_pressure_breakpoints: 10
driveline: {}

# Simulator workflow settings (model parameters are the kit's simulation: block, docs/simulator.md)
simulate: {}

# Report, e.g. band_pct: 3.0
report: {}
