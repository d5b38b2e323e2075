// Parser: every construct of the grammar lands in the right AST node, with
// precedence and associativity of expressions, and panic-mode recovery
// (one message per mistake, independent mistakes each reported).
#include <catch2/catch.hpp>

#include "natmo/compiler/formatter.hpp"
#include "natmo/compiler/parser.hpp"

using namespace natmo;
using namespace natmo::compiler;

namespace {

struct Parsed {
  SourceManager sources;
  DiagnosticEngine diags{sources};
  ast::File file;
};

std::unique_ptr<Parsed> run(const std::string& text) {
  auto parsed = std::make_unique<Parsed>();
  const int id = parsed->sources.add("t.natmo", text);
  parsed->file = parse(parsed->sources, id, parsed->diags);
  return parsed;
}

std::string expr_tree(const std::string& text) {
  SourceManager sources;
  DiagnosticEngine diags(sources);
  const int id = sources.add("e", text);
  const ast::Expr e = parse_expression(sources, id, diags);
  REQUIRE(diags.diagnostics().empty());
  return sexpr(e);
}

std::vector<DiagnosticKind> kinds(const Parsed& p) {
  std::vector<DiagnosticKind> out;
  for (const Diagnostic& d : p.diags.diagnostics()) out.push_back(d.kind);
  return out;
}

const char* kSketch = R"(use robot panda
scene shelf {
  box    table  at [0.5, 0, -0.02]  size [1.0, 1.2, 0.04]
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
  on stall replan with rrtconnect within 2 s
  expect converged within 6 s tolerance 1 mm
  expect no collision
}
)";

}  // namespace

TEST_CASE("parser: the issue's sketch parses into every node",
          "[front][parser]") {
  auto p = run(kSketch);
  REQUIRE(p->diags.diagnostics().empty());
  REQUIRE(p->file.items.size() == 3);
  const auto& use = std::get<ast::UseRobot>(p->file.items[0]);
  CHECK(use.robot.text == "panda");
  const auto& scene = std::get<ast::SceneDecl>(p->file.items[1]);
  REQUIRE(scene.objects.size() == 3);
  CHECK(scene.objects[1].kind == ast::ShapeKind::kSphere);
  CHECK(scene.objects[1].find("radius")->quantity->si() == Approx(0.08));
  CHECK(scene.objects[2].find("axis")->vector->elements.size() == 3);
  const auto& task = std::get<ast::TaskDecl>(p->file.items[2]);
  CHECK(task.body.size() == 12);
  const auto* start = task.find<ast::Start>();
  REQUIRE(start);
  CHECK(start->q.elements[1].value == -45);
  CHECK(start->q.elements[1].unit == ast::Unit::kDeg);
  CHECK(start->q.elements[1].text == "-45");
  const auto* goal = task.find<ast::PointGoal>();
  REQUIRE(goal);
  CHECK(goal->point.frame.text == "tip");
  CHECK(goal->stiffness.kind == ast::Gain::Kind::kDiag);
  const auto* avoid = task.find<ast::Avoid>();
  REQUIRE(avoid);
  CHECK(avoid->whole_scene);
  CHECK(avoid->influence.si() == Approx(0.12));
  const auto* stall = task.find<ast::OnStall>();
  REQUIRE(stall);
  CHECK(stall->planner.text == "rrtconnect");
  CHECK(stall->within->si() == 2.0);
  CHECK(task.find_all<ast::Expect>().size() == 2);
  CHECK(task.find_all<ast::Expect>()[1]->kind ==
        ast::Expect::Kind::kNoCollision);
  const auto* potential = task.find<ast::Potential>();
  REQUIRE(potential);
  CHECK(sexpr(potential->body) == "(* 2.0 (^ (- (index q 6) 45 deg) 2))");
}

