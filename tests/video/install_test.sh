#!/usr/bin/env bash
# cmake --install to a temporary prefix, then the installed binary runs the oracle on one table3
# scenario with the source tree out of reach: in a private mount namespace (unshare -m, as root)
# an empty tmpfs is mounted over the source directory, so neither the compiled-in source path
# nor the working directory can supply models, prompts, configs or scenarios; where unshare is
# not allowed, the run goes from a copy of the prefix moved elsewhere with REPLANBENCH_ROOT
# unset (which proves the relative lookup, not the absence of the source tree: it says so).
# Usage: install_test.sh BUILD_DIR SOURCE_DIR
set -uo pipefail
build=$1
src=$2
tmp=$(mktemp -d /tmp/rb_install.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=../lib.sh
source "$(dirname "$0")/../lib.sh"
unset REPLANBENCH_ROOT

expect "cmake --install to a temporary prefix" 0 "" -- \
  cmake --install "$build" --prefix "$tmp/P"
for f in bin/replanbench share/replanbench/models/cell.xml share/replanbench/prompts \
  share/replanbench/configs/vlm.json share/replanbench/scenarios/table3/trial_01.json \
  share/replanbench/grids/paper.json; do
  [[ -e "$tmp/P/$f" ]] && pass "installed $f" || fail "not installed: $f"
done
# the prefix moved: the binary finds its data relative to itself, not where it was installed
mv "$tmp/P" "$tmp/Q"
P=$tmp/Q
run=(env -u REPLANBENCH_ROOT "$P/bin/replanbench" run
  --scenario "$P/share/replanbench/scenarios/table3/trial_01.json" --vlm oracle --out "$tmp/X"
  --quiet)
if unshare -m true 2>/dev/null; then
  expect "installed oracle run with the source tree hidden" 0 "" -- \
    unshare -m sh -c 'mount -t tmpfs tmpfs "$1" && ls -A "$1" | wc -l | grep -qx 0 && cd / &&
                      shift && exec "$@"' sh "$src" "${run[@]}"
else
  echo "note: unshare -m is not allowed here: the source tree stays reachable"
  expect "installed oracle run from a moved prefix" 0 "" -- sh -c 'cd / && exec "$@"' sh "${run[@]}"
fi
ok=$(sql "$tmp/X" "SELECT count(*) FROM steps WHERE outcome = 'Success' AND judge_task_success = 1")
steps=$(sql "$tmp/X" "SELECT count(*) FROM steps")
check "the oracle succeeds in every step" "$ok" "$steps"
file=$(sql "$tmp/X" "SELECT scenario_file FROM episodes")
check "the scenario read from the installed data" "$file" "scenarios/table3/trial_01.json"

if ((failures)); then
  echo "$failures failure(s)"
  exit 1
fi
echo "all passed"
