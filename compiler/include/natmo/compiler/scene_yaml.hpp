// Reads the collision objects of a MoveIt planning-scene YAML file
// (world.collision_objects: primitives box/sphere/cylinder with
// primitive_poses) into scene objects, in metres and radians.
#pragma once

#include <string>
#include <vector>

#include "natmo/compiler/ast.hpp"

namespace natmo::compiler {

struct SceneYamlResult {
  std::vector<ast::Shape> objects;
  std::string error;  // empty on success
};

// `range` becomes every object's source range (the `from "..."` string).
SceneYamlResult read_scene_yaml(const std::string& path,
                                const ast::SourceRange& range);

}  // namespace natmo::compiler
