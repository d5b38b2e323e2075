// Collision meshes: reading STL, OBJ and DAE files the test writes, the
// spheres fitted to them (every vertex inside, no sphere beyond the
// tolerance, the budget kept), their cache, and URDF meshes found through
// package:// and relative paths.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>

#include "mesh_test_files.hpp"
#include "natmo/model/mesh.hpp"
#include "natmo/model/robots.hpp"

namespace {

namespace fs = std::filesystem;
using natmo::SphereFit;
using natmo::TriangleMesh;
using natmo_test::Soup;

using natmo_test::temp_folder;

// The closest point of triangle abc to p (Ericson, Real-Time Collision
// Detection, 5.1.5).
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p,
                                    const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Signed distance to a convex mesh (negative inside), by brute force: the
// reference the fit is checked against.
double convex_signed_distance(const TriangleMesh& mesh,
                              const Eigen::Vector3d& p) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& v : mesh.vertices) centroid += v;
  centroid /= static_cast<double>(mesh.vertices.size());
  double nearest = std::numeric_limits<double>::infinity();
  bool inside = true;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]],
                          &c = mesh.vertices[t[2]];
    nearest = std::min(nearest, (closest_on_triangle(p, a, b, c) - p).norm());
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.dot(a - centroid) < 0) n = -n;
    if (n.dot(p - a) > 0) inside = false;
  }
  return inside ? -nearest : nearest;
}

double distance_to_union(const SphereFit& fit, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const natmo::FittedSphere& s : fit.spheres)
    best = std::min(best, (p - s.center).norm() - s.radius);
  return best;
}

// The three promises of the fit, on a convex mesh.
void check_fit(const TriangleMesh& mesh, const SphereFit& fit,
               const natmo::SphereFitOptions& options) {
  REQUIRE(!fit.spheres.empty());
  CHECK(static_cast<int>(fit.spheres.size()) <= options.budget);
  CHECK(fit.tolerance >= options.tolerance);
  // Every vertex inside the union.
  for (const Eigen::Vector3d& v : mesh.vertices)
    CHECK(distance_to_union(fit, v) <= 1e-12);
  // Every surface point within the tolerance of it (seeded samples).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3i& t =
        mesh.triangles[static_cast<std::size_t>(k) % mesh.triangles.size()];
    double u = unit(rng), w = unit(rng);
    if (u + w > 1) u = 1 - u, w = 1 - w;
    const Eigen::Vector3d p = mesh.vertices[t[0]] +
                              u * (mesh.vertices[t[1]] - mesh.vertices[t[0]]) +
                              w * (mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    CHECK(distance_to_union(fit, p) <= fit.tolerance + 1e-12);
  }
  // No sphere reaches farther than the tolerance beyond the mesh: its
  // centre inside at depth d, its radius at most d + tolerance.
  for (const natmo::FittedSphere& s : fit.spheres) {
    const double signed_distance = convex_signed_distance(mesh, s.center);
    CHECK(signed_distance <= 1e-12);
    CHECK(s.radius + signed_distance <= fit.tolerance + 1e-9);
  }
}

TriangleMesh as_mesh(const Soup& soup) {
  TriangleMesh mesh;
  mesh.vertices = soup.vertices;
  for (const auto& t : soup.triangles)
    mesh.triangles.emplace_back(t[0], t[1], t[2]);
  return mesh;
}

TEST_CASE("STL, OBJ and DAE files read as their triangles, scaled", "[mesh]") {
  const fs::path folder = temp_folder("read");
  natmo_test::write_stl(folder / "box.stl",
                        natmo_test::box_soup({0.2, 0.1, 0.3}));
  natmo_test::write_obj(folder / "cylinder.obj",
                        natmo_test::cylinder_soup(0.05, 0.2, 24));
  natmo_test::write_dae(folder / "box.dae",
                        natmo_test::box_soup({0.1, 0.1, 0.1}),
                        {0.0, 0.0, 0.25});

  const TriangleMesh box =
      natmo::read_mesh_file((folder / "box.stl").string(), {2.0, 1.0, 1.0});
  CHECK(box.triangles.size() == 12);
  Eigen::Vector3d upper = Eigen::Vector3d::Constant(-1e9);
  for (const Eigen::Vector3d& v : box.vertices) upper = upper.cwiseMax(v);
  CHECK(upper.isApprox(Eigen::Vector3d(0.2, 0.05, 0.15), 1e-6));

  const TriangleMesh cylinder = natmo::read_mesh_file(
      (folder / "cylinder.obj").string(), Eigen::Vector3d::Ones());
  CHECK(cylinder.triangles.size() == 4 * 24);

  // The node's translation applies, the file's Z-up is kept (no rotation).
  const TriangleMesh dae = natmo::read_mesh_file((folder / "box.dae").string(),
                                                 Eigen::Vector3d::Ones());
  CHECK(dae.triangles.size() == 12);
  Eigen::Vector3d lower = Eigen::Vector3d::Constant(1e9);
  for (const Eigen::Vector3d& v : dae.vertices) lower = lower.cwiseMin(v);
  CHECK(lower.isApprox(Eigen::Vector3d(-0.05, -0.05, 0.2), 1e-6));

  std::ofstream(folder / "broken.stl") << "solid x\n facet nonsense\n";
  try {
    natmo::read_mesh_file((folder / "broken.stl").string(),
                          Eigen::Vector3d::Ones());
    FAIL("a broken STL read");
  } catch (const natmo::ModelError& e) {
    CHECK_THAT(e.what(), Catch::Contains("broken.stl"));
  }
  CHECK_THROWS_AS(natmo::read_mesh_file((folder / "absent.stl").string(),
                                        Eigen::Vector3d::Ones()),
                  natmo::ModelError);
  fs::remove_all(folder);
}

