#!/usr/bin/env bash
# Builds and runs the benchmarks in build-bench: bench_dynamics (natmo vs
# Orocos KDL), bench_law (the compiled law vs KDL + FCL, and simulation) and
# bench_compiler (parse, check and lower a generated 1,000-line task file).
#   scripts/bench.sh [--only dynamics|law|compiler] [--json PREFIX] [Google Benchmark flags...]
# e.g. scripts/bench.sh --json bench --only dynamics --benchmark_filter='panda_arm'
# (--json PREFIX writes PREFIX_dynamics.json, PREFIX_law.json, ...).
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${repo}/build-bench"
json=""
only=""
extra=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --json)
      [[ $# -ge 2 ]] || { echo "bench.sh: --json needs a file name" >&2; exit 2; }
      json="$2"; shift 2 ;;
    --json=*) json="${1#--json=}"; shift ;;
    --only)
      [[ $# -ge 2 ]] || { echo "bench.sh: --only needs dynamics, law or compiler" >&2; exit 2; }
      only="$2"; shift 2 ;;
    --only=*) only="${1#--only=}"; shift ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) extra+=("$1"); shift ;;
  esac
done

case "${only}" in
  "") names=(dynamics law compiler) ;;
  dynamics|law|compiler) names=("${only}") ;;
  *) echo "bench.sh: --only takes dynamics, law or compiler, not '${only}'" >&2; exit 2 ;;
esac
targets=()
for name in "${names[@]}"; do targets+=("bench_${name}"); done

cmake -S "${repo}" -B "${build}" -DCMAKE_BUILD_TYPE=Release \
  -DNATMO_BUILD_BENCH=ON -DNATMO_BUILD_TESTS=OFF >/dev/null
cmake --build "${build}" --target "${targets[@]}" -j"${NATMO_BUILD_JOBS:-2}"

status=0
for name in "${names[@]}"; do
  args=()
  if [[ -n "${json}" ]]; then
    args+=("--benchmark_out=${json}_${name}.json" "--benchmark_out_format=json")
  fi
  echo "== bench_${name}"
  "${build}/bench/bench_${name}" "${args[@]}" "${extra[@]}" || status=$?
done
exit "${status}"
