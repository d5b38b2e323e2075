// natmo test PATH...: finds task files (folders recursively), compiles each,
// runs the simulations their expectations need over --jobs threads and
// prints one line per expectation, in file, task and line order whatever the
// number of threads:
//   PASS tasks/reach.natmo:12  reach: converged in 2.31 s (bound 6 s)
// then exactly `N passed, N failed` (`, N skipped` when any). Files named
// fail_*.natmo must not compile: each `# expect-error: [LINE:COL: ]TEXT`
// comment in them is one expectation on the compiler's errors, and errors
// that no comment expects fail too. Exit 0 when nothing failed, 1 when
// something did, 2 on bad usage. Other files that declare no task (the
// scenes, robots or partners that task files import) have nothing to test
// and are left out, unless they have errors of their own. See docs/cli.md.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "command.hpp"
#include "interrupt_handlers.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/compiler/parser.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/ir/read_file.hpp"
#include "natmo/planning/replan.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/sequence.hpp"
#include "option_checks.hpp"
#include "output_file.hpp"
#include "report_html.hpp"
#include "run_files.hpp"
#include "trajectory_log.hpp"

namespace natmo::cli {
namespace {

namespace fs = std::filesystem;

// SIGINT and SIGTERM (InterruptHandlers) stop the runs not yet started and
// skip what they would have checked; the report of what finished is still
// written.
std::atomic<bool> g_test_interrupted{false};
extern "C" void on_test_interrupt(int) { g_test_interrupted.store(true); }

struct TestOptions {
  std::vector<std::string> paths;
  int jobs = 0;  // 0: the machine's hardware threads
  std::string junit;
  std::string report;  // the HTML index of every case
  std::string filter;
  double duration = -1.0;   // s; <= 0: from each task's expectations
  long planner_budget = 0;  // state checks per replan; 0: the task's time
  std::string limits;       // --limits stop|report; empty: each task's own
};

// One printed line: an expectation of a task, or of a fail_ file.
struct Line {
  Verdict verdict = Verdict::kSkip;
  int line = 0;       // in the file; 0: none
  std::string label;  // the task's name, or "compile"
  std::string text;   // the expectation as written
  std::string message;
};

// One task with expectations, and the runs it needs.
struct TaskJob {
  const ir::Task* task = nullptr;
  ExpectationPlan plan;
  std::vector<RunRecord> records;
  std::atomic<int> remaining{0};
};

struct FileJob {
  std::string path;
  bool expect_failure = false;  // fail_*.natmo
  bool imported_part = false;   // no task of its own (see declares_task)
  int own_errors = 0;           // errors located in the file itself
  std::unique_ptr<compiler::Compilation> compilation;
  ir::Program program;
  std::shared_ptr<const ArmModel> arm;
  std::vector<std::unique_ptr<TaskJob>> tasks;  // sorted by name
  std::vector<Line> lines;           // compile outcomes (fail_ files, errors)
  std::vector<Line> sequence_lines;  // the sequences' expectations
  std::string diagnostics;  // rendered, for a file that failed to compile
  double seconds = 0.0;     // wall time, for the JUnit report
};

// ---- Finding files ----

std::vector<std::string> find_task_files(
    const std::vector<std::string>& paths) {
  std::set<std::string> files;
  for (const std::string& path : paths) {
    std::error_code ec;
    const fs::file_status status = fs::status(path, ec);
    if (ec || !fs::exists(status)) {
      throw UsageError(fmt::format(
          "'{}' does not exist; give task files or folders of them", path));
    }
    if (fs::is_directory(status)) {
      std::size_t found = 0;
      for (auto it = fs::recursive_directory_iterator(path, ec);
           !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (it->is_regular_file() && it->path().extension() == ".natmo") {
          files.insert(it->path().generic_string());
          ++found;
        }
      }
      if (ec)
        throw UsageError(
            fmt::format("cannot read folder '{}': {}", path, ec.message()));
      if (found == 0)
        throw UsageError(
            fmt::format("no .natmo files in '{}' or its subfolders", path));
    } else {
      files.insert(fs::path(path).generic_string());
    }
  }
  return {files.begin(), files.end()};
}

bool is_fail_file(const std::string& path) {
  return fs::path(path).filename().string().rfind("fail_", 0) == 0;
}

// ---- Compiler errors, and what fail_ files expect of them ----

struct CompileError {
  int line = 0, column = 0;  // 0: no position
  std::string message;       // first line
  std::string where() const {
    return line > 0 ? fmt::format("{}:{}: ", line, column) : "";
  }
};

std::string first_line(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == ' ' || line.back() == '\r'))
    line.pop_back();
  return line;
}

