// Every diagnostic kind of diagnostic_kind.def: a source that triggers it,
// checked through the whole front end (parse + check). The table must cover
// every kind; a kind without an entry fails the first test. Also the exact
// printed form (file:line:col, source line, caret) and did-you-mean.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/sema.hpp"

using namespace natmo::compiler;
using DK = DiagnosticKind;

namespace {

const std::string kStart = "  start q [0, 0, 0, -90 deg, 0, 90 deg, 45 deg]\n";
const std::string kGoal = "  goal tip at [0.5, 0, 0.4] stiffness 100\n";
const std::string kDamping = "  damping 10\n";

// A task for panda with `extra` statements added to a valid body.
std::string task(const std::string& extra, const std::string& before = "") {
  return "use robot panda\n" + before + "task t {\n" + kStart + kGoal +
         kDamping + extra + "}\n";
}

// A scene `s` with `objects` and a task that uses it.
std::string scene_task(const std::string& objects,
                       const std::string& extra = "") {
  return task("  scene s\n" + extra, "scene s {\n" + objects + "}\n");
}

std::unique_ptr<Compilation> compile(const std::string& text,
                                     const std::string& name = "t.natmo") {
  auto c = load_string(name, text);
  check_if_parsed(*c);
  return c;
}

// Files on disk for the kinds that need them, in a fresh temporary folder.
std::filesystem::path temp_dir() {
  static const std::filesystem::path dir = [] {
    std::mt19937 random(20240613);
    auto path = std::filesystem::temp_directory_path() /
                ("natmo_front_" + std::to_string(random()));
    std::filesystem::create_directories(path);
    return path;
  }();
  return dir;
}
std::string write(const std::string& name, const std::string& text) {
  const auto path = temp_dir() / name;
  std::ofstream(path) << text;
  return path.string();
}

// Source text per kind, or a function that produces a compilation.
using Maker = std::function<std::unique_ptr<Compilation>()>;
std::map<DK, Maker> triggers() {
  auto text = [](std::string source) -> Maker {
    return [source] { return compile(source); };
  };
  std::map<DK, Maker> t;
  t[DK::kUnexpectedCharacter] = text("use robot panda @\n");
  t[DK::kUnterminatedString] = text("import \"abc\n");
  t[DK::kInvalidNumber] = text(task("  limits margin 1.2.3 gain 1\n"));
  t[DK::kNumberOutOfRange] = text(task("  potential p = 1e400 * q[0]\n"));
  t[DK::kExpressionTooDeep] =
      text(task("  potential p = " + std::string(101, '(') + "q[0]" +
                std::string(101, ')') + "\n"));
  t[DK::kExpressionTooLong] = [] {
    std::string sum = "q[0]";
    for (int i = 0; i < 1001; ++i) sum += " + 1";
    return compile(task("  potential p = " + sum + "\n"));
  };
  t[DK::kExpectedToken] = text(task("  goal tip [0, 0, 0] stiffness 1\n"));
  t[DK::kUnknownItem] = text("tsk t {\n}\n");
  t[DK::kUnknownStatement] = text(task("  gaol q [0]\n"));
  t[DK::kExtraTokens] = text("use robot panda extra\n");
  t[DK::kUnclosedBlock] = text("use robot panda\ntask t {\n  damping 1\n");
  t[DK::kBlockOpenedHere] = t[DK::kUnclosedBlock];
  t[DK::kDidYouMean] = text("use robot pand\n");
  t[DK::kCannotOpenFile] = [] {
    auto c = load_file((temp_dir() / "no_such_file.natmo").string());
    return c;
  };
  t[DK::kImportNotFound] = text("import \"no_such_import.natmo\"\n" + task(""));
  t[DK::kImportCycle] = [] {
    write("cycle_a.natmo", "import \"cycle_b.natmo\"\n");
    write("cycle_b.natmo", "import \"cycle_a.natmo\"\n");
    auto c = load_file((temp_dir() / "cycle_a.natmo").string());
    resolve_and_check(*c);
    return c;
  };
  t[DK::kImportTooDeep] = [] {
    // chain_0 imports chain_1 ... imports chain_70: deeper than 64.
    for (int i = 0; i < 70; ++i) {
      write("chain_" + std::to_string(i) + ".natmo",
            "import \"chain_" + std::to_string(i + 1) + ".natmo\"\n");
    }
    write("chain_70.natmo", "\n");
    return load_file((temp_dir() / "chain_0.natmo").string());
  };
  t[DK::kSceneFileError] = text("scene s from \"no_such_scene.yaml\"\n");
  t[DK::kDuplicateDefinition] = text(task("", "scene s {\n}\nscene s {\n}\n"));
  t[DK::kPreviousDefinition] = t[DK::kDuplicateDefinition];
  t[DK::kDuplicateStatement] = text(task(kDamping));
  t[DK::kPreviousStatement] = t[DK::kDuplicateStatement];
  t[DK::kMultipleRobots] = text("use robot panda\n" + task(""));
  t[DK::kNoRobot] = text("task t {\n" + kStart + "}\n");
  t[DK::kUnknownRobot] = text("use robot pand\n");
  t[DK::kRobotLoadFailed] = text("use robot \"no_such_robot.urdf\"\n");
  t[DK::kUnknownFrame] = text(task("  goal tipp at [0, 0, 0] stiffness 1\n"));
  t[DK::kUnknownScene] = text(task("  scene nowhere\n"));
  t[DK::kUnknownSceneObject] =
      text(scene_task("  sphere ball at [1, 1, 1] radius 0.1\n",
                      "  avoid bal influence 5 cm gain 1\n"));
  t[DK::kUnknownPlanner] = text(task("  on stall replan with rtconnect\n"));
  t[DK::kNoSceneToAvoid] = text(task("  avoid scene influence 5 cm gain 1\n"));
  t[DK::kEmptyRobot] = text("robot r {\n  dh standard\n}\nuse robot r\n");
  t[DK::kVectorSize] = text(task("  goal q [0, 0] stiffness 1\n"));
  t[DK::kMatrixSize] =
      text(task("  goal tip at [0, 0, 0] stiffness [[1, 0], [0, 1]]\n"));
  t[DK::kMatrixRagged] = text(task(
      "  goal tip at [0, 0, 0] stiffness [[1, 0, 0], [0, 1], [0, 0, 1]]\n"));
  t[DK::kMatrixNotSymmetric] = text(task(
      "  goal tip at [0, 0, 0] stiffness [[1, 2, 0], [0, 1, 0], [0, 0, 1]]\n"));
  t[DK::kMatrixNotPositiveDefinite] =
      text(task("  orient tip to rpy [0, 0, 0] stiffness diag(1, -2, 1)\n"));
  t[DK::kZeroDamping] =
      text("use robot panda\ntask t {\n" + kStart + kGoal + "  damping 0\n}\n");
  t[DK::kMissingDamping] =
      text("use robot panda\ntask t {\n" + kStart + kGoal + "}\n");
  t[DK::kMissingStart] =
      text("use robot panda\ntask t {\n" + kGoal + kDamping + "}\n");
  t[DK::kNoTerms] =
      text("use robot panda\ntask t {\n" + kStart + kDamping + "}\n");
  t[DK::kOutsideJointLimits] = text(
      task("  goal q [170 deg, 0, 0, -90 deg, 0, 90 deg, 0] stiffness 1\n"));
  t[DK::kAvoidSelectsNoPair] =
      text(scene_task("", "  avoid scene influence 5 cm gain 0.01\n"));
  t[DK::kLinkWithoutCollision] = text(
      "use robot puma560\nscene s {\n  sphere b at [2, 2, 2] radius 1 cm\n}\n");
  t[DK::kStartInCollision] =
      text(scene_task("  sphere blob at [0, 0, 0.3] radius 0.2\n"));
  t[DK::kNotPositive] = text(task("  expect converged within 0 s\n"));
  t[DK::kTimeTooLong] = text(task("  expect converged within 1e300 s\n"));
  t[DK::kSpeedNeedsJointGoal] =
      text("use robot panda\ntask t {\n" + kStart +
           "  goal tip at [0.5, 0, 0.4] stiffness 100 speed limits\n" +
           kDamping + "}\n");
  t[DK::kSpeedNeedsDiagonalStiffness] = text(
      "use robot planar2r\ntask t {\n  start q [0, 0]\n"
      "  goal q [1, 1] stiffness [[10, 1], [1, 10]] speed limits\n  damping 5\n}\n");
  t[DK::kSpeedUnit] = text(
      "use robot planar2r\ntask t {\n  start q [0, 0]\n"
      "  goal q [1, 1] stiffness 10 speed 90 deg\n  damping 5\n}\n");
  t[DK::kPayloadOnFixedBase] = text(
      "use robot panda_arm tip panda_link0\ntask t {\n  start q []\n"
      "  damping 1\n  plant payload 2 kg\n}\n");
  t[DK::kLimitsReversed] = text(
      "robot r {\n  joint revolute a 1 {\n    mass 1\n    limits 1 to -1\n  }\n}\n"
      "use robot r\n");
  t[DK::kMissingShapeProperty] =
      text(scene_task("  sphere ball at [1, 1, 1]\n"));
  t[DK::kShapePropertyNotApplicable] = text(
      scene_task("  sphere ball at [1, 1, 1] radius 0.1 size [1, 1, 1]\n"));
  t[DK::kDuplicateProperty] =
      text(scene_task("  sphere ball at [1, 1, 1] at [1, 1, 2] radius 0.1\n"));
  t[DK::kAccelerationLimitsSize] = text(
      "use robot planar2r acceleration [1, 2, 3]\ntask t {\n"
      "  start q [0, 0]\n  damping 1\n}\n");
  t[DK::kAccelerationLimitNotPositive] = text(
      "use robot planar2r acceleration [1, -2]\ntask t {\n"
      "  start q [0, 0]\n  damping 1\n}\n");
  t[DK::kUnitMismatch] = text(task("  limits margin 3 cm gain 1\n"));
  t[DK::kUnitNotAllowed] = text(task(
      "  expect converged tolerance 1 mm\n  on stall replan with rrt attempts 2 s\n"));
  t[DK::kExprUnitMismatch] = text(task("  potential p = q[0] - 1 m\n"));
  t[DK::kTolerancePairUnits] =
      text(task("  expect converged tolerance 1 mm, 2 mm\n"));
  t[DK::kToleranceUnitForGoal] =
      text(task("  expect converged tolerance 1 deg\n"));
  t[DK::kUnknownFunction] = text(task("  potential p = sine(q[0])\n"));
  t[DK::kUnknownVariable] = text(task("  potential p = x^2\n"));
  t[DK::kWrongArgumentCount] = text(task("  potential p = sin(q[0], q[1])\n"));
  t[DK::kJointIndexOutOfRange] = text(task("  potential p = q[7]^2\n"));
  t[DK::kJointIndexNotInteger] = text(task("  potential p = q[1.5]^2\n"));
  t[DK::kUnknownCoordinate] = text(task("  potential p = tip.w^2\n"));
  t[DK::kNotIndexable] = text(task("  potential p = tip[0]\n"));
  t[DK::kUnknownStallClass] = text(task("  expect stalled as local_minimun\n"));
  t[DK::kUnknownRunStatus] = text(task("  expect status stuck\n"));
  t[DK::kNotWholeNumber] =
      text(task("  expect converged from 2.5 random starts seed 1\n"));
  t[DK::kNegative] = text(task("  on stall replan\n  expect replans <= -1\n"));
  t[DK::kInvalidSeed] =
      text(task("  expect no collision from 3 random starts seed -4\n"));
  t[DK::kExpectWithoutReplan] = text(task("  expect replans <= 1\n"));
  // task() has a point goal: no straight joint-space segment to check.
  t[DK::kAheadWithoutJointGoal] = text(task("  on stall replan ahead\n"));
  // Sequences: task() defines task t.
  auto sequence = [](const std::string& body) {
    return task("") + "sequence s {\n" + body + "}\n";
  };
  t[DK::kEmptySequence] = text(sequence("  expect outcome completed\n"));
  t[DK::kUnknownStepTask] = text(sequence("  step u\n"));
  t[DK::kDuplicateStep] = text(sequence("  step t\n  step t\n"));
  t[DK::kUnknownStepTarget] = text(sequence("  step t else u\n"));
  t[DK::kStepTargetNotLater] = text(sequence("  step t else t\n"));
  t[DK::kSampledInSequence] = text(
      sequence("  step t\n  expect converged from 2 random starts seed 1\n"));
  t[DK::kOutcomeOutsideSequence] = text(task("  expect outcome completed\n"));
  t[DK::kUnknownOutcome] =
      text(sequence("  step t\n  expect outcome finished\n"));
  t[DK::kEstimateWithoutAdaptive] =
      text(task("  expect estimate tolerance 0.01\n"));
  // `follow`: a curve of one point, one point twice, a tube without it.
  t[DK::kCurveTooFewPoints] =
      text(task("  follow tip along [[0.5, 0, 0.4]] stiffness 100 pull 5 N\n"));
  t[DK::kCurveRepeatedPoint] =
      text(task("  follow tip along [[0.5, 0, 0.4], [0.5, 0, 0.4]] "
                "stiffness 100 pull 5 N\n"));
  t[DK::kTubeWithoutFollow] = text(task("  expect tube <= 5 mm\n"));
  return t;
}

std::vector<DK> kinds(const Compilation& c) {
  std::vector<DK> out;
  for (const Diagnostic& d : c.diags.diagnostics()) out.push_back(d.kind);
  return out;
}

}  // namespace

