// Mesh robots through the natmo command: inspect --spheres and --write-urdf
// on a ROS-style description the test writes, and a Panda whose collision
// spheres are given as meshes (an icosphere, scaled) keeping clear of a box
// under `avoid` as the built-in Panda does, and not without it.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "mesh_test_files.hpp"
#include "natmo/model/robots.hpp"
#include "natmo_process.hpp"

namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;
using natmo_test::run_natmo;

using natmo_test::temp_folder;

// The built-in Panda with each collision sphere of radius R written as the
// unit icosphere mesh scaled by R (package://pandalike/meshes/ball.obj).
fs::path write_mesh_panda(const fs::path& root) {
  const fs::path package = root / "pandalike";
  natmo_test::write_package_xml(package, "pandalike");
  fs::create_directories(package / "urdf");
  fs::create_directories(package / "meshes");
  natmo_test::write_obj(package / "meshes" / "ball.obj",
                        natmo_test::icosphere_soup(2));
  const std::string urdf = std::regex_replace(
      natmo::builtin_robot_urdf("panda"),
      std::regex("<sphere radius=\"([0-9.]+)\"/>"),
      "<mesh filename=\"package://pandalike/meshes/ball.obj\" scale=\"$1 $1 $1\"/>");
  REQUIRE(urdf.find("<sphere") == std::string::npos);
  std::ofstream(package / "urdf" / "panda.urdf") << urdf;
  return package / "urdf" / "panda.urdf";
}

// The hand is sent 10 cm into a table box: `avoid` keeps
// every collision sphere off the box.
std::string table_task(const std::string& robot, bool avoid) {
  return fmt::format(
      "use robot {}\n"
      "scene table {{\n"
      "  box top at [0.5, 0, 0.05] size [0.4, 0.4, 0.1]\n"
      "}}\n"
      "task reach_the_table {{\n"
      "  scene table\n"
      "  start q [0, -45 deg, 0, -135 deg, 0, 90 deg, 45 deg]\n"
      "  goal tip at [0.5, 0, 0] stiffness diag(200, 200, 200)\n"
      "{}"
      "  limits margin 10 deg gain 0.5\n"
      "  damping diag(20, 30, 20, 15, 8, 8, 3)\n"
      "  gravity compensate\n"
      "  on limit govern\n"
      "  expect no collision\n"
      "}}\n",
      robot, avoid ? "  avoid scene influence 6 cm gain 0.002\n" : "");
}

TEST_CASE("inspect --spheres and --write-urdf on a ROS-style description",
          "[mesh][cli]") {
  const fs::path root = temp_folder("inspect");
  const fs::path urdf = write_mesh_panda(root);
  const std::vector<std::string> mesh_options = {
      "--package-path",          root.string(),     "--sphere-cache",
      (root / "cache").string(), "--sphere-budget", "8"};
  std::vector<std::string> args = {"inspect", urdf.string(), "--spheres",
                                   "--json"};
  args.insert(args.end(), mesh_options.begin(), mesh_options.end());
  const auto shown = run_natmo(args);
  REQUIRE(shown.status == 0);
  const Json json = Json::parse(shown.out);
  CHECK(json["robot"] == "panda");
  REQUIRE(json["meshes"].size() >= 50);  // one per sphere of the built-in
  for (const Json& mesh : json["meshes"]) {
    CHECK(mesh["mesh"] == "package://pandalike/meshes/ball.obj");
    CHECK(mesh["spheres"].size() >= 1);
    CHECK(mesh["spheres"].size() <= 8);
    CHECK(mesh["tolerance"].get<double>() >= 0.01);
  }

  const fs::path written = root / "spheres.urdf";
  args = {"inspect", urdf.string(), "--write-urdf", written.string()};
  args.insert(args.end(), mesh_options.begin(), mesh_options.end());
  REQUIRE(run_natmo(args).status == 0);
  const std::string text = natmo_test::read_text(written);
  CHECK(text.find("<mesh") == std::string::npos);
  CHECK(text.find("<sphere radius=") != std::string::npos);
  // The written spheres load as a robot of their own.
  CHECK(run_natmo({"inspect", written.string()}).status == 0);

  // A missing package: the error names it and the option.
  const auto missing = run_natmo(
      {"inspect", urdf.string(), "--spheres", "--sphere-cache", "off"});
  CHECK(missing.status == 0);  // found above the URDF's folder
  fs::rename(root / "pandalike" / "package.xml",
             root / "pandalike" / "gone.xml");
  fs::rename(root / "pandalike", root / "elsewhere");
  const auto failed = run_natmo(
      {"inspect", (root / "elsewhere" / "urdf" / "panda.urdf").string(),
       "--spheres", "--sphere-cache", "off"});
  CHECK(failed.status == 2);
  CHECK_THAT(failed.err, Catch::Contains("no ROS package 'pandalike'"));
  CHECK_THAT(failed.err, Catch::Contains("--package-path"));
  fs::remove_all(root);
}

TEST_CASE("a Panda with mesh links keeps clear of a box under avoid",
          "[mesh][cli]") {
  const fs::path root = temp_folder("avoid");
  const fs::path urdf = write_mesh_panda(root);
  const std::string cache = (root / "cache").string();
  auto test_task = [&](const std::string& robot, bool avoid) {
    const fs::path task = root / fmt::format("task_{}.natmo", avoid);
    std::ofstream(task) << table_task(robot, avoid);
    return run_natmo(
        {"test", task.string(), "--duration", "4", "--sphere-cache", cache});
  };
  const auto builtin = test_task("panda", true);
  INFO(builtin.out << builtin.err);
  CHECK(builtin.status == 0);
  // Appended, not "\"" + ... + "\"": GCC 12 warns (-Wrestrict) on that
  // concatenation, a false positive.
  std::string mesh_robot = "\"";
  mesh_robot.append(urdf.string()).append("\"");
  const auto meshes = test_task(mesh_robot, true);
  INFO(meshes.out << meshes.err);
  CHECK(meshes.status == 0);
  // Without `avoid` the hand goes into the box: the expectation fails.
  const auto without = test_task(mesh_robot, false);
  INFO(without.out << without.err);
  CHECK(without.status == 1);
  fs::remove_all(root);
}

}  // namespace
