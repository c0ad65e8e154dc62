#!/usr/bin/env bash
# Faults a new user meets, driven through the CLI, each asserting the exact outcome: nothing
# lost, nothing replayed that was finished, a clear error naming the file and field.
#   two writers on one run directory          an unwritable images/ folder (infrastructure)
#   an edited scenario on --resume            duplicate grid cells, unknown synthetic profiles
#   inconsistent axes (both environments)     a finished run in a read-only directory
#   a closed model port (infrastructure)      a missing API key, bad option ranges, symlink loops
# Usage: faults.sh BINARY SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
holder=
trap 'if [[ -n $holder ]]; then kill $holder 2>/dev/null; wait $holder 2>/dev/null; fi; chmod -R u+w "$tmp"; rm -rf "$tmp"' EXIT
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"

set_dir=$tmp/set
mkdir -p "$set_dir"
cp "$src/scenarios/table3/trial_01.json" "$src/scenarios/table3/trial_11.json" "$set_dir/"
run=("$bin" run --vlm synthetic:o4-mini --env kinematic --seed 3 --quiet)

# --- two writers: the second is refused with the holder's pid and host, nothing is lost
"$bin" ablate --grid "$src/grids/paper.json" --env kinematic --out "$tmp/busy" --quiet \
  >/dev/null 2>&1 &
holder=$!
for _ in $(seq 1 400); do
  [[ -s $tmp/busy/run.lock ]] && break
  sleep 0.05
done
expect "two writers: run --resume on a busy run is refused" 2 \
  "being written by another process" "pid $holder host $(hostname)" "run.lock" -- \
  "${run[@]}" --scenario "$set_dir" --out "$tmp/busy" --resume
expect "two writers: ablate --resume on a busy run is refused" 2 "pid $holder" -- \
  "$bin" ablate --grid "$src/grids/paper.json" --env kinematic --out "$tmp/busy" --resume --quiet
kill -INT $holder
wait $holder
holder=
check "two writers: the first writer's steps are all there" \
  "$(sql "$tmp/busy" "SELECT count(*) FROM episodes e WHERE status = 'complete' AND num_steps <> (SELECT count(*) FROM steps s WHERE s.episode_key = e.episode_key)")" 0

# --- a finished run, read from a directory the reader cannot write
"${run[@]}" --scenario "$set_dir" --out "$tmp/done" >/dev/null
chmod -R a-w "$tmp/done"
reader=()
# as root: the same user without its capabilities, so the permission bits hold for it (another
# user could not enter a checkout that only its owner may enter)
[[ $(id -u) -eq 0 ]] && reader=(setpriv --bounding-set=-all --inh-caps=-all)
expect "read-only run: report" 0 "report: wrote" -- \
  "${reader[@]}" "$bin" report --db "$tmp/done" --out "/tmp/rb_faults_report.$$" --quiet
expect "read-only run: export" 0 "episodes.csv" -- \
  "${reader[@]}" "$bin" export --db "$tmp/done" --out "/tmp/rb_faults_export.$$"
rm -rf "/tmp/rb_faults_report.$$" "/tmp/rb_faults_export.$$"
chmod -R u+w "$tmp/done"
check "read-only run: no -shm left behind" "$(ls "$tmp/done" | grep -c shm)" 0

# --- an edited scenario: --resume refuses naming the file; --replay-changed replays only it
cp -r "$set_dir" "$tmp/edited_set"
"${run[@]}" --scenario "$tmp/edited_set" --out "$tmp/edited" >/dev/null
sed -i 's/"seed": \([0-9]*\)/"seed": 9\1/' "$tmp/edited_set/trial_01.json"  # another seed
expect "edited scenario: --resume refuses, naming the file" 2 \
  "inputs of 1 recorded episode(s) changed" "trial_01.json (1 episode)" "--replay-changed" -- \
  "${run[@]}" --scenario "$tmp/edited_set" --out "$tmp/edited" --resume
expect "edited scenario: --replay-changed replays exactly that episode" 0 \
  "1 episode(s) played, 1 skipped (complete)" "1 replayed (inputs changed)" -- \
  "${run[@]}" --scenario "$tmp/edited_set" --out "$tmp/edited" --resume --replay-changed

# --- an unwritable images/ folder is a results-database failure of each episode: they end as
# infrastructure errors naming the folder (exit 3), none is a result; a resume completes them
mkdir -p "$tmp/noimg"
ln -s /proc/1 "$tmp/noimg/images"
expect "unwritable images/: each episode ends in an infrastructure error" 3 \
  "ended in infrastructure errors" "images" -- \
  "${run[@]}" --scenario "$set_dir" --out "$tmp/noimg"
check "unwritable images/: no episode is a result" \
  "$(sql "$tmp/noimg" "SELECT count(*) FROM episodes WHERE status = 'complete'")" 0
rm "$tmp/noimg/images"
mkdir "$tmp/noimg/images"
expect "unwritable images/: --resume completes the run" 0 "2 episode(s) played" -- \
  "${run[@]}" --scenario "$set_dir" --out "$tmp/noimg" --resume

# --- a closed model port: infrastructure, not a result; the run exits non-zero and says why
cat >"$tmp/vlm.json" <<'EOF'
{"closed": {"provider": "openai", "base_url": "http://127.0.0.1:9/v1", "model": "m",
            "api_key_env": "RB_FAULTS_KEY", "timeout_s": 0.5, "connect_timeout_s": 0.5,
            "max_retries": 0}}
EOF
RB_FAULTS_KEY=k expect "closed port: the run exits 3 naming the infrastructure errors" 3 \
  "1 episode(s) ended in infrastructure errors" "transport" -- \
  "$bin" run --vlm closed --vlm-config "$tmp/vlm.json" --env kinematic --quiet \
  --scenario "$set_dir/trial_01.json" --out "$tmp/closed"
