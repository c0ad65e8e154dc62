#!/usr/bin/env bash
# Times a scripts/reproduce-like whole run: the ablation of a grid (default grids/paper.json)
# into a fresh run directory, then the report, and prints the wall time of each and the peak
# memory (GNU time's maximum resident set size) beside the target (<= 5 min on the 2-core
# machine; <= 400 MB per worker).
#
#   bench/whole_run.sh [GRID] [JOBS] [extra ablate flags, e.g. --env kinematic]
set -euo pipefail
cd "$(dirname "$0")/.."
grid=${1:-grids/paper.json}
jobs=${2:-2}
shift $(( $# > 2 ? 2 : $# )) || true
out=$(mktemp -d /tmp/rb_whole_run.XXXXXX)
trap 'rm -rf "$out"' EXIT
bin=build/replanbench
timer() { /usr/bin/time -f '%e s wall, %M KB max RSS' "$@"; }
echo "whole run: $grid, --jobs $jobs $*" >&2
start=$(date +%s.%N)
timer "$bin" ablate --grid "$grid" --out "$out/run" --jobs "$jobs" --quiet "$@" 2> "$out/ablate.time" \
  | tail -2
ablate_end=$(date +%s.%N)
timer "$bin" report --db "$out/run" --out "$out/report" > /dev/null 2> "$out/report.time" || true
end=$(date +%s.%N)
printf 'ablate: %s\n' "$(tail -1 "$out/ablate.time")"
printf 'report: %s\n' "$(tail -1 "$out/report.time")"
printf 'whole run: %.1f s (target <= 300 s on the 2-core machine; ablate %.1f s)\n' \
  "$(echo "$end - $start" | bc)" "$(echo "$ablate_end - $start" | bc)"
