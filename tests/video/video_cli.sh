#!/usr/bin/env bash
# Videos through the CLI: a small run in the cell, `video` on its first failed (else first)
# executed attempt written and decodable, a run whose stored state was tampered with refused
# (a replay that diverges is an error, never another video; `report --videos` goes on without
# that episode's videos), `execute --video`, and
# `report --videos` loaded in headless Chromium with every video playable (a duration, first
# and last frames that differ).
# Usage: video_cli.sh BINARY SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# shellcheck source=../lib.sh
source "$(dirname "$0")/../lib.sh"
cd "$src" || exit 1

expect "run: one table3 episode in the cell" 0 "" -- \
  "$bin" run --scenario scenarios/table3/trial_01.json --vlm synthetic:o4-mini --out "$tmp/run" \
  --quiet
pick="SELECT episode_key || char(9) || step_index || char(9) || attempt_index FROM attempts
      WHERE executed = 1 ORDER BY judge_task_success, episode_key, step_index, attempt_index"
IFS=$'\t' read -r episode step attempt <<<"$(sql "$tmp/run" "$pick")"
expect "video: one attempt" 0 "replay checked against the stored state" -- \
  "$bin" video --db "$tmp/run" --episode "$episode" --step "$step" --attempt "$attempt" \
  --width 160 --height 120 --strip "$tmp/strip.png" --out "$tmp/attempt.webm"
# the file is WebM (EBML magic) with frames; its decoding is checked in tests/video/webm_test.cc
check "video: a WebM file" "$(head -c 4 "$tmp/attempt.webm" | od -An -tx1 | tr -d ' ')" "1a45dfa3"
check "video: a motion strip" "$(head -c 4 "$tmp/strip.png" | od -An -tx1 | tr -d ' ')" "89504e47"
expect "video: an attempt that did not run is bad input" 2 "no executed attempt" -- \
  "$bin" video --db "$tmp/run" --episode "$episode" --step "$step" --attempt 9 \
  --out "$tmp/none.webm"
expect "video: an unknown episode is bad input" 2 "no complete episode" -- \
  "$bin" video --db "$tmp/run" --episode nosuch --out "$tmp/none.webm"

# the stored after image of that attempt replaced: the replay no longer ends in the stored state
cp -r "$tmp/run" "$tmp/tampered"
after=$(sql "$tmp/run" "SELECT after_image FROM attempts WHERE episode_key = '$episode'
                        AND step_index = $step AND attempt_index = $attempt")
before=$(sql "$tmp/run" "SELECT before_image FROM attempts WHERE episode_key = '$episode'
                         AND step_index = $step AND attempt_index = $attempt")
cp "$tmp/run/images/$before.png" "$tmp/tampered/images/$after.png"
expect "video: a diverged replay is an error" 2 "diverged" -- \
  "$bin" video --db "$tmp/tampered" --episode "$episode" --step "$step" --out "$tmp/t.webm"
[[ -e "$tmp/t.webm" ]] && fail "video: no file after a diverged replay" || pass "video: no file"
expect "report --videos: a diverged replay gets no video, the report goes on" 0 \
  "no video for $episode" "diverged" "attempt videos" -- \
  "$bin" report --db "$tmp/tampered" --out "$tmp/treport" --videos --quiet

expect "execute --video: a regrasp's motion" 0 "frames at 10 fps" -- \
  "$bin" execute --candidate 57 --out "$tmp/exec" --video "$tmp/exec/regrasp.webm" \
  --video-width 160 --video-height 120
check "execute --video: a WebM file" \
  "$(head -c 4 "$tmp/exec/regrasp.webm" 2>/dev/null | od -An -tx1 | tr -d ' ')" "1a45dfa3"

expect "report --videos: the timeline's attempts" 0 "attempt videos" -- \
  "$bin" report --db "$tmp/run" --out "$tmp/report" --videos --quiet
videos=$(grep -o '<video class="motion"' "$tmp/report/report.html" | wc -l)
executed=$(sql "$tmp/run" "SELECT count(*) FROM attempts WHERE executed = 1")
check "report --videos: one video per executed attempt" "$videos" "$executed"
grep -q '!\[\](videos/' "$tmp/report/report.md" && pass "report.md: motion strips" ||
  fail "report.md: no motion strip"
if command -v chromium >/dev/null 2>&1; then
  chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-component-update --disable-sync --no-first-run --user-data-dir="$tmp/profile" \
    --allow-file-access-from-files --autoplay-policy=no-user-gesture-required \
    --virtual-time-budget=30000 --dump-dom "file://$tmp/report/report.html" \
    >"$tmp/dom.html" 2>/dev/null
  total=$(grep -o 'data-videos-total="[0-9]*"' "$tmp/dom.html" | grep -o '[0-9]*')
  playable=$(grep -o 'data-videos-playable="[0-9]*"' "$tmp/dom.html" | grep -o '[0-9]*')
  check "chromium: every video element counted" "${total:-none}" "$videos"
  check "chromium: every video playable (duration > 0, first and last frames differ)" \
    "${playable:-none}" "$videos"
else
  echo "skip chromium: not installed"
fi

if ((failures)); then
  echo "$failures failure(s)"
  exit 1
fi
echo "all passed"
