// Lowering AST -> IR through the named passes, the end-to-end gradient of a
// lowered task, and the stability analysis.
#include <catch2/catch.hpp>
#include <random>

#include "analysis_fixture.hpp"
#include "natmo/compiler/analysis.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/runtime/potentials.hpp"

namespace ir = natmo::ir;
namespace nc = natmo::compiler;

namespace {

// The issue's example, on the built-in panda.
const char* kReach = R"(use robot panda
scene shelf {
  box    table  at [0.6, 0, -0.12]  size [0.6, 1.2, 0.04]
  sphere ball   at [0.45, 0.1, 0.3] radius 8 cm
  cylinder post at [0.3, -0.3, 0.3] radius 0.03 length 0.6 axis [0, 0, 1]
}
task reach {
  scene shelf
  start  q [0, -45 deg, 0, -135 deg, 0, 90 deg, 45 deg]
  goal   tip at [0.5, 0.2, 0.35] stiffness diag(300, 300, 300)
  orient tip to rpy [180 deg, 0, 0] stiffness 10
  avoid  scene influence 12 cm gain 0.05
  limits margin 10 deg gain 2
  potential wrist = 2.0 * (q[6] - 45 deg)^2
  damping diag(30, 30, 30, 20, 10, 10, 5)
  gravity compensate
  expect converged within 6 s tolerance 1 mm, 0.001 rad
  expect no collision
}
task home {
  start q [0, -45 deg, 0, -135 deg, 0, 90 deg, 45 deg]
  goal q [0, 0, 0, -90 deg, 0, 90 deg, 45 deg] stiffness 50
  limits margin 5 deg gain 1
  damping 10
}
)";

std::unique_ptr<nc::Compilation> checked(const std::string& text) {
  auto c = nc::load_string("test.natmo", text);
  nc::resolve_and_check(*c);
  std::string errors;
  for (const auto& d : c->diags.diagnostics()) {
    if (d.severity == nc::Severity::kError) errors += d.message + "\n";
  }
  INFO(errors);
  REQUIRE_FALSE(c->diags.has_errors());
  return c;
}

const ir::Term* find_term(const ir::Task& task, const std::string& name) {
  for (const ir::Term& t : task.terms) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

}  // namespace

TEST_CASE("a length and an angle tolerance lower to each goal's unit",
          "[ir][lower]") {
  for (const char* tolerance : {"5 mm, 2 deg", "2 deg, 5 mm"}) {
    INFO(tolerance);
    auto c =
        checked(std::string("use robot panda\ntask t {\n"
                            "  start q [0, 0, 0, -90 deg, 0, 90 deg, 45 deg]\n"
                            "  goal tip at [0.5, 0, 0.4] stiffness 100\n"
                            "  orient tip to rpy [0, 0, 0] stiffness 1\n"
                            "  damping 10\n  expect converged tolerance ") +
                tolerance + "\n}\n");
    const ir::Program p = nc::lower(*c);
    REQUIRE(p.tasks.size() == 1);
    REQUIRE(p.tasks[0].expectations.size() == 1);
    const ir::Expectation& e = p.tasks[0].expectations[0];
    CHECK(e.tolerance == Approx(0.005));
    CHECK(e.angle_tolerance == Approx(2 * M_PI / 180));
    CHECK(natmo::expected_goal_tolerance(p.tasks[0], natmo::GoalKind::kPoint) ==
          Approx(0.005));
    CHECK(natmo::expected_goal_tolerance(p.tasks[0],
                                         natmo::GoalKind::kOrientation) ==
          Approx(2 * M_PI / 180));
    // The IR's text and JSON keep both.
    CHECK(ir::from_json(ir::to_json(p))
              .tasks[0]
              .expectations[0]
              .angle_tolerance == Approx(e.angle_tolerance));
  }
}

