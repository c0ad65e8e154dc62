#!/usr/bin/env bash
# Inputs and ends of a run checked through the binary: seeds are unsigned 64-bit integers in
# grids and on the command line; run's summary keeps infrastructure-error steps apart from
# results; ablate --plan keeps modelled latency, API time and the harness's CPU time apart;
# --record-mode needs --cassette; store and output failures exit 4 with the system's reason;
# run under SIGTERM stops cleanly (exit 130, a resume hint) and --resume equals an
# uninterrupted run.
# Usage: integrity_cli.sh BINARY SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
pid=
trap 'if [[ -n $pid ]]; then kill $pid 2>/dev/null; wait $pid 2>/dev/null; fi; rm -rf "$tmp"' EXIT
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
# lacks NAME TEXT -- CMD...: the command's output does not contain TEXT
lacks() {
  local name=$1 text=$2
  shift 3
  local out
  out=$("$@" 2>&1)
  if [[ $out == *"$text"* ]]; then fail "$name: output has \"$text\""; else pass "$name"; fi
}
# grid FILE SEEDS: a one-trial kinematic grid with the seeds array written as given
grid() {
  cat >"$1" <<EOF
{"name": "seeds", "vlms": ["synthetic:o4-mini"], "env": "kinematic", "seeds": $2,
 "experiments": [{"scenarios": "$src/scenarios/table3/trial_01.json", "corrections": ["full"]}]}
EOF
}

# --- seeds in grids: exact up to 2^64-1, refused past it or as a fraction or a negative
grid "$tmp/big.json" "[9223372036854775807, 9007199254740993, 9007199254740992, 18446744073709551615]"
expect "grid seeds: 2^63-1, 2^53+1, 2^53 and 2^64-1 are four seeds" 0 "x 4 seed(s)" -- \
  "$bin" ablate --grid "$tmp/big.json" --out "$tmp/big" --quiet
check "grid seeds: four distinct run seeds stored" \
  "$(sql "$tmp/big" "SELECT count(DISTINCT seed) FROM configs")" 4
check "grid seeds: 2^63-1 is stored exactly" \
  "$(sql "$tmp/big" "SELECT count(*) FROM configs WHERE seed = 9223372036854775807")" 1
check "grid seeds: 2^53+1 is not rounded to 2^53" \
  "$(sql "$tmp/big" "SELECT count(*) FROM configs WHERE seed IN (9007199254740993, 9007199254740992)")" 2
for bad in "1.5" "-1" "18446744073709551616" "1e3"; do
  grid "$tmp/bad.json" "[0, $bad]"
  expect "grid seeds: $bad is refused with its path and the value as written" 2 \
    "at \$.seeds[1]" "found $bad" -- "$bin" ablate --grid "$tmp/bad.json" --plan
  lacks "grid seeds: $bad is not printed as a double" ".000000" -- \
    "$bin" ablate --grid "$tmp/bad.json" --plan
done

# --- seeds on the command line: the flag and the value as written, exit 2
for bad in "-1" "18446744073709551616" "1.5" "0x10"; do
  expect "--seed $bad is refused" 2 "--seed" "found \"$bad\"" -- \
    "$bin" run --scenario "$src/scenarios/table3/trial_01.json" --vlm synthetic:o4-mini \
    --env kinematic --quiet --out "$tmp/cli_seed" --seed "$bad"
done
expect "--seeds -1 is refused" 2 "--seeds" "found \"-1\"" -- \
  "$bin" ablate --grid "$tmp/big.json" --plan --seeds 0 -1
expect "--seed 18446744073709551615 is accepted" 0 "seed 18446744073709551615" -- \
  "$bin" run --scenario "$src/scenarios/table3/trial_01.json" --vlm synthetic:o4-mini \
  --env kinematic --quiet --out "$tmp/cli_max" --seed 18446744073709551615

# --- run's summary: infrastructure-error steps are not result steps
cat >"$tmp/vlm.json" <<'EOF'
{"closed": {"provider": "openai", "base_url": "http://127.0.0.1:9/v1", "model": "m",
            "api_key_env": "RB_INTEGRITY_KEY", "timeout_s": 0.5, "connect_timeout_s": 0.5,
            "max_retries": 0}}