TEST_CASE("diagnostics: every kind has a trigger that reports it",
          "[front][diagnostics]") {
  const auto table = triggers();
  for (DK kind : all_diagnostic_kinds()) {
    const DiagnosticInfo& info = diagnostic_info(kind);
    INFO("kind " << info.name);
    auto it = table.find(kind);
    REQUIRE(it != table.end());
    REQUIRE(it->second);
    const auto c = it->second();
    INFO(c->diags.render());
    CHECK(c->diags.has(kind));
    // Errors fail the check; warnings and notes alone do not.
    if (info.severity == Severity::kWarning) CHECK_FALSE(c->diags.has_errors());
  }
}

TEST_CASE("diagnostics: a clean task has none", "[front][diagnostics]") {
  const auto c = compile(task(""));
  CHECK(c->diags.render() == "");
}

TEST_CASE("diagnostics: one mistake gives one message",
          "[front][diagnostics]") {
  for (const char* statement :
       {"  goal q [0, 0] stiffness 1\n", "  limits margin 3 cm gain 1\n",
        "  potential p = sine(q[0])\n", "  gaol q [0]\n",
        "  goal q [0, 0, 0, -1, 0, 1, 0] stiffness 1 extra\n"}) {
    INFO(statement);
    const auto c = compile(task(statement));
    CHECK(c->diags.error_count() == 1);
  }
}

