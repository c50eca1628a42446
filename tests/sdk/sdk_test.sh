#!/bin/bash
# Installs this build as an SDK, builds the example plugin out of tree against it, and checks
# that the installed bearnav loads it and aligns with it.
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$source_dir/tests/sdk/example_plugin" -B "$work/plugin" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/plugin" > "$work/build.log"
plugin=$(find "$work/plugin" -name bearnav_median_voting.so)
[ -n "$plugin" ] || { echo "FAIL: the example plugin was not built"; exit 1; }
export BEARNAV_PLUGIN_PATH=$(dirname "$plugin")
"$work/prefix/bin/bearnav" plugins | tee "$work/plugins.txt"
grep -q '^median_voting  *voting' "$work/plugins.txt" || { echo "FAIL: median_voting not listed"; exit 1; }
grep -q "^orb .*$work/prefix/" "$work/plugins.txt" || { echo "FAIL: installed plugins not found"; exit 1; }
echo '{"voting": {"name": "median_voting", "params": {"min_matches": 5}}}' > "$work/config.json"
"$work/prefix/bin/bearnav" align --config "$work/config.json" | tee "$work/align.txt"
grep -q 'voting median_voting' "$work/align.txt"
grep -Eq 'error [-+]?[01]\.[0-9] px' "$work/align.txt" || { echo "FAIL: shift not recovered"; exit 1; }
echo "PASS: out-of-tree plugin built against the installed SDK and used by bearnav"