TEST_CASE("the issue's example lowers to the expected IR", "[ir][lower]") {
  auto c = checked(kReach);
  const ir::Program p = nc::lower(*c);
  CHECK(ir::validate(p).empty());
  CHECK(p.robot.source == ir::RobotSource::kBuiltin);
  CHECK(p.robot.name == "panda");
  CHECK(p.robot.dof == 7);
  REQUIRE(p.scenes.size() == 1);
  REQUIRE(p.scenes[0].objects.size() == 3);
  CHECK(p.scenes[0].objects[1].radius == Approx(0.08));
  REQUIRE(p.tasks.size() == 2);
  const ir::Task& t = p.tasks[0];
  CHECK(t.name == "reach");
  CHECK(t.objects.size() == 3);
  CHECK(t.start[3] == Approx(-135 * M_PI / 180));
  CHECK(t.damping(3, 3) == 20);
  CHECK(t.gravity == ir::GravityMode::kCompensate);
  REQUIRE(t.expectations.size() == 2);
  CHECK(t.expectations[0].within == 6);
  CHECK(t.expectations[0].tolerance == Approx(0.001));
  CHECK(t.expectations[1].kind == ir::ExpectKind::kNoCollision);

  const ir::Term* goal = find_term(t, "goal_tip");
  REQUIRE(goal);
  CHECK(goal->map.kind == ir::MapKind::kPoint);
  CHECK(goal->map.frame_index == c->arm->tip_frame);
  CHECK(goal->map.body == c->arm->frames[c->arm->tip_frame].body);
  CHECK(goal->potential.stiffness(1, 1) == 300);
  CHECK(goal->loc.str() == "test.natmo:10:3");

  const ir::Term* orient = find_term(t, "orient_tip");
  REQUIRE(orient);
  CHECK(orient->potential.rotation_stiffness.isApprox(
      10 * Eigen::Matrix3d::Identity()));
  CHECK(orient->potential.target_rotation(1, 1) == Approx(-1.0));

  const ir::Term* limits = find_term(t, "limits");
  REQUIRE(limits);
  CHECK(limits->potential.margin == Approx(10 * M_PI / 180));
  CHECK(limits->potential.lower == c->arm->lower_limits());
  CHECK(limits->potential.upper == c->arm->upper_limits());

  const ir::Term* wrist = find_term(t, "wrist");
  REQUIRE(wrist);
  REQUIRE(wrist->map.expr.gradient.size() == 1);
  CHECK(ir::to_infix(wrist->map.expr, wrist->map.expr.gradient[0], 6) ==
        "4 * (q[6] - 0.785398)");

  // avoid scene: one distance term, a selection of every moving collision
  // sphere against every object, that counts its pairs.
  int moving_spheres = 0;
  for (const natmo::CollisionShape& s : c->arm->collisions) {
    if (s.body >= 0)
      moving_spheres += static_cast<int>(natmo::sphere_cover(s).size());
  }
  REQUIRE(moving_spheres > 0);
  int avoid = 0;
  for (const ir::Term& term : t.terms) {
    if (term.statement != "avoid") continue;
    ++avoid;
    CHECK(term.name == "avoid_scene");
    CHECK(term.map.kind == ir::MapKind::kDistance);
    CHECK(term.map.object == ir::kAll);
    CHECK(term.map.collision == ir::kAll);
    CHECK(term.map.pair_count == 3 * moving_spheres);
    CHECK(term.potential.rho0 == Approx(0.12));
  }
  CHECK(avoid == 1);
  CHECK(t.effort_limits.size() == 7);

  const ir::Task& home = p.tasks[1];
  CHECK(home.terms.size() == 2);
  CHECK(home.damping.isApprox(10 * Eigen::MatrixXd::Identity(7, 7)));
}

TEST_CASE("an avoid statement names its object, or says it has no pairs",
          "[ir][lower]") {
  auto c = checked(R"(robot bare {
  dh standard
  joint revolute a 1 alpha 0 d 0 theta 0 {
    mass 1
    com [-0.5, 0, 0]
    inertia [0.01, 0.01, 0.01, 0, 0, 0]
    limits -180 deg to 180 deg
  }
}
use robot bare
scene s {
  sphere ball at [1.2, 0.9, 0] radius 0.2
  box wall at [0, 1, 0] size [1, 0.1, 1]
}
task t {
  scene s
  start q [0]
  goal q [1] stiffness 2
  avoid wall influence 20 cm gain 0.5
  damping 2
}
)");
  const ir::Program p = nc::lower(*c);
  CHECK(ir::validate(p).empty());
  const ir::Term* avoid = find_term(p.tasks[0], "avoid_wall");
  REQUIRE(avoid);
  CHECK(avoid->map.collision == ir::kAll);
  CHECK(avoid->map.object == 1);
  CHECK(avoid->map.object_name == "wall");
  CHECK(avoid->map.pair_count == 0);
  REQUIRE(p.tasks[0].notes.size() == 1);
  CHECK(
      p.tasks[0].notes[0].find(
          "`avoid` has no effect: the robot has no collision primitives on its moving links") !=
      std::string::npos);
  CHECK(
      ir::to_text(p).find(
          "map distance every collision sphere to object wall (#1): 0 pairs\n") !=
      std::string::npos);
}