TEST_CASE("diagnostics: independent mistakes each report",
          "[front][diagnostics]") {
  // Syntax errors first (checking an incomplete tree would cascade) ...
  const auto syntax =
      compile(task("  goal q [0, 0] stiffness\n  gaol q [0]\n"
                   "  potential p = q[9] +\n"));
  CHECK(syntax->diags.error_count() == 3);
  // ... then the checks, each independent mistake reported.
  const auto c = compile(
      task("  goal q [0, 0] stiffness 1\n  avoid scene influence 1 cm gain 1\n"
           "  potential p = q[9]\n  damping 1\n"));
  CHECK(c->diags.error_count() == 4);
}

TEST_CASE("diagnostics: printed form", "[front][diagnostics]") {
  const auto c2 = compile(
      "use robot panda\nscene s {\n  sphere b at [2, 2, 2] radius 1 cm\n}\n"
      "task t {\n" +
      kStart + kGoal + kDamping +
      "  scene s\n  avoid scene influence 12 deg gain 0.05\n}\n");
  CHECK(
      c2->diags.render() ==
      "t.natmo:10:25: error: the influence distance must be a length, but `12 deg` is an angle\n"
      "  avoid scene influence 12 deg gain 0.05\n"
      "                        ^~~~~~\n");
}

TEST_CASE("diagnostics: did you mean", "[front][diagnostics]") {
  const auto c = compile("use robot pand\n");
  REQUIRE(kinds(*c) == std::vector<DK>{DK::kUnknownRobot, DK::kDidYouMean});
  CHECK(c->diags.diagnostics()[1].message == "did you mean `panda`?");
  CHECK(closest_match("stifness", {"stiffness", "start"}) == "stiffness");
  CHECK(closest_match("xyz", {"stiffness", "start"}) == "");
  CHECK(edit_distance("tip", "tpi") == 1);
  CHECK(edit_distance("kitten", "sitting") == 3);
}

