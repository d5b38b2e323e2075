// Expectations (runtime/expectations.hpp) and `natmo test` (cli/cmd_test.cpp):
// each kind's check passes and fails on real runs of hand-built IR tasks,
// the sampled forms count their runs, random starts are seeded and clear of
// the scene, and the executable's output, order, JUnit report, fail_ files
// and exit statuses; plus URDF loading from several threads at once.
#include <fmt/format.h>
#include <sys/wait.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "natmo/compiler/driver.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/simulation.hpp"
#include "natmo_process.hpp"
#include "sim_test_tasks.hpp"

namespace {

namespace fs = std::filesystem;
using natmo::ExpectationOutcome;
using natmo::Verdict;
using natmo::ir::Expectation;
using natmo::ir::ExpectKind;

Expectation expect(ExpectKind kind) {
  Expectation e;
  e.kind = kind;
  e.loc.file = "test.natmo";
  e.loc.line = 7;
  return e;
}

// planar2r sent from rest at (0, 0) to a joint goal it reaches in ~1-2 s.
natmo::ir::Task joint_goal_task(const natmo::ArmModel& model) {
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0.0, 0.0), 12.0);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::Vector2d(0.8, -0.5), 40.0));
  return task;
}

// The tip sent 2.5 m away with 1 m links: stalls at the boundary
// singularity (tasks/planar2r_out_of_reach.natmo).
natmo::ir::Task out_of_reach_task(const natmo::ArmModel& model) {
  natmo::ir::Task task = sim_test::make_task(
      model, Eigen::Vector2d(30.0 * M_PI / 180, 40.0 * M_PI / 180), 12.0);
  task.terms.push_back(
      sim_test::point_goal(model, Eigen::Vector3d(2.5, 0, 0), 50.0));
  return task;
}

ExpectationOutcome evaluate_one(const natmo::ArmModel& model,
                                natmo::ir::Task task, const Expectation& e,
                                natmo::ExpectationOptions options = {}) {
  task.expectations = {e};
  const std::vector<ExpectationOutcome> outcomes =
      natmo::evaluate_expectations(model, task, options);
  REQUIRE(outcomes.size() == 1);
  INFO(outcomes[0].message);
  CHECK(outcomes[0].loc.line == 7);
  CHECK_FALSE(outcomes[0].message.empty());
  return outcomes[0];
}

}  // namespace

TEST_CASE("expect converged: time to converge against `within`") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = joint_goal_task(model);
  Expectation e = expect(ExpectKind::kConverged);
  e.within = 5.0;
  const ExpectationOutcome pass = evaluate_one(model, task, e);
  CHECK(pass.verdict == Verdict::kPass);
  CHECK(pass.measured > 0.1);
  CHECK(pass.measured < 5.0);
  CHECK(pass.bound == 5.0);
  CHECK_THAT(pass.message, Catch::StartsWith("converged in ") &&
                               Catch::EndsWith("(bound 5 s)"));
  // The same figure as the simulator's own.
  natmo::SimulationOptions options;
  options.duration = 7.5;
  const natmo::RunResult direct = natmo::Simulator(model, task, options).run();
  REQUIRE(direct.time_to_converge);
  CHECK(pass.measured == *direct.time_to_converge);

  e.within = 0.01;
  const ExpectationOutcome late = evaluate_one(model, task, e);
  CHECK(late.verdict == Verdict::kFail);
  CHECK_THAT(late.message, Catch::EndsWith("(bound 0.01 s)"));

  e.within = 0.0;  // no deadline: converging at all is enough
  CHECK(evaluate_one(model, task, e).verdict == Verdict::kPass);

  const ExpectationOutcome stalled =
      evaluate_one(model, out_of_reach_task(model), e);
  CHECK(stalled.verdict == Verdict::kFail);
  CHECK_THAT(stalled.message, Catch::Contains("not converged: stalled"));
}

