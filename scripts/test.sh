#!/usr/bin/env bash
# Configures (Release) if needed, builds everything with all cores and runs
# the whole test suite. BUILD_DIR picks the build directory (default: build);
# NATMO_SANITIZE (e.g. address,undefined) configures a new build directory
# with those sanitizers; extra arguments go to ctest, e.g.
# `scripts/test.sh -R cli`. With clang there, a 60 s libFuzzer run of the
# front end follows (NATMO_FUZZ_SECONDS).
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
status=0
(cd "$build_dir" && ctest --output-on-failure -j "$jobs" "$@") || status=$?

# With clang there, a libFuzzer smoke run of the front end (fuzz/): about
# NATMO_FUZZ_SECONDS (default 60; 0 skips it) from the example tasks, the
# goldens and the fixtures, in its own build directory (BUILD_DIR-fuzz). A
# crash fails the script and leaves the input in that directory. Not with
# NATMO_SANITIZE (a build of its own) or when ctest was given a selection.
fuzz_seconds="${NATMO_FUZZ_SECONDS:-60}"
if [ "$fuzz_seconds" != 0 ] && [ -z "${NATMO_SANITIZE:-}" ] && [ $# -eq 0 ] &&
  command -v clang++ >/dev/null 2>&1; then
  fuzz_dir="${build_dir}-fuzz"
  if [ ! -f "$fuzz_dir/CMakeCache.txt" ]; then
    CXX=clang++ cmake -S . -B "$fuzz_dir" -DCMAKE_BUILD_TYPE=Release \
      -DNATMO_BUILD_FUZZ=ON -DNATMO_BUILD_TESTS=OFF
  fi
  cmake --build "$fuzz_dir" -j "$jobs" --target fuzz_frontend
  corpus=$(mktemp -d)
  cp tasks/*.natmo tests/golden/*.natmo fuzz/fixtures/*.natmo "$corpus"/
  echo "fuzz smoke: fuzz_frontend for ${fuzz_seconds} s"
  fuzz_status=0
  "$fuzz_dir/fuzz/fuzz_frontend" -seed=1 -dict=fuzz/natmo.dict \
    -max_len=1048576 -max_total_time="$fuzz_seconds" -print_final_stats=1 \
    -artifact_prefix="$fuzz_dir/" "$corpus" 2>"$fuzz_dir/fuzz_smoke.log" ||
    fuzz_status=$?
  rm -rf "$corpus"
  grep -E '^(#[0-9]+.*DONE|stat::number_of_executed_units|stat::peak_rss_mb)' \
    "$fuzz_dir/fuzz_smoke.log" || true
  if [ "$fuzz_status" -ne 0 ]; then
    tail -n 60 "$fuzz_dir/fuzz_smoke.log"
    echo "fuzz smoke: fuzz_frontend failed (exit $fuzz_status); the input is in $fuzz_dir/" >&2
    [ "$status" -ne 0 ] || status=$fuzz_status
  fi
fi
exit "$status"