TEST_CASE(
    "diagnostics: SPD message names the matrix and its smallest eigenvalue",
    "[front][diagnostics]") {
  const auto c =
      compile(task("  orient tip to rpy [0, 0, 0] stiffness diag(1, -2, 1)\n"));
  REQUIRE(c->diags.has(DK::kMatrixNotPositiveDefinite));
  CHECK(
      c->diags.diagnostics()[0].message ==
      "the stiffness of `orient tip` is not positive definite (Cholesky fails): its smallest eigenvalue is -2; use a symmetric matrix with positive eigenvalues");
  // A full matrix with a negative eigenvalue: [[1, 2], [2, 1]] has -1.
  const auto full = compile(
      "use robot planar2r\ntask t {\n  start q [0, 0]\n"
      "  goal q [0, 0] stiffness [[1, 2], [2, 1]]\n  damping 1\n}\n");
  INFO(full->diags.render());
  REQUIRE(full->diags.has(DK::kMatrixNotPositiveDefinite));
  CHECK(full->diags.diagnostics()[0].message.find(
            "smallest eigenvalue is -1;") != std::string::npos);
}

TEST_CASE("diagnostics: joint limits name the joint and show the limits",
          "[front][diagnostics]") {
  const auto c = compile(
      task("  goal q [170 deg, 0, 0, -90 deg, 0, 90 deg, 0] stiffness 1\n"));
  REQUIRE(c->diags.diagnostics().size() == 1);
  CHECK(c->diags.diagnostics()[0].message.rfind("goal q puts joint 0 ('", 0) ==
        0);
  CHECK(c->diags.diagnostics()[0].message.find(
            "at 170 deg, outside its limits [-166 deg, 166 deg]") !=
        std::string::npos);
}

