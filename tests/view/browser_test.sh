#!/bin/bash
# Browser test of the live view: teaches the sim oval (unpaced), repeats it with --view on a free
# loopback port (paced to real time), loads the page twice in headless Chromium and checks, through
# the page's own #page-state, that the camera image, the histogram and the path were drawn and
# that the frame counter and the values moved on between the two loads. Keeps a screenshot.
#   browser_test.sh BEARNAV CONFIG_DIR OUT_DIR
set -u
bearnav=$1 configs=$2 out=$3
chromium=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium" ]; then
  echo "SKIP: chromium is not installed (Debian package 'chromium')"
  exit 77
fi
rm -rf "$out" && mkdir -p "$out"
profiles=$(mktemp -d)
repeat_pid=
cleanup() {
  [ -n "$repeat_pid" ] && kill -INT "$repeat_pid" 2>/dev/null && wait "$repeat_pid"
  rm -rf "$profiles"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$bearnav" teach --config "$configs/sim-oval.json" --map "$out/map" > "$out/teach.txt" 2>&1 ||
  fail "teach: $(tail -1 "$out/teach.txt")"
"$bearnav" repeat --config "$configs/sim-oval-repeat.json" --map "$out/map" --traversals 5 \
  --view 127.0.0.1:0 --view-linger 0 > "$out/repeat.txt" 2> "$out/repeat.err" &
repeat_pid=$!
url=
for _ in $(seq 100); do
  url=$(grep -o 'http://127.0.0.1:[0-9]*/' "$out/repeat.err" | head -1)
  [ -n "$url" ] && break
  kill -0 "$repeat_pid" 2>/dev/null || fail "repeat ended before serving: $(cat "$out/repeat.err")"
  sleep 0.1
done
[ -n "$url" ] || fail "repeat never printed the view's address"
echo "view at $url"

# Each load gets a profile of its own: a launch that finds another's profile still locked by a
# lingering child hands over to it and hangs.
browse() {
  timeout 45 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$(mktemp -d -p "$profiles")" --window-size=1400,950 \
    --virtual-time-budget=2500 "$@" "$url" 2>> "$out/chromium.log"
}
# The page's own summary of what it drew, as JSON.
page_state() {
  browse --dump-dom | grep -o '<pre id="page-state"[^>]*>[^<]*' | sed 's/^[^>]*>//'
}
field() { echo "$1" | grep -o "\"$2\":[^,}]*" | head -1 | cut -d: -f2; }

first=$(page_state)
[ -n "$first" ] || fail "no #page-state in the first DOM dump (see $out/chromium.log)"
sleep 1
second=$(page_state)
[ -n "$second" ] || fail "no #page-state in the second DOM dump"
# The screenshot is an artifact for people, not an assertion (the checks above and below read the
# page's own state): on some machines headless Chromium's screenshot of a page that keeps polling
# never completes under a virtual-time budget; then one is taken after a fixed wall time instead.
browse --screenshot="$out/view.png" > /dev/null || true
[ -s "$out/view.png" ] ||
  timeout 45 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$(mktemp -d -p "$profiles")" --window-size=1400,950 --timeout=4000 \
    --screenshot="$out/view.png" "$url" > /dev/null 2>> "$out/chromium.log" || true
echo "first load:  $first"
echo "second load: $second"

for state in "$first" "$second"; do
  [ "$(field "$state" connected)" = true ] || fail "page not connected"
  [ "$(field "$state" images_drawn)" -ge 1 ] || fail "no camera image drawn"
  [ "$(field "$state" image_width)" -gt 0 ] || fail "camera image has no width"
  [ "$(field "$state" matches_drawn)" -ge 1 ] || fail "no matches drawn"
  [ "$(field "$state" inliers_drawn)" -ge 1 ] || fail "no inliers drawn"
  [ "$(field "$state" histogram_bins)" -ge 2 ] || fail "no histogram drawn"
  [ "$(field "$state" winning_bin)" -ge 0 ] || fail "no winning bin marked"
  [ "$(field "$state" path_taught_points)" -ge 10 ] || fail "taught path not drawn"
  [ "$(field "$state" path_travelled_points)" -ge 1 ] || fail "travelled path not drawn"
done
f1=$(field "$first" frame) f2=$(field "$second" frame)
[ "$f2" -gt "$f1" ] || fail "frame counter did not move on between loads ($f1 -> $f2)"
[ "$(field "$second" path_travelled_points)" -gt "$(field "$first" path_travelled_points)" ] ||
  fail "travelled path did not grow between loads"
if [ -s "$out/view.png" ]; then shot="screenshot $out/view.png"
else shot="no screenshot (headless Chromium did not finish one; see $out/chromium.log)"; fi
echo "PASS: frames $f1 -> $f2, $shot"
