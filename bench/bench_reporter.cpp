#include "bench_reporter.hpp"

#include <unistd.h>

#include <cstdio>

namespace natmo::bench {

namespace {

std::optional<double> find(const std::map<std::string, double>& values,
                           const std::string& name) {
  const auto it = values.find(name);
  if (it == values.end()) return std::nullopt;
  return it->second;
}

}  // namespace

SummaryReporter::SummaryReporter()
    : ConsoleReporter(isatty(fileno(stdout)) ? OO_ColorTabular : OO_Tabular) {}

void SummaryReporter::ReportRuns(const std::vector<Run>& reports) {
  ConsoleReporter::ReportRuns(reports);
  for (const Run& run : reports) {
    if (run.error_occurred) continue;
    const std::string name = run.run_name.function_name;
    if (run.run_type == Run::RT_Aggregate) {
      if (run.aggregate_name == "median") {
        median_cpu_[name] = run.GetAdjustedCPUTime();
        median_real_[name] = run.GetAdjustedRealTime();
      } else if (run.aggregate_name == "min") {
        min_cpu_[name] = run.GetAdjustedCPUTime();
      }
    } else if (run.repetitions <= 1) {
      median_cpu_[name] = min_cpu_[name] = run.GetAdjustedCPUTime();
      median_real_[name] = run.GetAdjustedRealTime();
    }
  }
}

std::optional<double> SummaryReporter::median_cpu(
    const std::string& name) const {
  return find(median_cpu_, name);
}
std::optional<double> SummaryReporter::median_real(
    const std::string& name) const {
  return find(median_real_, name);
}
std::optional<double> SummaryReporter::min_cpu(const std::string& name) const {
  return find(min_cpu_, name);
}

bool initialize(int argc, char** argv, int repetitions, double min_time) {
  // Google Benchmark keeps pointers into the arguments: they live as long as
  // the process.
  static std::string repetitions_flag, aggregates_flag, min_time_flag;
  static std::vector<char*> args;
  repetitions_flag = "--benchmark_repetitions=" + std::to_string(repetitions);
  aggregates_flag = "--benchmark_report_aggregates_only=true";
  char min_time_text[32];
  std::snprintf(min_time_text, sizeof min_time_text, "%g", min_time);
  min_time_flag = std::string("--benchmark_min_time=") + min_time_text;
  args.assign(argv, argv + argc);
  args.insert(args.begin() + 1, {repetitions_flag.data(),
                                 aggregates_flag.data(), min_time_flag.data()});
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  return !benchmark::ReportUnrecognizedArguments(count, args.data());
}

}  // namespace natmo::bench
