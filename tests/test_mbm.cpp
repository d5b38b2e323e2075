// The MotionBenchMaker reader (natmo::mbm, bench/mbm) and `natmo bench mbm` on
// natmo's own small problem set, tests/data/mbm_mini (the real benchmark
// data is not part of the repository and not used here).
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/mbm/mbm_problem.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/planning/planning.hpp"
#include "natmo_process.hpp"

namespace {

namespace fs = std::filesystem;
using natmo::MbmError;

const fs::path kMini = fs::path(NATMO_SOURCE_DIR) / "tests/data/mbm_mini";

// A fresh folder under the system's temporary directory.
fs::path temp_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       fmt::format("natmo_test_mbm_{}_{}", getpid(), name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  REQUIRE(out.good());
}

using Run = natmo_test::NatmoRun;
using natmo_test::read_text;
using natmo_test::run_natmo;

std::string request_yaml(const std::vector<std::string>& start_names,
                         const std::vector<double>& start,
                         const std::vector<std::string>& goal_names,
                         const std::vector<double>& goal) {
  std::string text = "start_state:\n  joint_state:\n    name: [";
  for (std::size_t i = 0; i < start_names.size(); ++i)
    text += (i ? ", " : "") + start_names[i];
  text += "]\n    position: [";
  for (std::size_t i = 0; i < start.size(); ++i)
    text += fmt::format("{}{:.17g}", i ? ", " : "", start[i]);
  text += "]\ngoal_constraints:\n  - joint_constraints:\n";
  for (std::size_t i = 0; i < goal_names.size(); ++i) {
    text += fmt::format("      - joint_name: {}\n        position: {:.17g}\n",
                        goal_names[i], goal[i]);
  }
  return text;
}

TEST_CASE("mbm: request values come back in the model's joint order", "[mbm]") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  std::vector<std::string> names;
  for (const natmo::Joint& joint : model.joints) names.push_back(joint.name);
  names.push_back("panda_finger_joint1");
  names.push_back("panda_finger_joint2");
  const fs::path dir = temp_dir("order");
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> value(-2.5, 2.5);
  for (int trial = 0; trial < 20; ++trial) {
    // Shuffled order in the file; the reader must undo it.
    std::vector<std::string> start_names = names,
                             goal_names(names.begin(), names.begin() + 7);
    std::shuffle(start_names.begin(), start_names.end(), rng);
    std::shuffle(goal_names.begin(), goal_names.end(), rng);
    std::vector<double> start, goal;
    for (std::size_t i = 0; i < start_names.size(); ++i)
      start.push_back(value(rng));
    for (std::size_t i = 0; i < goal_names.size(); ++i)
      goal.push_back(value(rng));
    const fs::path path = dir / "request0001.yaml";
    write(path, request_yaml(start_names, start, goal_names, goal));

    const natmo::MbmRequest request = natmo::read_mbm_request(path.string());
    CHECK(request.start.size() == 9);
    CHECK(request.goal.size() == 7);
    const Eigen::VectorXd q_start =
        natmo::mbm_joint_vector(model, request.start, "start", path.string());
    const Eigen::VectorXd q_goal =
        natmo::mbm_joint_vector(model, request.goal, "goal", path.string());
    REQUIRE(q_start.size() == model.dof());
    for (int j = 0; j < model.dof(); ++j) {
      const std::string& joint = model.joints[j].name;
      const auto s = std::find(start_names.begin(), start_names.end(), joint);
      const auto g = std::find(goal_names.begin(), goal_names.end(), joint);
      CHECK(q_start[j] == Approx(start[s - start_names.begin()]).margin(1e-15));
      CHECK(q_goal[j] == Approx(goal[g - goal_names.begin()]).margin(1e-15));
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("mbm: bad requests are errors naming the file and the field",
          "[mbm]") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const fs::path dir = temp_dir("bad");
  const fs::path path = dir / "request0001.yaml";
  auto message_of = [&](const std::string& text) {
    write(path, text);
    try {
      const natmo::MbmRequest r = natmo::read_mbm_request(path.string());
      natmo::mbm_joint_vector(model, r.start, "start", path.string());
      natmo::mbm_joint_vector(model, r.goal, "goal", path.string());
    } catch (const MbmError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::vector<std::string> six = {"panda_joint1", "panda_joint2",
                                        "panda_joint3", "panda_joint4",
                                        "panda_joint5", "panda_joint6"};
  std::vector<std::string> seven = six;
  seven.push_back("panda_joint7");
  const std::vector<double> zeros(7, 0.0);

  std::string m = message_of("goal_constraints: []\n");
  CHECK(m.find(path.string()) != std::string::npos);
  CHECK(m.find("start_state") != std::string::npos);

  m = message_of(request_yaml(seven, zeros, seven, zeros) + "xx: [unclosed\n");
  CHECK(m.find("not valid YAML") != std::string::npos);

  m = message_of(request_yaml(six, {0, 0, 0, 0, 0, 0}, seven, zeros));
  CHECK(m.find("the start gives no value for joint 'panda_joint7'") !=
        std::string::npos);

  m = message_of(request_yaml(seven, zeros, six, {0, 0, 0, 0, 0, 0}));
  CHECK(m.find("the goal gives no value for joint 'panda_joint7'") !=
        std::string::npos);

  std::string text = request_yaml(seven, zeros, seven, zeros);
  text.replace(text.find("position: 0"), 11, "position: left");
  m = message_of(text);
  CHECK(
      m.find(
          "goal_constraints[0].joint_constraints[0].position is not a number") !=
      std::string::npos);

  m = message_of(
      "start_state:\n  joint_state:\n    name: [a, b]\n    position: [1]\n"
      "goal_constraints: []\n");
  CHECK(m.find("same length") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("mbm: problems are found per family, sorted, limited and filtered",
          "[mbm]") {
  using natmo::find_mbm_problems;
  using natmo::MbmSelection;
  const std::vector<natmo::MbmProblemFiles> all =
      find_mbm_problems(kMini.string(), {});
  REQUIRE(all.size() == 3);
  for (std::size_t i = 0; i < all.size(); ++i) {
    CHECK(all[i].family == "mini_panda");
    CHECK(all[i].number == static_cast<int>(i) + 1);
    CHECK(fs::path(all[i].scene).filename() ==
          fmt::format("scene{:04d}.yaml", i + 1));
    CHECK(fs::is_regular_file(all[i].request));
  }
  CHECK(all[1].id() == "mini_panda/0002");

  MbmSelection two;
  two.limit = 2;
  CHECK(find_mbm_problems(kMini.string(), two).size() == 2);
  // A family's own folder works as well.
  CHECK(find_mbm_problems((kMini / "mini_panda").string(), {}).size() == 3);

  MbmSelection unknown;
  unknown.families = {"kitchen"};
  CHECK_THROWS_WITH(
      find_mbm_problems(kMini.string(), unknown),
      Catch::Contains("no family 'kitchen'") && Catch::Contains("mini_panda"));
  CHECK_THROWS_WITH(find_mbm_problems((kMini / "nowhere").string(), {}),
                    Catch::Contains("is not a folder"));

  // A request without its scene, and a folder without problems.
  const fs::path dir = temp_dir("find");
  CHECK_THROWS_WITH(find_mbm_problems(dir.string(), {}),
                    Catch::Contains("holds no MotionBenchMaker problem"));
  write(dir / "request0007.yaml", "start_state: {}\n");
  CHECK_THROWS_WITH(find_mbm_problems(dir.string(), {}),
                    Catch::Contains("no scene file 'scene0007.yaml'"));
  fs::remove_all(dir);
}

// The mini problems are proper ones: the scene reads as two boxes and a
// cylinder, and every start and goal is valid for the panda's spheres.
TEST_CASE("mbm: the mini problems compile and their states are valid",
          "[mbm]") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  for (const natmo::MbmProblemFiles& p :
       natmo::find_mbm_problems(kMini.string(), {})) {
    INFO(p.id());
    const std::string text =
        fmt::format("use robot panda\nscene s from \"{}\"\n", p.scene);
    auto c = natmo::compiler::load_string("mini.natmo", text);
    natmo::compiler::check_if_parsed(*c);
    INFO(c->diags.render());
    REQUIRE_FALSE(c->diags.has_errors());
    const natmo::ir::Program program = natmo::compiler::lower(*c);
    REQUIRE(program.scenes.size() == 1);
    const std::vector<natmo::ir::SceneObject>& objects =
        program.scenes[0].objects;
    REQUIRE(objects.size() == 3);
    int boxes = 0, cylinders = 0;
    for (const natmo::ir::SceneObject& o : objects) {
      boxes += o.shape == natmo::ir::ObjectShape::kBox;
      cylinders += o.shape == natmo::ir::ObjectShape::kCylinder;
    }
    CHECK(boxes == 2);
    CHECK(cylinders == 1);

    const natmo::MbmRequest request = natmo::read_mbm_request(p.request);
    natmo::CollisionChecker checker(model, objects);
    const Eigen::VectorXd start =
        natmo::mbm_joint_vector(model, request.start, "start", p.request);
    const Eigen::VectorXd goal =
        natmo::mbm_joint_vector(model, request.goal, "goal", p.request);
    INFO(checker.first_contact(start).describe(model, &objects));
    CHECK(checker.valid(start));
    INFO(checker.first_contact(goal).describe(model, &objects));
    CHECK(checker.valid(goal));
  }
}

TEST_CASE("mbm: natmo bench mbm runs the mini problems, hybrid reaches all",
          "[mbm][cli]") {
  const fs::path dir = temp_dir("bench");
  const fs::path json_path = dir / "result.json";
  const Run run =
      run_natmo({"bench", "mbm", kMini.string(), "--mode", "potential",
                 "--mode", "hybrid", "--json", json_path.string()});
  INFO(run.out << run.err);
  REQUIRE(run.status == 0);
  CHECK(run.out.find("potential") != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(read_text(json_path));
  CHECK(j["problems"] == 3);
  CHECK(j["valid"] == 3);
  CHECK(j["invalid"] == 0);
  const nlohmann::json& p = j["modes"]["potential"];
  CHECK(p["problems"] == 3);
  CHECK(p["runs"].size() == 3);
  CHECK(p["replanned"] == 0);  // natural motion alone never plans
  // Potential mode runs the law as the theory writes it, its limits
  // reported: a soft goal without a speed profile, not governed.
  const nlohmann::json& natural = j["settings"]["potential"];
  CHECK(natural["speed"] == "none");
  CHECK(natural["on_limit"] == "report");
  CHECK(natural["influence"].get<double>() >
        j["settings"]["influence"].get<double>());
  for (const nlohmann::json& r : p["runs"]) {
    INFO(r.dump());
    CHECK(r["collisions"] == 0);
    CHECK(r["acceleration_ratio"].get<double>() > 0.0);  // measured
  }
  const nlohmann::json& m = j["modes"]["hybrid"];
  CHECK(m["problems"] == 3);
  REQUIRE(m["runs"].size() == 3);
  // Hybrid reaches every goal, replanning where natural motion stalls (in
  // 0001 the soft goal pull meets the barrier of the shelf), and the arm
  // really travels (at least the straight-line distance in joint space).
  CHECK(m["successes"] == 3);
  CHECK(m["successes"].get<int>() > p["successes"].get<int>());
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  for (const nlohmann::json& r : m["runs"]) {
    INFO(r.dump());
    CHECK(r["success"] == true);
    CHECK(r["collisions"] == 0);
    CHECK(r["final_error"].get<double>() < 0.01);
    CHECK(r["time_to_goal"].get<double>() > 0.0);
    // Within every limit (`on limit govern`, the bench's default).
    for (const char* ratio :
         {"velocity_ratio", "acceleration_ratio", "effort_ratio"}) {
      INFO(ratio);
      CHECK(r[ratio].get<double>() > 0.0);
      CHECK(r[ratio].get<double>() <= 1.0);
    }
    const auto files = natmo::find_mbm_problems(kMini.string(), {});
    const auto it =
        std::find_if(files.begin(), files.end(),
                     [&](const auto& f) { return f.id() == r["problem"]; });
    REQUIRE(it != files.end());
    const auto request = natmo::read_mbm_request(it->request);
    const double straight =
        (natmo::mbm_joint_vector(model, request.goal, "goal", "") -
         natmo::mbm_joint_vector(model, request.start, "start", ""))
            .norm();
    CHECK(r["path_length"].get<double>() >= straight - 0.01);
  }
  fs::remove_all(dir);
}

TEST_CASE("mbm: natmo bench mbm rejects bad options with a message",
          "[mbm][cli]") {
  Run run = run_natmo({"bench", "mbm", kMini.string(), "--mode", "fastest"});
  CHECK(run.status == 2);
  CHECK(
      run.err.find("--mode: 'fastest' is not one of potential, hybrid, plan") !=
      std::string::npos);
  run = run_natmo({"bench", "mbm", kMini.string(), "--family", "kitchen"});
  CHECK(run.status == 2);
  CHECK(run.err.find("no family 'kitchen'") != std::string::npos);
  run =
      run_natmo({"bench", "mbm", kMini.string(), "--potential-speed", "fast"});
  CHECK(run.status == 2);
  CHECK(run.err.find("--potential-speed: 'fast' is not limits, none or a "
                     "positive speed in rad/s") != std::string::npos);
  run = run_natmo({"bench", "mbm", kMini.string(), "--speed", "-1"});
  CHECK(run.status == 2);
  CHECK(run.err.find("--speed: '-1'") != std::string::npos);
  run = run_natmo({"bench", "mbm", "/nonexistent/folder"});
  CHECK(run.status == 2);
  CHECK(run.err.find("is not a folder") != std::string::npos);
}

TEST_CASE("mbm: a task file --write-tasks cannot write fails the bench",
          "[mbm][cli]") {
  const fs::path dir = temp_dir("write_tasks");
  // A folder where the second problem's task file goes: no file can be
  // opened there, as root too.
  fs::create_directories(dir / "mini_panda_0002.natmo");
  const Run run =
      run_natmo({"bench", "mbm", kMini.string(), "--mode", "potential",
                 "--quiet", "--json", (dir / "result.json").string(),
                 "--write-tasks", dir.string()});
  INFO(run.out << run.err);
  CHECK(run.status == 1);
  CHECK(run.err.find("--write-tasks: 1 of 3 task files were not written: "
                     "cannot write '" +
                     (dir / "mini_panda_0002.natmo").string() + "'") !=
        std::string::npos);
  // The others and the results are written.
  CHECK(fs::is_regular_file(dir / "mini_panda_0001.natmo"));
  CHECK(fs::is_regular_file(dir / "mini_panda_0003.natmo"));
  CHECK(fs::is_regular_file(dir / "result.json"));
  // An --out folder that cannot be created is a failed run, not bad usage.
  const Run blocked =
      run_natmo({"bench", "mbm", kMini.string(), "--quiet", "--out",
                 (dir / "result.json" / "sub").string()});
  CHECK(blocked.status == 1);
  CHECK(blocked.err.find("--out: cannot create the folder") !=
        std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
