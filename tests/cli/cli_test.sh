#!/usr/bin/env bash
# The CLI's subcommands (src/cli/cmd_<name>.cc), each driven once through the binary: --help
# explains, a small real invocation does its job, a bad input is an error naming it with the
# documented exit code (2 bad input). Slow paths (grids, physics) are covered elsewhere:
# tests/faults.sh, tests/regression_replay.sh and the module tests.
# Usage: cli_test.sh BINARY SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=../lib.sh
source "$(dirname "$0")/../lib.sh"

# every subcommand explains itself (cmd_*.cc)
for cmd in version info render candidates execute run certify ablate vlm report export merge video; do
  expect "$cmd --help" 0 "Usage" -- "$bin" "$cmd" --help
done
expect "no subcommand: the list of them" 0 "Subcommands" -- "$bin" --help
expect "an unknown subcommand is bad input" 2 "subcommand" -- "$bin" nosuch

# cmd_version: the provenance of the build
expect "version: git revision and libraries" 0 "replanbench " "MuJoCo" -- "$bin" version

# cmd_info: the cell as loaded
expect "info: the cell's joints and cameras" 0 "nq" "webcam" -- "$bin" info
expect "info: a missing model names the file" 2 "no_such_model.xml" -- \
  "$bin" info --model "$tmp/no_such_model.xml"

# cmd_render: one PNG of a keyframe
expect "render: writes a PNG" 0 "" -- \
  "$bin" render --keyframe fixation --width 64 --height 48 --out "$tmp/r.png"
if [[ -s $tmp/r.png ]] && [[ $(head -c 8 "$tmp/r.png" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a ]]; then
  pass "render: the file is a PNG"
else
  fail "render: no PNG at $tmp/r.png"
fi
expect "render: an image side out of range is bad input" 2 "width" -- \
  "$bin" render --keyframe fixation --width 0 --height 48 --out "$tmp/r0.png"

# cmd_candidates: the funnel of the left arm
expect "candidates: the funnel" 0 "sampled" "plannable" -- "$bin" candidates --arm left

# cmd_run + cmd_report + cmd_export + cmd_merge on a kinematic run of one scenario
expect "run: one kinematic episode" 0 "1 episode(s) played" -- \
  "$bin" run --scenario "$src/scenarios/table3/trial_01.json" --vlm synthetic:o4-mini \
  --env kinematic --quiet --out "$tmp/run"
expect "report: the tables of the run" 0 "report: wrote" -- \
  "$bin" report --db "$tmp/run" --out "$tmp/report" --quiet
[[ -s $tmp/report/table3.md && -s $tmp/report/report.html ]] && pass "report: table3.md, report.html" ||
  fail "report: table3.md or report.html missing"
expect "export: one CSV per table" 0 "" -- "$bin" export --db "$tmp/run" --out "$tmp/csv"
[[ -s $tmp/csv/steps.csv ]] && pass "export: steps.csv" || fail "export: steps.csv missing"
expect "merge: an input that does not exist is bad input" 2 "nowhere" -- \
  "$bin" merge --out "$tmp/merged" "$tmp/run" "$tmp/nowhere"

# cmd_certify: one scenario in the stand-in
expect "certify: the kinematic stand-in" 0 "" -- \
  "$bin" certify --scenario "$src/scenarios/table3/trial_01.json" --env kinematic --seed 0 --quiet

# cmd_ablate: the plan of the paper grid, nothing played
expect "ablate --plan: the paper grid" 0 "episodes" -- \
  "$bin" ablate --grid "$src/grids/paper.json" --plan

# cmd_vlm: one synthetic call
expect "vlm ask: one synthetic call" 0 "outcome" -- \
  "$bin" vlm ask --vlm synthetic:o4-mini --role select_fixation \
  --instruction "Move a little more to the left" \
  --candidates "$src/tests/data/vlm/fixation_candidates.json" --seed 3

echo "$failures failure(s)"
[[ $failures -eq 0 ]]
