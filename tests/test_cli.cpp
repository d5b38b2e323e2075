// End-to-end tests of the natmo command line: each runs the built executable
// (NATMO_EXE) through the shell and checks its exit status and output; the
// numbers of `inspect --json` are checked against direct library calls.
#include <fmt/core.h>
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <signal.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo_process.hpp"

namespace {

using Json = nlohmann::json;
namespace fs = std::filesystem;
using RunResult = natmo_test::NatmoRun;
using natmo_test::run_natmo;

fs::path temp_path(const std::string& suffix) {
  static int counter = 0;
  return fs::temp_directory_path() /
         fmt::format("natmo_test_cli_{}_{}{}", getpid(), counter++, suffix);
}

std::string join_numbers(const Eigen::VectorXd& v) {
  std::vector<std::string> items;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    items.push_back(fmt::format("{:.17g}", v[i]));  // round-trips exactly
  }
  return fmt::format("{}", fmt::join(items, ","));
}

// A state inside the joint limits (or within +-pi where there are none).
Eigen::VectorXd random_positions(const natmo::ArmModel& model,
                                 std::mt19937& rng) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const natmo::Joint& joint = model.joints[static_cast<std::size_t>(i)];
    const double lower = joint.lower > -1e299 ? joint.lower : -M_PI;
    const double upper = joint.upper < 1e299 ? joint.upper : M_PI;
    q[i] = std::uniform_real_distribution<double>(lower, upper)(rng);
  }
  return q;
}

Eigen::VectorXd random_velocities(int dof, std::mt19937& rng) {
  Eigen::VectorXd qd(dof);
  std::uniform_real_distribution<double> rate(-2.0, 2.0);
  for (int i = 0; i < dof; ++i) qd[i] = rate(rng);
  return qd;
}

// Relative to the magnitude where values exceed 1, absolute below.
constexpr double kTolerance = 1e-12;
bool near(double actual, double expected) {
  return std::abs(actual - expected) <=
         kTolerance * std::max(1.0, std::abs(expected));
}

void check_vector(const Json& json, const Eigen::VectorXd& expected,
                  const std::string& what) {
  INFO(what);
  REQUIRE(json.is_array());
  REQUIRE(json.size() == static_cast<std::size_t>(expected.size()));
  for (Eigen::Index i = 0; i < expected.size(); ++i) {
    INFO("element " << i);
    REQUIRE(json[static_cast<std::size_t>(i)].is_number());
    CHECK(near(json[static_cast<std::size_t>(i)].get<double>(), expected[i]));
  }
}

void check_matrix(const Json& json, const Eigen::MatrixXd& expected,
                  const std::string& what) {
  INFO(what);
  REQUIRE(json.is_array());
  REQUIRE(json.size() == static_cast<std::size_t>(expected.rows()));
  for (Eigen::Index r = 0; r < expected.rows(); ++r) {
    check_vector(json[static_cast<std::size_t>(r)], expected.row(r).transpose(),
                 what + " row " + std::to_string(r));
  }
}

void check_limit(const Json& json, double expected, const std::string& what) {
  INFO(what);
  if (std::abs(expected) >= 1e299) {
    CHECK(json.is_null());
  } else {
    REQUIRE(json.is_number());
    CHECK(json.get<double>() == expected);
  }
}

// Runs `natmo inspect ROBOT --json` at (q, qd) and checks every key against
// the library called directly at the same state.
void check_inspect_json(const std::string& robot, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& qd, bool pass_state) {
  std::vector<std::string> args = {"inspect", robot, "--json"};
  if (pass_state) {
    args.push_back("--q=" + join_numbers(q));
    args.push_back("--qd=" + join_numbers(qd));
  }
  const RunResult run = run_natmo(args);
  INFO("stderr: " << run.err);
  REQUIRE(run.status == 0);
  CHECK(run.err.empty());
  const Json out = Json::parse(run.out);
  REQUIRE(out.is_object());

  const std::set<std::string> expected_keys = {
      "robot",    "tip",      "dof",         "joints",   "q",       "qd",
      "tip_pose", "jacobian", "mass_matrix", "armature", "gravity", "coriolis"};
  std::set<std::string> keys;
  for (const auto& item : out.items()) keys.insert(item.key());
  CHECK(keys == expected_keys);

  const natmo::ArmModel model = natmo::load_robot(robot);
  const int dof = model.dof();
  CHECK(out["robot"] == model.name);
  CHECK(out["tip"] ==
        model.frames[static_cast<std::size_t>(model.tip_frame)].name);
  CHECK(out["dof"] == dof);

  REQUIRE(out["joints"].size() == static_cast<std::size_t>(dof));
  for (int i = 0; i < dof; ++i) {
    const natmo::Joint& joint = model.joints[static_cast<std::size_t>(i)];
    const Json& entry = out["joints"][static_cast<std::size_t>(i)];
    INFO("joint " << joint.name);
    std::set<std::string> joint_keys;
    for (const auto& item : entry.items()) joint_keys.insert(item.key());
    CHECK(joint_keys == std::set<std::string>{"name", "type", "lower", "upper",
                                              "velocity", "effort",
                                              "armature"});
    CHECK(entry["name"] == joint.name);
    CHECK(entry["type"] == std::string(natmo::to_string(joint.type)));
    check_limit(entry["lower"], joint.lower, "lower");
    check_limit(entry["upper"], joint.upper, "upper");
    check_limit(entry["velocity"], joint.velocity_limit, "velocity");
    check_limit(entry["effort"], joint.effort_limit, "effort");
    CHECK(entry["armature"].get<double>() == joint.armature);
  }

  // The state must come back bit for bit: that is what "full precision" means.
  for (int i = 0; i < dof; ++i) {
    CHECK(out["q"][static_cast<std::size_t>(i)].get<double>() == q[i]);
    CHECK(out["qd"][static_cast<std::size_t>(i)].get<double>() == qd[i]);
  }

  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, q);
  check_matrix(out["tip_pose"],
               natmo::frame_pose(model, data, model.tip_frame).matrix(),
               "tip_pose");
  Eigen::MatrixXd jacobian(6, dof);
  natmo::frame_jacobian(model, data, model.tip_frame, jacobian);
  check_matrix(out["jacobian"], jacobian, "jacobian");
  check_matrix(out["mass_matrix"], natmo::mass_matrix(model, data, q),
               "mass_matrix");
  check_vector(out["armature"], model.armature(), "armature");
  check_vector(out["gravity"], natmo::gravity(model, data, q), "gravity");
  check_vector(out["coriolis"], natmo::coriolis(model, data, q, qd),
               "coriolis");
}

