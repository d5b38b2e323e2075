// natmo sweep TASK: samples starts (and targets, initial velocities) of a
// task over a grid of parameter values, runs each sample to its end over
// --jobs threads (and MPI ranks under mpirun), and prints the fraction of
// each outcome per cell with 95 % intervals; --out DIR gets samples.csv,
// summary.json and report.html. `natmo sweep merge DIR...` joins the
// results of --shard K/N runs. The engine is natmo/runtime/sweep.hpp; see
// docs/sweep.md.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "command.hpp"
#include "interrupt_handlers.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/sweep.hpp"
#include "number_list.hpp"
#include "option_checks.hpp"
#include "output_file.hpp"
#include "sweep_mpi.hpp"
#include "sweep_output.hpp"
#include "task_loading.hpp"

namespace natmo::cli {
namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_sweep_interrupted{false};
extern "C" void on_sweep_interrupt(int) { g_sweep_interrupted.store(true); }

constexpr long kMaxSamples = 1000000000L;

struct SweepOptions {
  std::string file, task;
  long starts = 100;
  std::uint64_t seed = 1;
  std::string sampler = "uniform";
  std::string start_region = "limits";
  double start_radius = 0.5;
  double velocity = 0.0;
  std::string targets;  // box:HX,HY,HZ | grid:HX,HY,HZ | sphere:R | circle:R
  std::string target_goal;
  int grid = 0;  // nodes per axis; 0: enough for --starts
  std::vector<std::string> vary;
  std::string design = "product";
  double precision = 0.0;
  long batch = 100;
  int jobs = 0;
  double duration = -1.0, dt = 1e-3, control_period = 1e-3;
  std::string limits;
  double cluster_radius = 0.05;
  int max_redraws = 1000;
  std::string out;
  std::string shard;
  bool quiet = false;
  // merge
  std::vector<std::string> merge_inputs;
  std::string merge_out;
};

// ---- Option parsing ----

// "NAME=V1,V2,..." with each V a number or [a;b;...] (per joint).
SweepAxis parse_axis(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw UsageError(fmt::format(
        "--vary '{}': write NAME=V1,V2,... (e.g. damping=2,5,10; per joint: damping=[2;4],[5;10])",
        text));
  }
  SweepAxis axis;
  axis.name = text.substr(0, eq);
  const std::string values = text.substr(eq + 1);
  std::size_t at = 0;
  while (at <= values.size()) {
    std::string item;
    if (at < values.size() && values[at] == '[') {
      const std::size_t close = values.find(']', at);
      if (close == std::string::npos)
        throw UsageError(
            fmt::format("--vary {}: '[' without its ']'", axis.name));
      item = values.substr(at + 1, close - at - 1);
      std::replace(item.begin(), item.end(), ';', ',');
      at = close + 1;
      if (at < values.size() && values[at] != ',')
        throw UsageError(fmt::format(
            "--vary {}: a ',' must follow ']' (values: V1,V2 or [a;b],[c;d])",
            axis.name));
      ++at;
    } else {
      const std::size_t comma = values.find(',', at);
      item = values.substr(
          at, comma == std::string::npos ? std::string::npos : comma - at);
      at = comma == std::string::npos ? values.size() + 1 : comma + 1;
    }
    axis.values.push_back(parse_number_list("--vary " + axis.name, item));
  }
  return axis;
}

void parse_targets(const std::string& text, SweepSpace& space) {
  if (text.empty()) return;
  const std::size_t colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const auto region = parse_enum<TargetRegion>(kind);
  if (!region || *region == TargetRegion::kNone || colon == std::string::npos) {
    throw UsageError(fmt::format(
        "--targets '{}': write box:HX,HY,HZ, grid:HX,HY,HZ (half widths around the goal, m), sphere:R or circle:R (m)",
        text));
  }
  space.targets = *region;
  const Eigen::VectorXd v =
      parse_number_list("--targets", text.substr(colon + 1));
  if (*region == TargetRegion::kBox || *region == TargetRegion::kGrid) {
    if (v.size() != 3 || (v.array() < 0).any() || (v.array() == 0).all())
      throw UsageError(fmt::format(
          "--targets {}: give three half widths >= 0 (m), not all 0, e.g. {}:0.1,0.1,0",
          kind, kind));
    space.half_width = v;
  } else {
    if (v.size() != 1 || !(v[0] > 0))
      throw UsageError(fmt::format(
          "--targets {}: give one radius > 0 (m), e.g. {}:0.2", kind, kind));
    space.radius = v[0];
  }
}

