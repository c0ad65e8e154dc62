#!/usr/bin/env bash
# Inputs the loop must not take on trust, through the CLI:
#   an unknown start keyframe in the kinematic stand-in (refused, as the cell refuses it)
#   a whitespace-only reformat of a scenario on --resume (no change: the episode is skipped)
#   a scenario removed from the set on --resume (reported; --replay-changed drops its episode)
#   a resume with another model (the error names the key, not the whole configuration)
# Usage: integrity_loop.sh BINARY SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"

run=("$bin" run --env kinematic --seed 3 --quiet)
mkdir -p "$tmp/set"
cp "$src/scenarios/table3/trial_01.json" "$src/scenarios/table3/trial_11.json" "$tmp/set/"

# --- an unknown start keyframe: an input error naming the file and the value
mkdir -p "$tmp/nowhere"
sed 's/"start_keyframe": "[a-z]*"/"start_keyframe": "nowhere"/' \
  "$src/scenarios/table3/trial_01.json" >"$tmp/nowhere/trial_01.json"
expect "unknown start keyframe: the stand-in refuses it" 2 \
  "$tmp/nowhere/trial_01.json" "\$.start_keyframe" "'nowhere'" -- \
  "${run[@]}" --vlm oracle --scenario "$tmp/nowhere" --out "$tmp/nowhere_run"

# --- a whitespace-only reformat is no change: the complete episodes are skipped
cp -r "$tmp/set" "$tmp/reformatted"
"${run[@]}" --vlm oracle --scenario "$tmp/reformatted" --out "$tmp/reformat_run" >/dev/null
python3 - "$tmp/reformatted/trial_01.json" <<'PY'
import json, sys
path = sys.argv[1]
data = json.load(open(path))
open(path, "w").write(json.dumps(data, indent=7) + "\n\n")
PY
expect "reformatted scenario: --resume skips both episodes" 0 "2 skipped (complete)" -- \
  "${run[@]}" --vlm oracle --scenario "$tmp/reformatted" --out "$tmp/reformat_run" --resume

# --- a removed scenario is reported, and dropped only on request
cp -r "$tmp/set" "$tmp/shrunk"
"${run[@]}" --vlm oracle --scenario "$tmp/shrunk" --out "$tmp/shrunk_run" >/dev/null
rm "$tmp/shrunk/trial_11.json"
expect "removed scenario: --resume refuses, naming the episode" 2 \
  "no longer plays" "trial_11" "--replay-changed" -- \
  "${run[@]}" --vlm oracle --scenario "$tmp/shrunk" --out "$tmp/shrunk_run" --resume
check "removed scenario: the refused resume kept the episode" \
  "$(sql "$tmp/shrunk_run" "SELECT count(*) FROM episodes")" 2
expect "removed scenario: --replay-changed drops it" 0 "1 skipped (complete)" -- \
  "${run[@]}" --vlm oracle --scenario "$tmp/shrunk" --out "$tmp/shrunk_run" --resume \
  --replay-changed
check "removed scenario: one episode left" \
  "$(sql "$tmp/shrunk_run" "SELECT count(*) FROM episodes")" 1

# --- another model on --resume: the key that differs, briefly
"${run[@]}" --vlm oracle --scenario "$tmp/set" --out "$tmp/model_run" >/dev/null
out=$("${run[@]}" --vlm synthetic:o4-mini --scenario "$tmp/set" --out "$tmp/model_run" \
  --resume 2>&1)
rc=$?
check "another model: --resume exits 2" "$rc" 2
if [[ $out == *'vlm (recorded "oracle", now "synthetic:o4-mini")'* ]]; then
  pass "another model: the error names the key and both values"
else
  fail "another model: the error does not name the key"
  echo "$out" | tail -3 | cut -c1-300 | sed 's/^/     | /'
fi
check "another model: the error is short" "$((${#out} < 1200))" 1

if [[ $failures -ne 0 ]]; then
  echo "integrity_loop: $failures check(s) failed"
  exit 1
fi
echo "integrity_loop: every check passed"
