#!/usr/bin/env bash
# CI regression: replays the committed cassette in none mode (no model is called; a request
# that is not in the cassette is an error naming the nearest recorded one) and compares the
# tables with the committed ones. Usage: regression_replay.sh BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
dir=$src/tests/data/regression
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$bin" ablate --grid "$dir/grid.json" --out "$tmp/run" --cassette "$dir/cassette.jsonl" \
  --record-mode none --jobs 2 --quiet
"$bin" report --db "$tmp/run" --out "$tmp/report" >/dev/null
status=0
for f in "$dir"/tables/*; do
  name=$(basename "$f")
  if ! diff -u "$f" "$tmp/report/$name"; then
    echo "regression: $name differs from the committed table (above: - committed, + now)"
    status=1
  fi
done
if [[ $status -eq 0 ]]; then echo "regression: $(ls "$dir"/tables | wc -l) tables reproduced exactly"; fi
exit $status
