#!/usr/bin/env bash
# Configures (Release) if needed, builds everything with all cores and runs
# the whole test suite. BUILD_DIR picks the build directory (default: build);
# NATMO_SANITIZE (e.g. address,undefined) configures a new build directory
# with those sanitizers; extra arguments go to ctest, e.g.
# `scripts/test.sh -R cli`.
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir="${BUILD_DIR:-build}"
jobs=$(nproc 2>/dev/null || echo 2)

if [ ! -f "$build_dir/CMakeCache.txt" ]; then
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release \
    ${NATMO_SANITIZE:+-DNATMO_SANITIZE="$NATMO_SANITIZE"}
fi
cmake --build "$build_dir" -j "$jobs"

# ctest's last line is the summary ("100% tests passed, 0 tests failed out
# of N"); its status is non-zero when any test failed.
cd "$build_dir"
ctest --output-on-failure -j "$jobs" "$@"
