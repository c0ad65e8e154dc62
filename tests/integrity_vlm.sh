#!/usr/bin/env bash
# The model layer's inputs checked through the binary, against `replanbench vlm serve` on
# 127.0.0.1 only:
#   a 200 with a body that is no response is never recorded (once, new_episodes): the next run
#   calls the server again; a cassette entry whose request does not hash to its key, or with an
#   unknown key, is refused naming the line; a configuration entry named like a built-in model;
#   a negative timeout (its value); a base_url port outside 1-65535; --image DIR.
# Usage: integrity_vlm.sh BINARY SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
servers=()
trap 'for p in "${servers[@]}"; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done; rm -rf "$tmp"' EXIT
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"

ask=("$bin" vlm ask --role select_fixation --instruction "Move a little more to the left"
  --candidates "$src/tests/data/vlm/fixation_candidates.json" --seed 3)
export RB_INTEGRITY_VLM_KEY=sk-integrity-vlm-test

# serve FILE: starts `vlm serve` on FILE; sets $url to its base URL
serve() {
  local log=$tmp/serve.${#servers[@]}.log
  "$bin" vlm serve --cassette "$1" --seconds 300 >"$log" 2>&1 &
  servers+=($!)
  url=
  for _ in $(seq 1 200); do
    url=$(sed -n 's/.* at \(http:\/\/127\.0\.0\.1:[0-9]*\/v1\)$/\1/p' "$log")
    [[ -n $url ]] && return
    sleep 0.05
  done
  echo "FAIL vlm serve did not start: $(cat "$log")"
  exit 1
}
# config FILE URL: an OpenAI-shaped configuration "loop" whose requests equal the synthetic
# model's, so a cassette recorded from synthetic:o4-mini answers it
config() {
  cat >"$1" <<JSON
{"loop": {"provider": "openai", "base_url": "$2", "model": "synthetic/o4-mini",
          "api_key_env": "RB_INTEGRITY_VLM_KEY", "max_retries": 0}}
JSON
}
entries() { if [[ -f $1 ]]; then grep -c '"key"' "$1"; else echo 0; fi; }
# edit IN OUT PYTHON: rewrites the entry on line 2 of a cassette (as `e`) with a Python statement
edit() {
  python3 - "$1" "$2" "$3" <<'PY'
import json, sys
lines = open(sys.argv[1]).read().splitlines()
e = json.loads(lines[1])
exec(sys.argv[3])
lines[1] = json.dumps(e)
open(sys.argv[2], "w").write("\n".join(lines) + "\n")
PY
}

# --- a good answer recorded from the synthetic model, and the same entry with a garbage body
expect "record: a synthetic answer is recorded" 0 "outcome        ok" -- \
  "${ask[@]}" --vlm synthetic:o4-mini --cassette "$tmp/good.jsonl" --record-mode once
check "record: one entry" "$(entries "$tmp/good.jsonl")" 1
edit "$tmp/good.jsonl" "$tmp/garbage.jsonl" 'e["response"]["body"] = "<html>502 Bad Gateway</html>"'

# --- a 200 whose body is no response is not recorded; the next run calls the server again
for mode in once new_episodes; do
  serve "$tmp/garbage.jsonl"
  config "$tmp/garbage_$mode.json" "$url"
  expect "$mode: a 200 with a non-JSON body is an http_error" 1 "outcome        http_error" \
    "body is not a JSON object" -- \
    "${ask[@]}" --vlm loop --vlm-config "$tmp/garbage_$mode.json" \
    --cassette "$tmp/rec_$mode.jsonl" --record-mode "$mode"
  check "$mode: the garbage body is not recorded" "$(entries "$tmp/rec_$mode.jsonl")" 0
  serve "$tmp/good.jsonl"
  config "$tmp/good_$mode.json" "$url"
  expect "$mode: the next run calls the server again and records its answer" 0 \
    "outcome        ok" "latency        " "http           status 200, attempts 1" -- \
    "${ask[@]}" --vlm loop --vlm-config "$tmp/good_$mode.json" \
    --cassette "$tmp/rec_$mode.jsonl" --record-mode "$mode"
  check "$mode: the answer is recorded" "$(entries "$tmp/rec_$mode.jsonl")" 1
done

# --- an entry whose recorded request does not hash to its key is refused on replay
key=$(python3 -c 'import json,sys; print(json.loads(open(sys.argv[1]).read().splitlines()[1])["key"])' \
  "$tmp/good.jsonl")
edit "$tmp/good.jsonl" "$tmp/tampered.jsonl" 'e["request"]["body"]["model"] = "another-model"'
expect "hash: a tampered entry is refused with its line and both hashes" 2 \
  "tampered.jsonl:2:" "key $key" "whose hash is " -- \
  "${ask[@]}" --vlm synthetic:o4-mini --cassette "$tmp/tampered.jsonl" --record-mode none
expect "hash: the untouched cassette replays" 0 "replayed from the cassette" -- \
  "${ask[@]}" --vlm synthetic:o4-mini --cassette "$tmp/good.jsonl" --record-mode none

# --- unknown keys in an entry are refused
edit "$tmp/good.jsonl" "$tmp/extra.jsonl" 'e["note"] = "hand-edited"'
expect "strict: an unknown key in an entry is refused" 2 "extra.jsonl:2:" '"note"' -- \
  "${ask[@]}" --vlm synthetic:o4-mini --cassette "$tmp/extra.jsonl" --record-mode none
edit "$tmp/good.jsonl" "$tmp/extra_response.jsonl" 'e["response"]["headers"] = {}'
expect "strict: an unknown key in an entry's response is refused" 2 \
  "extra_response.jsonl:2:" '$.response' '"headers"' -- \
  "${ask[@]}" --vlm synthetic:o4-mini --cassette "$tmp/extra_response.jsonl" --record-mode none

# --- configuration values
cat >"$tmp/timeout.json" <<'JSON'
{"m": {"provider": "vllm", "base_url": "http://127.0.0.1:8000/v1", "model": "x", "timeout_s": -5}}
JSON
expect "config: a negative timeout says the value it found" 2 "timeout.json" "\$.m.timeout_s" \
  "found -5" -- "${ask[@]}" --vlm m --vlm-config "$tmp/timeout.json"
cat >"$tmp/port.json" <<'JSON'
{"m": {"provider": "vllm", "base_url": "http://127.0.0.1:99999/v1", "model": "x"}}
JSON
expect "config: port 99999 is refused when the configuration is loaded" 2 "port.json" \
  "\$.m.base_url" "1-65535" "99999" -- "${ask[@]}" --vlm m --vlm-config "$tmp/port.json"
for name in oracle synthetic:o4-mini; do
  cat >"$tmp/reserved.json" <<JSON
{"$name": {"provider": "vllm", "base_url": "http://127.0.0.1:8000/v1", "model": "x"}}
JSON
  expect "config: an entry named \"$name\" is refused (--vlm $name)" 2 "reserved.json" \
    "\$.$name" "built in" -- "${ask[@]}" --vlm "$name" --vlm-config "$tmp/reserved.json"
done

# --- an image path that is a directory
mkdir -p "$tmp/images"
expect "image: a directory is named as one" 2 "$tmp/images" "a directory" -- \
  "${ask[@]}" --vlm synthetic:o4-mini --image "$tmp/images"

echo "integrity_vlm: $failures failure(s)"
[[ $failures -eq 0 ]]
