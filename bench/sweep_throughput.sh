#!/usr/bin/env bash
# natmo sweep's throughput: simulations per second of a Panda sweep
# (tasks/panda_reach.natmo, starts around the task's start) at 1 and 2 jobs
# (or the job counts given), each the best of ROUNDS runs, as a Markdown
# table, with the CPU time per simulation (user + system): on free cores
# simulations/s grows with the jobs while the CPU time per simulation stays
# the same; on a loaded machine only the latter shows that the samples do
# not slow one another. Uses the natmo of BUILD (default build/).
#   bench/sweep_throughput.sh [JOBS...]     e.g. bench/sweep_throughput.sh 1 2 4
#   env: BUILD=build-bench STARTS=64 ROUNDS=3
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
natmo="${repo}/${BUILD:-build}/natmo"
starts="${STARTS:-64}"
rounds="${ROUNDS:-3}"
jobs=("$@")
[[ ${#jobs[@]} -gt 0 ]] || jobs=(1 2)
[[ -x "${natmo}" ]] || { echo "sweep_throughput.sh: no ${natmo}; build natmo first" >&2; exit 2; }

echo "| jobs | samples | wall [s] | simulations/s | per job | CPU ms per simulation |"
echo "| --- | --- | --- | --- | --- | --- |"
for j in "${jobs[@]}"; do
  best=""
  for ((r = 0; r < rounds; ++r)); do
    cpu_file="$(mktemp)"
    line="$( { /usr/bin/time -f '%U %S' -o "${cpu_file}" "${natmo}" sweep \
      "${repo}/tasks/panda_reach.natmo" --starts "${starts}" \
      --start-region around --start-radius 0.3 --seed 1 --jobs "${j}" --quiet; } 2>&1 >/dev/null |
      grep 'simulations in')"
    cpu="$(awk -v n="${starts}" '{printf "%.1f", 1000 * ($1 + $2) / n}' "${cpu_file}")"
    rm -f "${cpu_file}"
    # "natmo sweep: N simulations in S s (R/s) over ..."
    rate="$(sed -E 's/.*\(([0-9.]+)\/s\).*/\1/' <<<"${line}")"
    seconds="$(sed -E 's/.* in ([0-9.]+) s .*/\1/' <<<"${line}")"
    if [[ -z "${best}" ]] || awk "BEGIN{exit !(${rate} > ${best})}"; then
      best="${rate}"; best_seconds="${seconds}"; best_cpu="${cpu}"
    fi
  done
  per_job="$(awk "BEGIN{printf \"%.1f\", ${best} / ${j}}")"
  echo "| ${j} | ${starts} | ${best_seconds} | ${best} | ${per_job} | ${best_cpu} |"
done