// The robot the error cases use: panda, as in the docs, if it is built in.
std::string error_case_robot() {
  return natmo::is_builtin_robot("panda")
             ? "panda"
             : natmo::builtin_robot_names().front();
}

// The message natmo must print when the library refuses a robot or tip.
std::string load_error(const std::string& robot, const std::string& tip) {
  try {
    natmo::load_robot(robot, tip);
  } catch (const natmo::ModelError& e) {
    return fmt::format("natmo: error: {}\n", e.what());
  }
  FAIL("load_robot('" << robot << "', '" << tip << "') did not throw");
  return {};
}

void check_usage_error(const std::vector<std::string>& args,
                       const std::string& expected_stderr) {
  const RunResult run = run_natmo(args);
  INFO("args: " << fmt::format("{}", fmt::join(args, " ")));
  CHECK(run.status == 2);
  CHECK(run.out.empty());
  CHECK(run.err == expected_stderr);
}

}  // namespace

TEST_CASE("natmo --version prints the project version", "[cli]") {
  const RunResult run = run_natmo({"--version"});
  CHECK(run.status == 0);
  CHECK(run.out == std::string("natmo ") + NATMO_VERSION + "\n");
}

// The subcommands `natmo --help` lists: the names indented under
// "Subcommands:" (CLI11's layout).
std::vector<std::string> listed_subcommands(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream lines(help);
  std::string line;
  bool in_section = false;
  while (std::getline(lines, line)) {
    if (line == "Subcommands:") {
      in_section = true;
    } else if (in_section && line.size() > 2 && line.rfind("  ", 0) == 0) {
      if (line[2] == ' ') continue;  // a wrapped description
      std::istringstream words(line);
      std::string name;
      words >> name;
      names.push_back(name);
    } else if (in_section) {
      break;
    }
  }
  return names;
}

TEST_CASE("every subcommand has --help", "[cli]") {
  const RunResult top = run_natmo({"--help"});
  CHECK(top.status == 0);
  const std::vector<std::string> names = listed_subcommands(top.out);
  CHECK(std::find(names.begin(), names.end(), "inspect") != names.end());
  for (const std::string& name : names) {
    INFO(name);
    const RunResult help = run_natmo({name, "--help"});
    CHECK(help.status == 0);
    CHECK(help.out.find("Usage: natmo " + name) != std::string::npos);
  }

  const RunResult inspect = run_natmo({"inspect", "--help"});
  for (const char* option : {"ROBOT", "--tip", "--q", "--qd", "--json"}) {
    INFO(option);
    CHECK(inspect.out.find(option) != std::string::npos);
  }
}

TEST_CASE("command-line mistakes exit with status 2", "[cli]") {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {},                                          // no subcommand
           {"frobnicate"},                              // unknown one
           {"inspect"},                                 // missing ROBOT
           {"inspect", error_case_robot(), "--bogus"},  // unknown flag
           {"inspect", error_case_robot(), "--q"}}) {   // missing value
    INFO("args: " << fmt::format("{}", fmt::join(args, " ")));
    const RunResult run = run_natmo(args);
    CHECK(run.status == 2);
    CHECK_FALSE(run.err.empty());
  }
}

TEST_CASE("inspect --json matches the library for every built-in robot",
          "[cli]") {
  std::mt19937 rng(20260613);
  const std::vector<std::string> robots = natmo::builtin_robot_names();
  REQUIRE_FALSE(robots.empty());
  for (const std::string& robot : robots) {
    SECTION(robot) {
      const natmo::ArmModel model = natmo::load_robot(robot);
      const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(model.dof());
      check_inspect_json(robot, zeros, zeros, /*pass_state=*/false);
      for (int trial = 0; trial < 3; ++trial) {
        const Eigen::VectorXd q = random_positions(model, rng);
        const Eigen::VectorXd qd = random_velocities(model.dof(), rng);
        check_inspect_json(robot, q, qd, /*pass_state=*/true);
      }
    }
  }
}