TEST_CASE("diagnostics: expectation checks name the place and the fix",
          "[front][diagnostics][expect]") {
  struct Case {
    const char* statement;
    DK kind;
    const char* message;
  };
  const Case cases[] = {
      {"  expect stalled as saddel\n", DK::kUnknownStallClass,
       "unknown stall class 'saddel'; stall classes: local_minimum, saddle, singularity, joint_limit, plant_mismatch, unclassified"},
      {"  expect final q near [0, 0] tolerance 0.01\n", DK::kVectorSize,
       "`expect final q near` has 2 values, but robot 'panda' has 7 joints"},
      {"  expect final q near [0, 0, 0, -1, 0, 1, 0] tolerance 1 cm\n",
       DK::kUnitMismatch,
       "the tolerance of `expect final q near` must be an angle, but `1 cm` is a length"},
      {"  expect max torque <= 3 deg\n", DK::kUnitMismatch,
       "the bound of `expect max torque` must be a torque (Nm) or a force (N), but `3 deg` is an angle"},
      {"  expect energy nonincreasing tolerance 2 s\n", DK::kUnitMismatch,
       "the tolerance of `expect energy nonincreasing` must be an energy, but `2 s` is a time"},
      {"  expect converged within 2 m\n", DK::kUnitMismatch,
       "the time limit of `expect converged` must be a time, but `2 m` is a length"},
      {"  expect max torque <= 0\n", DK::kNotPositive,
       "the bound of `expect max torque` must be positive, but is 0"},
      {"  expect converged from 0 random starts seed 1\n", DK::kNotPositive,
       "the number of random starts must be positive, but is 0"},
      {"  expect converged from 10 random starts seed 1.5\n", DK::kInvalidSeed,
       "the seed must be a whole number from 0 to 18446744073709551615 (e.g. `seed 7`), but is 1.5"},
      {"  on stall replan\n  expect replans <= 0.5\n", DK::kNotWholeNumber,
       "the number of replans must be a whole number, but is 0.5"},
      // The task's goal is a point: an angle is not read as a length.
      {"  expect converged tolerance 1 deg\n", DK::kToleranceUnitForGoal,
       "the tolerance of `expect converged` is an angle (`1 deg`), but the goal `goal tip at [0.5, 0, 0.4] stiffness 100` needs a length: give a length and an angle, one for each kind of goal, e.g. `tolerance 1 mm, 1 deg`"},
      {"  orient tip to rpy [0, 0, 0] stiffness 1\n"
       "  expect converged tolerance 5 mm\n",
       DK::kToleranceUnitForGoal,
       "the tolerance of `expect converged` is a length (`5 mm`), but the goal `orient tip to rpy [0, 0, 0] stiffness 1` needs an angle: give a length and an angle, one for each kind of goal, e.g. `tolerance 5 mm, 1 deg`"},
      {"  expect converged tolerance 1 deg, 2 deg\n", DK::kTolerancePairUnits,
       "the two tolerances of `expect converged` must be a length and an angle (for point goals, and for joint and orientation goals), but `1 deg` is an angle and `2 deg` is an angle"},
      {"  expect converged tolerance 0.001, 1 deg\n", DK::kTolerancePairUnits,
       "the two tolerances of `expect converged` must be a length and an angle (for point goals, and for joint and orientation goals), but `0.001` is a plain number and `1 deg` is an angle"},
  };
  for (const Case& c : cases) {
    INFO(c.statement);
    const auto compiled = compile(task(c.statement));
    INFO(compiled->diags.render());
    REQUIRE(compiled->diags.error_count() == 1);
    REQUIRE(compiled->diags.diagnostics()[0].kind == c.kind);
    CHECK(compiled->diags.diagnostics()[0].message == c.message);
  }
}

