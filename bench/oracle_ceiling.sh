#!/usr/bin/env bash
# The harness's ceiling: the built-in oracle (--vlm oracle, vlm/perfect_model.h) on Table 3 and
# Table 1 with full corrections, per environment and seed. Prints the judged task success per
# scenario set and every failed step with the judge's and the skill's account of its last
# attempt. Figures go to bench/RESULTS.md ("The oracle's ceiling").
#
#   bench/oracle_ceiling.sh [ENV (kinematic|mujoco, default both)] [SEED...]   (default seed 0)
set -euo pipefail
cd "$(dirname "$0")/.."
envs=${1:-"kinematic mujoco"}
shift || true
seeds=${*:-0}
bin=build/replanbench
out=$(mktemp -d /tmp/rb_oracle.XXXXXX)
trap 'rm -rf "$out"' EXIT
for env in $envs; do
  for seed in $seeds; do
    for set in table3 table1; do
      dir=$out/$env-$seed-$set
      start=$(date +%s.%N)
      "$bin" run --scenario scenarios/$set --vlm oracle --corrections full --env "$env" \
        --seed "$seed" --jobs 2 --quiet --out "$dir" > "$dir.log"
      end=$(date +%s.%N)
      db=$dir/run.sqlite
      read -r ok total < <(sqlite3 -separator ' ' "$db" \
        "SELECT SUM(outcome = 'Success' AND judge_task_success = 1), COUNT(*) FROM steps")
      printf '%-9s seed %-3s %-6s: %s / %s steps judged successful (%.0f s)\n' \
        "$env" "$seed" "$set" "$ok" "$total" "$(echo "$end - $start" | bc)"
      sqlite3 -separator ' | ' "$db" "
        SELECT s.episode_key, s.step_index, s.outcome, s.instruction,
               COALESCE(NULLIF(s.error, ''), a.error, ''), COALESCE(a.judge_detail_json, '')
        FROM steps s LEFT JOIN attempts a ON a.episode_key = s.episode_key
          AND a.step_index = s.step_index AND a.attempt_index = s.n_attempts
        WHERE NOT (s.outcome = 'Success' AND s.judge_task_success = 1)
        ORDER BY s.episode_key, s.step_index" | sed 's/^/    failed: /'
    done
  done
done
