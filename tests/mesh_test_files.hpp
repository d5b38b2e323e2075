// Mesh files the tests write themselves: an ASCII STL box, an OBJ cylinder
// (a prism on a regular polygon), a COLLADA box under a translated node and
// an OBJ icosphere, and ROS-style description folders that use them.
#pragma once

#include <fmt/format.h>
#include <unistd.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace natmo_test {

struct Soup {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
};

// A box of full edges `size` about the origin.
inline Soup box_soup(const Eigen::Vector3d& size) {
  Soup s;
  for (int i = 0; i < 8; ++i) {
    s.vertices.emplace_back((i & 1 ? 0.5 : -0.5) * size.x(),
                            (i & 2 ? 0.5 : -0.5) * size.y(),
                            (i & 4 ? 0.5 : -0.5) * size.z());
  }
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  for (const auto& q : quads) {
    s.triangles.push_back({q[0], q[1], q[2]});
    s.triangles.push_back({q[0], q[2], q[3]});
  }
  return s;
}

// A prism on a regular `sides`-gon of circumradius `radius`, along z.
inline Soup cylinder_soup(double radius, double length, int sides) {
  Soup s;
  for (int k = 0; k < sides; ++k) {
    const double a = 2.0 * M_PI * k / sides;
    s.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a),
                            -0.5 * length);
    s.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a),
                            0.5 * length);
  }
  const int bottom = static_cast<int>(s.vertices.size());
  s.vertices.emplace_back(0, 0, -0.5 * length);
  s.vertices.emplace_back(0, 0, 0.5 * length);
  for (int k = 0; k < sides; ++k) {
    const int a0 = 2 * k, a1 = 2 * k + 1;
    const int b0 = 2 * ((k + 1) % sides), b1 = b0 + 1;
    s.triangles.push_back({a0, b0, b1});
    s.triangles.push_back({a0, b1, a1});
    s.triangles.push_back({bottom, b0, a0});
    s.triangles.push_back({bottom + 1, a1, b1});
  }
  return s;
}

// A unit icosphere, `levels` times subdivided.
inline Soup icosphere_soup(int levels) {
  Soup s;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  const double v[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                           {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                           {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& p : v)
    s.vertices.push_back(Eigen::Vector3d(p[0], p[1], p[2]).normalized());
  s.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::vector<std::array<int, 3>> finer;
    auto middle = [&](int a, int b) {
      s.vertices.push_back((s.vertices[a] + s.vertices[b]).normalized());
      return static_cast<int>(s.vertices.size()) - 1;
    };
    for (const auto& tri : s.triangles) {
      const int ab = middle(tri[0], tri[1]), bc = middle(tri[1], tri[2]),
                ca = middle(tri[2], tri[0]);
      finer.push_back({tri[0], ab, ca});
      finer.push_back({tri[1], bc, ab});
      finer.push_back({tri[2], ca, bc});
      finer.push_back({ab, bc, ca});
    }
    s.triangles = std::move(finer);
  }
  return s;
}

inline void write_stl(const std::filesystem::path& path, const Soup& s) {
  std::ofstream out(path);
  out << "solid box\n";
  for (const auto& t : s.triangles) {
    out << " facet normal 0 0 0\n  outer loop\n";
    for (int k : t) {
      const Eigen::Vector3d& p = s.vertices[k];
      out << fmt::format("   vertex {} {} {}\n", p.x(), p.y(), p.z());
    }
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid box\n";
}

inline void write_obj(const std::filesystem::path& path, const Soup& s) {
  std::ofstream out(path);
  for (const Eigen::Vector3d& p : s.vertices)
    out << fmt::format("v {} {} {}\n", p.x(), p.y(), p.z());
  for (const auto& t : s.triangles)
    out << fmt::format("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
}

// COLLADA, Z up, with the geometry under a node translated by `offset`.
inline void write_dae(const std::filesystem::path& path, const Soup& s,
                      const Eigen::Vector3d& offset) {
  std::string positions, indices;
  for (const Eigen::Vector3d& p : s.vertices)
    positions += fmt::format("{} {} {} ", p.x(), p.y(), p.z());
  for (const auto& t : s.triangles)
    indices += fmt::format("{} {} {} ", t[0], t[1], t[2]);
  std::ofstream(path) << fmt::format(
      R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="part-mesh" name="part">
      <mesh>
        <source id="part-positions">
          <float_array id="part-positions-array" count="{}">{}</float_array>
          <technique_common>
            <accessor source="#part-positions-array" count="{}" stride="3">
              <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
            </accessor>
          </technique_common>
        </source>
        <vertices id="part-vertices"><input semantic="POSITION" source="#part-positions"/></vertices>
        <triangles count="{}"><input semantic="VERTEX" source="#part-vertices" offset="0"/><p>{}</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="Scene" name="Scene">
      <node id="part" name="part" type="NODE">
        <matrix sid="transform">1 0 0 {} 0 1 0 {} 0 0 1 {} 0 0 0 1</matrix>
        <instance_geometry url="#part-mesh"/>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
)",
      3 * s.vertices.size(), positions, s.vertices.size(), s.triangles.size(),
      indices, offset.x(), offset.y(), offset.z());
}

// A fresh, empty folder under the system's temporary folder.
inline std::filesystem::path temp_folder(const std::string& name) {
  static int counter = 0;
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() /
      fmt::format("natmo_test_mesh_{}_{}_{}", getpid(), counter++, name);
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  return folder;
}

inline void write_package_xml(const std::filesystem::path& folder,
                              const std::string& name) {
  std::filesystem::create_directories(folder);
  std::ofstream(folder / "package.xml")
      << "<?xml version=\"1.0\"?>\n<package format=\"3\">\n  <name>" << name
      << "</name>\n  <version>0.0.1</version>\n</package>\n";
}

}  // namespace natmo_test
