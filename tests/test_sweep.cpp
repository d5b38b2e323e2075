// The sweep engine (natmo/runtime/sweep.hpp): the samplers, the Wilson
// interval against published values, the stopping rule, task properties,
// and a stall basin in target space estimated by the sweep against the same
// basin measured independently on a fine grid.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/sweep.hpp"
#include "sim_test_tasks.hpp"

namespace {

using natmo::SweepOutcome;

struct Loaded {
  std::unique_ptr<natmo::compiler::Compilation> compilation;
  natmo::ir::Program program;
};

Loaded load(const std::string& path) {
  Loaded l;
  l.compilation = natmo::compiler::load_file(path);
  natmo::compiler::check_if_parsed(*l.compilation);
  REQUIRE(l.compilation->diags.error_count() == 0);
  l.program = natmo::compiler::lower(*l.compilation, {});
  REQUIRE(l.compilation->arm);
  return l;
}

}  // namespace

TEST_CASE("Wilson intervals: published values and the ends") {
  // Newcombe (1998), Table I: 81/263 -> [0.2553, 0.3662]; 15/148 ->
  // [0.0624, 0.1605]; 0/20 -> [0, 0.1611].
  const natmo::Interval a = natmo::wilson_interval(81, 263);
  CHECK(a.lower == Approx(0.2553).margin(1e-4));
  CHECK(a.upper == Approx(0.3662).margin(1e-4));
  const natmo::Interval b = natmo::wilson_interval(15, 148);
  CHECK(b.lower == Approx(0.0624).margin(1e-4));
  CHECK(b.upper == Approx(0.1605).margin(1e-4));
  const natmo::Interval c = natmo::wilson_interval(0, 20);
  CHECK(c.lower == 0.0);
  CHECK(c.upper == Approx(0.1611).margin(1e-4));
  // 0 of 500: below 1 % (z^2 / (n + z^2) = 0.76 %).
  CHECK(natmo::wilson_interval(0, 500).upper < 0.01);
  CHECK(natmo::wilson_interval(7, 7).upper == 1.0);
}

TEST_CASE("Halton and uniform points: per index, in the unit cube") {
  CHECK(natmo::radical_inverse(1, 2) == 0.5);
  CHECK(natmo::radical_inverse(6, 2) == 0.375);  // 110 -> 0.011
  CHECK(natmo::radical_inverse(5, 3) == Approx(2.0 / 3 + 1.0 / 9));
  for (const natmo::SweepSampler s :
       natmo::enum_values<natmo::SweepSampler>()) {
    const Eigen::VectorXd p = natmo::unit_point(s, 9, 123, 17);
    CHECK(p == natmo::unit_point(s, 9, 123, 17));
    CHECK(p != natmo::unit_point(s, 10, 123, 17));
    CHECK(p != natmo::unit_point(s, 9, 124, 17));
    CHECK((p.array() >= 0.0).all());
    CHECK((p.array() < 1.0).all());
  }
  // Halton fills the square evenly: each quarter holds a quarter of the
  // first 256 points (2 and 3 are the bases), to within 4.
  int quarter[4] = {0, 0, 0, 0};
  for (std::uint64_t i = 0; i < 256; ++i) {
    const Eigen::VectorXd p =
        natmo::unit_point(natmo::SweepSampler::kHalton, 3, i, 2);
    ++quarter[(p[0] < 0.5 ? 0 : 1) + (p[1] < 0.5 ? 0 : 2)];
  }
  for (const int q : quarter) CHECK(std::abs(q - 64) <= 4);
}

TEST_CASE("draw_sample: a function of (seed, index), inside the region") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::Vector2d(0.1, 0.2), 5.0);
  task.objects = {sim_test::sphere("ball", Eigen::Vector3d(0.6, 0, 0), 0.2)};
  natmo::SweepSpace space;
  space.seed = 4;
  space.initial_speed = 0.3;
  int redrawn = 0;
  for (std::uint64_t i = 0; i < 40; ++i) {
    const natmo::SweepDraw d = natmo::draw_sample(model, task, space, i);
    CHECK(d.start == natmo::draw_sample(model, task, space, i).start);
    CHECK(d.clear);
    CHECK_FALSE(natmo::penetrates_scene(model, task.objects, d.start));
    CHECK((d.start.array().abs() <= M_PI).all());
    REQUIRE(d.velocity.size() == 2);
    CHECK((d.velocity.array().abs() <= 0.3).all());
    redrawn += d.redraws;
  }
  CHECK(redrawn > 0);  // the ball covers part of the joint space
  space.starts = natmo::StartRegion::kAround;
  space.start_radius = 0.05;
  for (std::uint64_t i = 0; i < 10; ++i) {
    const natmo::SweepDraw d = natmo::draw_sample(model, task, space, i);
    CHECK(((d.start - task.start).array().abs() <= 0.05).all());
  }
}