TEST_CASE("expect stalled [as CLASS] and expect status") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  Expectation stalled = expect(ExpectKind::kStalled);
  CHECK(evaluate_one(model, out_of_reach_task(model), stalled).verdict ==
        Verdict::kPass);
  stalled.stall_class = natmo::ir::StallClass::kSingularity;
  const ExpectationOutcome as_singularity =
      evaluate_one(model, out_of_reach_task(model), stalled);
  CHECK(as_singularity.verdict == Verdict::kPass);
  CHECK_THAT(as_singularity.message, Catch::Contains("as singularity"));
  stalled.stall_class = natmo::ir::StallClass::kLocalMinimum;
  CHECK(evaluate_one(model, out_of_reach_task(model), stalled).verdict ==
        Verdict::kFail);
  stalled.stall_class = std::nullopt;
  CHECK(evaluate_one(model, joint_goal_task(model), stalled).verdict ==
        Verdict::kFail);

  Expectation status = expect(ExpectKind::kStatus);
  status.status = natmo::ir::RunStatus::kStalled;
  const ExpectationOutcome is_stalled =
      evaluate_one(model, out_of_reach_task(model), status);
  CHECK(is_stalled.verdict == Verdict::kPass);
  CHECK_THAT(is_stalled.message, Catch::StartsWith("status stalled"));
  status.status = natmo::ir::RunStatus::kConverged;
  CHECK(evaluate_one(model, out_of_reach_task(model), status).verdict ==
        Verdict::kFail);
  CHECK(evaluate_one(model, joint_goal_task(model), status).verdict ==
        Verdict::kPass);
}

TEST_CASE("expect no collision, once and from random starts") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = joint_goal_task(model);
  Expectation e = expect(ExpectKind::kNoCollision);

  task.objects = {sim_test::sphere("far", Eigen::Vector3d(5, 5, 0), 0.2)};
  const ExpectationOutcome clear = evaluate_one(model, task, e);
  CHECK(clear.verdict == Verdict::kPass);
  CHECK_THAT(clear.message, Catch::StartsWith("no collision"));

  // A ball on the sweep of link 1 from 0 to 0.8 rad (no avoid term).
  task.objects = {sim_test::sphere(
      "ball", Eigen::Vector3d(0.5 * std::cos(0.4), 0.5 * std::sin(0.4), 0),
      0.1)};
  const ExpectationOutcome hit = evaluate_one(model, task, e);
  CHECK(hit.verdict == Verdict::kFail);
  CHECK_THAT(hit.message, Catch::Contains("link1 in ball"));

  // From random starts: the far ball never, the near one sometimes.
  e.random_starts = 12;
  e.seed = 3;
  task.objects = {sim_test::sphere("far", Eigen::Vector3d(5, 5, 0), 0.2)};
  const ExpectationOutcome all = evaluate_one(model, task, e);
  CHECK(all.verdict == Verdict::kPass);
  CHECK(all.runs == 12);
  CHECK(all.held == 12);
  CHECK_THAT(all.message, Catch::StartsWith("12/12 without collision"));
}

TEST_CASE("expect energy nonincreasing: the energy watch against a bound") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = joint_goal_task(model);
  Expectation e = expect(ExpectKind::kEnergyNonincreasing);
  e.tolerance = 1e-3;  // J per control sample
  const ExpectationOutcome exact = evaluate_one(model, task, e);
  CHECK(exact.verdict == Verdict::kPass);
  CHECK(exact.bound == 1e-3);
  CHECK(exact.measured <= 1e-3);

  // An unknown 5 kg payload drags the arm down: E = K + phi rises.
  natmo::ExpectationOptions payload;
  payload.simulation.plant.payload.mass = 5.0;
  const ExpectationOutcome heavy = evaluate_one(model, task, e, payload);
  CHECK(heavy.verdict == Verdict::kFail);
  CHECK(heavy.measured > 1e-3);
  CHECK_THAT(heavy.message, Catch::StartsWith("energy rose by at most"));

  // The default bound is relative to the initial energy.
  e.tolerance = 0.0;
  const ExpectationOutcome relative = evaluate_one(model, task, e);
  const natmo::RunResult run = natmo::Simulator(model, task).run();
  CHECK(relative.bound ==
        Approx(1e-9 * std::max(std::abs(run.energy.initial), 1e-6)));
  // It bounds the rise beyond the zero-order hold's from rest: here the
  // first period's rise passes the relative bound and is the hold's.
  REQUIRE(run.energy.hold_allowance > 0.0);
  CHECK(run.energy.first_increase > relative.bound);
  CHECK(run.energy.first_increase <= 1.25 * run.energy.hold_allowance);
  CHECK(relative.measured == run.energy.max_excess);
  CHECK((relative.verdict == Verdict::kPass) ==
        (run.energy.max_excess <= relative.bound));
  CHECK(relative.verdict == Verdict::kPass);
  CHECK_THAT(relative.message, Catch::Contains("zero-order hold's from rest"));
}

