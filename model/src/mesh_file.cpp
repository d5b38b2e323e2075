// The one translation unit that includes assimp: mesh files as triangles.
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include <assimp/Importer.hpp>
#include <filesystem>

#include "natmo/model/arm_model.hpp"
#include "natmo/model/mesh.hpp"

namespace natmo {
namespace {

// Appends the triangles of `node` and its children; `parent` is the product
// of the transforms above it.
void append_node(const aiScene& scene, const aiNode& node,
                 const aiMatrix4x4& transform, const Eigen::Vector3d& scale,
                 TriangleMesh& out) {
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[m]];
    const int first = static_cast<int>(out.vertices.size());
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D p = transform * mesh.mVertices[v];
      out.vertices.emplace_back(scale.x() * p.x, scale.y() * p.y,
                                scale.z() * p.z);
    }
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines: no surface
      out.triangles.emplace_back(first + static_cast<int>(face.mIndices[0]),
                                 first + static_cast<int>(face.mIndices[1]),
                                 first + static_cast<int>(face.mIndices[2]));
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    const aiNode& child = *node.mChildren[c];
    append_node(scene, child, transform * child.mTransformation, scale, out);
  }
}

}  // namespace

TriangleMesh read_mesh_file(const std::string& path,
                            const Eigen::Vector3d& scale) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw ModelError(fmt::format(
        "mesh file '{}' does not exist or is not a file; check the path",
        path));
  }
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw ModelError(fmt::format(
        "cannot read mesh file '{}': {}; give an STL, OBJ or DAE file that assimp reads",
        path, importer.GetErrorString()));
  }
  TriangleMesh mesh;
  // The root's transform is left out: assimp puts a file's up-axis
  // conversion there, which ROS tools undo.
  append_node(*scene, *scene->mRootNode, aiMatrix4x4(), scale, mesh);
  if (mesh.triangles.empty()) {
    throw ModelError(fmt::format(
        "mesh file '{}' holds no triangles; give a mesh with a surface", path));
  }
  return mesh;
}

}  // namespace natmo
