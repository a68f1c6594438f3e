#!/usr/bin/env bash
# Pipeline speed: a cold reports/malibu.html from a clean clone (environment installed first,
# not timed), a no-op rerun, and the rerun after one raw file changes. Prints seconds, and the cold
# build's CPU with the floor it sets on this machine's cores.
#   bash bench/pipeline.sh [mirror folder]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
mirror=${1:-$(cd "$here/.." && pwd)/shared/data/cycles}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git clone -q "$here" "$work/clone"
cd "$work/clone"
make -s .venv/bin/.installed >/dev/null 2>&1
snake() { .venv/bin/snakemake reports/malibu.html --config cycles_mirror="$mirror" >"$work/log" 2>&1; }
t() { local s e; s=$(date +%s%N); "$@"; e=$(date +%s%N); printf '%d.%03d' $(((e - s) / 1000000000)) $((((e - s) / 1000000) % 1000)); }
TIMEFORMAT='%R %U %S'
{ time snake; } 2>"$work/cold_time"
read -r wall user sys <"$work/cold_time"
cores=$(nproc)
echo "cold (clean clone, numba cache empty): $wall s"
# the CPU every job of the cold build used, and the shortest time any schedule of it could take on these cores
echo "  its CPU: $user s user + $sys s system; on $cores cores no schedule ends under $(.venv/bin/python -c "print(round(($user + $sys) / $cores, 1))") s"
echo "  where it went (each job's log ends with its time; pipeline.workflow.jobs.run):"
find logs -name '*.log' | sort | while read -r f; do
  line=$( { grep '^job time: ' "$f" || true; } | tail -n 1 | sed 's/^job time: //')
  if [ -n "$line" ]; then printf '    %-44s %s\n' "${f#logs/}" "$line"; fi
done
echo "no-op rerun:                           $(t snake) s"
.venv/bin/python - <<'PY'
from pathlib import Path
p = Path("raw/epa/malibu/shift_points.csv")
lines = p.read_text().splitlines()
head, row = lines[0].split(","), lines[1].split(",")
c = head.index("vehicle_speed_mph")
row[c] = f"{float(row[c]) + 0.1:.2f}"
lines[1] = ",".join(row)
p.write_text("\n".join(lines) + "\n")
PY
echo "after editing shift_points.csv:        $(t snake) s"
echo "  reran: $(grep -o 'Rule: [a-z_0-9]*' "$work/log" | sed 's/Rule: //' | sort | tr '\n' ' ')"