TEST_CASE("parser: the other constructs", "[front][parser]") {
  auto p = run(R"(import "common.natmo"
use robot "arms/my_arm.urdf" tip "tool0"
scene moveit from "scene.yaml"
robot two_link {
  dh modified
  gravity [0, -9.81, 0]
  tool [0, 0, 0.1] rpy [0, 0, 90 deg]
  joint revolute a 0 alpha 0 d 0 theta 0 {
    mass 1
    com [0.5, 0, 0]
    inertia [0.01, 0.01, 0.01, 0, 0, 0]
    limits -180 deg to 180 deg
    velocity 2
    effort 50
    armature 0.1
    sphere at [0.5, 0, 0] radius 0.05
  }
  joint prismatic a 1 d 0
}
task t {
  goal q [0, 1] stiffness [[2, 1], [1, 2]]
  goal point on link2 offset [0, 0, 0.1] at [1, 0, 0] stiffness 5
  avoid ball influence 5 cm gain 1
  on stall replan with prm attempts 4
}
)");
  REQUIRE(p->diags.diagnostics().empty());
  REQUIRE(p->file.items.size() == 5);
  CHECK(std::get<ast::Import>(p->file.items[0]).path.text == "common.natmo");
  const auto& use = std::get<ast::UseRobot>(p->file.items[1]);
  CHECK(use.robot_is_string);
  CHECK(use.tip->text == "tool0");
  CHECK(std::get<ast::SceneDecl>(p->file.items[2]).from_file->text ==
        "scene.yaml");
  const auto& robot = std::get<ast::RobotDecl>(p->file.items[3]);
  REQUIRE(robot.body.size() == 5);
  CHECK(std::get<ast::RobotSetting>(robot.body[0]).word == "modified");
  CHECK(std::get<ast::RobotSetting>(robot.body[2]).rpy.has_value());
  const auto& j1 = std::get<ast::DhJoint>(robot.body[3]);
  CHECK(j1.params.size() == 4);
  CHECK(j1.properties.size() == 7);
  CHECK(j1.collisions.size() == 1);
  CHECK(std::get<ast::DhJoint>(robot.body[4]).prismatic);
  const auto& task = std::get<ast::TaskDecl>(p->file.items[4]);
  const auto* joint_goal = task.find<ast::JointGoal>();
  REQUIRE(joint_goal);
  CHECK(joint_goal->stiffness.kind == ast::Gain::Kind::kMatrix);
  CHECK(joint_goal->stiffness.matrix.rows.size() == 2);
  const auto* point_goal = task.find<ast::PointGoal>();
  REQUIRE(point_goal);
  CHECK(point_goal->point.explicit_point);
  CHECK(point_goal->point.frame.text == "link2");
  CHECK(point_goal->point.offset->elements[2].value == 0.1);
  CHECK_FALSE(task.find<ast::Avoid>()->whole_scene);
  CHECK(task.find<ast::OnStall>()->attempts->value == 4);
}

TEST_CASE("parser: `on stall replan ahead` with and without its clauses",
          "[front][parser]") {
  auto p = run(R"(task t {
  on stall replan ahead
}
task u {
  on stall replan ahead with lazyprm within 500 ms attempts 2
}
task v {
  on stall replan with lazyprm
}
)");
  INFO(p->diags.render());
  REQUIRE(p->diags.diagnostics().empty());
  REQUIRE(p->file.items.size() == 3);
  const auto* t =
      std::get<ast::TaskDecl>(p->file.items[0]).find<ast::OnStall>();
  REQUIRE(t);
  CHECK(t->ahead);
  CHECK(t->planner.text.empty());
  CHECK_FALSE(t->within);
  const auto* u =
      std::get<ast::TaskDecl>(p->file.items[1]).find<ast::OnStall>();
  REQUIRE(u);
  CHECK(u->ahead);
  CHECK(u->planner.text == "lazyprm");
  CHECK(u->within->si() == Approx(0.5));
  CHECK(u->attempts->value == 2);
  const auto* v =
      std::get<ast::TaskDecl>(p->file.items[2]).find<ast::OnStall>();
  REQUIRE(v);
  CHECK_FALSE(v->ahead);
  // The formatter prints `ahead` back where the grammar has it, and its
  // output parses to the same settings.
  const std::string text = format(p->file, p->sources);
  CHECK(text.find("  on stall replan ahead\n") != std::string::npos);
  CHECK(text.find("  on stall replan ahead with lazyprm within 500 ms "
                  "attempts 2\n") != std::string::npos);
  CHECK(text.find("  on stall replan with lazyprm\n") != std::string::npos);
  auto again = run(text);
  REQUIRE(again->diags.diagnostics().empty());
  CHECK(format(again->file, again->sources) == text);
  CHECK(std::get<ast::TaskDecl>(again->file.items[1])
            .find<ast::OnStall>()
            ->ahead);
}