TEST_CASE("a task's plant payload is simulated unless the options give one") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = joint_goal_task(model);
  Expectation stalled = expect(ExpectKind::kStalled);
  stalled.stall_class = natmo::ir::StallClass::kPlantMismatch;
  // The exact plant reaches the goal: the expectation fails.
  CHECK(evaluate_one(model, task, stalled).verdict == Verdict::kFail);

  // 0.5 kg at the tip that the law does not know holds the arm 0.26 rad
  // off the goal.
  natmo::ir::PlantPayload payload;
  payload.mass = 0.5;
  task.plant_payload = payload;
  CHECK(natmo::plan_expectations(model, task)
            .options.simulation.plant.payload.mass == 0.5);
  CHECK(evaluate_one(model, task, stalled).verdict == Verdict::kPass);

  // A payload in the options replaces the task's.
  natmo::ExpectationOptions options;
  options.simulation.plant.payload.mass = 2.0;
  CHECK(natmo::plan_expectations(model, task, options)
            .options.simulation.plant.payload.mass == 2.0);
}

TEST_CASE("expect final q near, max torque and replans") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  const natmo::ir::Task task = joint_goal_task(model);

  Expectation near = expect(ExpectKind::kFinalQNear);
  near.q_near = Eigen::Vector2d(0.8, -0.5);
  near.tolerance = 0.01;
  const ExpectationOutcome at_goal = evaluate_one(model, task, near);
  CHECK(at_goal.verdict == Verdict::kPass);
  CHECK(at_goal.measured < 0.01);
  near.q_near = Eigen::Vector2d(0.8, -0.4);
  const ExpectationOutcome off = evaluate_one(model, task, near);
  CHECK(off.verdict == Verdict::kFail);
  CHECK(off.measured == Approx(0.1).margin(0.01));
  near.q_near = Eigen::Vector3d(0.8, -0.5, 0);
  const ExpectationOutcome wrong_size = evaluate_one(model, task, near);
  CHECK(wrong_size.verdict == Verdict::kFail);
  CHECK_THAT(wrong_size.message, Catch::Contains("has 3 entries"));

  // The largest applied |tau_j|, as an observer of the same run sees it.
  double largest = 0.0;
  natmo::SimulationOptions options;
  options.duration = 10.0;
  natmo::Simulator(model, task, options).run([&](const natmo::Sample& s) {
    largest = std::max(largest, s.tau.cwiseAbs().maxCoeff());
    return true;
  });
  REQUIRE(largest > 1.0);
  Expectation torque = expect(ExpectKind::kMaxTorque);
  torque.max_torque = largest * 1.001;
  const ExpectationOutcome under = evaluate_one(model, task, torque);
  CHECK(under.verdict == Verdict::kPass);
  CHECK(under.measured == Approx(largest).epsilon(1e-12));
  CHECK_THAT(under.message, Catch::StartsWith("max torque ") &&
                                Catch::Contains(" N m at joint "));
  torque.max_torque = largest * 0.999;
  CHECK(evaluate_one(model, task, torque).verdict == Verdict::kFail);

  Expectation replans = expect(ExpectKind::kReplans);
  replans.max_replans = 0;
  const ExpectationOutcome none = evaluate_one(model, task, replans);
  CHECK(none.verdict == Verdict::kPass);
  CHECK_THAT(none.message, Catch::StartsWith("0 replans"));
}

