// What `natmo sweep` writes and reads back: the sweep's settings (the JSON
// summary's "config", which `natmo sweep merge` compares between shards),
// samples.csv (every sample, numbers in their shortest exact form, so that
// a CSV read back gives the same doubles), summary.json, report.html (plots
// as inline SVG) and the table printed on the terminal.
#pragma once

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "natmo/runtime/sweep.hpp"

namespace natmo::cli {

struct SweepConfig {
  std::string task_file, task_name, robot;
  std::vector<std::string> joints;
  std::vector<SweepAxis> axes;
  std::vector<std::vector<int>> cells;  // value index per axis
  bool paired = false;
  long samples = 0;  // per cell, at most
  long batch = 100;
  double precision = 0.0;  // 0: no stopping rule
  SweepSpace space;
  std::string target_goal;  // the moved goal's name ("" when none)
  double cluster_radius = 0.05;
  double duration = 0.0, dt = 0.0, control_period = 0.0;
  std::string limits;  // "" : the task's own
  int shard = 1, shards = 1;

  // One cell's value of each axis, "2" or "2;3" (per joint).
  std::string value_text(int cell, std::size_t axis) const;
  std::string cell_label(int cell) const;  // "damping=2, stiffness=10"
};

nlohmann::ordered_json config_json(const SweepConfig& config);
// Throws UsageError naming `source` when a field is missing or wrong.
SweepConfig config_from_json(const nlohmann::json& json,
                             const std::string& source);

std::string samples_csv(const SweepConfig& config,
                        const std::vector<SweepRecord>& records);
// Throws UsageError naming the file and line of a malformed row.
std::vector<SweepRecord> read_samples_csv(const SweepConfig& config,
                                          const std::string& text,
                                          const std::string& source);

std::string summary_json(const SweepConfig& config,
                         const std::vector<CellSummary>& cells, bool complete);
std::string report_html(const SweepConfig& config,
                        const std::vector<SweepRecord>& records,
                        const std::vector<CellSummary>& cells);
void print_summary_table(std::FILE* out, const SweepConfig& config,
                         const std::vector<CellSummary>& cells);

}  // namespace natmo::cli