TEST_CASE("parser: every expectation form", "[front][parser][expect]") {
  auto p = run(R"(task t {
  on stall replan
  expect converged within 8 s tolerance 1 mm from 100 random starts within limits seed 7
  expect no collision from 20 random starts seed 3
  expect stalled as local_minimum
  expect stalled
  expect energy nonincreasing tolerance 1e-9 J
  expect replans <= 2
  expect status planner_timeout
  expect final q near [0, -45 deg] tolerance 0.01
  expect max torque <= 87 Nm
}
)");
  INFO(p->diags.render());
  REQUIRE(p->diags.diagnostics().empty());
  const auto& task = std::get<ast::TaskDecl>(p->file.items[0]);
  const auto* stall = task.find<ast::OnStall>();
  REQUIRE(stall);
  CHECK_FALSE(stall->ahead);
  CHECK(stall->planner.text.empty());
  CHECK_FALSE(stall->within);
  CHECK_FALSE(stall->attempts);
  const auto e = task.find_all<ast::Expect>();
  REQUIRE(e.size() == 9);
  using Kind = ast::Expect::Kind;
  CHECK(e[0]->kind == Kind::kConverged);
  CHECK(e[0]->within->si() == 8.0);
  CHECK(e[0]->tolerance->si() == Approx(1e-3));
  REQUIRE(e[0]->sampling);
  CHECK(e[0]->sampling->count.value == 100);
  CHECK(e[0]->sampling->within_limits);
  CHECK(e[0]->sampling->seed.text == "7");
  CHECK(e[1]->kind == Kind::kNoCollision);
  REQUIRE(e[1]->sampling);
  CHECK_FALSE(e[1]->sampling->within_limits);
  CHECK(e[1]->sampling->count.value == 20);
  CHECK(e[2]->kind == Kind::kStalled);
  CHECK(e[2]->word->text == "local_minimum");
  CHECK(e[3]->kind == Kind::kStalled);
  CHECK_FALSE(e[3]->word);
  CHECK(e[4]->kind == Kind::kEnergyNonincreasing);
  CHECK(e[4]->tolerance->unit == ast::Unit::kJ);
  CHECK(e[4]->tolerance->si() == 1e-9);
  CHECK(e[5]->kind == Kind::kReplans);
  CHECK(e[5]->bound->value == 2);
  CHECK(e[6]->kind == Kind::kStatus);
  CHECK(e[6]->word->text == "planner_timeout");
  CHECK(e[7]->kind == Kind::kFinalQNear);
  REQUIRE(e[7]->q->elements.size() == 2);
  CHECK(e[7]->q->elements[1].unit == ast::Unit::kDeg);
  CHECK(e[7]->tolerance->value == 0.01);
  CHECK(e[8]->kind == Kind::kMaxTorque);
  CHECK(e[8]->bound->unit == ast::Unit::kNm);
  CHECK(e[8]->bound->si() == 87);
  // Each statement's range ends at its last token.
  CHECK(e[7]->range.end.column == 50);
}

TEST_CASE("parser: broken expectations report once, with a near word",
          "[front][parser][expect]") {
  struct Case {
    const char* statement;
    const char* first;   // the first message
    const char* second;  // the did-you-mean note, or ""
  };
  const Case cases[] = {
      {"expect colision",
       "expected `converged`, `no`, `stalled`, `energy`, `replans`, `status`, `final`, `max`, `tube`, `within`, `estimate` or `outcome` but found `colision`",
       ""},
      {"expect stalld",
       "expected `converged`, `no`, `stalled`, `energy`, `replans`, `status`, `final`, `max`, `tube`, `within`, `estimate` or `outcome` but found `stalld`",
       "did you mean `stalled`?"},
      {"expect converged tolerence 1 mm",
       "expected `within`, `tolerance`, `from` or a new line but found `tolerence`",
       "did you mean `tolerance`?"},
      {"expect replans 2", "expected `<=` but found the number `2`", ""},
      {"expect max torque < 2", "unexpected character '<'", ""},
      {"expect converged from 5 random starts",
       "expected `within limits` or `seed` but found a new line", ""},
      {"expect no collision from 5 random starts within limits sed 2",
       "expected `seed` but found `sed`", "did you mean `seed`?"},
      {"expect final q near [0, 0]",
       "expected `tolerance` but found a new line", ""},
      {"on stall replan wth rrt",
       "expected `ahead`, `with`, `within`, `attempts` or a new line but found `wth`",
       "did you mean `with`?"},
      {"on stall replan ahaed",
       "expected `ahead`, `with`, `within`, `attempts` or a new line but found `ahaed`",
       "did you mean `ahead`?"},
      {"on stall replan ahead wth rrt",
       "expected `with`, `within`, `attempts` or a new line but found `wth`",
       "did you mean `with`?"},
      {"on stall replan with rrt ahead",
       "expected `with`, `within`, `attempts` or a new line but found `ahead`",
       ""},
  };
  for (const Case& c : cases) {
    INFO(c.statement);
    auto p =
        run(std::string("task t {\n  ") + c.statement + "\n  damping 1\n}\n");
    const auto& d = p->diags.diagnostics();
    REQUIRE(d.size() == (*c.second ? 2u : 1u));
    CHECK(d[0].message == c.first);
    if (*c.second) CHECK(d[1].message == c.second);
    // The statement after it still parses (recovery).
    const auto& task = std::get<ast::TaskDecl>(p->file.items[0]);
    CHECK(task.find<ast::Damping>() != nullptr);
  }
}

