#!/bin/bash
# Installs this build as an SDK, builds the example plugin out of tree against it, installs the
# plugin, and checks that the installed bearnav finds it without being told where and aligns
# with it.
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cmake --install "$build_dir" --prefix "$work/prefix" > "$work/install.log"
for tool in bearnav-bench bearnav-experiment bearnav-map-bench bearnav-frontend-timing; do
  [ -x "$work/prefix/bin/$tool" ] || fail "$tool is not installed"
done
shared=$(cd "$source_dir/.." && pwd)/shared
if grep -aq "$shared" "$work/prefix/bin/bearnav-frontend-timing"; then
  fail "the installed bearnav-frontend-timing has the build machine's $shared compiled in"
fi

cmake -S "$source_dir/tests/sdk/example_plugin" -B "$work/plugin" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/plugin" > "$work/build.log"
[ -f "$(find "$work/plugin" -name bearnav_median_voting.json)" ] || fail "no manifest was written"
cmake --install "$work/plugin" > "$work/plugin-install.log"
installed="$work/prefix/lib/bearnav/plugins"
[ -f "$installed/bearnav_median_voting.so" ] || fail "the plugin did not install into $installed"
[ -f "$installed/bearnav_median_voting.json" ] || fail "its manifest did not install"

unset BEARNAV_PLUGIN_PATH
"$work/prefix/bin/bearnav" plugins | tee "$work/plugins.txt"
grep -q "^median_voting  *voting .*$installed/bearnav_median_voting.so" "$work/plugins.txt" ||
  fail "median_voting not listed"
grep -q "^orb .*$installed/" "$work/plugins.txt" || fail "installed plugins not found"
echo '{"voting": {"name": "median_voting", "params": {"min_matches": 5}}}' > "$work/config.json"
"$work/prefix/bin/bearnav" align --config "$work/config.json" | tee "$work/align.txt"
grep -q 'voting median_voting' "$work/align.txt"
grep -Eq 'error [-+]?[01]\.[0-9] px' "$work/align.txt" || fail "shift not recovered"
echo "PASS: out-of-tree plugin built against the installed SDK, installed beside bearnav's, used"