TEST_CASE("lowering runs named passes and can stop after each", "[ir][lower]") {
  auto c = checked(kReach);
  const std::vector<std::string> expected = {
      "build",       "terms",         "resolve", "speed",
      "avoid_pairs", "differentiate", "validate"};
  CHECK(nc::lowering_passes() == expected);
  std::vector<std::string> seen;
  nc::LowerOptions options;
  options.after_pass = [&](std::string_view pass, const ir::Program&) {
    seen.emplace_back(pass);
  };
  nc::lower(*c, options);
  CHECK(seen == expected);

  const std::string after_build = nc::dump_after(*c, "build", "reach");
  CHECK(after_build.find("term ") == std::string::npos);
  const std::string after_terms = nc::dump_after(*c, "terms", "reach");
  CHECK(after_terms.find("every collision sphere to every scene object") !=
        std::string::npos);
  CHECK(after_terms.find("d/dq[6]") == std::string::npos);
  CHECK(after_terms.find("pairs") == std::string::npos);  // not counted yet
  const std::string after_pairs = nc::dump_after(*c, "avoid_pairs", "reach");
  CHECK(after_pairs.find(
            "every collision sphere to every scene object: 174 pairs\n") !=
        std::string::npos);
  const std::string last = nc::dump_after(*c, "validate", "reach");
  CHECK(last.find("d/dq[6] = 4 * (q[6] - 0.7853981634)") != std::string::npos);
  CHECK(last == ir::to_text(nc::lower(*c, {"reach", {}, ""})));
  CHECK_THROWS_WITH(nc::dump_after(*c, "optimize"),
                    Catch::Contains("unknown pass 'optimize'") &&
                        Catch::Contains("avoid_pairs"));
  CHECK_THROWS_WITH(nc::lower(*c, {"rech", {}, ""}),
                    Catch::Contains("no task named 'rech'") &&
                        Catch::Contains("reach, home"));
}

TEST_CASE("lowered IR prints stably and round-trips through JSON",
          "[ir][lower]") {
  auto c = checked(kReach);
  const ir::Program p = nc::lower(*c);
  const std::string text = ir::to_text(p);
  CHECK(text == ir::to_text(nc::lower(*c)));
  const std::string json = ir::to_json(p);
  CHECK(ir::to_json(ir::from_json(json)) == json);
  CHECK(ir::to_text(ir::from_json(json)) == text);
}