TEST_CASE("diagnostics: a tolerance in each goal's unit is accepted",
          "[front][diagnostics][expect]") {
  for (const char* statements : {
           "  expect converged tolerance 5 mm\n",
           "  expect converged tolerance 0.005\n",
           "  orient tip to rpy [0, 0, 0] stiffness 1\n"
           "  expect converged tolerance 5 mm, 1 deg\n",
           "  orient tip to rpy [0, 0, 0] stiffness 1\n"
           "  expect converged tolerance 1 deg, 5 mm\n",
       }) {
    INFO(statements);
    const auto compiled = compile(task(statements));
    INFO(compiled->diags.render());
    CHECK(compiled->diags.error_count() == 0);
  }
}

TEST_CASE("diagnostics: unknown names in expectations suggest the near one",
          "[front][diagnostics][expect]") {
  const auto status = compile(task("  expect status planer_timeout\n"));
  REQUIRE(kinds(*status) ==
          std::vector<DK>{DK::kUnknownRunStatus, DK::kDidYouMean});
  CHECK(status->diags.diagnostics()[1].message ==
        "did you mean `planner_timeout`?");
  const auto planner = compile(task("  on stall replan with informedrrtstr\n"));
  REQUIRE(kinds(*planner) ==
          std::vector<DK>{DK::kUnknownPlanner, DK::kDidYouMean});
  CHECK(planner->diags.diagnostics()[1].message ==
        "did you mean `informedrrtstar`?");
  // Every planner the runtime knows is accepted, and the default needs none.
  for (const std::string& name : natmo::enum_names<natmo::ir::Planner>()) {
    INFO(name);
    CHECK(compile(task("  on stall replan with " + name + "\n"))
              ->diags.render() == "");
  }
  CHECK(compile(task("  on stall replan\n"))->diags.render() == "");
  for (const std::string& name : known_run_statuses()) {
    INFO(name);
    CHECK(compile(task("  on stall replan\n  expect status " + name + "\n"))
              ->diags.render() == "");
  }
  for (const std::string& name : known_stall_classes()) {
    INFO(name);
    CHECK(compile(task("  expect stalled as " + name + "\n"))->diags.render() ==
          "");
  }
}

