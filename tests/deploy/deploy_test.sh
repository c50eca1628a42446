#!/bin/bash
# Deploys configs/sim-oval.json, moves the bundle, runs it from its new place, then tampers with
# it and expects `deploy --check` to name what changed.
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
unset BEARNAV_PLUGIN_PATH

"$build_dir/bin/bearnav" deploy --config "$source_dir/configs/sim-oval.json" --out "$work/bundle" |
  tee "$work/deploy.txt"
mv "$work/bundle" "$work/moved"
bundle="$work/moved"

# exactly the plugins the config names: the orb frontend, histogram voting and the odometry
# localiser (the defaults) and sim
"$bundle/bin/bearnav" plugins > "$work/plugins.txt" 2>&1 || { cat "$work/plugins.txt"; fail "plugins"; }
cat "$work/plugins.txt"
names=$(awk 'NR > 1 {print $1}' "$work/plugins.txt" | sort | tr '\n' ' ')
[ "$names" = "histogram odometry orb sim " ] ||
  fail "the bundle lists '$names', not 'histogram odometry orb sim '"
[ "$(grep -c " $bundle/lib/bearnav/plugins/bearnav_" "$work/plugins.txt")" = 4 ] ||
  fail "the plugins are not the bundle's own"
ldd "$bundle/bin/bearnav" > "$work/ldd.txt"
grep -q "libbearnav.so.0 => $bundle/" "$work/ldd.txt" ||
  fail "the moved bundle's bearnav does not use the bundle's libbearnav: $(grep bearnav "$work/ldd.txt")"

"$bundle/bin/bearnav" align --config "$bundle/config/sim-oval.json" | tee "$work/align.txt"
grep -q "truth:     +37 px" "$work/align.txt" || fail "align did not run on the built-in pair"

# the checksums agree with coreutils' sha256sum, and the package list is this machine's
sum=$(sha256sum "$bundle/lib/bearnav/plugins/bearnav_sim.so" | cut -d' ' -f1)
grep -q "\"lib/bearnav/plugins/bearnav_sim.so\": \"$sum\"" "$bundle/bearnav-bundle.json" ||
  fail "the manifest's SHA-256 of bearnav_sim.so differs from sha256sum's $sum"
grep -q '^libopencv-core' "$bundle/debian-packages.txt" || fail "OpenCV is not among the packages"
[ "$(wc -l < "$bundle/debian-packages.txt")" -lt 20 ] ||
  fail "the bundle lists more than the packages its files link directly"
if grep -q 'ddsc' "$bundle/debian-packages.txt"; then fail "a bundle without ros2 needs Cyclone DDS"; fi

"$bundle/bin/bearnav" deploy --check "$bundle" | tee "$work/check.txt"
grep -q ": intact: " "$work/check.txt" || fail "the fresh bundle does not check"

printf 'x' >> "$bundle/lib/bearnav/plugins/bearnav_histogram.so"
cp "$bundle/lib/bearnav/plugins/bearnav_orb.so" "$bundle/lib/bearnav/plugins/bearnav_extra.so"
rm "$bundle/config/sim-oval.json"
if "$bundle/bin/bearnav" deploy --check "$bundle" > "$work/tampered.txt"; then
  cat "$work/tampered.txt"
  fail "--check passed a tampered bundle"
fi
cat "$work/tampered.txt"
grep -qx "changed:   lib/bearnav/plugins/bearnav_histogram.so" "$work/tampered.txt" || fail "change not named"
grep -qx "unexpected: lib/bearnav/plugins/bearnav_extra.so" "$work/tampered.txt" || fail "extra file not named"
grep -qx "missing:   config/sim-oval.json" "$work/tampered.txt" || fail "missing file not named"
echo "PASS: the bundle runs after a move, lists exactly its plugins, and --check names what changed"