EOF
RB_INTEGRITY_KEY=k expect "run summary: no result steps when every call failed" 3 \
  "steps 0, task success 0 (0.0%" "step(s) ended in infrastructure errors (1 episode(s)" -- \
  "$bin" run --vlm closed --vlm-config "$tmp/vlm.json" --env kinematic --quiet \
  --scenario "$src/scenarios/table3/trial_01.json" --out "$tmp/closed"

# --- ablate --plan: built-in models take no API time; the wall time is the harness's CPU time
expect "plan: the paper grid's built-in models take no API time" 0 \
  "API time: none (built in)" "modelled latency" "harness CPU" "bench/RESULTS.md" -- \
  "$bin" ablate --grid "$src/grids/paper.json" --plan --jobs 2
lacks "plan: the paper grid is not hours of model latency" "8.28 h" -- \
  "$bin" ablate --grid "$src/grids/paper.json" --plan
expect "plan: the oracle is built in" 0 "oracle (model oracle) [built in" -- \
  "$bin" ablate --grid "$src/grids/paper.json" --plan

# --- --record-mode needs --cassette
expect "run --record-mode without --cassette is refused" 2 "--record-mode requires --cassette" -- \
  "$bin" run --scenario "$src/scenarios/table3/trial_01.json" --vlm synthetic:o4-mini \
  --env kinematic --quiet --out "$tmp/rec" --record-mode once
expect "ablate --record-mode without --cassette is refused" 2 "--record-mode requires --cassette" -- \
  "$bin" ablate --grid "$tmp/big.json" --out "$tmp/rec2" --record-mode all

# --- an output that cannot be written: exit 4 with the system's reason
# (a file size limit stands in for a full disk: write() fails with EFBIG; the copy is out of WAL
# mode so that reading it writes no -shm file; outputs are renamed into place, so a symlink to
# /dev/full would only be replaced)
cp -r "$tmp/big" "$tmp/big_copy"
sqlite3 "$tmp/big_copy/run.sqlite" "PRAGMA journal_mode = DELETE;" >/dev/null
expect "export to a full disk: exit 4 with the errno text" 4 "File too large" -- \
  bash -c 'trap "" XFSZ; ulimit -f 1; exec "$@"' _ "$bin" export --db "$tmp/big_copy" \
  --out "$tmp/full" --format canonical
check "export to a full disk: no partial file" "$(ls -A "$tmp/full" 2>/dev/null | wc -l)" 0
expect "export where no folder can be made: exit 4 with the reason" 4 "No such file or directory" -- \
  "$bin" export --db "$tmp/big" --out /proc/self/no/such

# --- run under SIGTERM: the episode in progress finishes, exit 130 with the resume hint, and
# --resume gives the database an uninterrupted run gives
play=("$bin" run --scenario "$src/scenarios/table3" --vlm synthetic:o4-mini --env kinematic
  --seed 7 --quiet)
"${play[@]}" --out "$tmp/whole" >/dev/null 2>&1
"${play[@]}" --out "$tmp/cut" >"$tmp/cut.log" 2>&1 &
pid=$!
for _ in $(seq 1 400); do
  [[ -s $tmp/cut/run.lock ]] && break
  sleep 0.01
done
kill -TERM $pid
wait $pid
rc=$?
pid=
check "SIGTERM: run exits 130" "$rc" 130
check "SIGTERM: run prints the resume hint" "$(grep -c -- '--out '"$tmp"'/cut --resume' "$tmp/cut.log")" 1
check "SIGTERM: not every episode was played" \
  "$(test "$(sql "$tmp/cut" "SELECT count(*) FROM episodes")" -lt 20 && echo yes)" yes
expect "SIGTERM: --resume completes the run" 0 "summary:" -- "${play[@]}" --out "$tmp/cut" --resume
for d in whole cut; do
  "$bin" export --db "$tmp/$d" --out "$tmp/$d.export" --format canonical >/dev/null
  awk '/^## /{skip = ($2 == "runs")} !skip' "$tmp/$d.export/canonical.txt" >"$tmp/$d.txt"
done
if same_dump "$tmp/whole.txt" "$tmp/cut.txt"; then
  pass "SIGTERM: the resumed run equals the uninterrupted one"
else
  fail "SIGTERM: the resumed run differs from the uninterrupted one"
fi

echo "$failures failure(s)"
[[ $failures -eq 0 ]]
