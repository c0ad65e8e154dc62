# The shell tests' helpers (sourced by tests/faults.sh and tests/cli/cli_test.sh): results are
# counted in $failures; `expect` runs a command and checks its exit code and output.
failures=0
pass() { echo "ok   $1"; }
fail() {
  echo "FAIL $1"
  failures=$((failures + 1))
}
# expect NAME WANT_RC PATTERN... -- runs the command after "--", checks its exit code and that
# each pattern (a fixed string) is in its stdout+stderr
expect() {
  local name=$1 want=$2
  shift 2
  local patterns=()
  while [[ $1 != -- ]]; do
    patterns+=("$1")
    shift
  done
  shift
  local out rc
  out=$("$@" 2>&1)
  rc=$?
  if [[ $rc -ne $want ]]; then
    fail "$name: exit code $rc, expected $want"
    echo "$out" | tail -5 | sed 's/^/     | /'
    return
  fi
  for p in "${patterns[@]}"; do
    if [[ $out != *"$p"* ]]; then
      fail "$name: output lacks \"$p\""
      echo "$out" | tail -5 | sed 's/^/     | /'
      return
    fi
  done
  pass "$name"
}
sql() { python3 -c 'import sqlite3,sys; print(sqlite3.connect("file:" + sys.argv[1] + "?mode=ro", uri=True).execute(sys.argv[2]).fetchone()[0])' "$1/run.sqlite" "$2"; }
check() {  # check NAME GOT WANT
  if [[ "$2" == "$3" ]]; then pass "$1"; else fail "$1: got $2, expected $3"; fi
}
# play_dump BIN GRID DIR NAME ARGS...: `ablate` GRID into DIR/NAME (its output in DIR/NAME.log;
# exits 1 on failure), then the run's canonical dump without the runs table (whose provenance
# records the host and the thread count) into DIR/NAME.txt
play_dump() {
  local bin=$1 grid=$2 dir=$3 name=$4
  shift 4
  "$bin" ablate --grid "$grid" --out "$dir/$name" --quiet "$@" >"$dir/$name.log" 2>&1 ||
    { echo "FAIL ablate $* ($name):"; tail -5 "$dir/$name.log"; exit 1; }
  "$bin" export --db "$dir/$name" --out "$dir/$name.export" --format canonical >/dev/null
  awk '/^## /{skip = ($2 == "runs")} !skip' "$dir/$name.export/canonical.txt" >"$dir/$name.txt"
}
# same_dump A B: shows the first 40 lines of their diff; true when the two dumps are equal
same_dump() {
  diff -u "$1" "$2" | head -40 || true
  cmp -s "$1" "$2"
}