TEST_CASE("parser: expression precedence and associativity",
          "[front][parser]") {
  CHECK(expr_tree("1 + 2 * 3") == "(+ 1 (* 2 3))");
  CHECK(expr_tree("1 - 2 - 3") == "(- (- 1 2) 3)");
  CHECK(expr_tree("8 / 4 / 2") == "(/ (/ 8 4) 2)");
  CHECK(expr_tree("2 ^ 3 ^ 2") == "(^ 2 (^ 3 2))");
  CHECK(expr_tree("-q[0]^2") == "(- (^ (index q 0) 2))");
  CHECK(expr_tree("2 ^ -1") == "(^ 2 (- 1))");
  CHECK(expr_tree("(1 + 2) * 3") == "(* (+ 1 2) 3)");
  CHECK(expr_tree("atan2(tip.y, tip.x)") == "(call atan2 (. tip y) (. tip x))");
  CHECK(expr_tree("sin(q[1] - 10 deg) * 3 mm") ==
        "(* (call sin (- (index q 1) 10 deg)) 3 mm)");
}

TEST_CASE("parser: the formatter's infix keeps the tree", "[front][parser]") {
  for (const char* text :
       {"1 - (2 - 3)", "(1 + 2) * 3", "-(a + b)", "a / (b * c)", "(a ^ b) ^ c",
        "a ^ -b", "(-a) ^ 2", "f(x, y)[0]"}) {
    INFO(text);
    SourceManager sources;
    DiagnosticEngine diags(sources);
    const ast::Expr e =
        parse_expression(sources, sources.add("e", text), diags);
    const std::string printed = format_expr(e);
    CHECK(expr_tree(printed) == sexpr(e));
  }
}

TEST_CASE("parser: recovery gives one message per mistake", "[front][parser]") {
  SECTION("a broken statement does not hide the next one") {
    auto p = run(
        "task t {\n  goal tip [1, 2, 3] stiffness 1\n  damping\n  start q [0]\n}\n");
    CHECK(kinds(*p) ==
          std::vector<DiagnosticKind>{DiagnosticKind::kExpectedToken,
                                      DiagnosticKind::kExpectedToken});
    const auto& task = std::get<ast::TaskDecl>(p->file.items[0]);
    REQUIRE(task.body.size() == 1);  // the start survives
    CHECK(std::holds_alternative<ast::Start>(task.body[0]));
  }
  SECTION("independent mistakes in different blocks each report") {
    auto p = run(
        "scene s {\n  sphere b at [0, 0] radius\n}\ntask t {\n  gaol q [0]\n}\n");
    CHECK(kinds(*p) ==
          std::vector<DiagnosticKind>{DiagnosticKind::kExpectedToken,
                                      DiagnosticKind::kUnknownStatement,
                                      DiagnosticKind::kDidYouMean});
    CHECK(p->file.items.size() == 2);
  }
  SECTION("a lexical error gives no syntax error on top") {
    auto p = run("task t {\n  start q [0, @, 1]\n}\n");
    CHECK(kinds(*p) ==
          std::vector<DiagnosticKind>{DiagnosticKind::kUnexpectedCharacter});
  }
  SECTION("a missing brace is reported at the next top-level item") {
    auto p = run("task a {\n  damping 1\ntask b {\n  damping 2\n}\n");
    CHECK(kinds(*p) ==
          std::vector<DiagnosticKind>{DiagnosticKind::kUnclosedBlock,
                                      DiagnosticKind::kBlockOpenedHere});
    CHECK(p->file.items.size() == 2);
  }
  SECTION("a broken header skips to the next item") {
    auto p = run("task {\n  damping 1\n}\ntask ok {\n  damping 2\n}\n");
    CHECK(kinds(*p) ==
          std::vector<DiagnosticKind>{DiagnosticKind::kExpectedToken});
    REQUIRE(p->file.items.size() == 1);
    CHECK(std::get<ast::TaskDecl>(p->file.items[0]).name.text == "ok");
  }
  SECTION("keywords are matched with a did-you-mean") {
    auto p = run("task t {\n  goal tip at [0, 0, 0] stifness 1\n}\n");
    REQUIRE(kinds(*p) ==
            std::vector<DiagnosticKind>{DiagnosticKind::kExpectedToken,
                                        DiagnosticKind::kDidYouMean});
    CHECK(p->diags.diagnostics()[1].message == "did you mean `stiffness`?");
  }
}

TEST_CASE("parser: ranges cover the construct", "[front][parser]") {
  auto p = run("task t {\n  start q [1, 2 deg]\n}\n");
  const auto& task = std::get<ast::TaskDecl>(p->file.items[0]);
  const auto& start = std::get<ast::Start>(task.body[0]);
  CHECK(start.range.begin.line == 2);
  CHECK(start.range.begin.column == 3);
  CHECK(start.range.end.column == 21);
  CHECK(start.q.elements[1].range.begin.column == 15);
  CHECK(start.q.elements[1].range.end.column == 20);
  CHECK(task.range.end.line == 3);
}