// Compiles the file: the checks, then the lowering of every task. Returns
// the errors (empty when it compiled).
std::vector<CompileError> compile_file(FileJob& job) {
  job.compilation = compiler::load_file(job.path);
  compiler::Compilation& c = *job.compilation;
  compiler::check_if_parsed(c);
  std::vector<CompileError> errors;
  for (const compiler::Diagnostic& d : c.diags.diagnostics()) {
    if (d.severity != compiler::Severity::kError) continue;
    CompileError error;
    if (d.range.begin.file >= 0) {
      error.line = d.range.begin.line;
      error.column = d.range.begin.column;
    }
    // The file itself is the first source loaded; errors without a place
    // (it cannot be opened) are its own too.
    if (d.range.begin.file <= 0) ++job.own_errors;
    error.message = first_line(d.message);
    errors.push_back(std::move(error));
  }
  if (!errors.empty()) {
    job.diagnostics = c.diags.render();
    return errors;
  }
  try {
    job.program = compiler::lower(c, {});
  } catch (const compiler::LowerError& e) {
    job.diagnostics = std::string(e.what()) + "\n";
    CompileError error;
    error.line = e.loc().line;
    error.column = e.loc().line > 0 ? e.loc().column : 0;
    error.message = first_line(e.message());
    errors.push_back(std::move(error));
    return errors;
  }
  if (!c.arm) {
    errors.push_back({0, 0, "the file names no robot (add `use robot NAME`)"});
    job.diagnostics = errors.back().message + "\n";
  }
  job.arm = c.arm;
  return errors;
}

struct ExpectedError {
  int comment_line = 0;
  bool positioned = false;
  int line = 0, column = 0;
  std::string message;
  std::string text() const {
    return positioned ? fmt::format("{}:{}: {}", line, column, message)
                      : message;
  }
};

std::vector<ExpectedError> read_expected_errors(const std::string& path) {
  static const std::regex comment(
      R"(^\s*#\s*expect-error:\s*(?:(\d+):(\d+):\s+)?(.*?)\s*$)");
  std::vector<ExpectedError> expected;
  std::string text, error;
  if (!read_regular_file(path, &text, &error)) return expected;
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::smatch m;
    if (!std::regex_match(line, m, comment)) continue;
    ExpectedError e;
    e.comment_line = number;
    e.positioned = m[1].matched;
    if (e.positioned) {
      e.line = std::stoi(m[1].str());
      e.column = std::stoi(m[2].str());
    }
    e.message = m[3].str();
    expected.push_back(std::move(e));
  }
  return expected;
}

std::string list_errors(const std::vector<CompileError>& errors) {
  if (errors.empty()) return "no error (the file compiled)";
  std::string text;
  for (const CompileError& e : errors)
    text += (text.empty() ? "" : "; ") + e.where() + e.message;
  return text;
}

