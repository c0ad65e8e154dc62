#!/usr/bin/env bash
# Reused executions and captures change no result (env::MemoEnvironmentFactory): a small
# MuJoCo grid (a Table 3 trial, the same trial with a wrong-candidate and a grasp-slip fault, a
# tool-preparation trial; the synthetic o4-mini profile and the oracle; corrections none and
# full) is played with reuse at --jobs 2 and with --no-reuse at --jobs 1. The reuse run must
# take executions and captures over, and the two databases, dumped without their volatile
# columns and the runs table (`replanbench export --format canonical`), must be identical.
# Usage: reuse.sh BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"

mkdir -p "$tmp/faulted"
python3 - "$src/scenarios/table3/trial_01.json" "$tmp/faulted/trial_01_faulted.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["id"] = s["id"] + "_faulted"
s.setdefault("perturbations", {})["faults"] = [
    {"step": 1, "kind": "wrong_candidate"},
    {"step": 2, "kind": "grasp_slip"},
]
json.dump(s, open(sys.argv[2], "w"), indent=2)
PY

cat >"$tmp/grid.json" <<JSON
{
  "name": "reuse",
  "vlms": ["synthetic:o4-mini", "oracle"],
  "env": "mujoco",
  "seeds": [3],
  "experiments": [
    {"scenarios": "$src/scenarios/table3/trial_01.json", "corrections": ["none", "full"]},
    {"scenarios": "$tmp/faulted", "corrections": ["none", "full"]},
    {"scenarios": "$src/scenarios/table1/tools_01.json", "corrections": ["none", "full"]}
  ]
}
JSON

play_dump "$bin" "$tmp/grid.json" "$tmp" reused --jobs 2
play_dump "$bin" "$tmp/grid.json" "$tmp" fresh --jobs 1 --no-reuse

status=0
taken() { sed -n "s/^ablate: $1: [0-9]* [a-z]*, \([0-9]*\) taken over.*/\1/p" "$tmp/$2.log"; }
for what in executions captures; do
  n=$(taken "$what" reused)
  if [[ -n $n && $n -gt 0 ]]; then
    echo "ok   the reuse run took $n $what over"
  else
    echo "FAIL the reuse run took no $what over:"
    grep '^ablate:' "$tmp/reused.log" | sed 's/^/     | /'
    status=1
  fi
done
if grep -q '^ablate: executions:' "$tmp/fresh.log"; then
  echo "FAIL --no-reuse still reports reuse:"
  grep '^ablate: executions:' "$tmp/fresh.log" | sed 's/^/     | /'
  status=1
fi
rows() { awk -v table="$1" '/^## /{t = $2; next} t == table' "$tmp/fresh.txt" | wc -l; }
steps=$(rows steps)
faults=$(grep -c 'fault wrong_candidate\|fault grasp_slip' "$tmp/fresh.txt" || true)
if [[ $steps -lt 20 || $faults -lt 2 ]]; then
  echo "FAIL the fresh run recorded $steps steps, $faults faulted attempts (expected a played grid)"
  status=1
fi
if same_dump "$tmp/fresh.txt" "$tmp/reused.txt"; then
  echo "ok   the reuse run equals the fresh run ($steps steps, $faults faulted attempts)"
else
  echo "FAIL the reuse run differs from the fresh run (above: - fresh, + reused)"
  status=1
fi
exit $status