void parse_shard(const std::string& text, SweepConfig& config) {
  if (text.empty()) return;
  int k = 0, n = 0;
  char extra = 0;
  if (std::sscanf(text.c_str(), "%d/%d%c", &k, &n, &extra) != 2 || n < 1 ||
      k < 1 || k > n) {
    throw UsageError(fmt::format(
        "--shard '{}': write K/N with 1 <= K <= N (e.g. 2/8: the second of 8 parts)",
        text));
  }
  config.shard = k;
  config.shards = n;
}

// Whether sample `index` is this process's: shard K of N takes the
// indices K-1 modulo N; of those, MPI rank r of P every P-th.
bool is_mine(const SweepConfig& c, std::int64_t index, int rank, int ranks) {
  if (index % c.shards != c.shard - 1) return false;
  return (index / c.shards) % ranks == rank;
}

// ---- Running ----

class Progress {
 public:
  Progress(long total, bool shown) : total_(total), shown_(shown) {}
  void add(long n) {
    done_ += n;
    if (!shown_) return;
    const auto now = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    if (now - last_ < std::chrono::milliseconds(200) && done_ < total_) return;
    last_ = now;
    const double seconds = std::chrono::duration<double>(now - begin_).count();
    const long done = done_.load();
    const int width = 30;
    const int filled = static_cast<int>(width * static_cast<double>(done) /
                                        std::max(1L, total_));
    fmt::print(stderr, "\r  [{}{}] {}/{} samples, {:.0f}/s ",
               std::string(static_cast<std::size_t>(filled), '#'),
               std::string(static_cast<std::size_t>(width - filled), '.'), done,
               total_, seconds > 0 ? done / seconds : 0.0);
  }
  void finish() {
    if (shown_) fmt::print(stderr, "\n");
  }

 private:
  long total_;
  bool shown_;
  std::atomic<long> done_{0};
  std::mutex mutex_;
  const std::chrono::steady_clock::time_point begin_ =
      std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
};

struct Work {
  int cell;
  std::int64_t index;
};

std::vector<SweepRecord> run_work(const ArmModel& model,
                                  const std::vector<ir::Task>& tasks,
                                  const SweepSpace& space,
                                  const SimulationOptions& simulation,
                                  const std::vector<Work>& work, int jobs,
                                  Progress& progress) {
  std::vector<SweepRecord> records(work.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < work.size(); i = next++) {
      if (g_sweep_interrupted.load()) continue;
      const Work& w = work[i];
      records[i] =
          run_sample(model, tasks[static_cast<std::size_t>(w.cell)], space,
                     simulation, w.cell, static_cast<std::uint64_t>(w.index));
      progress.add(1);
    }
  };
  std::vector<std::thread> threads;
  const int extra =
      std::min<int>(jobs,
                    static_cast<int>(std::max<std::size_t>(1, work.size()))) -
      1;
  for (int t = 0; t < extra; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  return records;
}

// Whether the stopping rule stops `cell` after its first `end` samples.
bool cell_done(const std::vector<SweepRecord>& records, int cell, long end,
               double precision) {
  std::vector<long> counts(enum_values<SweepOutcome>().size(), 0);
  for (const SweepRecord& r : records)
    if (r.cell == cell && r.index < end)
      ++counts[static_cast<std::size_t>(r.outcome)];
  return intervals_narrower(counts, end, precision);
}

std::vector<CellSummary> summarize(const SweepConfig& config,
                                   const std::vector<SweepRecord>& records) {
  std::vector<CellSummary> cells;
  const double measure = target_measure(config.space);
  std::size_t at = 0;
  for (int cell = 0; cell < static_cast<int>(config.cells.size()); ++cell) {
    std::vector<SweepRecord> of_cell;
    for (; at < records.size() && records[at].cell == cell; ++at)
      of_cell.push_back(records[at]);
    cells.push_back(
        summarize_cell(cell, of_cell, config.cluster_radius, measure));
  }
  return cells;
}