check "closed port: the episode is not complete" \
  "$(sql "$tmp/closed" "SELECT status FROM episodes")" failed
expect "closed port: report" 0 "report: wrote" -- \
  "$bin" report --db "$tmp/closed" --out "$tmp/closed_report" --quiet
check "closed port: the report shows it as missing, not as a result" \
  "$(python3 -c 'import json, sys; j = json.load(open(sys.argv[1])); print(j["episodes"], j["incomplete_episodes"])' "$tmp/closed_report/summary.json")" "0 1"
RB_FAULTS_KEY=k expect "closed port: --resume plays it again" 3 "1 episode(s) played" -- \
  "$bin" run --vlm closed --vlm-config "$tmp/vlm.json" --env kinematic --quiet \
  --scenario "$set_dir/trial_01.json" --out "$tmp/closed" --resume

# --- a missing API key is an error before anything is written
env -u RB_FAULTS_KEY "$bin" run --vlm closed --vlm-config "$tmp/vlm.json" --env kinematic \
  --scenario "$set_dir/trial_01.json" --out "$tmp/nokey" >"$tmp/nokey.log" 2>&1
rc=$?
check "missing API key: exit code" $rc 2
check "missing API key: the message names the variable" "$(grep -c RB_FAULTS_KEY "$tmp/nokey.log")" 1
check "missing API key: no run.sqlite" "$(ls "$tmp/nokey" 2>/dev/null | grep -c run.sqlite)" 0

# --- grids: duplicate cells and unknown profiles, also under --plan; a warning above the limits
grid() { echo "{\"name\": \"g\", \"env\": \"kinematic\", \"vlms\": $1, \"seeds\": $2, \"experiments\": $3}" >"$tmp/grid.json"; }
t3='{"scenarios": "scenarios/table3", "corrections": ["full"]}'
grid '["synthetic:o4-mini"]' '[0, 0]' "[$t3]"
expect "grid: the same seed twice" 2 "grid.json: at \$.seeds[1]" "also at \$.seeds[0]" -- \
  "$bin" ablate --grid "$tmp/grid.json" --plan
grid '["synthetic:o4-mini", "synthetic:o4-mini"]' '[0]' "[$t3]"
expect "grid: a VLM twice" 2 "at \$.vlms[1]" "also at \$.vlms[0]" -- \
  "$bin" ablate --grid "$tmp/grid.json" --out "$tmp/gridrun"
grid '["synthetic:o4-mini"]' '[0]' '[{"scenarios": "scenarios/table3", "corrections": ["full", "full"]}]'
expect "grid: a correction twice" 2 "at \$.experiments[0].corrections[1]" -- \
  "$bin" ablate --grid "$tmp/grid.json" --plan
grid '["synthetic:o4-mini"]' '[0]' "[$t3, $t3]"
expect "grid: an experiment twice" 2 "at \$.experiments[1].corrections[0]" \
  "also at \$.experiments[0].corrections[0]" -- "$bin" ablate --grid "$tmp/grid.json" --plan
grid '["synthetic:gpt-17"]' '[0]' "[$t3]"
expect "grid: an unknown synthetic profile under --plan" 2 "at \$.vlms[0]" "gpt-17" -- \
  "$bin" ablate --grid "$tmp/grid.json" --plan
check "grid: nothing was written" "$(ls "$tmp" | grep -c gridrun)" 0
expect "plan: a warning above --warn-hours" 0 "warning: the expected wall time" -- \
  "$bin" ablate --grid "$src/grids/paper.json" --plan --warn-hours 0.1

# --- scenarios whose axis cannot mean anything, in both environments
sed 's/"axis": "y"/"axis": "x"/' "$src/scenarios/table3/trial_11.json" >"$tmp/bad_axis.json"
for env in kinematic mujoco; do
  expect "axis: a right-arm left/right step ($env)" 2 \
    "bad_axis.json: at \$.steps[0].expect.axis: expected \"y\" for the right arm" -- \
    "$bin" run --vlm synthetic:o4-mini --env $env --scenario "$tmp/bad_axis.json" --out "$tmp/axis_$env"
done

# --- option ranges and file-system faults are input errors (exit 2)
expect "ablate --seeds: a seed twice" 2 "--seeds: seed 0 is given twice" -- \
  "$bin" ablate --grid "$src/grids/paper.json" --plan --seeds 0 0
expect "ablate --seeds: a negative seed" 2 "--seeds: expected an unsigned 64-bit integer" "found \"-1\"" -- \
  "$bin" ablate --grid "$src/grids/paper.json" --plan --seeds -1
expect "ablate --seeds 0: the paper's single pass" 0 "episodes 130," -- \
  "$bin" ablate --grid "$src/grids/paper.json" --plan --seeds 0
expect "execute --candidate -1" 2 "--candidate: expected an integer in [0" -- \
  "$bin" execute --candidate -1 --out "$tmp/exec"
expect "candidates --samples -1" 2 "--samples: expected an integer in [1" -- \
  "$bin" candidates --samples -1
expect "render --width 100000" 2 "--width: expected an integer in [1, 4096], found 100000" -- \
  "$bin" render --width 100000 --out "$tmp/r.png"
ln -s loop_b.json "$tmp/loop_a.json"
ln -s loop_a.json "$tmp/loop_b.json"
expect "a symlink loop is an input error" 2 "loop_a.json" -- \
  "${run[@]}" --scenario "$tmp/loop_a.json" --out "$tmp/symloop"

if [[ $failures -ne 0 ]]; then
  echo "faults: $failures check(s) failed"
  exit 1
fi
echo "faults: every check passed"