TEST_CASE("the checks on hand-made run records") {
  // Figures the simulator does not produce on demand (replans, collisions in
  // sampled runs, interruptions) come from records built here.
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = joint_goal_task(model);
  Expectation replans = expect(ExpectKind::kReplans);
  replans.max_replans = 1;
  Expectation status = expect(ExpectKind::kStatus);
  status.status = natmo::ir::RunStatus::kPlannerTimeout;
  task.expectations = {replans, status};
  const natmo::ExpectationPlan plan = natmo::plan_expectations(model, task);
  REQUIRE(plan.runs.size() == 1);
  std::vector<natmo::RunRecord> records(1);
  records[0].executed = true;
  records[0].result.status = natmo::RunStatus::kPlannerTimeout;
  records[0].result.replans.resize(2);
  std::vector<ExpectationOutcome> out =
      natmo::judge_expectations(model, task, plan, records);
  REQUIRE(out.size() == 2);
  CHECK(out[0].verdict == Verdict::kFail);
  CHECK_THAT(out[0].message, Catch::StartsWith("2 replans"));
  CHECK(out[1].verdict == Verdict::kPass);

  records[0].result.replans.resize(1);
  records[0].result.status = natmo::RunStatus::kFailed;
  out = natmo::judge_expectations(model, task, plan, records);
  CHECK(out[0].verdict == Verdict::kPass);
  CHECK(out[1].verdict == Verdict::kFail);

  records[0].result.status = natmo::RunStatus::kInterrupted;
  out = natmo::judge_expectations(model, task, plan, records);
  CHECK(out[0].verdict == Verdict::kSkip);
  CHECK(out[1].verdict == Verdict::kSkip);

  records[0].error = "the task does not fit";
  out = natmo::judge_expectations(model, task, plan, records);
  CHECK(out[0].verdict == Verdict::kFail);
  CHECK_THAT(out[0].message, Catch::Contains("could not start"));
}

TEST_CASE("sampled converged: N seeded runs, counted") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task = joint_goal_task(model);
  Expectation e = expect(ExpectKind::kConverged);
  e.within = 6.0;
  e.random_starts = 10;
  e.within_limits = false;  // the start +- 0.5 rad
  e.seed = 7;
  const ExpectationOutcome all = evaluate_one(model, task, e);
  CHECK(all.verdict == Verdict::kPass);
  CHECK(all.runs == 10);
  CHECK(all.held == 10);
  CHECK(all.message == "10/10 converged within 6 s");

  e.within = 0.3;  // some starts are that close to the goal, most are not
  const ExpectationOutcome few = evaluate_one(model, task, e);
  CHECK(few.verdict == Verdict::kFail);
  CHECK(few.held < 10);
  CHECK_THAT(few.message, Catch::StartsWith(fmt::format(
                              "{}/10 converged within 0.3 s", few.held)) &&
                              Catch::Contains("first failure: start #"));

  // Expectations with the same starts share the runs; the run from the
  // task's own start is only made when something reads it.
  Expectation collision = expect(ExpectKind::kNoCollision);
  collision.random_starts = 10;
  collision.within_limits = true;
  collision.seed = 7;
  e.within = 0.0;
  e.within_limits = true;
  task.expectations = {e, collision};
  const natmo::ExpectationPlan shared = natmo::plan_expectations(model, task);
  CHECK(shared.nominal_run == -1);
  CHECK(shared.sets.size() == 1);
  CHECK(shared.runs.size() == 10);
  task.expectations.push_back(expect(ExpectKind::kNoCollision));
  CHECK(natmo::plan_expectations(model, task).runs.size() == 11);
}