TEST_CASE("a lowered task's joint-space gradient matches differences",
          "[ir][lower]") {
  auto c = checked(kReach);
  const ir::Program p = nc::lower(*c);
  const natmo::ArmModel& arm = *c->arm;
  natmo::ArmData data(arm);
  natmo::TermWorkspace work(arm.dof());
  std::mt19937 rng(42);
  for (const ir::Task& task : p.tasks) {
    INFO("task " << task.name);
    for (int trial = 0; trial < 5; ++trial) {
      Eigen::VectorXd q(arm.dof());
      for (int j = 0; j < arm.dof(); ++j) {
        // Inside the limits, beyond the barrier margins.
        const double lo = arm.joints[j].lower + 0.2,
                     hi = arm.joints[j].upper - 0.2;
        q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
      Eigen::VectorXd grad(arm.dof()), scratch(arm.dof()), fd(arm.dof());
      natmo::task_potential(arm, data, task, q, grad, work);
      const double h = 1e-6;
      for (int j = 0; j < arm.dof(); ++j) {
        Eigen::VectorXd a = q, b = q;
        a[j] += h;
        b[j] -= h;
        fd[j] = (natmo::task_potential(arm, data, task, a, scratch, work) -
                 natmo::task_potential(arm, data, task, b, scratch, work)) /
                (2 * h);
      }
      INFO("analytic " << grad.transpose() << "\nnumeric  " << fd.transpose());
      CHECK((grad - fd).norm() <= 1e-5 * (1 + fd.norm()));
    }
  }
}

TEST_CASE("inline DH robots are carried in the IR", "[ir][lower]") {
  auto c = checked(R"(robot two_link {
  dh standard
  joint revolute a 0.5 alpha 0 d 0 theta 0 {
    mass 2
    com [-0.25, 0, 0]
    inertia [0.01, 0.05, 0.05, 0, 0, 0]
    limits -170 deg to 170 deg
    effort 50
    sphere at [-0.25, 0, 0] radius 5 cm
  }
  joint revolute a 0.4 alpha 0 d 0 theta 0 {
    mass 1
    com [-0.2, 0, 0]
    inertia [0.01, 0.03, 0.03, 0, 0, 0]
    limits -170 deg to 170 deg
    effort 20
  }
}
use robot two_link
task swing {
  start q [0, 0]
  goal q [30 deg, 45 deg] stiffness diag(40, 20)
  damping diag(5, 2)
}
)");
  const ir::Program p = nc::lower(*c);
  CHECK(p.robot.source == ir::RobotSource::kDh);
  CHECK(p.robot.name == "two_link");
  REQUIRE(p.robot.dh.has_value());
  REQUIRE(p.robot.dh->rows.size() == 2);
  CHECK(p.robot.dh->rows[0].a == Approx(0.5));
  CHECK(p.robot.dh->rows[1].effort_limit == Approx(20));
  // The table rebuilds the same arm.
  const natmo::ArmModel rebuilt = natmo::build_dh_model(*p.robot.dh);
  CHECK(rebuilt.dof() == 2);
  CHECK(ir::to_json(ir::from_json(ir::to_json(p))) == ir::to_json(p));

  const nc::StabilityReport r =
      nc::analyze(p.tasks[0], c->arm.get(), natmo_test::analysis_options());
  CHECK(r.result == nc::StabilityResult::kTheorem1);
  CHECK(r.has(natmo::ir::FindingId::kTheorem1));
  CHECK(r.has(natmo::ir::FindingId::kSaturation));  // the effort limits
}

TEST_CASE("the analysis says which theorem applies and what to do",
          "[ir][analysis]") {
  auto c = checked(kReach);
  const ir::Program p = nc::lower(*c);
  const natmo::ArmModel* arm = c->arm.get();

  const nc::StabilityReport reach =
      nc::analyze(p.tasks[0], arm, natmo_test::analysis_options());
  CHECK(reach.result == nc::StabilityResult::kTheorem2);
  CHECK(reach.has(natmo::ir::FindingId::kSingularities));
  CHECK(reach.has(natmo::ir::FindingId::kStall));
  CHECK(reach.has(natmo::ir::FindingId::kOrientationAntipodes));
  CHECK(reach.has(natmo::ir::FindingId::kBarrier));
  CHECK(reach.has(natmo::ir::FindingId::kExpression));
  const std::string text = nc::explain(p.tasks[0], arm);
  CHECK(text.find("task reach: Theorem 2 applies") == 0);
  CHECK(text.find("add `on stall replan") != std::string::npos);
  CHECK(text.find("[test.natmo:10:3]") != std::string::npos);

  const nc::StabilityReport home =
      nc::analyze(p.tasks[1], arm, natmo_test::analysis_options());
  CHECK(home.result == nc::StabilityResult::kTheorem1);
  CHECK_FALSE(home.has(natmo::ir::FindingId::kStall));
  CHECK_FALSE(home.has(natmo::ir::FindingId::kSingularities));

  // Variations of the joint-goal task, one hypothesis broken at a time.
  auto variant = [&](const std::string& replace, const std::string& with) {
    std::string text = kReach;
    const auto at = text.find(replace);
    REQUIRE(at != std::string::npos);
    text.replace(at, replace.size(), with);
    auto cc = checked(text);
    const ir::Program pp = nc::lower(*cc);
    return nc::analyze(pp.tasks[1], cc->arm.get(),
                       natmo_test::analysis_options());
  };
  SECTION("no gravity compensation: sag") {
    const auto r = variant("  damping 10\n", "  damping 10\n  gravity none\n");
    CHECK(r.result == nc::StabilityResult::kNone);
    CHECK(r.has(natmo::ir::FindingId::kSag));
    CHECK(r.summary.find("Theorem 1 would apply") != std::string::npos);
  }
  SECTION("zero damping: never settles") {
    const auto r = variant("  damping 10\n", "  damping 0\n");
    CHECK(r.result == nc::StabilityResult::kNone);
    CHECK(r.has(natmo::ir::FindingId::kZeroDamping));
  }
  SECTION("stiffness beyond the torque limits: saturation") {
    const auto r = variant("stiffness 50\n", "stiffness 50000\n");
    CHECK(r.result == nc::StabilityResult::kTheorem1);
    REQUIRE(r.has(natmo::ir::FindingId::kSaturation));
    CHECK(nc::to_text(r).find("warning: the arm has torque limits") !=
          std::string::npos);
  }
  SECTION("on stall replan turns the stall advice into a note") {
    std::string text = kReach;
    text.replace(text.find("  gravity compensate\n"), 0,
                 "  on stall replan with rrtconnect within 2 s\n");
    auto cc = checked(text);
    const ir::Program pp = nc::lower(*cc);
    CHECK(pp.tasks[0].replan.enabled);
    CHECK(pp.tasks[0].replan.time == 2);
    const std::string explained = nc::explain(pp.tasks[0], cc->arm.get());
    CHECK(explained.find("`on stall replan` (rrtconnect) handles them") !=
          std::string::npos);
  }
}

