#!/bin/bash
# Cross-compiles neon_check.cpp with the matcher's sources for aarch64 and runs it under qemu-user.
# Exit 77 (ctest: skipped) when the cross compiler or qemu is not installed
# (Debian: g++-aarch64-linux-gnu qemu-user-static).
set -euo pipefail
source_dir=$1 work_dir=$2
cxx=$(command -v aarch64-linux-gnu-g++ || true)
qemu=$(command -v qemu-aarch64-static || command -v qemu-aarch64 || true)
if [[ -z $cxx || -z $qemu ]]; then
  echo "skipped: needs aarch64-linux-gnu-g++ and qemu-aarch64(-static) (apt: g++-aarch64-linux-gnu qemu-user-static)"
  exit 77
fi
match=$source_dir/framework/src/match
mkdir -p "$work_dir"
"$cxx" -std=c++17 -O2 -static -Wall -Wextra -I"$match" -o "$work_dir/neon_check" \
  "$source_dir/tests/neon/neon_check.cpp" "$match/binary_index.cpp" "$match/kernel_scalar.cpp" \
  "$match/kernel_neon.cpp"
"$qemu" "$work_dir/neon_check"