TEST_CASE("random starts: seeded, inside the limits, clear of the scene") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  natmo::ir::Task task = sim_test::make_task(
      model, Eigen::VectorXd::Constant(model.dof(), 0.1), 1.0);
  const Eigen::VectorXd lower = model.lower_limits();
  const Eigen::VectorXd upper = model.upper_limits();

  const auto a = natmo::draw_random_starts(model, task, 50, true, 11, 100);
  const auto b = natmo::draw_random_starts(model, task, 50, true, 11, 100);
  const auto c = natmo::draw_random_starts(model, task, 50, true, 12, 100);
  REQUIRE(a.size() == 50);
  REQUIRE(c.size() == 50);
  double spread = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i] == b[i]);
    CHECK(a[i] != c[i]);
    CHECK((a[i].array() >= lower.array()).all());
    CHECK((a[i].array() <= upper.array()).all());
    spread = std::max(spread, (a[i] - task.start).cwiseAbs().maxCoeff());
  }
  CHECK(spread > 1.0);  // uniform over the limits, not near the start

  // Without `within limits`: the start +- 0.5 rad, clipped to the limits.
  task.start = upper;
  const auto noisy = natmo::draw_random_starts(model, task, 50, false, 5, 100);
  REQUIRE(noisy.size() == 50);
  bool below_upper = false;
  for (const Eigen::VectorXd& q : noisy) {
    CHECK(((upper - q).array() >= 0.0).all());
    CHECK(((upper - q).array() <= 0.5).all());
    below_upper = below_upper || ((upper - q).array() > 0.0).any();
  }
  CHECK(below_upper);

  // A big ball by the shoulder: starts that penetrate it are drawn again.
  task.start = Eigen::VectorXd::Zero(model.dof());
  task.objects = {sim_test::sphere("ball", Eigen::Vector3d(0.5, 0, 0.5), 0.25)};
  int redrawn = 0;
  const auto clear =
      natmo::draw_random_starts(model, task, 30, true, 2, 10000, &redrawn);
  REQUIRE(clear.size() == 30);
  CHECK(redrawn > 0);
  for (const Eigen::VectorXd& q : clear)
    CHECK_FALSE(natmo::penetrates_scene(model, task.objects, q));
  // The rejected ones were in collision: with no redraw allowed, fewer.
  int none = 0;
  CHECK(natmo::draw_random_starts(model, task, 30, true, 2, 0, &none).size() <
        30);
}

TEST_CASE("URDF models load from several threads at once") {
  // urdfdom reports through console_bridge's one global handler; the loader
  // serialises its capture, so every thread gets its own error text.
  const std::string broken =
      "<robot name=\"r\"><link name=\"a\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"missing\"/><axis xyz=\"0 0 1\"/><limit lower=\"0\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>";
  std::string serial_error;
  try {
    natmo::load_urdf_string(broken, "broken.urdf");
  } catch (const natmo::ModelError& e) {
    serial_error = e.what();
  }
  REQUIRE_THAT(serial_error,
               Catch::StartsWith("broken.urdf: not a valid URDF"));
  const natmo::ArmModel panda = natmo::builtin_robot("panda");

  constexpr int kThreads = 4;
  constexpr int kRounds = 25;
  std::vector<int> good(kThreads, 0), same_error(kThreads, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < kRounds; ++round) {
        const natmo::ArmModel m =
            natmo::builtin_robot((round + t) % 2 ? "panda" : "planar2r");
        if ((round + t) % 2 && m.dof() == panda.dof() &&
            m.joints.back().name == panda.joints.back().name)
          ++good[t];
        if ((round + t) % 2 == 0 && m.dof() == 2) ++good[t];
        try {
          natmo::load_urdf_string(broken, "broken.urdf");
        } catch (const natmo::ModelError& e) {
          if (e.what() == serial_error) ++same_error[t];
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < kThreads; ++t) {
    CHECK(good[t] == kRounds);
    CHECK(same_error[t] == kRounds);
  }
}

// ---- natmo test, through the executable ----

namespace {

using Exec = natmo_test::NatmoRun;
using natmo_test::read_text;
using natmo_test::run_natmo;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// A folder of task files, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    static int counter = 0;
    path = fs::temp_directory_path() /
           fmt::format("natmo_test_expect_dir_{}_{}", getpid(), counter++);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path file = path / name;
    fs::create_directories(file.parent_path());
    std::ofstream(file) << text;
    return file.string();
  }
};

const char* kReachTasks = R"(use robot planar2r

