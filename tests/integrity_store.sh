#!/usr/bin/env bash
# The results database taken on no trust, through the CLI: a damaged database is refused by
# every command that opens a run (exit 4, the file and SQLite's findings, nothing written); a
# report or export that cannot be written leaves no partial file and says why (errno text); a
# run with incomplete or missing episodes says so and --require-complete fails on it; the
# canonical export of a --jobs 1 and a --jobs 2 run is the same; the failure kind is a column.
# Usage: integrity_store.sh BINARY SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"

set_dir=$tmp/table3  # the folder name is the scenario set: Table 3 shows its cells
mkdir -p "$set_dir"
cp "$src/scenarios/table3/trial_01.json" "$src/scenarios/table3/trial_11.json" \
  "$src/scenarios/table3/trial_12.json" "$set_dir/"
run=("$bin" run --vlm synthetic:o4-mini --env kinematic --seed 5 --quiet --scenario "$set_dir")
"${run[@]}" --out "$tmp/good" >/dev/null 2>&1 || fail "setup: run"

# --- a damaged database: bytes overwritten inside a page of a table
cp -r "$tmp/good" "$tmp/bad"
rm -f "$tmp/bad/run.sqlite-wal" "$tmp/bad/run.sqlite-shm"
page=$(python3 -c 'import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); print(c.execute("PRAGMA page_size").fetchone()[0], c.execute("SELECT rootpage FROM sqlite_schema WHERE name = ?", ("attempts",)).fetchone()[0])' "$tmp/bad/run.sqlite")
read -r page_size root <<<"$page"
python3 - "$tmp/bad/run.sqlite" "$page_size" "$root" <<'PY'
import sys
path, size, root = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
with open(path, "r+b") as f:  # the b-tree page header of the attempts table's root page
    f.seek((root - 1) * size)
    f.write(b"\x55" * 64)
PY
for cmd in report export merge resume; do
  case $cmd in
    report) args=("$bin" report --db "$tmp/bad" --out "$tmp/bad_report" --quiet) ;;
    export) args=("$bin" export --db "$tmp/bad" --out "$tmp/bad_export") ;;
    merge) args=("$bin" merge --out "$tmp/bad_merge" "$tmp/bad") ;;
    resume) args=("${run[@]}" --out "$tmp/bad" --resume) ;;
  esac
  expect "damaged database: $cmd exits 4 naming the file and SQLite's findings" 4 \
    "$tmp/bad/run.sqlite" "quick_check" -- "${args[@]}"
done
check "damaged database: report, export and merge wrote nothing" \
  "$(ls -d "$tmp/bad_report" "$tmp/bad_export" "$tmp/bad_merge" 2>/dev/null | wc -l)" 0

# --- a report or export that cannot be written: no partial file, the errno text. A file size
# limit (ulimit -f, SIGXFSZ ignored: write() fails with EFBIG) stands in for a full disk; the
# database is taken out of WAL mode so that reading it writes no -shm file
cp -r "$tmp/good" "$tmp/full"
sqlite3 "$tmp/full/run.sqlite" "PRAGMA journal_mode = DELETE;" >/dev/null || fail "setup: journal"
mkdir -p "$tmp/small_report" "$tmp/small_export"
expect "full disk: report fails with the errno text" 4 "File too large" -- \
  bash -c 'trap "" XFSZ; ulimit -f 8; exec "$@"' _ "$bin" report --db "$tmp/full" \
  --out "$tmp/small_report" --quiet
check "full disk: report left no file" "$(ls -A "$tmp/small_report" | wc -l)" 0
expect "full disk: export fails with the errno text" 4 "File too large" -- \
  bash -c 'trap "" XFSZ; ulimit -f 8; exec "$@"' _ "$bin" export --db "$tmp/full" \
  --out "$tmp/small_export"
check "full disk: export left no file" "$(ls -A "$tmp/small_export" | wc -l)" 0
: >"$tmp/not_a_folder"
expect "unwritable folder: export names it with the errno text" 4 "$tmp/not_a_folder" \
  "Not a directory" -- "$bin" export --db "$tmp/good" --out "$tmp/not_a_folder/x"

# --- a run with an incomplete and a missing episode
cp -r "$tmp/good" "$tmp/partial"
sqlite3 "$tmp/partial/run.sqlite" "PRAGMA foreign_keys = ON;
  UPDATE episodes SET status = 'running', outcome = NULL WHERE scenario_id LIKE '%trial_11';
  DELETE FROM episodes WHERE scenario_id LIKE '%trial_12';" || fail "setup: partial"
expect "partial run: report says so on stdout with the counts" 0 "INCOMPLETE RUN" \
  "1 incomplete" -- "$bin" report --db "$tmp/partial" --out "$tmp/partial_report"
check "partial run: report.md says so at the top" \
  "$(sed -n 3p "$tmp/partial_report/report.md" | grep -c 'INCOMPLETE RUN')" 1
check "partial run: report.html has the banner" \
  "$(grep -c 'class="banner incomplete"' "$tmp/partial_report/report.html")" 1
check "partial run: the affected cell is marked in Table 3" \
  "$(grep -c '(incomplete)' "$tmp/partial_report/table3.md")" 1
expect "partial run: --require-complete exits non-zero" 1 "INCOMPLETE RUN" -- \
  "$bin" report --db "$tmp/partial" --out "$tmp/partial_report2" --quiet --require-complete
expect "complete run: --require-complete passes" 0 "report: wrote" -- \
  "$bin" report --db "$tmp/good" --out "$tmp/good_report" --quiet --require-complete
check "complete run: no banner" "$(grep -c 'INCOMPLETE RUN' "$tmp/good_report/report.md")" 0

# --- the canonical export leaves out the thread count, hosts and wall times
grid=$tmp/grid.json
cat >"$grid" <<JSON
{"name": "integrity", "vlms": ["synthetic:o4-mini"], "env": "kinematic", "seeds": [0],
 "experiments": [{"scenarios": "$set_dir", "corrections": ["none", "full"]}]}
JSON
"$bin" ablate --grid "$grid" --out "$tmp/j1" --jobs 1 --quiet >/dev/null 2>&1 || fail "ablate j1"
"$bin" ablate --grid "$grid" --out "$tmp/j2" --jobs 2 --quiet >/dev/null 2>&1 || fail "ablate j2"
"$bin" export --db "$tmp/j1" --out "$tmp/e1" --format canonical >/dev/null
"$bin" export --db "$tmp/j2" --out "$tmp/e2" --format canonical >/dev/null
if diff -q "$tmp/e1/canonical.txt" "$tmp/e2/canonical.txt" >/dev/null; then
  pass "canonical export: --jobs 1 and --jobs 2 compare equal"
else
  fail "canonical export: --jobs 1 and --jobs 2 differ"
  diff "$tmp/e1/canonical.txt" "$tmp/e2/canonical.txt" | head -5 | sed 's/^/     | /'
fi

# --- the failure kind is its own column of attempts
check "failure kind: attempts.failure_kind exists" \
  "$(sql "$tmp/good" "SELECT count(*) FROM pragma_table_info('attempts') WHERE name = 'failure_kind'")" 1

echo "integrity_store: $failures failure(s)"
[[ $failures -eq 0 ]]
