// The sphere fit of a collision mesh (natmo/model/mesh.hpp) on a
// 50,000-triangle mesh, and loading the same fit from the cache. The
// issue's targets: the fit under 1 s, the cached load under 10 ms.
//
// The mesh is generated here and written as a binary STL to a fresh folder
// under the system's temporary folder: a closed latitude-longitude
// ellipsoid of 30 x 12.5 x 10 cm (a link-sized body) with 50,000 triangles.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "bench_reporter.hpp"
#include "natmo/model/mesh.hpp"

namespace {

namespace fs = std::filesystem;

// A closed latitude-longitude ellipsoid of 2 x rings x (segments) triangles
// less the pole fans' degenerate halves: rings x segments x 2 - 2 x segments.
natmo::TriangleMesh ellipsoid(int rings, int segments,
                              const Eigen::Vector3d& semi_axes) {
  natmo::TriangleMesh mesh;
  mesh.vertices.push_back({0, 0, semi_axes.z()});
  for (int i = 1; i < rings; ++i) {
    const double theta = M_PI * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * M_PI * j / segments;
      mesh.vertices.push_back({semi_axes.x() * std::sin(theta) * std::cos(phi),
                               semi_axes.y() * std::sin(theta) * std::sin(phi),
                               semi_axes.z() * std::cos(theta)});
    }
  }
  mesh.vertices.push_back({0, 0, -semi_axes.z()});
  const int south = static_cast<int>(mesh.vertices.size()) - 1;
  auto at = [&](int ring, int j) {
    return 1 + (ring - 1) * segments + (j % segments);
  };
  for (int j = 0; j < segments; ++j) {
    mesh.triangles.emplace_back(0, at(1, j), at(1, j + 1));
    mesh.triangles.emplace_back(south, at(rings - 1, j + 1), at(rings - 1, j));
  }
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      mesh.triangles.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      mesh.triangles.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  return mesh;
}

void write_binary_stl(const fs::path& path, const natmo::TriangleMesh& mesh) {
  std::ofstream out(path, std::ios::binary);
  char header[80] = {};
  out.write(header, sizeof header);
  const std::uint32_t count = static_cast<std::uint32_t>(mesh.triangles.size());
  out.write(reinterpret_cast<const char*>(&count), sizeof count);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    float values[12] = {};
    for (int k = 0; k < 3; ++k) {
      for (int a = 0; a < 3; ++a)
        values[3 + 3 * k + a] = static_cast<float>(mesh.vertices[t[k]][a]);
    }
    out.write(reinterpret_cast<const char*>(values), sizeof values);
    const std::uint16_t attributes = 0;
    out.write(reinterpret_cast<const char*>(&attributes), sizeof attributes);
  }
}

struct Bench {
  fs::path folder;
  fs::path stl;
  natmo::MeshSettings no_cache, cached;
};

}  // namespace

int main(int argc, char** argv) {
  if (!natmo::bench::initialize(argc, argv, 5, 0.5)) return 1;
  Bench bench;
  bench.folder = fs::temp_directory_path() /
                 ("natmo_bench_mesh_" + std::to_string(getpid()));
  fs::create_directories(bench.folder);
  bench.stl = bench.folder / "ellipsoid.stl";
  // 126 rings x 200 segments: 2 x 200 + 2 x 124 x 200 = 50,000 triangles.
  const natmo::TriangleMesh mesh =
      ellipsoid(126, 200, Eigen::Vector3d(0.15, 0.0625, 0.05));
  write_binary_stl(bench.stl, mesh);
  bench.no_cache.cache_dir = "off";
  bench.cached.cache_dir = (bench.folder / "cache").string();
  const natmo::SphereFit fit = natmo::mesh_file_spheres(
      bench.stl.string(), Eigen::Vector3d::Ones(), bench.cached);
  std::printf(
      "mesh: %zu triangles, %zu vertices; fit: %zu spheres, tolerance %.4g m (asked %.4g), %d samples\n",
      mesh.triangles.size(), mesh.vertices.size(), fit.spheres.size(),
      fit.tolerance, bench.no_cache.fit.tolerance, fit.samples);

  benchmark::RegisterBenchmark(
      "fit 50k triangles (read + fit, no cache)",
      [&](benchmark::State& state) {
        for (auto _ : state) {
          benchmark::DoNotOptimize(natmo::mesh_file_spheres(
              bench.stl.string(), Eigen::Vector3d::Ones(), bench.no_cache));
        }
      })
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("fit 50k triangles (fit only)",
                               [&](benchmark::State& state) {
                                 for (auto _ : state)
                                   benchmark::DoNotOptimize(natmo::fit_spheres(
                                       mesh, bench.no_cache.fit));
                               })
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark(
      "load 50k-triangle fit from the cache",
      [&](benchmark::State& state) {
        for (auto _ : state) {
          benchmark::DoNotOptimize(natmo::mesh_file_spheres(
              bench.stl.string(), Eigen::Vector3d::Ones(), bench.cached));
        }
      })
      ->Unit(benchmark::kMillisecond);

  natmo::bench::SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  fs::remove_all(bench.folder);
  const auto fit_ms =
      reporter.median_real("fit 50k triangles (read + fit, no cache)");
  const auto load_ms =
      reporter.median_real("load 50k-triangle fit from the cache");
  if (fit_ms && load_ms) {
    std::printf(
        "targets: fit %.1f ms (< 1000: %s), cached load %.2f ms (< 10: %s)\n",
        *fit_ms, *fit_ms < 1000 ? "met" : "MISSED", *load_ms,
        *load_ms < 10 ? "met" : "MISSED");
  }
  return 0;
}
