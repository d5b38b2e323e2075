// One compilation: the source files (a main file and what it imports), their
// syntax trees, the diagnostics, and what the semantic checks resolved (the
// robot model, the scenes and tasks by name). The lowering reads it.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "natmo/compiler/ast.hpp"
#include "natmo/compiler/diagnostic.hpp"
#include "natmo/compiler/scene_yaml.hpp"
#include "natmo/compiler/source.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/robots.hpp"

namespace natmo::compiler {

struct Compilation {
  Compilation() : diags(sources) {}
  Compilation(const Compilation&) = delete;
  Compilation& operator=(const Compilation&) = delete;

  SourceManager sources;
  DiagnosticEngine diags;
  // The main file first, then imported files in the order first imported.
  std::vector<ast::File> files;

  // ---- Filled by the driver's resolve step (resolve_inputs, driver.hpp) ----
  bool inputs_resolved = false;
  // The first `use robot` of the files (the checks report the others).
  const ast::UseRobot* use_robot = nullptr;
  // What that `use robot` loaded when it names a built-in robot or a URDF
  // file; empty for a `robot` block (the checks build it) or an unknown name.
  struct LoadedRobot {
    std::string source;  // built-in name, or the URDF path as opened
    std::shared_ptr<const ArmModel> arm;  // without the tip; null on error
    std::string error;                    // why it did not load
    // With `tip`, loaded when `arm` has that frame.
    std::shared_ptr<const ArmModel> arm_at_tip;
    std::string tip_error;
  };
  std::optional<LoadedRobot> loaded_robot;
  // What each `scene NAME from "file"` read (its objects are in the scene).
  std::map<const ast::SceneDecl*, SceneYamlResult> scene_files;

  // ---- Filled by check() (sema.hpp) ----
  bool checked = false;
  // The robot: null when none is selected or it failed to load.
  std::shared_ptr<const ArmModel> arm;
  const ast::RobotDecl* robot_decl = nullptr;  // when a `robot` block is used
  std::optional<DhTable> dh_table;  // that block's table, SI (for the IR)
  std::string robot_name;           // as written in `use robot`
  std::string robot_source;         // built-in name, or the URDF path as opened
  // `use robot ... at [..] rpy [..]`: the base in the world frame (`arm` is
  // already placed there: natmo::set_base_pose).
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();
  std::vector<const ast::SceneDecl*> scenes;  // every scene, in file order
  std::vector<const ast::TaskDecl*> tasks;    // every task, in file order
  std::vector<const ast::SequenceDecl*> sequences;  // every sequence

  const ast::SceneDecl* find_scene(const std::string& name) const;
  const ast::TaskDecl* find_task(const std::string& name) const;
  std::vector<std::string> task_names() const;
};

}  // namespace natmo::compiler
