#!/usr/bin/env bash
# Speed of the uncertainty propagation: the joint set's replicates of one vehicle (resample every input,
# rederive, simulate every test weight x cycle), timed alone after the nominal inputs exist.
#   bash bench/uncertainty.sh <vehicle> <cores> [cycles mirror]
set -euo pipefail
vehicle=${1:-malibu}
cores=${2:-2}
mirror=${3:-}
config=(); [[ -n "$mirror" ]] && config=(--config "cycles_mirror=$mirror")
snake=.venv/bin/snakemake
$snake -q -c "$cores" "reports/$vehicle/results.csv" "${config[@]}" >/dev/null
n=$(.venv/bin/python -c "from pipeline.workflow.config import DEFAULTS as D; print(D.uncertainty.replicates)")
size=$(.venv/bin/python -c "from pipeline.workflow.config import DEFAULTS as D; print(D.uncertainty.batch_size)")
targets=()
for ((b = 0; b * size < n; b++)); do targets+=("derived/$vehicle/uncertainty/joint/$(printf %04d $b).csv"); done
rm -f "derived/$vehicle/uncertainty/joint/"*.csv*
start=$(date +%s.%N)
$snake -q -c "$cores" "${targets[@]}" "${config[@]}" >/dev/null
end=$(date +%s.%N)
awk -v n="$n" -v c="$cores" -v s="$start" -v e="$end" -v v="$vehicle" 'BEGIN {
  printf "%s: %d joint replicates (resample, rederive, simulate every run) in %.1f s on %d cores: %.2f s per replicate\n",
         v, n, e - s, c, (e - s) / n }'