TEST_CASE(
    "fitted spheres cover a box, a cylinder and a sphere within the tolerance",
    "[mesh]") {
  const natmo::SphereFitOptions options{0.01, 32};
  for (const Soup& soup : {natmo_test::box_soup({0.12, 0.08, 0.3}),
                           natmo_test::cylinder_soup(0.05, 0.25, 24),
                           natmo_test::icosphere_soup(2)}) {
    TriangleMesh mesh = as_mesh(soup);
    if (mesh.vertices.size() > 100) {  // the unit icosphere: 6 cm
      for (Eigen::Vector3d& v : mesh.vertices) v *= 0.06;
    }
    const SphereFit fit = natmo::fit_spheres(mesh, options);
    check_fit(mesh, fit, options);
    // Deterministic: the same spheres again.
    const SphereFit again = natmo::fit_spheres(mesh, options);
    REQUIRE(again.spheres.size() == fit.spheres.size());
    for (std::size_t i = 0; i < fit.spheres.size(); ++i) {
      CHECK(again.spheres[i].center == fit.spheres[i].center);
      CHECK(again.spheres[i].radius == fit.spheres[i].radius);
    }
  }
}

TEST_CASE("a small budget grows the tolerance and keeps the promises",
          "[mesh]") {
  const natmo::SphereFitOptions options{0.004, 4};
  const TriangleMesh mesh = as_mesh(natmo_test::box_soup({0.1, 0.1, 0.4}));
  const SphereFit fit = natmo::fit_spheres(mesh, options);
  CHECK(fit.tolerance > options.tolerance);
  check_fit(mesh, fit, options);
  CHECK_THROWS_AS(natmo::fit_spheres(mesh, {0.0, 4}), natmo::ModelError);
  CHECK_THROWS_AS(natmo::fit_spheres(mesh, {0.01, 0}), natmo::ModelError);
}

TEST_CASE("fits are cached by the mesh file's content", "[mesh]") {
  const fs::path folder = temp_folder("cache");
  natmo_test::write_obj(folder / "cylinder.obj",
                        natmo_test::cylinder_soup(0.04, 0.2, 16));
  natmo::MeshSettings settings;
  settings.cache_dir = (folder / "cache").string();
  const SphereFit first = natmo::mesh_file_spheres(
      (folder / "cylinder.obj").string(), Eigen::Vector3d::Ones(), settings);
  REQUIRE(fs::exists(settings.cache_dir));
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(settings.cache_dir)) {
    (void)entry;
    ++entries;
  }
  CHECK(entries == 1);
  const SphereFit second = natmo::mesh_file_spheres(
      (folder / "cylinder.obj").string(), Eigen::Vector3d::Ones(), settings);
  REQUIRE(second.spheres.size() == first.spheres.size());
  for (std::size_t i = 0; i < first.spheres.size(); ++i) {
    CHECK(second.spheres[i].center.isApprox(first.spheres[i].center, 1e-12));
    CHECK(second.spheres[i].radius ==
          Approx(first.spheres[i].radius).epsilon(1e-12));
  }
  // Another scale is another entry.
  natmo::mesh_file_spheres((folder / "cylinder.obj").string(),
                           Eigen::Vector3d::Constant(2.0), settings);
  entries = 0;
  for (const auto& entry : fs::directory_iterator(settings.cache_dir)) {
    (void)entry;
    ++entries;
  }
  CHECK(entries == 2);
  fs::remove_all(folder);
}

