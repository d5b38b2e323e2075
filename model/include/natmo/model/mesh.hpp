// Collision meshes: reading them (assimp, in mesh_file.cpp only), finding
// them as ROS does (package://, file:// and relative paths), and the spheres
// fitted to them, cached on disk by the mesh's content hash.
//
// The fit (fit_spheres) covers a mesh's surface with few spheres:
//  1. Surface samples: every vertex, plus, on each triangle whose longest
//     edge e exceeds sqrt(3) d (d = tolerance / 4), the points of its
//     uniform subdivision into n^2 triangles (n = ceil(e / (sqrt(3) d))), so
//     that every surface point is within d of a sample.
//  2. Candidate centres: the centres of a 32-per-longest-side voxel grid
//     that lie inside the mesh (ray parity along x, y and z, at least two of
//     the three votes), and the samples themselves. A candidate at c may have
//     radius r(c) = max(0, s(c) - d) + tolerance, s(c) being its distance to
//     the nearest sample: s(c) - d is at most its distance to the surface,
//     so no point of the sphere lies farther than the tolerance outside the
//     mesh (for a sample, r = tolerance).
//  3. Greedy set cover: repeatedly the candidate covering the most
//     uncovered samples (ties: the larger radius, then the lower index),
//     first among the inside centres until none covers more, then among the
//     samples left uncovered (thin parts with no voxel centre inside),
//     until every sample is covered. Every vertex is then inside a sphere
//     and every surface point within d of one.
//  4. More spheres than the budget: the tolerance is multiplied by 1.5 and
//     the fit runs again (SphereFit::tolerance says what was reached).
// Deterministic: no random source, a fixed order everywhere.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace natmo {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;  // indices into vertices
};

// The triangles of every mesh in a file (STL, OBJ, DAE, ... whatever assimp
// reads), node transforms applied below the root (the root's own transform,
// where assimp puts a file's up-axis conversion, is not, as MoveIt does),
// each vertex multiplied by `scale` per axis. Throws ModelError naming the
// path when it cannot be read or holds no triangle.
TriangleMesh read_mesh_file(const std::string& path,
                            const Eigen::Vector3d& scale);

struct SphereFitOptions {
  double tolerance = 0.01;  // m
  int budget = 32;          // spheres per mesh at most
};

struct FittedSphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // in the mesh's frame
  double radius = 0.0;
};

struct SphereFit {
  std::vector<FittedSphere> spheres;
  double tolerance = 0.0;  // the one reached (>= the one asked for)
  int samples = 0;         // surface samples covered at that tolerance
};

// The cover described at the top. Throws ModelError for an empty mesh or
// options out of range (tolerance <= 0, budget < 1).
SphereFit fit_spheres(const TriangleMesh& mesh,
                      const SphereFitOptions& options);

// How robots' meshes are found and fitted, for the whole process: the CLI
// sets it from its options (--package-path, --sphere-tolerance,
// --sphere-budget, --sphere-cache), else the environment.
struct MeshSettings {
  // Folders searched for ROS packages (a folder with a package.xml, named by
  // its <name> or the folder's name), before ROS_PACKAGE_PATH.
  std::vector<std::string> package_path;
  SphereFitOptions fit;
  // Where fits are cached: NATMO_SPHERE_CACHE, else $XDG_CACHE_HOME/natmo,
  // else ~/.cache/natmo; "off": no cache.
  std::string cache_dir;
};
// The settings in force (defaults: the environment's).
MeshSettings mesh_settings();
void set_mesh_settings(MeshSettings settings);
std::string default_sphere_cache_dir();

// A URDF mesh filename as a file path: package://NAME/REST in the package
// NAME (found in settings.package_path, ROS_PACKAGE_PATH, or a folder above
// `urdf_folder` holding a package.xml of that name), file:///abs/path, or a
// path relative to `urdf_folder`. Throws ModelError saying what was looked
// for, where, and the fix.
std::string resolve_mesh_path(const std::string& filename,
                              const std::string& urdf_folder,
                              const MeshSettings& settings);

// The spheres of a mesh file at `scale` with settings.fit, from the cache
// when it holds them (keyed by a hash of the file's bytes, the scale and the
// options), else fitted and stored there. Throws ModelError.
SphereFit mesh_file_spheres(const std::string& path,
                            const Eigen::Vector3d& scale,
                            const MeshSettings& settings);
// The same for a mesh given as data (a scene's), keyed by its numbers.
SphereFit mesh_spheres(const TriangleMesh& mesh, const MeshSettings& settings);

// 64-bit FNV-1a, the cache's key hash.
std::uint64_t fnv1a(const void* data, std::size_t size,
                    std::uint64_t seed = 1469598103934665603ull);

}  // namespace natmo
