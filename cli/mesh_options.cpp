#include "mesh_options.hpp"

#include <fmt/format.h>

#include <cmath>

#include "command.hpp"
#include "natmo/model/mesh.hpp"

namespace natmo::cli {

void add_mesh_options(CLI::App* app, MeshOptions* options) {
  app->add_option("--package-path", options->package_path,
                  "A folder searched for the ROS packages of package:// mesh "
                  "URIs (repeatable; before ROS_PACKAGE_PATH)");
  app->add_option("--sphere-tolerance", options->sphere_tolerance,
                  "How far [m] the spheres fitted to a collision mesh may "
                  "miss or overreach its surface (default 0.01)");
  app->add_option("--sphere-budget", options->sphere_budget,
                  "Spheres per collision mesh at most (default 32; the "
                  "tolerance grows until they suffice)");
  app->add_option(
      "--sphere-cache", options->sphere_cache,
      "The folder of cached sphere fits, or 'off' (default "
      "$NATMO_SPHERE_CACHE, $XDG_CACHE_HOME/natmo, ~/.cache/natmo)");
}

void apply_mesh_options(const MeshOptions& options) {
  MeshSettings settings = mesh_settings();
  settings.package_path = options.package_path;
  if (options.sphere_tolerance != 0.0) {
    if (!(options.sphere_tolerance > 0.0) ||
        !std::isfinite(options.sphere_tolerance)) {
      throw UsageError(fmt::format(
          "--sphere-tolerance {} is not a positive length; give metres, e.g. 0.005",
          options.sphere_tolerance));
    }
    settings.fit.tolerance = options.sphere_tolerance;
  }
  if (options.sphere_budget != 0) {
    if (options.sphere_budget < 1) {
      throw UsageError(fmt::format(
          "--sphere-budget {} is below 1; give the most spheres per mesh, e.g. 32",
          options.sphere_budget));
    }
    settings.fit.budget = options.sphere_budget;
  }
  if (!options.sphere_cache.empty()) settings.cache_dir = options.sphere_cache;
  set_mesh_settings(std::move(settings));
}

}  // namespace natmo::cli