TEST_CASE("inspect takes --tip and a vector that starts with a minus",
          "[cli]") {
  const std::string robot = error_case_robot();
  const natmo::ArmModel full = natmo::load_robot(robot);
  // The link the last joint moves: a tip every chain has.
  const std::string tip = full.joints.back().child_link;
  const natmo::ArmModel model = natmo::load_robot(robot, tip);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(model.dof(), 0.25);
  q[0] = -0.5;
  // "--q -0.5,..." as two arguments: CLI11 must take it as the value.
  const RunResult run = run_natmo(
      {"inspect", robot, "--tip", tip, "--json", "--q", join_numbers(q)});
  INFO("stderr: " << run.err);
  REQUIRE(run.status == 0);
  const Json out = Json::parse(run.out);
  CHECK(out["tip"] ==
        model.frames[static_cast<std::size_t>(model.tip_frame)].name);
  natmo::ArmData data(model);
  natmo::forward_kinematics(model, data, q);
  check_matrix(out["tip_pose"],
               natmo::frame_pose(model, data, model.tip_frame).matrix(),
               "tip_pose");
}

TEST_CASE("inspect reads a URDF file given by path", "[cli]") {
  const std::string robot = error_case_robot();
  const fs::path urdf_path = temp_path(".urdf");
  {
    std::ofstream out(urdf_path);
    out << natmo::builtin_robot_urdf(robot);
  }
  const RunResult from_file =
      run_natmo({"inspect", urdf_path.string(), "--json"});
  const RunResult built_in = run_natmo({"inspect", robot, "--json"});
  fs::remove(urdf_path);
  INFO("stderr: " << from_file.err);
  REQUIRE(from_file.status == 0);
  REQUIRE(built_in.status == 0);
  const Json file_json = Json::parse(from_file.out);
  const Json builtin_json = Json::parse(built_in.out);
  CHECK(file_json["mass_matrix"] == builtin_json["mass_matrix"]);
  CHECK(file_json["tip_pose"] == builtin_json["tip_pose"]);
  CHECK(file_json["joints"] == builtin_json["joints"]);
}

TEST_CASE("inspect prints readable tables", "[cli]") {
  for (const std::string& robot : natmo::builtin_robot_names()) {
    INFO(robot);
    const natmo::ArmModel model = natmo::load_robot(robot);
    const RunResult run = run_natmo({"inspect", robot});
    REQUIRE(run.status == 0);
    CHECK(run.err.empty());
    CHECK(run.out.find("robot  " + model.name + "\n") != std::string::npos);
    CHECK(run.out.find(fmt::format("dof    {}\n", model.dof())) !=
          std::string::npos);
    for (const natmo::Joint& joint : model.joints) {
      CHECK(run.out.find(joint.name) != std::string::npos);
    }
    for (const char* section :
         {"lower [rad|m]", "tip pose", "tip Jacobian", "mass matrix",
          "gravity g(q) [N m|N]", "coriolis C(q,qd) qd [N m|N]"}) {
      INFO(section);
      CHECK(run.out.find(section) != std::string::npos);
    }
  }
}

TEST_CASE("inspect reports bad input in one line with status 2", "[cli]") {
  const std::string robot = error_case_robot();
  const natmo::ArmModel model = natmo::load_robot(robot);
  const int dof = model.dof();
  REQUIRE(dof >= 2);
  // A valid vector with item 1 replaced by `bad`.
  auto with_item = [dof](const std::string& bad) {
    std::vector<std::string> items(static_cast<std::size_t>(dof), "0");
    items[1] = bad;
    return fmt::format("{}", fmt::join(items, ","));
  };

  SECTION("unknown robot") {
    check_usage_error({"inspect", "no_such_robot"},
                      load_error("no_such_robot", ""));
  }
  SECTION("missing URDF file") {
    check_usage_error({"inspect", "no/such/file.urdf"},
                      load_error("no/such/file.urdf", ""));
  }
  SECTION("unknown tip") {
    check_usage_error({"inspect", robot, "--tip", "no_such_link"},
                      load_error(robot, "no_such_link"));
  }
  SECTION("wrong vector length") {
    const std::string short_q =
        fmt::format("{}", fmt::join(std::vector<std::string>(
                                        static_cast<std::size_t>(dof - 1), "0"),
                                    ","));
    check_usage_error(
        {"inspect", robot, "--q", short_q},
        fmt::format("natmo: error: --q has {} value{}, but {} has {} joints\n",
                    dof - 1, dof - 1 == 1 ? "" : "s", model.name, dof));
    check_usage_error(
        {"inspect", robot, "--qd", with_item("0,0")},
        fmt::format("natmo: error: --qd has {} values, but {} has {} joints\n",
                    dof + 1, model.name, dof));
  }
  SECTION("not a number") {
    check_usage_error({"inspect", robot, "--q", with_item("abc")},
                      "natmo: error: --q: 'abc' is not a number\n");
    check_usage_error({"inspect", robot, "--qd", with_item("1.5x")},
                      "natmo: error: --qd: '1.5x' is not a number\n");
    check_usage_error({"inspect", robot, "--q", with_item("")},
                      "natmo: error: --q: '' is not a number\n");
  }
  SECTION("NaN and infinity") {
    check_usage_error({"inspect", robot, "--q", with_item("nan")},
                      "natmo: error: --q: 'nan' is not a finite number\n");
    check_usage_error({"inspect", robot, "--qd", with_item("-inf")},
                      "natmo: error: --qd: '-inf' is not a finite number\n");
    check_usage_error({"inspect", robot, "--q", with_item("1e999")},
                      "natmo: error: --q: '1e999' is not a finite number\n");
  }
  SECTION("finite values whose results overflow") {
    const std::string fast = with_item("1e308");
    check_usage_error(
        {"inspect", robot, "--qd", fast},
        fmt::format(
            "natmo: error: --qd: the velocities {} overflow C(q,qd) qd, which grows with their square (a result is not a finite number); give smaller velocities\n",
            fast));
  }
}