void write_results(const SweepConfig& config,
                   const std::vector<SweepRecord>& records,
                   const std::vector<CellSummary>& cells, bool complete,
                   const std::string& out) {
  if (out.empty()) return;
  const fs::path folder(out);
  write_output_file(folder / "samples.csv", samples_csv(config, records));
  write_output_file(folder / "summary.json",
                    summary_json(config, cells, complete));
  write_output_file(folder / "report.html",
                    report_html(config, records, cells));
}

SweepConfig make_config(const SweepOptions& o, const LoadedTask& loaded,
                        const ir::Task& task) {
  SweepConfig c;
  c.task_file = o.file;
  c.task_name = task.name;
  c.robot = loaded.arm->name;
  for (const Joint& j : loaded.arm->joints) c.joints.push_back(j.name);
  c.samples = o.starts;
  c.batch = o.batch;
  c.precision = o.precision;
  c.cluster_radius = o.cluster_radius;
  c.limits = o.limits;
  c.dt = o.dt;
  c.control_period = o.control_period;
  c.duration = o.duration > 0 ? o.duration : default_duration(task);
  parse_shard(o.shard, c);
  const auto sampler = parse_enum<SweepSampler>(o.sampler);
  if (!sampler)
    throw UsageError(fmt::format(
        "--sampler: '{}' is not one of uniform, halton", o.sampler));
  c.space.sampler = *sampler;
  const auto region = parse_enum<StartRegion>(o.start_region);
  if (!region)
    throw UsageError(
        fmt::format("--start-region: '{}' is not one of limits, around, task",
                    o.start_region));
  c.space.starts = *region;
  c.space.seed = o.seed;
  c.space.start_radius = o.start_radius;
  c.space.initial_speed = o.velocity;
  c.space.max_redraws = o.max_redraws;
  parse_targets(o.targets, c.space);
  if (c.space.targets != TargetRegion::kNone) {
    try {
      c.space.target_term = point_goal_term(task, o.target_goal);
    } catch (const SweepError& e) {
      throw UsageError(e.what());
    }
    c.target_goal =
        task.terms[static_cast<std::size_t>(c.space.target_term)].name;
    if (c.space.targets == TargetRegion::kGrid) {
      const int axes =
          static_cast<int>((c.space.half_width.array() > 0).count());
      int nodes = o.grid;
      if (nodes == 0) {
        nodes = 2;
        while (std::pow(nodes, axes) < static_cast<double>(o.starts)) ++nodes;
      }
      c.space.grid_nodes = nodes;
    }
  } else if (!o.target_goal.empty() || o.grid != 0) {
    throw UsageError("--target-goal and --grid need --targets");
  }
  if (c.space.starts == StartRegion::kTask &&
      c.space.targets == TargetRegion::kNone && c.space.initial_speed == 0.0)
    throw UsageError(
        "--start-region task with no --targets and no --velocity samples nothing: every sample would be the same run");
  for (const std::string& text : o.vary) c.axes.push_back(parse_axis(text));
  for (std::size_t a = 0; a < c.axes.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (c.axes[a].name == c.axes[b].name)
        throw UsageError(fmt::format(
            "--vary {} is given twice; give its values once", c.axes[a].name));
  if (o.design != "product" && o.design != "paired")
    throw UsageError(
        fmt::format("--design: '{}' is not one of product, paired", o.design));
  c.paired = o.design == "paired";
  try {
    c.cells = sweep_cells(c.axes, c.paired);
  } catch (const SweepError& e) {
    throw UsageError(e.what());
  }
  return c;
}

// The task of each cell: the axes' values set (SweepError -> UsageError).
std::vector<ir::Task> cell_tasks(const SweepConfig& c, const ArmModel& model,
                                 const ir::Task& task) {
  std::vector<ir::Task> tasks;
  for (const std::vector<int>& levels : c.cells) {
    ir::Task t = task;
    // A sweep measures the basins of the task's own law: no replanning.
    t.replan.enabled = false;
    for (std::size_t a = 0; a < c.axes.size(); ++a) {
      try {
        set_task_property(
            model, t, c.axes[a].name,
            c.axes[a].values[static_cast<std::size_t>(levels[a])]);
      } catch (const SweepError& e) {
        throw UsageError(fmt::format("--vary {}", e.what()));
      }
    }
    tasks.push_back(std::move(t));
  }
  return tasks;
}

SimulationOptions simulation_options(const SweepConfig& c,
                                     const ir::Task& task) {
  SimulationOptions sim;
  sim.dt = c.dt;
  sim.control_period = c.control_period;
  if (const std::string problem =
          control_period_problem(c.control_period, c.dt);
      !problem.empty())
    throw UsageError("--control-period: " + problem);
  sim.duration = c.duration;
  sim.plant.payload = task_payload(task);
  add_task_plant_features(task, sim.plant);
  if (!c.limits.empty()) sim.on_limit = limit_action_option(c.limits);
  return sim;
}

int run_sweep(const SweepOptions& o) {
  if (o.file.empty())
    throw UsageError("give a task file: natmo sweep TASK [options]");
  MpiWorld world;
  if (launched_by_mpi() && !mpi_built() && world.rank() == 0)
    fmt::print(
        stderr,
        "natmo sweep: this natmo was built without MPI (OpenMPI not found by CMake): each process runs the whole sweep on its own\n");
  const bool root = world.rank() == 0;
  std::ostringstream diagnostics;
  LoadedTask loaded = load_task(o.file, o.task, root ? std::cerr : diagnostics);
  const ir::Task& task = *loaded.task;
  const SweepConfig config = make_config(o, loaded, task);
  const std::vector<ir::Task> tasks = cell_tasks(config, *loaded.arm, task);
  const SimulationOptions simulation = simulation_options(config, task);
  if (!o.out.empty() && root) create_output_folder(o.out, "--out");
  const int jobs =
      o.jobs > 0
          ? o.jobs
          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  if (root && task.replan.enabled)
    fmt::print(
        stderr,
        "natmo sweep: task {} replans on stall; the sweep runs its law without replanning, to measure the stall basins\n",
        task.name);

  g_sweep_interrupted.store(false);
  InterruptHandlers handlers(on_sweep_interrupt);
  const auto begin = std::chrono::steady_clock::now();
  // Sharded runs take every sample (the stopping rule is applied at the
  // merge, on the same indices); otherwise batch by batch.
  const bool stopping = config.precision > 0 && config.shards == 1;
  const long step = stopping ? config.batch : config.samples;
  const long cell_count = static_cast<long>(config.cells.size());
  Progress progress(cell_count * config.samples / config.shards / world.size(),
                    root && !o.quiet && isatty(fileno(stderr)));
  std::vector<int> active(config.cells.size());
  for (std::size_t c = 0; c < active.size(); ++c)
    active[c] = static_cast<int>(c);
  std::vector<SweepRecord> local, gathered;
  for (long start = 0; start < config.samples && !active.empty();
       start += step) {
    const long end = std::min(config.samples, start + step);
    std::vector<Work> work;
    for (const int cell : active)
      for (long i = start; i < end; ++i)
        if (is_mine(config, i, world.rank(), world.size()))
          work.push_back({cell, i});
    std::vector<SweepRecord> batch = run_work(*loaded.arm, tasks, config.space,
                                              simulation, work, jobs, progress);
    if (!stopping) {
      local = std::move(batch);
      break;
    }
    // Rank 0 decides which cells go on, from every sample so far.
    std::vector<SweepRecord> all = world.gather(batch);
    gathered.insert(gathered.end(), std::make_move_iterator(all.begin()),
                    std::make_move_iterator(all.end()));
    if (root) {
      std::vector<int> going_on;
      for (const int cell : active)
        if (!cell_done(gathered, cell, end, config.precision))
          going_on.push_back(cell);
      active = going_on;
    }
    world.broadcast(active);
    if (g_sweep_interrupted.load()) break;
  }
  if (!stopping) gathered = world.gather(local);
  progress.finish();
  if (!root) return kExitOk;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin)
          .count();

  const bool interrupted = g_sweep_interrupted.load();
  std::vector<SweepRecord> records;
  if (interrupted) {
    // Keep what ran; the summary says it is incomplete.
    for (SweepRecord& r : gathered)
      if (r.outcome != SweepOutcome::kNotRun || !r.error.empty())
        records.push_back(std::move(r));
    std::sort(records.begin(), records.end(),
              [](const SweepRecord& a, const SweepRecord& b) {
                return a.cell != b.cell ? a.cell < b.cell : a.index < b.index;
              });
  } else if (config.shards > 1) {
    records = std::move(gathered);
    std::sort(records.begin(), records.end(),
              [](const SweepRecord& a, const SweepRecord& b) {
                return a.cell != b.cell ? a.cell < b.cell : a.index < b.index;
              });
  } else {
    records = finalize_records(std::move(gathered),
                               static_cast<int>(config.cells.size()),
                               config.batch, config.precision);
  }
  const std::vector<CellSummary> cells = summarize(config, records);
  fmt::print(
      stdout, "natmo sweep: {} ({}), {} cell{}{}\n", task.name, o.file,
      cells.size(), cells.size() == 1 ? "" : "s",
      config.shards > 1
          ? fmt::format(", shard {}/{} (merge the shards for the estimates)",
                        config.shard, config.shards)
          : "");
  print_summary_table(stdout, config, cells);
  std::fflush(stdout);
  fmt::print(
      stderr,
      "natmo sweep: {} simulations in {:.1f} s ({:.1f}/s) over {} job{} x {} process{}\n",
      records.size(), seconds, records.size() / std::max(seconds, 1e-9), jobs,
      jobs == 1 ? "" : "s", world.size(), world.size() == 1 ? "" : "es");
  write_results(config, records, cells, !interrupted && config.shards == 1,
                o.out);
  return interrupted ? kExitFailure : kExitOk;
}

