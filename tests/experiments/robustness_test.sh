#!/bin/bash
# One path, scenario and frontend, two loops, one seed: the paper and confident variants run and
# write their loop-end errors under the required header; a variant this build cannot configure is
# reported, not fatal.
set -eu
build=$1
source_dir=$2
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$build/bin/bearnav-experiment" robustness --path oval --scenario day --frontend orb \
  --variant paper,confident,along-path --loops 2 --seeds 1 --out "$out" \
  --configs "$source_dir/configs/robustness" > "$out/log.txt"
fail() { echo "FAIL: $*"; cat "$out/log.txt"; exit 1; }
[ "$(head -1 "$out/robustness.csv")" = "scenario,path,frontend,variant,loop,error_m" ] ||
  fail "robustness.csv header: $(head -1 "$out/robustness.csv")"
for variant in profile-only paper confident; do
  for loop in 0 1 2; do
    grep -Eq "^day,oval,orb,$variant,$loop,[0-9]+\.[0-9]{3}$" "$out/robustness.csv" ||
      fail "no loop $loop row for $variant"
  done
done
# Loop 0 is the 1 m start offset of the scenario.
grep -Eq '^day,oval,orb,paper,0,(0\.9[5-9][0-9]|1\.0[0-4][0-9])$' "$out/robustness.csv" ||
  fail "loop 0 of paper is not the 1 m start offset"
[ "$(grep -c '^day,oval,orb,confident,[12],' "$out/robustness-loops.csv")" = 2 ] ||
  fail "robustness-loops.csv lacks the RMS and max of the two loops"
grep -q '| day | oval | orb | along-path |' "$out/robustness.md" || fail "along-path missing from the table"
[ -s "$out/robustness-oval-orb.png" ] || fail "no plot"
echo "robustness subset: $(grep -c . "$out/robustness.csv") rows"
# --offset replaces every scenario's start offset: loop 0 is the paper's 0.9 m + 0.8 m, 1.204 m.
"$build/bin/bearnav-experiment" robustness --path oval --scenario day --frontend orb \
  --variant paper --loops 1 --seeds 1 --offset 0.9m+0.8m --out "$out/offset" \
  --configs "$source_dir/configs/robustness" > "$out/log.txt"
grep -Eq '^day,oval,orb,paper,0,1\.(19[5-9]|20[0-9]|21[0-4])$' "$out/offset/robustness.csv" ||
  fail "loop 0 of paper is not the 0.9 m + 0.8 m start offset"
if "$build/bin/bearnav-experiment" robustness --offset 2m --out "$out/bad" > "$out/log.txt" 2>&1; then
  fail "--offset 2m was accepted"
fi
grep -qF -- "--offset: expected scenario or one of 1m, 0.9m+0.8m, got '2m'" "$out/log.txt" ||
  fail "--offset 2m: $(cat "$out/log.txt")"
