// The options of every command that loads robots, on how collision meshes
// are found and made into spheres (natmo::MeshSettings).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace natmo::cli {

struct MeshOptions {
  std::vector<std::string> package_path;
  double sphere_tolerance = 0.0;  // m; 0: the default
  int sphere_budget = 0;          // 0: the default
  std::string sphere_cache;       // "": the default; "off": none
};

// Adds --package-path, --sphere-tolerance, --sphere-budget and
// --sphere-cache to `app`.
void add_mesh_options(CLI::App* app, MeshOptions* options);
// Makes them the process's mesh settings; throws UsageError for a value out
// of range.
void apply_mesh_options(const MeshOptions& options);

}  // namespace natmo::cli