task slow {
  start q [0, 0]
  goal q [0.8, -0.5] stiffness 40
  damping 12
  gravity compensate
  expect converged within 0.01 s
}

task quick {
  start q [0, 0]
  goal q [0.8, -0.5] stiffness 40
  damping 12
  gravity compensate
  expect converged within 5 s
  expect no collision
}

task nothing_expected {
  start q [0, 0]
  goal q [0.8, -0.5] stiffness 40
  damping 12
}
)";

// The compiler's first error for `text` (line, column, message), so that the
// tests follow its wording.
std::string first_error(const std::string& text) {
  auto c = natmo::compiler::load_string("probe.natmo", text);
  natmo::compiler::check_if_parsed(*c);
  for (const auto& d : c->diags.diagnostics()) {
    if (d.severity != natmo::compiler::Severity::kError) continue;
    return fmt::format("{}:{}: {}", d.range.begin.line, d.range.begin.column,
                       d.message.substr(0, d.message.find('\n')));
  }
  return "";
}

}  // namespace

TEST_CASE("natmo test leaves out files without a task of their own") {
  TempDir dir;
  dir.write("reach.natmo", kReachTasks);
  // Parts that task files import: a scene, and one half of an import
  // cycle, which compiled on its own would fail.
  dir.write("parts/shelf.natmo",
            "scene shelf {\n  sphere ball at [2, 2, 0] radius 0.1\n}\n");
  dir.write("parts/partner.natmo", "import \"../fail_cycle.natmo\"\n");
  dir.write(
      "fail_cycle.natmo",
      "# expect-error: import cycle: '../fail_cycle.natmo' is already being imported (it imports this file, directly or through its imports); remove one of the imports\n"
      "import \"parts/partner.natmo\"\n");
  const Exec r = run_natmo(
      {"test", dir.path.string(), "--limits", "report", "--jobs", "1"});
  INFO(r.out << r.err);
  const std::vector<std::string> lines = lines_of(r.out);
  CHECK(r.out.find("parts/") == std::string::npos);
  CHECK_THAT(r.out, Catch::Contains("fail_cycle.natmo:1  compile"));
  CHECK(lines.back() == "3 passed, 1 failed");  // slow fails, as above
  CHECK_THAT(r.err, Catch::Contains("natmo test: 2 files"));
}

TEST_CASE("natmo test: one line per expectation, in order, and the total") {
  TempDir dir;
  dir.write("b/reach.natmo", kReachTasks);
  const Exec r = run_natmo(
      {"test", dir.path.string(), "--limits", "report", "--jobs", "2"});
  INFO(r.out << r.err);
  CHECK(r.status == 1);
  const std::vector<std::string> lines = lines_of(r.out);
  REQUIRE(lines.size() == 4);
  const std::string file = (dir.path / "b/reach.natmo").generic_string();
  // Tasks by name (quick before slow), expectations by line.
  CHECK_THAT(lines[0],
             Catch::StartsWith("PASS " + file + ":16  quick: converged in "));
  CHECK_THAT(lines[1],
             Catch::StartsWith("PASS " + file + ":17  quick: no collision"));
  CHECK_THAT(lines[2], Catch::StartsWith("FAIL " + file +
                                         ":8  slow: not converged: timeout") &&
                           Catch::EndsWith("(bound 0.01 s)"));
  CHECK(lines[3] == "2 passed, 1 failed");

  // The same with one job, and with a task filter.
  const Exec one = run_natmo(
      {"test", dir.path.string(), "--limits", "report", "--jobs", "1"});
  CHECK(one.out == r.out);
  CHECK(one.status == 1);
  const Exec quick = run_natmo(
      {"test", dir.path.string(), "--filter", "quick", "--limits", "report"});
  CHECK(quick.status == 0);
  CHECK(lines_of(quick.out).back() == "2 passed, 0 failed");
}