void check_fail_file(FileJob& job) {
  const std::vector<CompileError> errors = compile_file(job);
  const std::vector<ExpectedError> expected = read_expected_errors(job.path);
  if (expected.empty()) {
    job.lines.push_back(
        {Verdict::kFail, 1, "compile", "expect-error",
         fmt::format(
             "a fail_ file needs a '# expect-error: LINE:COL: TEXT' comment naming the error it must produce; it produced: {}",
             list_errors(errors))});
    return;
  }
  std::vector<bool> used(errors.size(), false);
  for (const ExpectedError& e : expected) {
    int found = -1;
    for (std::size_t i = 0; i < errors.size() && found < 0; ++i) {
      const bool at = !e.positioned || (errors[i].line == e.line &&
                                        errors[i].column == e.column);
      if (!used[i] && at && errors[i].message == e.message)
        found = static_cast<int>(i);
    }
    Line line{Verdict::kFail, e.comment_line, "compile",
              "expect-error: " + e.text(), ""};
    if (found >= 0) {
      used[static_cast<std::size_t>(found)] = true;
      line.verdict = Verdict::kPass;
      line.message = fmt::format("error {}{}", errors[found].where(),
                                 errors[found].message);
    } else {
      line.message = fmt::format("expected error {}; got: {}", e.text(),
                                 list_errors(errors));
    }
    job.lines.push_back(std::move(line));
  }
  for (std::size_t i = 0; i < errors.size(); ++i) {
    if (used[i]) continue;
    job.lines.push_back(
        {Verdict::kFail, errors[i].line, "compile", "unexpected error",
         fmt::format(
             "unexpected error {}{} (add an '# expect-error:' comment for it)",
             errors[i].where(), errors[i].message)});
  }
}

// Whether the file itself (its imports not followed) has a `task` block.
// One without is a part that task files import: compiled on its own it may
// not even make sense (half of an import cycle, a scene without a robot),
// so only its own errors count. A file that does not parse counts as a
// task file, so that its errors are reported.
bool declares_task(const std::string& path) {
  std::string text, error;
  if (!read_regular_file(path, &text, &error)) return true;
  compiler::SourceManager sources;
  compiler::DiagnosticEngine diags(sources);
  const int id = sources.add(path, std::move(text));
  const ast::File file = compiler::parse(sources, id, diags);
  if (diags.has_errors()) return true;
  return std::any_of(file.items.begin(), file.items.end(),
                     [](const ast::Item& item) {
                       return std::holds_alternative<ast::TaskDecl>(item) ||
                              std::holds_alternative<ast::SequenceDecl>(item);
                     });
}

bool contains(const std::string& text, const std::string& part) {
  return part.empty() || text.find(part) != std::string::npos;
}

// Compiles one file and plans its tasks' runs (on a worker thread).
void prepare_file(FileJob& job, const TestOptions& options,
                  const ExpectationOptions& evaluation) {
  const auto begin = std::chrono::steady_clock::now();
  if (job.expect_failure) {
    check_fail_file(job);
  } else {
    const std::vector<CompileError> errors = compile_file(job);
    if (job.own_errors == 0 && !declares_task(job.path)) {
      job.imported_part = true;
    } else if (!errors.empty()) {
      job.lines.push_back(
          {Verdict::kFail, errors.front().line, "compile", "compiles",
           fmt::format("does not compile: {}{}{}", errors.front().where(),
                       errors.front().message,
                       errors.size() > 1 ? fmt::format(" (and {} more errors)",
                                                       errors.size() - 1)
                                         : "")});
    } else {
      const bool whole_file = contains(job.path, options.filter);
      for (const ir::Task& task : job.program.tasks) {
        // Tasks without expectations have nothing to test: left out.
        if (task.expectations.empty()) continue;
        if (!whole_file && !contains(task.name, options.filter)) continue;
        auto task_job = std::make_unique<TaskJob>();
        task_job->task = &task;
        task_job->plan = plan_expectations(*job.arm, task, evaluation);
        task_job->records.resize(task_job->plan.runs.size());
        task_job->remaining.store(static_cast<int>(task_job->plan.runs.size()));
        job.tasks.push_back(std::move(task_job));
      }
      std::stable_sort(job.tasks.begin(), job.tasks.end(),
                       [](const auto& a, const auto& b) {
                         return a->task->name < b->task->name;
                       });
      // A sequence runs once, here on the file's worker.
      for (const ir::Sequence& sequence : job.program.sequences) {
        if (sequence.expectations.empty()) continue;
        if (!whole_file && !contains(sequence.name, options.filter)) continue;
        SimulationOptions simulation = evaluation.simulation;
        simulation.log_every = 0;
        const SequenceResult result =
            run_sequence(*job.arm, job.program, sequence, simulation);
        for (const ExpectationOutcome& o :
             judge_sequence(*job.arm, job.program, sequence, result)) {
          job.sequence_lines.push_back(
              {o.verdict, o.loc.line, sequence.name, o.text, o.message});
        }
      }
    }
  }
  job.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin)
          .count();
}

