// What the three benchmarks share: Google Benchmark's console table as usual
// (colour only on a terminal, so that logs and docs get plain text), with
// the statistics each benchmark's own summary table reads kept by name, and
// the default repetitions that make medians meaningful on a noisy machine.
#pragma once

#include <benchmark/benchmark.h>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace natmo::bench {

// Per benchmark name (Run::run_name.function_name, e.g. "rnea/panda_arm/kdl"):
// the median CPU and wall time over the repetitions, and the minimum CPU
// time where the benchmark computes a "min" statistic. With one repetition
// there are no aggregates, and the run itself is the median and minimum.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  SummaryReporter();
  void ReportRuns(const std::vector<Run>& reports) override;

  std::optional<double> median_cpu(const std::string& name) const;
  std::optional<double> median_real(const std::string& name) const;
  std::optional<double> min_cpu(const std::string& name) const;

 private:
  std::map<std::string, double> median_cpu_, median_real_, min_cpu_;
};

// benchmark::Initialize with `repetitions`, aggregates only and `min_time`
// (seconds) as defaults; flags given on the command line come later and
// win. False when a flag is not recognised (already reported).
bool initialize(int argc, char** argv, int repetitions, double min_time);

}  // namespace natmo::bench