// A Panda joint goal 15 deg from its start with the given gains, written to
// a temporary file (the caller removes it); the damping is on line 5.
fs::path panda_gain_task(const std::string& stiffness,
                         const std::string& damping) {
  const fs::path path = temp_path(".natmo");
  std::ofstream out(path);
  out << "use robot panda_arm\n"
         "task t {\n"
         "  start q [0, -45 deg, 0, -135 deg, 0, 90 deg, 45 deg]\n"
         "  goal q [0, -30 deg, 0, -120 deg, 0, 90 deg, 45 deg] stiffness "
      << stiffness << "\n  damping " << damping << "\n}\n";
  return path;
}

TEST_CASE("run warns when the damping is too high for the control period",
          "[cli]") {
  // Damping 20 on the Panda's wrist (M_77 about 0.005 kg m^2) with a torque
  // held for 1 ms: T K2 / M is about 4, the wrist chatters. At 0.2 ms it is
  // 0.86 and the same task converges.
  const fs::path task_path = panda_gain_task("200", "20");
  const RunResult chatter =
      run_natmo({"run", task_path.string(), "--duration", "2"});
  const RunResult fine =
      run_natmo({"run", task_path.string(), "--duration", "2",
                 "--control-period", "0.0002", "--dt", "0.0002"});
  fs::remove(task_path);
  INFO("stderr (1 ms): " << chatter.err);
  CHECK(chatter.status == 1);  // the chattering wrist never settles
  CHECK_THAT(
      chatter.err,
      Catch::Contains(
          ":5:3: warning: the damping is too high for a 1 ms control period"));
  CHECK_THAT(chatter.err, Catch::Contains("joint 6 (panda_joint7)"));
  INFO("stderr (0.2 ms): " << fine.err);
  CHECK(fine.status == 0);
  CHECK(fine.err.find("damping is too high") == std::string::npos);
}

TEST_CASE("run warns when the stiffness is too high for the damping", "[cli]") {
  // The sampled loop of each joint is stable only while K1 T / 2 < K2:
  // 1e5 x 1e-3 / 2 = 50 against a damping of 8. Stiffness 5000 (2.5 < 8)
  // gets no warning.
  const fs::path stiff = panda_gain_task("1e5", "8"),
                 moderate = panda_gain_task("5000", "8");
  const RunResult grows = run_natmo({"run", stiff.string(), "--duration", "1"});
  const RunResult fine =
      run_natmo({"run", moderate.string(), "--duration", "1"});
  fs::remove(stiff);
  fs::remove(moderate);
  INFO("stderr (1e5): " << grows.err);
  CHECK_THAT(
      grows.err,
      Catch::Contains(
          ":4:3: warning: the goal stiffness is too high for its damping at a 1 ms control period"));
  CHECK_THAT(grows.err,
             Catch::Contains("K1 T / 2 = 50 is above its damping 8"));
  INFO("stderr (5000): " << fine.err);
  CHECK(fine.err.find("too high") == std::string::npos);
}

namespace {

// The summary.json that `natmo run FILE --out DIR` writes.
Json run_summary(const std::string& file) {
  const fs::path out = temp_path("_run");
  const RunResult run =
      run_natmo({"run", file, "--quiet", "--out", out.string()});
  INFO("natmo run " << file << ": " << run.err);
  CHECK(run.status == 0);
  const Json summary = Json::parse(natmo_test::read_text(out / "summary.json"));
  fs::remove_all(out);
  return summary;
}

}  // namespace

TEST_CASE("run takes the IR that compile --emit json writes", "[cli]") {
  const std::string task = NATMO_SOURCE_DIR "/tasks/panda_reach.natmo";
  const RunResult compiled = run_natmo({"compile", task, "--emit", "json"});
  INFO("compile: " << compiled.err);
  REQUIRE(compiled.status == 0);
  const fs::path ir_path = temp_path(".ir.json");
  std::ofstream(ir_path) << compiled.out;

  const Json direct = run_summary(task);
  const Json from_ir = run_summary(ir_path.string());
  fs::remove(ir_path);
  CHECK(direct["status"] == "converged");
  CHECK(from_ir["status"] == direct["status"]);
  CHECK(from_ir["robot"] == direct["robot"]);
  REQUIRE(direct["final_errors"].size() == 2);
  CHECK(from_ir["final_errors"] == direct["final_errors"]);
  CHECK(from_ir["end_time"] == direct["end_time"]);
  CHECK(from_ir["final_q"] == direct["final_q"]);
}