// Runs `work(i)` for i in [0, count) over `jobs` threads.
template <class Work>
void parallel_for(int count, int jobs, const Work& work) {
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int i = next++; i < count; i = next++) work(i);
  };
  std::vector<std::thread> threads;
  const int extra = std::min(jobs, count) - 1;
  for (int t = 0; t < extra; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
}

// ---- Reports ----

std::string xml_escape(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      case '\n':
        out += "&#10;";
        break;
      case '\t':
        out += "&#9;";
        break;
      case '\r':
        out += "&#13;";
        break;
      default:
        // Other control characters are not allowed in XML 1.0 at all.
        out += static_cast<unsigned char>(c) < 0x20 ? '?' : c;
    }
  }
  return out;
}

struct Counts {
  int passed = 0, failed = 0, skipped = 0;
  void add(Verdict v) {
    (v == Verdict::kPass ? passed : v == Verdict::kFail ? failed : skipped)++;
  }
  int total() const { return passed + failed + skipped; }
};

struct FileReport {
  std::string path;
  std::vector<Line> lines;
  double seconds = 0.0;
};

std::string junit_xml(const std::vector<FileReport>& files) {
  Counts all;
  double all_seconds = 0.0;
  for (const FileReport& f : files) {
    for (const Line& l : f.lines) all.add(l.verdict);
    all_seconds += f.seconds;
  }
  std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  xml += fmt::format(
      "<testsuites name=\"natmo test\" tests=\"{}\" failures=\"{}\" skipped=\"{}\" errors=\"0\" time=\"{:.3f}\">\n",
      all.total(), all.failed, all.skipped, all_seconds);
  for (const FileReport& f : files) {
    Counts counts;
    for (const Line& l : f.lines) counts.add(l.verdict);
    xml += fmt::format(
        "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" skipped=\"{}\" errors=\"0\" time=\"{:.3f}\">\n",
        xml_escape(f.path), counts.total(), counts.failed, counts.skipped,
        f.seconds);
    for (const Line& l : f.lines) {
      const std::string name =
          l.line > 0 ? fmt::format("{}: {} (line {})", l.label, l.text, l.line)
                     : fmt::format("{}: {}", l.label, l.text);
      xml += fmt::format(
          "    <testcase name=\"{}\" classname=\"{}\" file=\"{}\" line=\"{}\"",
          xml_escape(name), xml_escape(f.path + "." + l.label),
          xml_escape(f.path), l.line);
      if (l.verdict == Verdict::kPass) {
        xml += fmt::format(">\n      <system-out>{}</system-out>\n",
                           xml_escape(l.message));
      } else if (l.verdict == Verdict::kFail) {
        xml += fmt::format(
            ">\n      <failure message=\"{}\" type=\"expectation\"/>\n",
            xml_escape(l.message));
      } else {
        xml += fmt::format(">\n      <skipped message=\"{}\"/>\n",
                           xml_escape(l.message));
      }
      xml += "    </testcase>\n";
    }
    xml += "  </testsuite>\n";
  }
  xml += "</testsuites>\n";
  return xml;
}

std::string format_line(const std::string& path, const Line& l) {
  const std::string where =
      l.line > 0 ? fmt::format("{}:{}", path, l.line) : path;
  return fmt::format("{} {}  {}: {}\n", to_string(l.verdict), where, l.label,
                     l.message);
}

// ---- The HTML report ----

// trajectory.csv's rows of a replayed run, in memory: every `stride`-th
// and the last, so that a long run stays within the report's frames.
class ReplayRecorder : public RunObserver {
 public:
  ReplayRecorder(const ArmModel& model, const ir::Task& task, long stride)
      : log_(model, task), stride_(stride) {
    csv_ = log_.header();
  }
  void on_sample(const Sample& s) override {
    last_.clear();
    log_.append_row(s, last_);
    last_kept_ = rows_++ % stride_ == 0;
    if (last_kept_) csv_ += last_;
  }
  std::string csv() const { return last_kept_ ? csv_ : csv_ + last_; }

 private:
  TrajectoryLog log_;
  long stride_;
  long rows_ = 0;
  bool last_kept_ = true;
  std::string csv_, last_;
};