TEST_CASE("natmo test: output independent of --jobs over many files") {
  TempDir dir;
  for (int i = 0; i < 5; ++i) {
    dir.write(fmt::format("set{}/t{}.natmo", i % 2, i),
              fmt::format(R"(use robot planar2r
task t{0} {{
  start q [{1}, 0]
  goal q [0.8, -0.5] stiffness 40
  damping 12
  expect converged within {2} s
  expect converged within 8 s from 4 random starts within limits seed {0}
}}
)",
                          i, 0.2 * i, i % 2 ? 0.05 : 5.0));
  }
  const Exec a = run_natmo(
      {"test", dir.path.string(), "--limits", "report", "--jobs", "1"});
  const Exec b = run_natmo(
      {"test", dir.path.string(), "--limits", "report", "--jobs", "2"});
  const Exec c = run_natmo(
      {"test", dir.path.string(), "--limits", "report", "--jobs", "3"});
  INFO(a.out << a.err);
  CHECK(a.out == b.out);
  CHECK(a.out == c.out);
  const std::vector<std::string> lines = lines_of(a.out);
  REQUIRE(lines.size() == 11);
  // Sorted by path: set0/t0, set0/t2, set0/t4, set1/t1, set1/t3.
  CHECK_THAT(lines[0], Catch::Contains("set0/t0.natmo:6  t0:"));
  CHECK_THAT(lines[1], Catch::Contains("t0: 4/4 converged within 8 s"));
  CHECK_THAT(lines[6], Catch::Contains("set1/t1.natmo:6  t1:"));
  CHECK(lines.back() == "8 passed, 2 failed");
}

TEST_CASE("natmo test --junit: a well-formed report with the counts") {
  TempDir dir;
  dir.write("reach.natmo", kReachTasks);
  // A failure message with every character XML must escape.
  dir.write("fail_quotes.natmo",
            "# expect-error: <\"it's\" & 'more'>\nuse robot planar2r\n");
  const fs::path report = dir.path / "report.xml";
  const Exec r = run_natmo(
      {"test", dir.path.string(), "--junit", report.string(), "--jobs", "2"});
  INFO(r.out << r.err);
  CHECK(r.status == 1);
  tinyxml2::XMLDocument xml;
  REQUIRE(xml.LoadFile(report.c_str()) == tinyxml2::XML_SUCCESS);
  const tinyxml2::XMLElement* suites = xml.FirstChildElement("testsuites");
  REQUIRE(suites != nullptr);
  const std::vector<std::string> lines = lines_of(r.out);
  const int passed = static_cast<int>(std::count_if(
      lines.begin(), lines.end(),
      [](const std::string& l) { return l.rfind("PASS", 0) == 0; }));
  const int failed = static_cast<int>(std::count_if(
      lines.begin(), lines.end(),
      [](const std::string& l) { return l.rfind("FAIL", 0) == 0; }));
  CHECK(suites->IntAttribute("tests") == passed + failed);
  CHECK(suites->IntAttribute("failures") == failed);
  CHECK(lines.back() == fmt::format("{} passed, {} failed", passed, failed));
  int suite_count = 0, cases = 0, failures = 0;
  bool escaped_text_found = false;
  for (const tinyxml2::XMLElement* suite =
           suites->FirstChildElement("testsuite");
       suite; suite = suite->NextSiblingElement("testsuite")) {
    ++suite_count;
    int in_suite = 0;
    for (const tinyxml2::XMLElement* c = suite->FirstChildElement("testcase");
         c; c = c->NextSiblingElement("testcase")) {
      ++cases;
      ++in_suite;
      if (const auto* f = c->FirstChildElement("failure")) {
        ++failures;
        const std::string message = f->Attribute("message");
        escaped_text_found =
            escaped_text_found ||
            message.find("<\"it's\" & 'more'>") != std::string::npos;
      }
    }
    CHECK(suite->IntAttribute("tests") == in_suite);
  }
  CHECK(suite_count == 2);
  CHECK(cases == passed + failed);
  CHECK(failures == failed);
  CHECK(escaped_text_found);
}