// ---- merge ----

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw UsageError(fmt::format(
        "cannot read '{}'; give the --out folders of natmo sweep --shard runs",
        path.string()));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

int merge_shards(const SweepOptions& o) {
  if (o.merge_inputs.empty())
    throw UsageError("natmo sweep merge: give the shards' --out folders");
  if (o.merge_out.empty())
    throw UsageError("natmo sweep merge: give --out DIR for the merged result");
  std::optional<SweepConfig> config;
  std::vector<bool> seen;
  std::vector<SweepRecord> records;
  for (const std::string& input : o.merge_inputs) {
    fs::path folder(input);
    if (!fs::is_directory(folder)) folder = folder.parent_path();
    const fs::path summary = folder / "summary.json";
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(read_text(summary));
    } catch (const nlohmann::json::exception& e) {
      throw UsageError(
          fmt::format("{}: not JSON ({})", summary.string(), e.what()));
    }
    SweepConfig c = config_from_json(json.value("config", nlohmann::json()),
                                     summary.string());
    if (!config) {
      config = c;
      seen.assign(static_cast<std::size_t>(c.shards), false);
    }
    SweepConfig a = *config, b = c;
    a.shard = b.shard = 1;
    if (config_json(a) != config_json(b) || c.shards != config->shards)
      throw UsageError(fmt::format(
          "{}: another sweep than {} (task, options or shard count differ); merge the shards of one sweep",
          summary.string(), o.merge_inputs.front()));
    if (seen[static_cast<std::size_t>(c.shard - 1)])
      throw UsageError(fmt::format("{}: shard {}/{} is given twice", input,
                                   c.shard, c.shards));
    seen[static_cast<std::size_t>(c.shard - 1)] = true;
    const fs::path csv = folder / "samples.csv";
    std::vector<SweepRecord> part =
        read_samples_csv(c, read_text(csv), csv.string());
    records.insert(records.end(), std::make_move_iterator(part.begin()),
                   std::make_move_iterator(part.end()));
  }
  for (std::size_t k = 0; k < seen.size(); ++k)
    if (!seen[k])
      throw UsageError(fmt::format("shard {}/{} is missing; give every shard",
                                   k + 1, seen.size()));
  SweepConfig merged = *config;
  merged.shard = merged.shards = 1;
  try {
    records = finalize_records(std::move(records),
                               static_cast<int>(merged.cells.size()),
                               merged.batch, merged.precision);
  } catch (const SweepError& e) {
    throw UsageError(e.what());
  }
  create_output_folder(o.merge_out, "--out");
  const std::vector<CellSummary> cells = summarize(merged, records);
  fmt::print(stdout, "natmo sweep merge: {} ({}), {} shards, {} samples\n",
             merged.task_name, merged.task_file, seen.size(), records.size());
  print_summary_table(stdout, merged, cells);
  write_results(merged, records, cells, true, o.merge_out);
  return kExitOk;
}

}  // namespace