// A failed task's run again, recorded: the run from the task's start, else
// the first of the failed sampled expectation's set.
struct Replay {
  const FileJob* file = nullptr;
  const TaskJob* task = nullptr;
  int run = -1;
  nlohmann::ordered_json data;
};

// One replay per failed task, of its first failed expectation's run.
void add_replay(std::vector<Replay>& replays, const FileJob& file,
                const TaskJob& task, int failed_expectation) {
  if (!replays.empty() && replays.back().task == &task) return;
  int run = task.plan.nominal_run;
  const int set =
      task.plan.set_of[static_cast<std::size_t>(failed_expectation)];
  if (run < 0 && set >= 0)
    run = task.plan.sets[static_cast<std::size_t>(set)].first_run;
  if (run >= 0) replays.push_back({&file, &task, run, {}});
}

void record_replay(Replay& replay, const ReplanOptions& replan) {
  const ArmModel& arm = *replay.file->arm;
  const ir::Task& task = *replay.task->task;
  const ExpectationPlan& plan = replay.task->plan;
  const PlannedRun& planned = plan.runs[static_cast<std::size_t>(replay.run)];
  const SimulationOptions& sim = plan.options.simulation;
  const double samples = planned.duration / sim.control_period;
  const long stride =
      std::max(1L, static_cast<long>(std::ceil(samples / kReportFrames)));
  ReplayRecorder recorder(arm, task, stride);
  const RunRecord record = execute_run(arm, task, plan, replay.run, &recorder);
  SimulationOptions shown = sim;
  shown.duration = planned.duration;
  std::vector<std::string> notes = {fmt::format(
      "Run {} of the task, simulated again for this replay{}.", replay.run + 1,
      replan.check_budget > 0 || !task.replan.enabled
          ? ""
          : " (a planner bounded by time, not --planner-budget, may plan "
            "differently)")};
  if (!record.error.empty()) notes.push_back("The run failed: " + record.error);
  std::istringstream csv(recorder.csv());
  replay.data =
      run_report_data(fmt::format("{}: {}", replay.file->path, task.name), csv,
                      summary_json(replay.file->path, task, arm, record.result,
                                   shown, replan, false),
                      scene_json(arm, task, nullptr), std::move(notes));
}

std::string test_report_page(const std::vector<FileReport>& files,
                             const Counts& counts,
                             std::vector<Replay>& replays) {
  nlohmann::ordered_json cases = nlohmann::ordered_json::array();
  for (const FileReport& f : files) {
    for (const Line& l : f.lines) {
      int replay = -1;
      for (std::size_t k = 0; k < replays.size(); ++k) {
        if (replays[k].file->path == f.path &&
            replays[k].task->task->name == l.label &&
            l.verdict == Verdict::kFail)
          replay = static_cast<int>(k);
      }
      cases.push_back({{"file", f.path},
                       {"line", l.line},
                       {"label", l.label},
                       {"text", l.text},
                       {"verdict", std::string(to_string(l.verdict))},
                       {"message", l.message},
                       {"replay", replay}});
    }
  }
  nlohmann::ordered_json data;
  data["kind"] = "test";
  data["title"] = "natmo test";
  data["counts"] = {{"passed", counts.passed},
                    {"failed", counts.failed},
                    {"skipped", counts.skipped}};
  data["cases"] = cases;
  data["replays"] = nlohmann::ordered_json::array();
  for (Replay& r : replays) data["replays"].push_back(std::move(r.data));
  return report_page(data);
}

// A --junit or --report file, opened for writing whole (none for no path);
// throws UsageError naming the option when it cannot be.
std::unique_ptr<OutputFile> open_result_file(const std::string& path,
                                             std::string_view option) {
  if (path.empty()) return nullptr;
  try {
    return std::make_unique<OutputFile>(path, OutputFile::Mode::kAtomic);
  } catch (const OutputError& e) {
    throw UsageError(fmt::format("{}: {}", option, e.what()));
  }
}

