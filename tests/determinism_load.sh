#!/usr/bin/env bash
# Same seed, same results, whatever the load and --jobs: a small MuJoCo grid
# (two Table 3 trials, the synthetic o4-mini profile, corrections full; trial 13 is the one whose
# candidate set once changed on a busy machine) is played three times:
#   idle, --jobs 2;   under competing CPU load (2 x nproc `yes` processes), --jobs 2;   idle, --jobs 1
# and the databases, dumped without their volatile columns (`replanbench export --format
# canonical`: times, durations, retries, measured latencies) and without the runs table (its
# provenance records the host and the thread count), must be identical.
# Usage: determinism_load.sh BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
burners=()
stop_burners() {
  for pid in "${burners[@]}"; do
    kill "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  burners=()
}
trap 'stop_burners; rm -rf "$tmp"' EXIT
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"

cat >"$tmp/grid.json" <<JSON
{
  "name": "determinism-under-load",
  "vlms": ["synthetic:o4-mini"],
  "env": "mujoco",
  "seeds": [11],
  "experiments": [
    {"scenarios": "$src/scenarios/table3/trial_13.json", "corrections": ["full"]},
    {"scenarios": "$src/scenarios/table3/trial_01.json", "corrections": ["full"]}
  ]
}
JSON

# play JOBS NAME: one run of the grid, then its canonical dump without the runs table
play() { play_dump "$bin" "$tmp/grid.json" "$tmp" "$2" --jobs "$1"; }

play 2 idle
# competing load: more busy processes than cores, at the harness's own priority
for _ in $(seq $((2 * $(nproc)))); do
  yes >/dev/null &
  burners+=($!)
done
play 2 busy
stop_burners
play 1 serial

status=0
rows() { awk -v table="$1" '/^## /{t = $2; next} t == table' "$tmp/idle.txt" | wc -l; }
steps=$(rows steps)
attempts=$(rows attempts)
if [[ $steps -lt 5 || $attempts -lt 5 ]]; then
  echo "FAIL the idle run recorded $steps steps, $attempts attempts (expected a played grid)"
  status=1
fi
for run in busy serial; do
  if same_dump "$tmp/idle.txt" "$tmp/$run.txt"; then
    echo "ok   $run run equals the idle run ($steps steps, $attempts attempts)"
  else
    echo "FAIL $run run differs from the idle run (above: - idle, + $run)"
    status=1
  fi
done
exit $status