TEST_CASE("the stopping rule: fixed batches of indices") {
  std::vector<SweepOutcome> outcomes;
  for (int i = 0; i < 1000; ++i)
    outcomes.push_back(i % 4 == 0 ? SweepOutcome::kStalledLocalMinimum
                                  : SweepOutcome::kConverged);
  // p = 1/4: the width 2 z sqrt(p (1 - p) / n) falls below 0.1 near
  // n = 290; checked only at multiples of 50.
  const long n = natmo::stopping_count(outcomes, 50, 0.1);
  CHECK(n % 50 == 0);
  CHECK(n >= 250);
  CHECK(n <= 350);
  const natmo::Interval w = natmo::wilson_interval(n / 4, n);
  CHECK(w.upper - w.lower < 0.1);
  const natmo::Interval before = natmo::wilson_interval((n - 50) / 4, n - 50);
  CHECK(before.upper - before.lower >= 0.1);
  CHECK(natmo::stopping_count(outcomes, 50, 0.0) == 1000);
  CHECK(natmo::stopping_count(outcomes, 50, 1e-6) == 1000);
}

TEST_CASE("task properties: set by name, refused with the names") {
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  Loaded l = load(NATMO_SOURCE_DIR "/tasks/planar2r_local_minimum.natmo");
  natmo::ir::Task task = l.program.tasks.at(0);
  natmo::set_task_property(model, task, "damping",
                           Eigen::VectorXd::Constant(1, 3));
  CHECK(task.damping == 3.0 * Eigen::Matrix2d::Identity());
  natmo::set_task_property(model, task, "damping", Eigen::Vector2d(2, 5));
  CHECK(task.damping(1, 1) == 5.0);
  natmo::set_task_property(model, task, "goal_tip.stiffness",
                           Eigen::VectorXd::Constant(1, 7));
  CHECK(task.terms[0].potential.stiffness(2, 2) == 7.0);
  natmo::set_task_property(model, task, "avoid_scene.influence",
                           Eigen::VectorXd::Constant(1, 0.2));
  CHECK(task.terms[1].potential.rho0 == 0.2);
  CHECK_THROWS_WITH(natmo::set_task_property(model, task, "dampin",
                                             Eigen::VectorXd::Constant(1, 1)),
                    Catch::Contains("it has: damping"));
  CHECK_THROWS_WITH(natmo::set_task_property(model, task, "damping",
                                             Eigen::Vector3d(1, 2, 3)),
                    Catch::Contains("3 values given"));
  CHECK_THROWS_AS(natmo::set_task_property(model, task, "damping",
                                           Eigen::VectorXd::Constant(1, -1)),
                  natmo::SweepError);
}

TEST_CASE("a stall basin in target space: the sweep against a fine grid") {
  // Targets on a circle of 0.9 m around the goal of the ball task: from its
  // start the arm reaches some, and stalls at a local minimum in front of
  // the ball for the others. The grid measures the basin's share of the
  // circle with 180 evenly spaced targets, simulated directly; the sweep's
  // 100 uniform targets must hold that share in their 95 % interval.
  Loaded l = load(NATMO_SOURCE_DIR "/tasks/planar2r_local_minimum.natmo");
  const natmo::ArmModel& model = *l.compilation->arm;
  natmo::ir::Task task = l.program.tasks.at(0);
  natmo::set_task_property(model, task, "damping",
                           Eigen::VectorXd::Constant(1, 10));
  natmo::SimulationOptions sim;
  sim.duration = 20.0;
  sim.on_limit = natmo::ir::LimitAction::kReport;
  sim.log_every = 0;

  const Eigen::Vector3d goal = task.terms[0].potential.target;
  const double radius = 0.9;
  const int nodes = 180;
  int grid_stalls = 0;
  for (int k = 0; k < nodes; ++k) {
    const double angle = 2.0 * M_PI * (k + 0.5) / nodes;
    natmo::ir::Task moved = task;
    moved.terms[0].potential.target =
        goal + radius * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0);
    const natmo::RunResult r = natmo::Simulator(model, moved, sim).run();
    if (r.status == natmo::RunStatus::kStalled) ++grid_stalls;
  }
  const double grid_share = static_cast<double>(grid_stalls) / nodes;
  INFO("grid share " << grid_share);
  CHECK(grid_share > 0.5);  // an intermediate basin, not all or nothing
  CHECK(grid_share < 0.99);

  natmo::SweepSpace space;
  space.seed = 3;
  space.starts = natmo::StartRegion::kTask;
  space.targets = natmo::TargetRegion::kCircle;
  space.radius = radius;
  space.target_term = natmo::point_goal_term(task, "");
  std::vector<natmo::SweepRecord> records;
  for (int i = 0; i < 100; ++i)
    records.push_back(natmo::run_sample(model, task, space, sim, 0,
                                        static_cast<std::uint64_t>(i)));
  const natmo::CellSummary s =
      natmo::summarize_cell(0, records, 0.05, natmo::target_measure(space));
  INFO("sweep " << s.stalls << "/" << s.samples << " ["
                << s.stall_interval.lower << ", " << s.stall_interval.upper
                << "]");
  CHECK(s.stall_interval.lower <= grid_share);
  CHECK(grid_share <= s.stall_interval.upper);
  // The basin's length on the circle: the share of its 2 pi r.
  CHECK(s.stall_measure ==
        Approx(2 * M_PI * radius * s.stalls / s.samples).epsilon(1e-12));
  // Distinct equilibria, each with its class and share; they add up.
  long clustered = 0;
  for (const natmo::StallCluster& c : s.clusters) {
    CHECK(natmo::is_stall(c.outcome));
    clustered += c.count;
  }
  CHECK(clustered == s.stalls);
}