// The report of the runs: every failed task's replay recorded (over the
// jobs), then the page.
void write_test_report(OutputFile& file, const std::vector<FileReport>& reports,
                       const Counts& counts, std::vector<Replay>& replays,
                       int jobs, const ReplanOptions& replan) {
  parallel_for(static_cast<int>(replays.size()), jobs, [&](int i) {
    record_replay(replays[static_cast<std::size_t>(i)], replan);
  });
  file.write(test_report_page(reports, counts, replays));
  file.commit();
}

int run_tests(const TestOptions& options) {
  const auto begin = std::chrono::steady_clock::now();
  if (options.paths.empty())
    throw UsageError("give at least one task file or folder");
  int jobs = options.jobs;
  if (jobs < 0) throw UsageError("--jobs must be 1 or more (0: all cores)");
  if (jobs == 0)
    jobs = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  std::vector<std::string> paths = find_task_files(options.paths);
  g_test_interrupted.store(false);
  InterruptHandlers handlers(on_test_interrupt);
  if (!options.report.empty()) require_report("--report");
  // Opened first, so that an unwritable path fails before the runs (a bad
  // option); each appears whole at the end, so a killed run leaves no
  // partial report.
  std::unique_ptr<OutputFile> report_file =
      open_result_file(options.report, "--report");
  std::unique_ptr<OutputFile> junit =
      open_result_file(options.junit, "--junit");

  ExpectationOptions evaluation;
  evaluation.duration = options.duration;
  ReplanOptions replan;
  replan.check_budget = options.planner_budget;
  replan.interrupt = &g_test_interrupted;
  evaluation.simulation.replanner = make_replanner(replan);
  if (!options.limits.empty())
    evaluation.simulation.on_limit = limit_action_option(options.limits);
  evaluation.interrupt = &g_test_interrupted;

  // Compile every file and plan its runs, in parallel.
  std::vector<std::unique_ptr<FileJob>> files;
  for (const std::string& path : paths) {
    auto job = std::make_unique<FileJob>();
    job->path = path;
    job->expect_failure = is_fail_file(path);
    files.push_back(std::move(job));
  }
  parallel_for(static_cast<int>(files.size()), jobs, [&](int i) {
    FileJob& job = *files[static_cast<std::size_t>(i)];
    try {
      prepare_file(job, options, evaluation);
    } catch (const std::exception& e) {
      // E.g. a robot that failed to load: the file fails, the rest goes on.
      job.lines.push_back({Verdict::kFail, 0, "compile", "compiles",
                           fmt::format("cannot be tested: {}", e.what())});
    }
  });

  // The filter keeps files whose path contains it, and tasks whose name
  // does; a file that fails to compile is kept only by its path.
  std::vector<FileJob*> kept;
  for (const auto& job : files) {
    if (job->imported_part) continue;
    if (contains(job->path, options.filter) || !job->tasks.empty() ||
        !job->sequence_lines.empty())
      kept.push_back(job.get());
  }
  if (kept.empty()) {
    throw UsageError(fmt::format(
        "--filter '{}' matches no file path and no task name", options.filter));
  }

  // Every run of every task, in one pool; results printed in order as
  // soon as a task and everything before it are done.
  struct RunRef {
    FileJob* file;
    TaskJob* task;
    int run;
  };
  std::vector<RunRef> runs;
  for (FileJob* file : kept)
    for (auto& task : file->tasks)
      for (int r = 0; r < static_cast<int>(task->plan.runs.size()); ++r)
        runs.push_back({file, task.get(), r});

  std::mutex mutex;
  std::condition_variable done;
  std::atomic<int> next{0};
  auto worker = [&] {
    for (int i = next++; i < static_cast<int>(runs.size()); i = next++) {
      const RunRef& ref = runs[static_cast<std::size_t>(i)];
      if (!g_test_interrupted.load()) {
        RunRecord& record =
            ref.task->records[static_cast<std::size_t>(ref.run)];
        try {
          record = execute_run(*ref.file->arm, *ref.task->task, ref.task->plan,
                               ref.run);
        } catch (const std::exception& e) {
          // Not the task's fault; the run fails with the reason.
          record = RunRecord{};
          record.executed = true;
          record.error = fmt::format("internal error: {}", e.what());
        }
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        ref.task->remaining.fetch_sub(1);
      }
      done.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < std::min<int>(jobs, static_cast<int>(runs.size())); ++t)
    threads.emplace_back(worker);

  Counts counts;
  std::vector<FileReport> reports;
  std::vector<Replay> replays;
  for (FileJob* file : kept) {
    FileReport report{file->path, file->lines, file->seconds};
    for (const Line& l : file->lines) {
      std::cout << format_line(file->path, l);
      counts.add(l.verdict);
    }
    if (!file->diagnostics.empty() && !file->expect_failure)
      std::cerr << file->diagnostics;
    for (auto& task : file->tasks) {
      {
        std::unique_lock<std::mutex> lock(mutex);
        done.wait(lock, [&] { return task->remaining.load() == 0; });
      }
      double seconds = 0.0;
      for (const RunRecord& r : task->records) seconds += r.result.wall_seconds;
      report.seconds += seconds;
      const std::vector<ExpectationOutcome> outcomes = judge_expectations(
          *file->arm, *task->task, task->plan, task->records);
      for (std::size_t k = 0; k < outcomes.size(); ++k) {
        const ExpectationOutcome& o = outcomes[k];
        if (o.verdict == Verdict::kFail && report_file)
          add_replay(replays, *file, *task, static_cast<int>(k));
        Line l{o.verdict, o.loc.line, task->task->name, o.text, o.message};
        std::cout << format_line(file->path, l);
        counts.add(l.verdict);
        report.lines.push_back(std::move(l));
      }
      std::cout.flush();
    }
    for (const Line& l : file->sequence_lines) {
      std::cout << format_line(file->path, l);
      counts.add(l.verdict);
      report.lines.push_back(l);
    }
    reports.push_back(std::move(report));
  }
  for (std::thread& t : threads) t.join();

  if (junit) {
    junit->write(junit_xml(reports));
    junit->commit();
  }
  if (report_file)
    write_test_report(*report_file, reports, counts, replays, jobs, replan);
  std::size_t task_count = 0;
  for (FileJob* file : kept) task_count += file->tasks.size();
  std::cerr << fmt::format(
      "natmo test: {} file{}, {} task{}, {} simulation{} in {:.1f} s over {} job{}\n",
      kept.size(), kept.size() == 1 ? "" : "s", task_count,
      task_count == 1 ? "" : "s", runs.size(), runs.size() == 1 ? "" : "s",
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin)
          .count(),
      jobs, jobs == 1 ? "" : "s");
  std::cout << fmt::format("{} passed, {} failed", counts.passed,
                           counts.failed);
  if (counts.skipped > 0)
    std::cout << fmt::format(", {} skipped", counts.skipped);
  std::cout << "\n";
  std::cout.flush();
  return counts.failed > 0 || g_test_interrupted.load() ? kExitFailure
                                                        : kExitOk;
}

}  // namespace