TEST_CASE("lowering refuses compilations with errors", "[ir][lower]") {
  auto c = nc::load_string("bad.natmo",
                           "use robot panda\ntask t {\n  start q [0]\n}\n");
  nc::resolve_and_check(*c);
  REQUIRE(c->diags.has_errors());
  CHECK_THROWS_AS(nc::lower(*c), nc::LowerError);
}

TEST_CASE(
    "a broken guarantee of the checks is an internal error, not a user error",
    "[ir][lower]") {
  auto c = checked(kReach);
  // A start vector of the wrong size, past the checks: the lowering asserts.
  for (natmo::ast::Item& item : c->files[0].items) {
    auto* task = std::get_if<natmo::ast::TaskDecl>(&item);
    if (!task || task->name.text != "home") continue;
    for (natmo::ast::TaskStmt& stmt : task->body) {
      if (auto* start = std::get_if<natmo::ast::Start>(&stmt)) {
        start->q.elements.resize(1);
      }
    }
  }
  try {
    nc::lower(*c);
    FAIL("lowering accepted an unchecked start vector");
  } catch (const nc::InternalError& e) {
    const std::string message = e.what();
    CHECK(message.find("test.natmo:") == 0);
    CHECK(message.find("internal error") != std::string::npos);
  }
  // A request that cannot be met stays a LowerError, without a place.
  try {
    nc::LowerOptions options;
    options.task = "nosuch";
    nc::lower(*checked(kReach), options);
    FAIL("lowering accepted an unknown task");
  } catch (const nc::LowerError& e) {
    CHECK_FALSE(e.loc().valid());
    CHECK(std::string(e.what()) == e.message());
  }
}

TEST_CASE("explain covers every task of a compilation", "[ir][analysis]") {
  auto c = checked(kReach);
  const std::string text = nc::explain(*c);
  CHECK(text.find("task reach: Theorem 2 applies") == 0);
  CHECK(text.find("\ntask home: Theorem 1 applies") != std::string::npos);
}

TEST_CASE("points on links and task-space variables lower and differentiate",
          "[ir][lower]") {
  auto c = checked(R"(use robot panda
task probe {
  start q [0, -45 deg, 0, -135 deg, 0, 90 deg, 45 deg]
  goal point on panda_link4 offset [0, 0, 0.1] at [0.3, 0.1, 0.5] stiffness [[200, 10, 0], [10, 150, 0], [0, 0, 100]]
  potential height = 10 * (tip.z - 0.4)^2 + sin(q[0]) * panda_link4.x - cos(atan2(tip.y, tip.x)) / sqrt(1 + q[1]^2)
  damping 5
}
)");
  const ir::Program p = nc::lower(*c);
  const ir::Task& t = p.tasks[0];
  const ir::Term* goal = find_term(t, "goal_panda_link4");
  REQUIRE(goal);
  const int frame = *c->arm->find_frame("panda_link4");
  CHECK(goal->map.offset == Eigen::Vector3d(0, 0, 0.1));
  CHECK(goal->map.point.isApprox(c->arm->frames[frame].placement *
                                 Eigen::Vector3d(0, 0, 0.1)));
  CHECK(goal->potential.stiffness(0, 1) == 10);
  const ir::Term* height = find_term(t, "height");
  REQUIRE(height);
  // Inputs: the tip point, the joints, the link4 point (first use order).
  CHECK(height->map.inputs.size() == 3);
  CHECK(height->map.expr.vars.size() == 6);

  const natmo::ArmModel& arm = *c->arm;
  natmo::ArmData data(arm);
  natmo::TermWorkspace work(arm.dof());
  const Eigen::VectorXd q = t.start;
  Eigen::VectorXd grad(arm.dof()), scratch(arm.dof()), fd(arm.dof());
  natmo::task_potential(arm, data, t, q, grad, work);
  for (int j = 0; j < arm.dof(); ++j) {
    Eigen::VectorXd a = q, b = q;
    a[j] += 1e-6;
    b[j] -= 1e-6;
    fd[j] = (natmo::task_potential(arm, data, t, a, scratch, work) -
             natmo::task_potential(arm, data, t, b, scratch, work)) /
            2e-6;
  }
  INFO("analytic " << grad.transpose() << "\nnumeric  " << fd.transpose());
  CHECK((grad - fd).norm() <= 1e-5 * (1 + fd.norm()));
}