TEST_CASE("run reports an IR file it cannot use with status 2", "[cli]") {
  SECTION("not JSON") {
    const fs::path path = temp_path(".json");
    std::ofstream(path) << "{ \"robot\": ";
    const RunResult run = run_natmo({"run", path.string()});
    fs::remove(path);
    CHECK(run.status == 2);
    CHECK(run.out.empty());
    CHECK_THAT(run.err,
               Catch::StartsWith("natmo: error: '" + path.string() + "': "));
  }
  SECTION("JSON that is not valid IR") {
    const RunResult compiled =
        run_natmo({"compile", NATMO_SOURCE_DIR "/tasks/panda_reach.natmo",
                   "--emit", "json"});
    REQUIRE(compiled.status == 0);
    Json ir = Json::parse(compiled.out);
    ir["robot"]["dof"] = 3;  // the task's start and gains have 7 entries
    const fs::path path = temp_path(".json");
    std::ofstream(path) << ir.dump();
    const RunResult run = run_natmo({"run", path.string()});
    fs::remove(path);
    CHECK(run.status == 2);
    CHECK(run.out.empty());
    CHECK_THAT(
        run.err,
        Catch::StartsWith(
            "natmo: error: '" + path.string() +
            "' is not a valid natmo IR: task reach: start has 7 entries, the robot 3 joints"));
  }
  SECTION("no such file") {
    const RunResult run = run_natmo({"run", "no_such_task.ir.json"});
    CHECK(run.status == 2);
    CHECK(
        run.err ==
        "natmo: error: cannot read 'no_such_task.ir.json': No such file or directory\n");
  }
}