// A two-joint robot in a ROS-style folder: base with an STL box by a
// relative path, link1 with an OBJ cylinder through package:// (scaled),
// link2 with a DAE box through package://.
fs::path write_testbot(const fs::path& root) {
  const fs::path package = root / "src" / "testbot_description";
  natmo_test::write_package_xml(package, "testbot_description");
  fs::create_directories(package / "urdf");
  fs::create_directories(package / "meshes");
  natmo_test::write_stl(package / "meshes" / "base.stl",
                        natmo_test::box_soup({0.2, 0.2, 0.1}));
  natmo_test::write_obj(package / "meshes" / "arm.obj",
                        natmo_test::cylinder_soup(0.5, 3.0, 16));
  natmo_test::write_dae(package / "meshes" / "hand.dae",
                        natmo_test::box_soup({0.06, 0.06, 0.06}), {0, 0, 0.03});
  const std::string inertial =
      "<inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" "
      "iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>";
  std::ofstream(package / "urdf" / "testbot.urdf") << fmt::format(
      R"(<robot name="testbot">
  <link name="base"><collision><geometry><mesh filename="../meshes/base.stl"/></geometry></collision></link>
  <link name="link1">{0}
    <collision><origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><mesh filename="package://testbot_description/meshes/arm.obj" scale="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="link2">{0}
    <collision><geometry><mesh filename="package://testbot_description/meshes/hand.dae"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="50"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="2" effort="50"/></joint>
</robot>
)",
      inertial);
  return package / "urdf" / "testbot.urdf";
}

TEST_CASE("URDF collision meshes become spheres, found as ROS finds them",
          "[mesh]") {
  const fs::path root = temp_folder("urdf");
  const fs::path urdf = write_testbot(root);
  natmo::MeshSettings saved = natmo::mesh_settings();
  natmo::MeshSettings settings = saved;
  settings.cache_dir = "off";
  settings.fit = {0.01, 16};

  SECTION("through the package path") {
    settings.package_path = {(root / "src").string()};
    natmo::set_mesh_settings(settings);
    const natmo::ArmModel model = natmo::load_urdf_file(urdf.string());
    REQUIRE(model.mesh_covers.size() == 3);
    int on_link1 = 0;
    for (const natmo::CollisionShape& shape : model.collisions) {
      CHECK(shape.kind == natmo::ShapeKind::kSphere);
      CHECK(!shape.mesh.empty());
      if (shape.link != "link1") continue;
      ++on_link1;
      // The cylinder scaled to radius 5 cm, 30 cm long, 15 cm up: every
      // centre inside it.
      const Eigen::Vector3d c = shape.origin.translation();
      CHECK(std::hypot(c.x(), c.y()) <= 0.05 + 1e-9);
      CHECK(c.z() >= -1e-9);
      CHECK(c.z() <= 0.3 + 1e-9);
    }
    CHECK(on_link1 >= 1);
    CHECK(on_link1 <= 16);
    // Written as URDF spheres, the same robot loads without a mesh.
    std::string text;
    {
      std::ifstream in(urdf);
      text.assign(std::istreambuf_iterator<char>(in), {});
    }
    const std::string spheres = natmo::urdf_with_sphere_collisions(text, model);
    CHECK(spheres.find("<mesh") == std::string::npos);
    const natmo::ArmModel kept = natmo::load_urdf_string(spheres, "kept.urdf");
    REQUIRE(kept.collisions.size() == model.collisions.size());
    CHECK(kept.mesh_covers.empty());
    for (std::size_t i = 0; i < kept.collisions.size(); ++i) {
      CHECK(kept.collisions[i].origin.translation().isApprox(
          model.collisions[i].origin.translation(), 1e-9));
    }
  }
  SECTION("through the package that holds the URDF, with no path") {
    settings.package_path.clear();
    natmo::set_mesh_settings(settings);
    const natmo::ArmModel model = natmo::load_urdf_file(urdf.string());
    CHECK(model.mesh_covers.size() == 3);
  }
  SECTION("a missing package or file is an error naming it and the fix") {
    settings.package_path = {(root / "src").string()};
    natmo::set_mesh_settings(settings);
    std::string text;
    {
      std::ifstream in(urdf);
      text.assign(std::istreambuf_iterator<char>(in), {});
    }
    const std::string unknown_package = std::regex_replace(
        text, std::regex("package://testbot_description/meshes/arm"),
        "package://nobot/meshes/arm");
    try {
      natmo::load_urdf_string(unknown_package, "nobot.urdf", "", "",
                              urdf.parent_path().string());
      FAIL("an unknown package loaded");
    } catch (const natmo::ModelError& e) {
      CHECK_THAT(e.what(), Catch::Contains("nobot.urdf: line 5: link 'link1'"));
      CHECK_THAT(e.what(), Catch::Contains("no ROS package 'nobot'"));
      CHECK_THAT(e.what(), Catch::Contains("--package-path"));
    }
    fs::remove(urdf.parent_path().parent_path() / "meshes" / "hand.dae");
    try {
      natmo::load_urdf_file(urdf.string());
      FAIL("a missing mesh loaded");
    } catch (const natmo::ModelError& e) {
      CHECK_THAT(e.what(), Catch::Contains("hand.dae"));
      CHECK_THAT(e.what(), Catch::Contains("does not exist"));
    }
  }
  natmo::set_mesh_settings(saved);
  fs::remove_all(root);
}

}  // namespace