TEST_CASE("every expectation form lowers with its fields, text and place",
          "[ir][lower][expect]") {
  auto c = checked(R"(use robot planar2r
task t {
  start q [0, 0]
  goal q [30 deg, 20 deg] stiffness 10
  damping 2
  on stall replan
  expect converged within 8 s from 100 random starts within limits seed 7
  expect converged tolerance 0.5 deg
  expect no collision from 20 random starts seed 18446744073709551615
  expect stalled as local_minimum
  expect stalled
  expect energy nonincreasing
  expect energy nonincreasing tolerance 2e-6 J
  expect replans <= 2
  expect status planner_timeout
  expect final q near [30 deg,  # a comment inside the vector
                       20 deg] tolerance 1 deg
  expect max torque <= 12.5 N
}
)");
  const ir::Program p = nc::lower(*c);
  REQUIRE(p.tasks.size() == 1);
  const ir::Task& t = p.tasks[0];
  CHECK(t.replan.enabled);
  CHECK(t.replan.planner == natmo::ir::Planner::kRrtConnect);
  CHECK(t.replan.time == 1.0);
  CHECK(t.replan.attempts == 3);
  const auto& e = t.expectations;
  REQUIRE(e.size() == 11);
  using K = ir::ExpectKind;
  CHECK(e[0].kind == K::kConverged);
  CHECK(e[0].within == 8.0);
  CHECK(e[0].tolerance == 1e-3);  // the default
  CHECK(e[0].random_starts == 100);
  CHECK(e[0].within_limits);
  CHECK(e[0].seed == 7u);
  CHECK(
      e[0].text ==
      "expect converged within 8 s from 100 random starts within limits seed 7");
  CHECK(e[0].loc.str() == "test.natmo:7:3");
  CHECK(e[1].tolerance == Approx(0.5 * M_PI / 180).epsilon(1e-15));
  CHECK(e[1].random_starts == 0);
  CHECK(e[2].kind == K::kNoCollision);
  CHECK(e[2].random_starts == 20);
  CHECK_FALSE(e[2].within_limits);
  CHECK(e[2].seed == 18446744073709551615ull);  // exact, not via a double
  CHECK(e[3].kind == K::kStalled);
  CHECK(e[3].stall_class == natmo::ir::StallClass::kLocalMinimum);
  CHECK(e[4].stall_class == std::nullopt);
  CHECK(e[5].kind == K::kEnergyNonincreasing);
  CHECK(e[5].tolerance == 0.0);  // the runtime's default
  CHECK(e[6].tolerance == 2e-6);
  CHECK(e[7].kind == K::kReplans);
  CHECK(e[7].max_replans == 2);
  CHECK(e[8].kind == K::kStatus);
  CHECK(e[8].status == natmo::ir::RunStatus::kPlannerTimeout);
  CHECK(e[9].kind == K::kFinalQNear);
  REQUIRE(e[9].q_near.size() == 2);
  CHECK(e[9].q_near[0] == Approx(M_PI / 6).epsilon(1e-15));
  CHECK(e[9].q_near[1] == Approx(M_PI / 9).epsilon(1e-15));
  CHECK(e[9].tolerance == Approx(M_PI / 180).epsilon(1e-15));
  // Written over two lines with a comment: one line, as written.
  CHECK(e[9].text == "expect final q near [30 deg, 20 deg] tolerance 1 deg");
  CHECK(e[10].kind == K::kMaxTorque);
  CHECK(e[10].max_torque == 12.5);
  CHECK(ir::validate(p).empty());
  // Every field survives JSON.
  const std::string json = ir::to_json(p);
  CHECK(ir::to_json(ir::from_json(json)) == json);
  CHECK(ir::from_json(json).tasks[0].expectations[2].seed ==
        18446744073709551615ull);
}