Command add_sweep_command(CLI::App& natmo) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* app = natmo.add_subcommand(
      "sweep",
      "Sample starts and targets of a task over parameter values; outcome fractions with 95 % intervals (docs/sweep.md).");
  app->add_option("TASK", o->file, "Task file (.natmo) or its IR (.json)");
  app->add_option("--task", o->task,
                  "Task to sweep (default: the file's only task)");
  app->add_option("--starts,-n", o->starts,
                  "Samples per cell (at most, with --precision)")
      ->check(whole_number_in(1, kMaxSamples));
  app->add_option("--seed", o->seed, "Seed of the samples")
      ->check(seed_range());
  app->add_option("--sampler", o->sampler,
                  "uniform or halton (low discrepancy)");
  app->add_option(
      "--start-region", o->start_region,
      "limits (uniform in the joint limits), around (the task's start +- --start-radius) or task (its start only)");
  app->add_option("--start-radius", o->start_radius,
                  "Half width of `around` starts [rad | m]")
      ->check(positive("rad"));
  app->add_option(
         "--velocity", o->velocity,
         "Initial joint velocities uniform in +- this [rad/s] (default 0: at rest)")
      ->check(non_negative("rad/s"));
  app->add_option(
      "--targets", o->targets,
      "Move the point goal's target: box:HX,HY,HZ, grid:HX,HY,HZ (half widths, m), sphere:R or circle:R (m)");
  app->add_option(
      "--target-goal", o->target_goal,
      "The point goal --targets moves (default: the task's only one)");
  app->add_option(
         "--grid", o->grid,
         "Nodes per axis of --targets grid (default: enough for --starts)")
      ->check(CLI::Range(2, 100000));
  app->add_option(
         "--vary", o->vary,
         "A parameter axis NAME=V1,V2,... (damping, stiffness, TERM.stiffness|weight|gain|influence|margin, stall.velocity|window|progress; per joint: [a;b]); repeatable")
      ->take_all();
  app->add_option(
      "--design", o->design,
      "product (every combination of the axes) or paired (the i-th values together)");
  app->add_option(
         "--precision", o->precision,
         "Stop a cell when every outcome's 95 % interval is narrower than this (a fraction); checked every --batch samples")
      ->check(number_in(0.0, 1.0, true, ""));
  app->add_option("--batch", o->batch,
                  "Samples between checks of the stopping rule")
      ->check(whole_number_in(1, kMaxSamples));
  app->add_option("--jobs,-j", o->jobs,
                  "Threads (default: the machine's cores)")
      ->check(CLI::Range(0, 4096));
  app->add_option(
         "--duration", o->duration,
         "Simulated time of each sample [s] (default: 1.5x the task's largest `within`, else 10 s)")
      ->check(duration_range());
  app->add_option("--dt", o->dt, "Integration step [s]")
      ->check(number_in(kMinStep, 1.0, false, "s"));
  app->add_option("--control-period", o->control_period,
                  "Controller sampling period [s], a multiple of --dt")
      ->check(number_in(kMinStep, 1.0, false, "s"));
  app->add_option(
      "--limits", o->limits,
      "stop, report or govern at the joints' velocity limits (default: the task's `on limit`)");
  app->add_option(
         "--cluster-radius", o->cluster_radius,
         "Stall points closer than this (max norm, rad | m) are one equilibrium")
      ->check(positive("rad"));
  app->add_option("--max-redraws", o->max_redraws,
                  "Starts in collision drawn again per sample, at most")
      ->check(CLI::Range(0, 1000000));
  app->add_option("--out", o->out,
                  "Write DIR/samples.csv, DIR/summary.json, DIR/report.html");
  app->add_option(
      "--shard", o->shard,
      "K/N: run the K-th of N parts of the samples (merge them with natmo sweep merge)");
  app->add_flag("--quiet", o->quiet, "No progress bar");

  CLI::App* merge = app->add_subcommand(
      "merge",
      "Join the --out folders of natmo sweep --shard K/N runs into one result");
  merge
      ->add_option("SHARD", o->merge_inputs,
                   "The shards' --out folders (or their summary.json)")
      ->required();
  merge->add_option("--out", o->merge_out, "Write the merged result here")
      ->required();
  return {app, [o, merge] {
            return merge->parsed() ? merge_shards(*o) : run_sweep(*o);
          }};
}

}  // namespace natmo::cli
