# Workflow parameters. Each reaches its rule through params:, so a change reruns what depends on it.
# Kit-specific settings belong in the kit's vehicle.yaml, not here.

# Folder holding udds.csv, hwfet.csv, us06.csv, la92.csv (time_s,speed_mph) to use instead of
# downloading EPA's schedules; null downloads. `make report` sets it to ../shared/data/cycles when present.
cycles_mirror: null
cycles_download_timeout_s: 60