TEST_CASE("natmo test: fail_ files must fail with the expected error") {
  TempDir dir;
  const std::string bad_robot = "use robot pnada\n";
  const std::string actual = first_error(bad_robot);
  REQUIRE_FALSE(actual.empty());
  // The comment is line 1, so the error moves one line down.
  const std::string moved = first_error("#\n" + bad_robot);
  dir.write("fail_right.natmo", "# expect-error: " + moved + "\n" + bad_robot);
  const std::string text_only = moved.substr(moved.find(' ') + 1);
  dir.write("fail_text_only.natmo",
            "# expect-error: " + text_only + "\n" + bad_robot);
  dir.write("fail_wrong.natmo",
            "# expect-error: 2:11: unknown robot 'panda'\n" + bad_robot);
  dir.write("fail_compiles.natmo",
            "# expect-error: 1:1: something\nuse robot planar2r\n");
  dir.write("fail_no_comment.natmo", bad_robot);
  dir.write("broken.natmo", bad_robot);

  const Exec r = run_natmo({"test", dir.path.string(), "--jobs", "2"});
  INFO(r.out << r.err);
  CHECK(r.status == 1);
  const std::vector<std::string> lines = lines_of(r.out);
  REQUIRE(lines.size() == 8);
  const std::string d = dir.path.generic_string() + "/";
  CHECK_THAT(lines[0],
             Catch::StartsWith("FAIL " + d +
                               "broken.natmo:1  compile: does not compile: "));
  CHECK_THAT(
      lines[1],
      Catch::StartsWith(
          "FAIL " + d +
          "fail_compiles.natmo:1  compile: expected error 1:1: something; got: no error"));
  CHECK_THAT(lines[2],
             Catch::StartsWith(
                 "FAIL " + d +
                 "fail_no_comment.natmo:1  compile: a fail_ file needs"));
  CHECK(lines[3] ==
        "PASS " + d + "fail_right.natmo:1  compile: error " + moved);
  CHECK(lines[4] ==
        "PASS " + d + "fail_text_only.natmo:1  compile: error " + moved);
  CHECK_THAT(
      lines[5],
      Catch::StartsWith(
          "FAIL " + d +
          "fail_wrong.natmo:1  compile: expected error 2:11: unknown robot 'panda'; got: " +
          moved));
  // The error it did produce was expected by no comment.
  CHECK_THAT(lines[6],
             Catch::StartsWith(
                 "FAIL " + d +
                 "fail_wrong.natmo:2  compile: unexpected error " + moved));
  CHECK(lines[7] == "2 passed, 5 failed");
  // A file that does not compile shows its diagnostics on stderr.
  CHECK_THAT(r.err, Catch::Contains("broken.natmo:1:"));

  // Only the good ones: all pass, exit 0.
  const Exec good =
      run_natmo({"test", d + "fail_right.natmo", d + "fail_text_only.natmo"});
  CHECK(good.status == 0);
  CHECK(good.out.substr(good.out.rfind("2 passed")) == "2 passed, 0 failed\n");
}

TEST_CASE("natmo test: usage errors exit 2") {
  TempDir dir;
  dir.write("reach.natmo", kReachTasks);
  const Exec missing = run_natmo({"test", (dir.path / "nope").string()});
  CHECK(missing.status == 2);
  CHECK_THAT(missing.err, Catch::Contains("does not exist"));
  CHECK(run_natmo({"test"}).status == 2);
  CHECK(run_natmo({"test", dir.path.string(), "--jobs", "-1"}).status == 2);
  CHECK(run_natmo({"test", dir.path.string(), "--bogus"}).status == 2);
  CHECK(run_natmo({"test", dir.path.string(), "--limits", "warn"}).status == 2);
  const Exec unmatched =
      run_natmo({"test", dir.path.string(), "--filter", "zzz"});
  CHECK(unmatched.status == 2);
  CHECK_THAT(unmatched.err, Catch::Contains("--filter 'zzz'"));
  TempDir empty;
  const Exec none = run_natmo({"test", empty.path.string()});
  CHECK(none.status == 2);
  CHECK_THAT(none.err, Catch::Contains("no .natmo files"));
  const Exec junit = run_natmo({"test", dir.path.string(), "--junit",
                                (dir.path / "no/such/dir/r.xml").string()});
  CHECK(junit.status == 2);
}