Command add_test_command(CLI::App& natmo) {
  auto options = std::make_shared<TestOptions>();
  CLI::App* app = natmo.add_subcommand(
      "test",
      "Check the expectations of task files (exit 0: all held, 1: some failed).");
  app->add_option("PATH", options->paths,
                  "Task files, or folders searched recursively for *.natmo")
      ->required();
  app->add_option("--jobs,-j", options->jobs,
                  "Simulations in parallel (default: the machine's cores)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--junit", options->junit, "Write a JUnit XML report here");
  app->add_option(
      "--report", options->report,
      "Write an HTML index of every case here, with a 3D replay of each failed task (open it in a browser)");
  app->add_option("--filter", options->filter,
                  "Keep files whose path, or tasks whose name, contains TEXT");
  app->add_option(
         "--duration", options->duration,
         "Simulated time of every run [s] (default: 1.5x the task's largest `within`, else 10 s)")
      ->check(duration_range());
  app->add_option(
         "--planner-budget", options->planner_budget,
         "Each replan's planner stops after N state checks instead of the task's `within` time: results that do not depend on the machine's load")
      ->check(whole_number_in(1, kMaxPlannerBudget));
  app->add_option(
      "--limits", options->limits,
      "stop, report or govern: what every run does at the joints' limits (default: each task's `on limit`, else stop)");
  return {app, [options] { return run_tests(*options); }};
}

}  // namespace natmo::cli