TEST_CASE("`on stall replan` takes each setting on its own",
          "[ir][lower][expect]") {
  auto c = checked(R"(use robot planar2r
task t {
  start q [0, 0]
  goal q [30 deg, 20 deg] stiffness 10
  damping 2
  on stall replan within 250 ms
}
task u {
  start q [0, 0]
  goal q [30 deg, 20 deg] stiffness 10
  damping 2
  on stall replan with kpiece attempts 5
}
)");
  const ir::Program p = nc::lower(*c);
  REQUIRE(p.tasks.size() == 2);
  CHECK(p.tasks[0].replan.planner == natmo::ir::Planner::kRrtConnect);
  CHECK(p.tasks[0].replan.time == 0.25);
  CHECK(p.tasks[0].replan.attempts == 3);
  CHECK(p.tasks[1].replan.planner == natmo::ir::Planner::kKpiece);
  CHECK(p.tasks[1].replan.time == 1.0);
  CHECK(p.tasks[1].replan.attempts == 5);
  CHECK_FALSE(p.tasks[0].replan.ahead);
  CHECK_FALSE(p.tasks[1].replan.ahead);
}

TEST_CASE("`on stall replan ahead` lowers to ReplanSettings::ahead",
          "[ir][lower]") {
  auto c = checked(R"(use robot planar2r
task t {
  start q [0, 0]
  goal q [30 deg, 20 deg] stiffness 10
  damping 2
  on stall replan ahead with kpiece within 2 s
}
)");
  const ir::Program p = nc::lower(*c);
  REQUIRE(p.tasks.size() == 1);
  CHECK(p.tasks[0].replan.enabled);
  CHECK(p.tasks[0].replan.ahead);
  CHECK(p.tasks[0].replan.planner == natmo::ir::Planner::kKpiece);
  CHECK(p.tasks[0].replan.time == 2.0);
  CHECK(p.tasks[0].replan.attempts == 3);
  CHECK(ir::validate(p).empty());
}

TEST_CASE("explain comments on expectations with the theorem that applies",
          "[ir][analysis][expect]") {
  auto c = checked(R"(use robot planar2r
task joints {
  start q [0, 0]
  goal q [30 deg, 20 deg] stiffness 10
  damping 2
  expect converged from 100 random starts within limits seed 7
  expect stalled
  expect max torque <= 0.001
}
task reach {
  start q [0, 0]
  goal tip at [1, 1, 0] stiffness 10
  damping 2
  gravity none
  expect converged from 50 random starts seed 2
  expect energy nonincreasing
}
)");
  const ir::Program p = nc::lower(*c);
  const nc::StabilityReport joints =
      nc::analyze(p.tasks[0], c->arm.get(), natmo_test::analysis_options());
  CHECK(joints.result == nc::StabilityResult::kTheorem1);
  CHECK(joints.has(natmo::ir::FindingId::kExpectSampled));
  CHECK(joints.has(natmo::ir::FindingId::kExpectStalled));
  CHECK(joints.has(natmo::ir::FindingId::kExpectTorque));
  const nc::StabilityReport reach =
      nc::analyze(p.tasks[1], c->arm.get(), natmo_test::analysis_options());
  CHECK(reach.has(natmo::ir::FindingId::kExpectSampled));
  CHECK(reach.has(natmo::ir::FindingId::kExpectEnergy));
  for (const nc::Finding& f : reach.findings) {
    // Uncompensated gravity is in the energy checked: the rate holds.
    if (f.id == natmo::ir::FindingId::kExpectEnergy) {
      CHECK(f.severity == nc::Finding::Severity::kNote);
      CHECK_THAT(f.message, Catch::Contains("includes gravity's potential"));
    }
    if (f.id == natmo::ir::FindingId::kExpectSampled) {
      CHECK(f.severity == nc::Finding::Severity::kAdvice);
    }
  }
}