TEST_CASE("diagnostics: `on stall replan ahead` needs a full joint goal",
          "[front][diagnostics][ahead]") {
  const std::string joint_task =
      "use robot panda\ntask t {\n" + kStart +
      "  goal q [0.1, 0, 0, -1.5, 0, 1.5, 0.7] stiffness 10\n" + kDamping;
  // A joint goal for every joint, the only goal: clean.
  CHECK(compile(joint_task + "  on stall replan ahead within 2 s\n}\n")
            ->diags.render() == "");
  // A point goal (task()): warned, with the fix.
  const auto point = compile(task("  on stall replan ahead\n"));
  CHECK_FALSE(point->diags.has_errors());
  REQUIRE(kinds(*point) == std::vector<DK>{DK::kAheadWithoutJointGoal});
  CHECK(
      point->diags.diagnostics()[0].message ==
      "`ahead` does nothing in task 't': its goal is in task space, so there is no straight joint-space segment to check at the start; give the task one `goal q [...]` for every joint as its only goal, or drop `ahead`");
  // A joint goal with an orientation goal besides it: warned too.
  const auto both = compile(joint_task +
                            "  orient tip to rpy [180 deg, 0, 0] stiffness 1\n"
                            "  on stall replan ahead\n}\n");
  REQUIRE(kinds(*both) == std::vector<DK>{DK::kAheadWithoutJointGoal});
  CHECK(both->diags.diagnostics()[0].message.find(
            "task-space goals besides its joint goal") != std::string::npos);
  // Without `ahead`: nothing to warn about.
  CHECK(compile(task("  on stall replan\n"))->diags.render() == "");
  // `blocked` is a replan's cause, never a stall's.
  CHECK(compile(task("  expect stalled as blocked\n"))
            ->diags.has(DK::kUnknownStallClass));
}

TEST_CASE("diagnostics: replanning outcomes without `on stall replan` warn",
          "[front][diagnostics][expect]") {
  const auto c = compile(task(
      "  expect status failed\n  expect status timeout\n  expect replans <= 2\n"));
  CHECK_FALSE(c->diags.has_errors());
  REQUIRE(kinds(*c) ==
          std::vector<DK>{DK::kExpectWithoutReplan, DK::kExpectWithoutReplan});
  CHECK(
      c->diags.diagnostics()[0].message ==
      "`expect status failed` can never hold: task 't' has no `on stall replan`");
  CHECK(
      c->diags.diagnostics()[1].message ==
      "`expect replans <= 2` is always met: task 't' has no `on stall replan`");
  // `on stall replan` after the expectation counts too.
  CHECK(compile(task("  expect replans <= 2\n  on stall replan\n"))
            ->diags.render() == "");
}

TEST_CASE("diagnostics: the bounds on one expression are exact",
          "[front][diagnostics][limits]") {
  // q[0] is two levels: the expression and its index.
  auto nested = [](int levels) {
    return std::string(static_cast<std::size_t>(levels - 2), '(') + "q[0]" +
           std::string(static_cast<std::size_t>(levels - 2), ')');
  };
  auto sum = [](int operations) {
    std::string text = "q[0]";
    for (int i = 0; i < operations; ++i) text += " + 1";
    return text;
  };
  // 100 levels and 1,000 operations are accepted; one more of either is
  // refused.
  CHECK(
      compile(task("  potential p = " + nested(100) + "\n"))->diags.render() ==
      "");
  CHECK(compile(task("  potential p = " + nested(101) + "\n"))
            ->diags.has(DK::kExpressionTooDeep));
  CHECK(compile(task("  potential p = " + sum(1000) + "\n"))->diags.render() ==
        "");
  const auto too_long = compile(task("  potential p = " + sum(1001) + "\n"));
  REQUIRE(too_long->diags.error_count() == 1);
  CHECK(too_long->diags.has(DK::kExpressionTooLong));
  // The count starts again for each potential.
  CHECK(compile(task("  potential a = " + sum(1000) +
                     "\n  potential b = " + sum(1000) + "\n"))
            ->diags.render() == "");
  // A deep expression reports once, at the token past the bound, and the
  // rest of the file is still checked.
  const auto deep =
      compile(task("  potential p = " + nested(5000) + "\n  gaol q [0]\n"));
  CHECK(deep->diags.error_count() == 2);
  CHECK(deep->diags.has(DK::kUnknownStatement));
}