namespace {

// A planar 2R arm that swings around its goal with little damping: it takes
// thousands of simulated seconds (many wall seconds) to converge, so a run
// is still going when the test signals it. The caller removes the file.
fs::path endless_task() {
  const fs::path path = temp_path(".natmo");
  std::ofstream(path) << "use robot planar2r\n"
                         "task swing {\n"
                         "  start q [0, 0]\n"
                         "  goal q [0.3, -0.2] stiffness 2\n"
                         "  damping 0.01\n"
                         "  gravity compensate\n"
                         "  expect converged within 900 s\n"
                         "}\n";
  return path;
}

bool exists_nonempty(const fs::path& path) {
  std::error_code ec;
  return fs::file_size(path, ec) > 0 && !ec;
}

// natmo started with `args` (its output to `log`), sent SIGTERM once
// `ready()` holds; the wait status of its end. Polls, with timeouts far
// beyond what the steps take, so that a slow machine only waits longer.
int terminate_when(const std::vector<std::string>& args, const fs::path& log,
                   const std::function<bool()>& ready, int signal = SIGTERM) {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    std::vector<char*> argv;
    std::string exe = NATMO_EXE;
    argv.push_back(exe.data());
    std::vector<std::string> copies = args;
    for (std::string& a : copies) argv.push_back(a.data());
    argv.push_back(nullptr);
    std::FILE* out = std::fopen(log.c_str(), "w");
    if (out != nullptr) {
      dup2(fileno(out), STDOUT_FILENO);
      dup2(fileno(out), STDERR_FILENO);
    }
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  using Clock = std::chrono::steady_clock;
  int status = 0;
  auto give_up = Clock::now() + std::chrono::seconds(120);
  bool signalled = false;
  while (Clock::now() < give_up) {
    const pid_t done = waitpid(pid, &status, WNOHANG);
    if (done == pid) break;
    if (!signalled && ready()) {
      kill(pid, signal);
      signalled = true;
      give_up = Clock::now() + std::chrono::seconds(120);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (waitpid(pid, &status, WNOHANG) == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    FAIL("natmo did not end within the timeout");
  }
  INFO("natmo said: " << natmo_test::read_text(log));
  CHECK(signalled);
  fs::remove(log);
  return status;
}

}  // namespace

TEST_CASE("run ends as interrupted on SIGTERM, with whole rows and a summary",
          "[cli]") {
  const fs::path task = endless_task();
  const fs::path out = temp_path("_sigterm_run");
  const fs::path csv = out / "trajectory.csv";
  // Two lines: the header and at least one whole row have reached the file.
  const int status =
      terminate_when({"run", task.string(), "--quiet", "--duration", "1000000",
                      "--out", out.string()},
                     temp_path(".log"), [&] {
                       const std::string text = natmo_test::read_text(csv);
                       return std::count(text.begin(), text.end(), '\n') >= 2;
                     });
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  const Json summary = Json::parse(natmo_test::read_text(out / "summary.json"));
  CHECK(summary["status"] == "interrupted");
  const std::string text = natmo_test::read_text(csv);
  REQUIRE(!text.empty());
  CHECK(text.back() == '\n');
  std::istringstream lines(text);
  std::string line;
  std::getline(lines, line);
  const auto columns = std::count(line.begin(), line.end(), ',');
  int rows = 0;
  while (std::getline(lines, line)) {
    ++rows;
    REQUIRE(std::count(line.begin(), line.end(), ',') == columns);
  }
  CHECK(rows >= 1);
  fs::remove_all(out);
  fs::remove(task);
}

TEST_CASE("run ends as interrupted on SIGINT while it replans", "[cli]") {
  // No path exists past the post: each attempt plans for its whole minute.
  const fs::path task = temp_path(".natmo");
  std::ofstream(task)
      << "use robot planar2r\n"
         "scene post {\n"
         "  cylinder post at [0.5, 0, 0] radius 0.05 length 0.4 axis [0, 0, 1]\n"
         "}\n"
         "task through_the_post {\n"
         "  scene post\n"
         "  start q [-1.5, 0.3]\n"
         "  goal q [1.5, 0.3] stiffness 10\n"
         "  avoid scene influence 15 cm gain 0.05\n"
         "  damping 16\n"
         "  on stall replan with rrtconnect within 60 s attempts 2\n"
         "}\n";
  const fs::path out = temp_path("_replanning");
  const auto begin = std::chrono::steady_clock::now();
  // The stall comes within a fraction of a second of wall time; then the
  // planner runs.
  const int status = terminate_when(
      {"run", task.string(), "--quiet", "--out", out.string()},
      temp_path(".log"),
      [&] {
        return exists_nonempty(out / "trajectory.csv") &&
               std::chrono::steady_clock::now() - begin >
                   std::chrono::seconds(3);
      },
      SIGINT);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin)
          .count();
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK(seconds < 30.0);  // not the 120 s of planning
  const Json summary = Json::parse(natmo_test::read_text(out / "summary.json"));
  CHECK(summary["status"] == "interrupted");
  REQUIRE(summary["replans"].size() >= 1);
  CHECK(summary["replans"].back()["outcome"] == "interrupted");
  fs::remove_all(out);
  fs::remove(task);
}

TEST_CASE("test writes a whole JUnit report, or none, on SIGTERM", "[cli]") {
  const fs::path task = endless_task();
  const fs::path junit = temp_path(".xml");
  const fs::path partial = junit.string() + ".tmp";
  // Either name means the report is open, so the handlers are in place.
  const int status =
      terminate_when({"test", task.string(), "--jobs", "1", "--duration",
                      "1000000", "--junit", junit.string()},
                     temp_path(".log"),
                     [&] { return fs::exists(junit) || fs::exists(partial); });
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK_FALSE(fs::exists(partial));
  REQUIRE(exists_nonempty(junit));
  const std::string xml = natmo_test::read_text(junit);
  CHECK_THAT(xml, Catch::StartsWith("<?xml"));
  CHECK_THAT(xml, Catch::EndsWith("</testsuites>\n"));
  CHECK_THAT(xml, Catch::Contains("<skipped"));
  fs::remove(junit);
  fs::remove(task);
}

TEST_CASE("run exits 1, naming the file, when an output cannot be written",
          "[cli]") {
  const std::string task = NATMO_SOURCE_DIR "/tasks/panda_reach.natmo";
  const fs::path out = temp_path("_full");
  fs::create_directories(out);
  // /dev/full takes the open and fails every write: a full disk.
  const std::string name =
      GENERATE(std::string("trajectory.csv"), std::string("summary.json"));
  fs::create_symlink("/dev/full", out / name);
  const RunResult run =
      run_natmo({"run", task, "--quiet", "--out", out.string()});
  INFO("stderr: " << run.err);
  CHECK(run.status == 1);
  CHECK_THAT(run.err,
             Catch::Contains("cannot write '" + (out / name).string() + "'"));
  fs::remove_all(out);
}

TEST_CASE(
    "run exits 1, naming the folder and the fix, when --out cannot be used",
    "[cli]") {
  const std::string task = NATMO_SOURCE_DIR "/tasks/panda_reach.natmo";
  const fs::path file = temp_path("_not_a_folder");
  std::ofstream(file) << "a file, not a folder\n";
  for (const fs::path& out : {file, file / "sub"}) {
    const RunResult run =
        run_natmo({"run", task, "--quiet", "--out", out.string()});
    INFO("stderr: " << run.err);
    CHECK(run.status == 1);
    CHECK_THAT(
        run.err,
        Catch::Contains("--out: cannot create the folder '" + out.string() +
                        "'") &&
            Catch::Contains(
                "give --out a folder that can be created and written to"));
  }
  fs::remove(file);
  // A folder that takes no trajectory.csv (a folder of that name in it).
  const fs::path out = temp_path("_blocked");
  fs::create_directories(out / "trajectory.csv");
  const RunResult run =
      run_natmo({"run", task, "--quiet", "--out", out.string()});
  INFO("stderr: " << run.err);
  CHECK(run.status == 1);
  CHECK_THAT(run.err,
             Catch::Contains("--out: cannot write '" +
                             (out / "trajectory.csv").string() + "'") &&
                 Catch::Contains("give --out a folder that can be written to"));
  fs::remove_all(out);
}

TEST_CASE("test exits 1 when its JUnit report cannot be written", "[cli]") {
  const std::string task = NATMO_SOURCE_DIR "/tasks/panda_reach.natmo";
  const RunResult run = run_natmo({"test", task, "--junit", "/dev/full"});
  INFO("stderr: " << run.err);
  CHECK(run.status == 1);
  CHECK_THAT(run.err, Catch::Contains("cannot write '/dev/full'"));
}

TEST_CASE("run in a reused --out folder leaves no summary of a previous run",
          "[cli]") {
  const fs::path task = endless_task();
  const fs::path out = temp_path("_reused");
  fs::create_directories(out);
  std::ofstream(out / "summary.json") << "{\"task\": \"previous\"}\n";
  const fs::path csv = out / "trajectory.csv";
  // Killed outright while its trajectory grows: no summary of its own.
  const int status = terminate_when(
      {"run", task.string(), "--quiet", "--duration", "1000000", "--out",
       out.string()},
      temp_path(".log"),
      [&] {
        const std::string text = natmo_test::read_text(csv);
        return std::count(text.begin(), text.end(), '\n') >= 2;
      },
      SIGKILL);
  CHECK(WIFSIGNALED(status));
  CHECK(fs::exists(csv));
  CHECK_FALSE(fs::exists(out / "summary.json"));
  fs::remove_all(out);
  fs::remove(task);
}

namespace {

// The lines of a CSV file, split at commas.
std::vector<std::vector<std::string>> csv_rows(const fs::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream lines(natmo_test::read_text(path));
  std::string line;
  while (std::getline(lines, line)) {
    std::vector<std::string> fields;
    std::stringstream items(line);
    std::string item;
    while (std::getline(items, item, ',')) fields.push_back(item);
    rows.push_back(fields);
  }
  return rows;
}

// The data a report page carries (script#natmo-data), parsed.
Json report_data(const fs::path& page) {
  const std::string html = natmo_test::read_text(page);
  const std::string open =
      "<script type=\"application/json\" id=\"natmo-data\">";
  const auto begin = html.find(open);
  REQUIRE(begin != std::string::npos);
  const auto end = html.find("</script>", begin);
  REQUIRE(end != std::string::npos);
  return Json::parse(
      html.substr(begin + open.size(), end - begin - open.size()));
}

fs::path reach_task_2r() {
  const fs::path path = temp_path(".natmo");
  std::ofstream(path) << "use robot planar2r\n"
                         "task reach {\n"
                         "  start q [0.2, 0.4]\n"
                         "  goal q [0.5, -0.3] stiffness 20\n"
                         "  damping 8\n"
                         "  gravity compensate\n"
                         "}\n";
  return path;
}

bool built_with_report() {
  const RunResult probe = run_natmo({"report", "/nonexistent"});
  if (probe.status == 1 &&
      probe.err.find("built without the HTML report") != std::string::npos) {
    WARN("natmo was built without the HTML report: its checks are skipped");
    return false;
  }
  return true;
}

}  // namespace

TEST_CASE(
    "run --out names the columns with their units, logs the tip and the goal "
    "errors, and thins the rows with --log-every",
    "[cli]") {
  const fs::path task = reach_task_2r();
  const fs::path out = temp_path("_log");
  const RunResult run = run_natmo({"run", task.string(), "--quiet",
                                   "--duration", "0.2", "--out", out.string()});
  INFO("stderr: " << run.err);
  REQUIRE(run.status == 1);  // 0.2 s: not there yet
  const auto rows = csv_rows(out / "trajectory.csv");
  REQUIRE(rows.size() == 202);  // the header, t = 0 ... 0.2 s at 1 ms
  const std::vector<std::string> header = {"t [s]",
                                           "q:joint1 [rad]",
                                           "q:joint2 [rad]",
                                           "qd:joint1 [rad/s]",
                                           "qd:joint2 [rad/s]",
                                           "tau:joint1 [N m]",
                                           "tau:joint2 [N m]",
                                           "potential [J]",
                                           "kinetic [J]",
                                           "energy [J]",
                                           "mode",
                                           "term:goal_q [J]",
                                           "tip_x [m]",
                                           "tip_y [m]",
                                           "tip_z [m]",
                                           "error:goal_q [rad]"};
  CHECK(rows[0] == header);
  // The tip and the error columns against the library.
  const natmo::ArmModel model = natmo::builtin_robot("planar2r");
  natmo::ArmData data(model);
  for (std::size_t r : {std::size_t{1}, std::size_t{100}, rows.size() - 1}) {
    INFO("row " << r);
    REQUIRE(rows[r].size() == header.size());
    const Eigen::Vector2d q(std::stod(rows[r][1]), std::stod(rows[r][2]));
    natmo::forward_kinematics(model, data, q);
    const Eigen::Vector3d tip =
        natmo::frame_pose(model, data, model.tip_frame).translation();
    for (int k = 0; k < 3; ++k)
      CHECK(std::abs(std::stod(rows[r][12 + k]) - tip[k]) < 1e-12);
    CHECK(std::abs(std::stod(rows[r][15]) -
                   (q - Eigen::Vector2d(0.5, -0.3)).norm()) < 1e-12);
  }
  const Json scene = Json::parse(natmo_test::read_text(out / "scene.json"));
  CHECK(scene["robot"]["joints"].size() == 2);
  CHECK(scene["robot"]["joints"][0]["name"] == "joint1");
  CHECK(scene["goals"][0]["kind"] == "joints");

  // Every 7th control sample, and the last.
  const RunResult thin =
      run_natmo({"run", task.string(), "--quiet", "--duration", "0.2",
                 "--log-every", "7", "--out", out.string()});
  REQUIRE(thin.status == 1);
  const auto thinned = csv_rows(out / "trajectory.csv");
  CHECK(thinned.size() == 1 + 29 + 1);  // samples 0, 7, ..., 196, and 200
  CHECK(thinned[2][0] == rows[8][0]);
  CHECK(thinned.back()[0] == rows.back()[0]);
  CHECK(run_natmo({"run", task.string(), "--log-every", "0"}).status == 2);
  fs::remove_all(out);
  fs::remove(task);
}

TEST_CASE("report rebuilds a run folder's page, an older natmo's too",
          "[cli]") {
  if (!built_with_report()) return;
  const fs::path task = endless_task();  // no convergence: 4 s of rows
  const fs::path out = temp_path("_report");
  const RunResult run = run_natmo({"run", task.string(), "--quiet",
                                   "--duration", "4", "--out", out.string()});
  INFO("stderr: " << run.err);
  REQUIRE(run.status <= 1);
  REQUIRE(fs::exists(out / "report.html"));
  fs::remove(out / "report.html");
  const RunResult report = run_natmo({"report", out.string()});
  INFO("report stderr: " << report.err);
  REQUIRE(report.status == 0);
  const Json data = report_data(out / "report.html");
  const std::size_t rows = csv_rows(out / "trajectory.csv").size() - 1;
  CHECK(data["kind"] == "run");
  CHECK(data["trajectory"]["rows_logged"] == rows);
  // 4001 rows, at most 3000 frames: every 2nd row and the last.
  CHECK(data["trajectory"]["stride"] == 2);
  CHECK(data["trajectory"]["t"].size() == (rows + 1) / 2);
  CHECK(data["trajectory"]["q"].size() == 2);
  CHECK(data["trajectory"]["errors"][0]["name"] == "goal_q");
  CHECK(data["scene"]["robot"]["name"] == "planar2r");

  // An older natmo's folder: bare names, no tip or errors, no scene.json,
  // no summary.json, and a last line cut short.
  const fs::path old = temp_path("_old");
  fs::create_directories(old);
  std::ofstream(old / "trajectory.csv")
      << "t,q0,q1,qd0,qd1,tau0,tau1,potential,kinetic,energy,mode,goal\n"
         "0,0.2,0.4,0,0,1,2,0.5,0,0.5,law,0.5\n"
         "0.001,0.21,0.39,0.1,-0.1,1,2,0.4,0.1,0.5,law,0.4\n"
         "0.002,0.22,0.38,0.1,-0.1,1,2,0.3,0.2,0.5,law,0.3\n"
         "0.003,0.2";
  const RunResult old_report = run_natmo({"report", old.string()});
  INFO("old report stderr: " << old_report.err);
  REQUIRE(old_report.status == 0);
  const Json old_data = report_data(old / "report.html");
  CHECK(old_data["trajectory"]["rows_logged"] == 3);
  CHECK(old_data["trajectory"]["q"][1] == Json::array({0.4, 0.39, 0.38}));
  CHECK(old_data["trajectory"]["terms"][0]["name"] == "goal");
  CHECK(old_data["trajectory"]["tip"].is_null());
  CHECK(old_data["scene"].is_null());
  CHECK(old_data["notes"].size() == 3);  // no summary, no scene, a cut line

  // Not a run folder: bad input.
  const RunResult none = run_natmo({"report", temp_path("_none").string()});
  CHECK(none.status == 2);
  CHECK_THAT(none.err, Catch::Contains("is not a run folder"));
  fs::remove_all(old);
  fs::create_directories(old);
  const RunResult empty = run_natmo({"report", old.string()});
  CHECK(empty.status == 2);
  CHECK_THAT(empty.err, Catch::Contains("has no trajectory.csv"));
  fs::remove_all(old);
  fs::remove_all(out);
  fs::remove(task);
}

TEST_CASE("test --report indexes every case, with a replay of each failed one",
          "[cli]") {
  if (!built_with_report()) return;
  const fs::path task = temp_path(".natmo");
  std::ofstream(task) << "use robot planar2r\n"
                         "task quick {\n"
                         "  start q [0.2, 0.4]\n"
                         "  goal q [0.5, -0.3] stiffness 20\n"
                         "  damping 8\n"
                         "  gravity compensate\n"
                         "  expect converged within 3 s tolerance 0.01\n"
                         "}\n"
                         "task too_quick {\n"
                         "  start q [0.2, 0.4]\n"
                         "  goal q [0.5, -0.3] stiffness 20\n"
                         "  damping 8\n"
                         "  gravity compensate\n"
                         "  expect converged within 0.1 s tolerance 0.01\n"
                         "}\n";
  const fs::path page = temp_path(".html");
  const RunResult run =
      run_natmo({"test", task.string(), "--report", page.string()});
  INFO("stdout: " << run.out << "\nstderr: " << run.err);
  CHECK(run.status == 1);
  const Json data = report_data(page);
  CHECK(data["kind"] == "test");
  REQUIRE(data["cases"].size() == 2);
  CHECK(data["counts"]["passed"] == 1);
  CHECK(data["counts"]["failed"] == 1);
  REQUIRE(data["replays"].size() == 1);
  for (const Json& c : data["cases"]) {
    INFO(c.dump());
    CHECK(c["text"].get<std::string>().find("expect converged") == 0);
    CHECK(c["replay"] == (c["verdict"] == "FAIL" ? 0 : -1));
  }
  const Json& replay = data["replays"][0];
  CHECK(replay["summary"]["task"] == "too_quick");
  CHECK(replay["trajectory"]["t"].size() ==
        replay["trajectory"]["rows_logged"]);
  CHECK(replay["trajectory"]["t"].size() > 100);
  fs::remove(page);
  fs::remove(task);
}
