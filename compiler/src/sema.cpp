// Semantic checks over the syntax trees of a compilation. Order: names and
// definitions, the robot (it decides sizes and units of joint vectors), the
// scenes, then each task. A failed check reports and the checking goes on
// with the next independent value, so that one run lists every mistake.
#include "natmo/compiler/sema.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>

#include "natmo/compiler/scene_yaml.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/broad_phase.hpp"
#include "natmo/model/geometry.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/scene_geometry.hpp"
#include "natmo/model/robots.hpp"

namespace natmo::compiler {

// The words of the IR's lists (natmo/ir/enums/*.def).
const std::vector<std::string>& known_planners() {
  static const std::vector<std::string> names = enum_names<ir::Planner>();
  return names;
}

const std::vector<std::string>& known_stall_classes() {
  static const std::vector<std::string> classes = [] {
    std::vector<std::string> names;
    // goal_reached is the classifier's "no stall" answer, not a stall.
    for (ir::StallClass k : enum_values<ir::StallClass>()) {
      if (k != ir::StallClass::kGoalReached) names.emplace_back(to_string(k));
    }
    return names;
  }();
  return classes;
}

const std::vector<std::string>& known_run_statuses() {
  static const std::vector<std::string> statuses = enum_names<ir::RunStatus>();
  return statuses;
}

const std::vector<FunctionInfo>& known_functions() {
  static const std::vector<FunctionInfo> functions = {
      {"sin", 1},  {"cos", 1}, {"tan", 1},   {"exp", 1}, {"log", 1},
      {"sqrt", 1}, {"abs", 1}, {"atan2", 2}, {"min", 2}, {"max", 2}};
  return functions;
}

const ast::SceneDecl* Compilation::find_scene(const std::string& name) const {
  for (const ast::SceneDecl* scene : scenes) {
    if (scene->name.text == name) return scene;
  }
  return nullptr;
}

const ast::TaskDecl* Compilation::find_task(const std::string& name) const {
  for (const ast::TaskDecl* task : tasks) {
    if (task->name.text == name) return task;
  }
  return nullptr;
}

std::vector<std::string> Compilation::task_names() const {
  std::vector<std::string> names;
  for (const ast::TaskDecl* task : tasks) names.push_back(task->name.text);
  return names;
}

namespace {

using ast::Dimension;
using DK = DiagnosticKind;

std::string show(const ast::Quantity& q) {
  if (q.unit == ast::Unit::kNone) return q.text;
  return q.text + " " + ast::unit_name(q.unit);
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& word : words) {
    if (!out.empty()) out += ", ";
    out += word;
  }
  return out;
}

std::string number(double value) { return fmt::format("{:.6g}", value); }

Eigen::Matrix3d rpy_matrix(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// A checked scene object in SI units, for the start-in-collision test.
struct SceneObject {
  const ast::Shape* shape = nullptr;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double bound = 0.0;  // radius of a sphere about pose's origin that holds it
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box edges
  double radius = 0.0, length = 0.0;
  Solid solid;  // the same object for the runtime's distance functions
};

// Built-in robots by (name, tip), each built once per process: building one
// parses its embedded URDF, which took about as long as checking a
// 1,000-line task file. Models are immutable once built.
std::shared_ptr<const ArmModel> cached_builtin_robot(const std::string& name,
                                                     const std::string& tip) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, std::string>,
                  std::shared_ptr<const ArmModel>>
      cache;
  const std::lock_guard<std::mutex> lock(mutex);
  std::shared_ptr<const ArmModel>& model = cache[{name, tip}];
  if (!model)
    model = std::make_shared<const ArmModel>(builtin_robot(name, tip));
  return model;
}

class Checker {
 public:
  explicit Checker(Compilation& c) : c_(c), d_(c.diags) {}

  void run() {
    collect_definitions();
    resolve_robot();
    for (ast::SceneDecl* scene : scenes_) check_scene(*scene);
    for (ast::TaskDecl* task : tasks_) check_task(*task);
    c_.checked = true;
  }

 private:
  // ---- Definitions ----

  void collect_definitions() {
    std::map<std::string, ast::SourceRange> robots, scenes, tasks;
    for (ast::File& file : c_.files) {
      for (ast::Item& item : file.items) {
        if (auto* robot = std::get_if<ast::RobotDecl>(&item)) {
          if (define(robots, "robot", robot->name))
            robot_decls_.push_back(robot);
        } else if (auto* scene = std::get_if<ast::SceneDecl>(&item)) {
          if (define(scenes, "scene", scene->name)) {
            scenes_.push_back(scene);
            c_.scenes.push_back(scene);
          }
        } else if (auto* task = std::get_if<ast::TaskDecl>(&item)) {
          if (define(tasks, "task", task->name)) {
            tasks_.push_back(task);
            c_.tasks.push_back(task);
          }
        } else if (auto* use = std::get_if<ast::UseRobot>(&item)) {
          if (c_.use_robot) {
            d_.report(DK::kMultipleRobots, use->range);
            d_.report(DK::kPreviousStatement, c_.use_robot->range, "use robot");
          } else {
            c_.use_robot = use;
          }
        }
      }
    }
  }

  bool define(std::map<std::string, ast::SourceRange>& table, const char* what,
              const ast::Name& name) {
    auto [it, inserted] = table.emplace(name.text, name.range);
    if (!inserted) {
      d_.report(DK::kDuplicateDefinition, name.range, what, name.text);
      d_.report(DK::kPreviousDefinition, it->second, name.text);
    }
    return inserted;
  }

  std::string file_dir(const ast::SourceRange& range) const {
    if (range.begin.file < 0) return "";
    return std::filesystem::path(c_.sources.file(range.begin.file).name)
        .parent_path()
        .string();
  }
  std::string relative_to(const ast::SourceRange& range,
                          const std::string& path) const {
    if (std::filesystem::path(path).is_absolute()) return path;
    const std::string dir = file_dir(range);
    if (dir.empty()) return path;
    return (std::filesystem::path(dir) / path).lexically_normal().string();
  }

  // A whole file, or false when it is missing, a folder or unreadable.
  static bool read_file(const std::string& path, std::string& text) {
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) return false;
    std::ifstream in(path, std::ios::binary);
    if (!in) return false;
    std::ostringstream buffer;
    buffer << in.rdbuf();
    text = buffer.str();
    return true;
  }

  // ---- The robot ----

  void resolve_robot() {
    const ast::UseRobot* use = c_.use_robot;
    if (!use) return;
    c_.robot_name = use->robot.text;
    const std::string tip = use->tip ? use->tip->text : "";
    for (const ast::RobotDecl* decl : robot_decls_) {
      if (!use->robot_is_string && decl->name.text == use->robot.text) {
        c_.robot_decl = decl;
        c_.robot_source = decl->name.text;
        build_dh_robot(*decl);
        if (c_.arm && use->tip) set_tip(*use->tip);
        return;
      }
    }
    const std::string& name = use->robot.text;
    const bool is_path = use->robot_is_string ||
                         name.find('/') != std::string::npos ||
                         name.ends_with(".urdf");
    try {
      if (is_path) {
        c_.robot_source = relative_to(use->robot.range, name);
        // Read here, so that messages name the file as written: the
        // resolved path depends on the folder natmo runs in.
        std::string urdf;
        if (!read_file(c_.robot_source, urdf)) {
          d_.report(DK::kRobotLoadFailed, use->robot.range, name,
                    "there is no such file or it cannot be read (a relative "
                    "path starts from the task file's folder)");
          return;
        }
        c_.arm = std::make_shared<ArmModel>(load_urdf_string(urdf, name));
        if (use->tip) set_tip(*use->tip);
        if (c_.arm && use->tip) {
          c_.arm =
              std::make_shared<ArmModel>(load_urdf_string(urdf, name, "", tip));
        }
      } else if (is_builtin_robot(name)) {
        c_.robot_source = name;
        c_.arm = cached_builtin_robot(name, "");
        if (use->tip) set_tip(*use->tip);
        if (c_.arm && use->tip) {
          c_.arm = cached_builtin_robot(name, tip);
        }
      } else {
        std::vector<std::string> names = builtin_robot_names();
        for (const ast::RobotDecl* decl : robot_decls_) {
          names.push_back(decl->name.text);
        }
        d_.report(DK::kUnknownRobot, use->robot.range, name,
                  join(builtin_robot_names()));
        did_you_mean(use->robot, names);
      }
    } catch (const ModelError& e) {
      d_.report(DK::kRobotLoadFailed, use->robot.range, name, e.what());
      c_.arm.reset();
    }
  }

  // Checks that the tip names a frame of the model loaded without it.
  void set_tip(const ast::Name& tip) {
    if (c_.arm->find_frame(tip.text)) {
      if (c_.robot_decl) {
        auto arm = std::make_shared<ArmModel>(*c_.arm);
        arm->tip_frame = *arm->find_frame(tip.text);
        arm->tip_link = tip.text;
        c_.arm = arm;
      }
      return;
    }
    d_.report(DK::kUnknownFrame, tip.range, c_.robot_name, tip.text);
    did_you_mean(tip, frame_names());
    c_.arm.reset();
  }

  std::vector<std::string> frame_names() const {
    std::vector<std::string> names;
    if (!c_.arm) return names;
    for (const Frame& frame : c_.arm->frames) names.push_back(frame.name);
    if (!c_.arm->find_frame("tip")) names.push_back("tip");
    return names;
  }

  void did_you_mean(const ast::Name& name,
                    const std::vector<std::string>& candidates) {
    const std::string near = closest_match(name.text, candidates);
    if (!near.empty()) d_.report(DK::kDidYouMean, name.range, near);
  }

  void build_dh_robot(const ast::RobotDecl& decl) {
    DhTable table;
    table.name = decl.name.text;
    bool ok = true;
    std::map<std::string, ast::SourceRange> seen;
    auto once = [&](const std::string& key, const ast::SourceRange& range) {
      if (!seen.emplace(key, range).second) {
        d_.report(DK::kDuplicateProperty, range, key);
        return false;
      }
      return true;
    };
    for (const ast::RobotStmt& stmt : decl.body) {
      if (const auto* setting = std::get_if<ast::RobotSetting>(&stmt)) {
        if (!once(setting->key, setting->key_range)) {
          ok = false;
          continue;
        }
        if (setting->key == "dh") {
          table.convention = setting->word == "modified"
                                 ? DhConvention::kModified
                                 : DhConvention::kStandard;
        } else if (setting->key == "gravity") {
          if (auto g = vector3(*setting->vector, Dimension::kNone,
                               "the gravity vector", "a vector has 3")) {
            table.gravity = *g;
          } else {
            ok = false;
          }
        } else {  // tool
          auto position = vector3(*setting->vector, Dimension::kLength,
                                  "the tool offset", "a position has 3");
          std::optional<Eigen::Vector3d> rpy = Eigen::Vector3d::Zero();
          if (setting->rpy) {
            rpy = vector3(*setting->rpy, Dimension::kAngle, "the tool rpy",
                          "roll, pitch, yaw are 3");
          }
          if (position && rpy) {
            table.tool = Eigen::Isometry3d::Identity();
            table.tool.translate(*position);
            table.tool.rotate(rpy_matrix(*rpy));
          } else {
            ok = false;
          }
        }
      } else {
        DhRow row;
        ok = dh_row(std::get<ast::DhJoint>(stmt), row) && ok;
        table.rows.push_back(std::move(row));
      }
    }
    if (table.rows.empty()) {
      d_.report(DK::kEmptyRobot, decl.name.range, decl.name.text);
      return;
    }
    if (!ok) return;
    try {
      c_.arm = std::make_shared<ArmModel>(build_dh_model(table));
      c_.dh_table = table;
    } catch (const ModelError& e) {
      d_.report(DK::kRobotLoadFailed, decl.name.range, decl.name.text,
                e.what());
    }
  }

  bool dh_row(const ast::DhJoint& joint, DhRow& row) {
    bool ok = true;
    row.type = joint.prismatic ? JointType::kPrismatic : JointType::kRevolute;
    const Dimension joint_dim =
        joint.prismatic ? Dimension::kLength : Dimension::kAngle;
    std::map<std::string, ast::SourceRange> seen;
    auto once = [&](const std::string& key, const ast::SourceRange& range) {
      if (!seen.emplace(key, range).second) {
        d_.report(DK::kDuplicateProperty, range, key);
        ok = false;
        return false;
      }
      return true;
    };
    for (const ast::DhJoint::Param& param : joint.params) {
      if (!once(param.key, param.key_range)) continue;
      const bool angle = param.key == "alpha" || param.key == "theta";
      const std::string what = "DH parameter " + param.key;
      if (!quantity_ok(param.value,
                       angle ? Dimension::kAngle : Dimension::kLength, what)) {
        ok = false;
        continue;
      }
      const double v = param.value.si();
      if (param.key == "a") row.a = v;
      if (param.key == "alpha") row.alpha = v;
      if (param.key == "d") row.d = v;
      if (param.key == "theta") row.theta = v;
    }
    for (const ast::LinkProperty& p : joint.properties) {
      if (!once(p.key, p.key_range)) continue;
      if (p.key == "mass") {
        ok = quantity_ok(*p.quantity, Dimension::kMass, "the mass") &&
             positive(*p.quantity, "the mass") && ok;
        row.inertial.mass = p.quantity->si();
      } else if (p.key == "com") {
        if (auto com = vector3(*p.vector, Dimension::kLength,
                               "the centre of mass", "a position has 3")) {
          row.inertial.com = *com;
        } else {
          ok = false;
        }
      } else if (p.key == "inertia") {
        ok = inertia(p, row.inertial.inertia) && ok;
      } else if (p.key == "limits") {
        const bool lower_ok =
            quantity_ok(*p.lower, joint_dim, "the lower limit");
        const bool upper_ok =
            quantity_ok(*p.upper, joint_dim, "the upper limit");
        if (lower_ok && upper_ok && p.lower->si() > p.upper->si()) {
          d_.report(DK::kLimitsReversed, p.range, show(*p.lower),
                    show(*p.upper));
          ok = false;
        }
        ok = ok && lower_ok && upper_ok;
        row.lower = p.lower->si();
        row.upper = p.upper->si();
      } else {
        const std::string what = "the " + p.key;
        ok = quantity_ok(*p.quantity, Dimension::kNone, what) && ok;
        const double v = p.quantity->si();
        if (p.key == "armature") {
          if (v < 0) {
            d_.report(DK::kNotPositive, p.quantity->range, what,
                      show(*p.quantity));
            ok = false;
          }
          row.armature = v;
        } else {
          ok = positive(*p.quantity, what) && ok;
          (p.key == "velocity" ? row.velocity_limit : row.effort_limit) = v;
        }
      }
    }
    for (const ast::Shape& shape : joint.collisions) {
      SceneObject object;
      if (!shape_ok(shape, object)) {
        ok = false;
        continue;
      }
      CollisionShape collision;
      collision.kind = shape.kind == ast::ShapeKind::kBox ? ShapeKind::kBox
                       : shape.kind == ast::ShapeKind::kSphere
                           ? ShapeKind::kSphere
                           : ShapeKind::kCylinder;
      collision.origin = object.pose;
      collision.radius = object.radius;
      collision.length = object.length;
      collision.size = object.size;
      row.collisions.push_back(collision);
    }
    return ok;
  }

  // `inertia [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]` or a symmetric 3x3 matrix.
  bool inertia(const ast::LinkProperty& p, Eigen::Matrix3d& out) {
    const std::string what = "the inertia";
    if (p.vector) {
      const ast::Vector& v = *p.vector;
      if (v.elements.size() != 6) {
        d_.report(DK::kVectorSize, v.range, what, v.elements.size(),
                  "it takes 6: [Ixx, Iyy, Izz, Ixy, Iyz, Ixz]");
        return false;
      }
      Eigen::VectorXd x(6);
      for (int i = 0; i < 6; ++i) {
        if (!quantity_ok(v.elements[i], Dimension::kNone, what)) return false;
        x[i] = v.elements[i].si();
      }
      out << x[0], x[3], x[5], x[3], x[1], x[4], x[5], x[4], x[2];
    } else {
      auto m = matrix(*p.matrix, 3, what, "an inertia is 3x3");
      if (!m) return false;
      out = *m;
    }
    return spd(out, what, p.vector ? p.vector->range : p.matrix->range);
  }

  // ---- Values ----

  bool quantity_ok(const ast::Quantity& q, Dimension expected,
                   const std::string& what) {
    if (expected == Dimension::kNone) {
      if (q.unit != ast::Unit::kNone) {
        d_.report(DK::kUnitNotAllowed, q.range, what, show(q),
                  ast::unit_name(q.unit));
        return false;
      }
      return true;
    }
    if (q.dimension() != Dimension::kNone && q.dimension() != expected) {
      d_.report(DK::kUnitMismatch, q.range, what, ast::dimension_name(expected),
                show(q), ast::dimension_name(q.dimension()));
      return false;
    }
    return true;
  }

  bool positive(const ast::Quantity& q, const std::string& what) {
    if (q.si() > 0) return true;
    d_.report(DK::kNotPositive, q.range, what, show(q));
    return false;
  }

  std::optional<Eigen::Vector3d> vector3(const ast::Vector& v, Dimension dim,
                                         const std::string& what,
                                         const std::string& reason) {
    if (v.elements.size() != 3) {
      d_.report(DK::kVectorSize, v.range, what, v.elements.size(),
                reason.empty() ? "it takes 3" : reason);
      return std::nullopt;
    }
    Eigen::Vector3d out;
    bool ok = true;
    for (int i = 0; i < 3; ++i) {
      ok = quantity_ok(v.elements[i], dim, what) && ok;
      out[i] = v.elements[i].si();
    }
    if (!ok) return std::nullopt;
    return out;
  }

  Dimension joint_dimension(int i) const {
    return c_.arm->joints[i].type == JointType::kPrismatic ? Dimension::kLength
                                                           : Dimension::kAngle;
  }
  std::string joints_reason() const {
    return fmt::format("robot '{}' has {} joints", c_.robot_name,
                       c_.arm->dof());
  }

  // A joint vector: dof values, each an angle or a length by joint type.
  std::optional<Eigen::VectorXd> joint_vector(const ast::Vector& v,
                                              const std::string& what) {
    const int dof = c_.arm->dof();
    if (static_cast<int>(v.elements.size()) != dof) {
      d_.report(DK::kVectorSize, v.range, what, v.elements.size(),
                joints_reason());
      return std::nullopt;
    }
    Eigen::VectorXd out(dof);
    bool ok = true;
    for (int i = 0; i < dof; ++i) {
      const ast::Quantity& q = v.elements[i];
      if (!quantity_ok(q, joint_dimension(i),
                       fmt::format("joint {} of {}", i, what))) {
        ok = false;
        continue;
      }
      out[i] = q.si();
      const Joint& joint = c_.arm->joints[i];
      const double tol = 1e-12;
      if (out[i] < joint.lower - tol || out[i] > joint.upper + tol) {
        // Limits in the unit the user wrote, so that they compare at sight.
        const double scale = ast::unit_to_si(q.unit);
        const char* unit =
            q.unit == ast::Unit::kNone ? "" : ast::unit_name(q.unit);
        auto in_unit = [&](double si) {
          return fmt::format("{:.4g}{}{}", si / scale, *unit ? " " : "", unit);
        };
        d_.report(DK::kOutsideJointLimits, q.range, what, i, joint.name,
                  show(q), in_unit(joint.lower), in_unit(joint.upper));
        ok = false;
      }
    }
    if (!ok) return std::nullopt;
    return out;
  }

  std::optional<Eigen::MatrixXd> matrix(const ast::Matrix& m, int n,
                                        const std::string& what,
                                        const std::string& reason) {
    const int rows = static_cast<int>(m.rows.size());
    const int cols = rows > 0 ? static_cast<int>(m.rows[0].elements.size()) : 0;
    for (int r = 1; r < rows; ++r) {
      if (static_cast<int>(m.rows[r].elements.size()) != cols) {
        d_.report(DK::kMatrixRagged, m.rows[r].range, r + 1, what,
                  m.rows[r].elements.size(), cols);
        return std::nullopt;
      }
    }
    if (rows != n || cols != n) {
      d_.report(DK::kMatrixSize, m.range, what, rows, cols, reason);
      return std::nullopt;
    }
    Eigen::MatrixXd out(n, n);
    bool ok = true;
    for (int r = 0; r < n; ++r) {
      for (int col = 0; col < n; ++col) {
        ok = quantity_ok(m.rows[r].elements[col], Dimension::kNone, what) && ok;
        out(r, col) = m.rows[r].elements[col].si();
      }
    }
    if (!ok) return std::nullopt;
    for (int r = 0; r < n; ++r) {
      for (int col = r + 1; col < n; ++col) {
        const double scale =
            std::max({1.0, std::abs(out(r, col)), std::abs(out(col, r))});
        if (std::abs(out(r, col) - out(col, r)) > 1e-9 * scale) {
          d_.report(DK::kMatrixNotSymmetric, m.rows[r].elements[col].range,
                    what, r + 1, col + 1, m.rows[r].elements[col].text, col + 1,
                    r + 1, m.rows[col].elements[r].text);
          return std::nullopt;
        }
      }
    }
    return out;
  }

  // A gain as an n x n matrix (scalar: k I, diag: its diagonal).
  std::optional<Eigen::MatrixXd> gain(const ast::Gain& g, int n,
                                      const std::string& what,
                                      const std::string& reason) {
    switch (g.kind) {
      case ast::Gain::Kind::kScalar:
        if (!quantity_ok(g.scalar, Dimension::kNone, what)) return std::nullopt;
        return Eigen::MatrixXd::Identity(n, n) * g.scalar.si();
      case ast::Gain::Kind::kDiag: {
        if (static_cast<int>(g.diag.size()) != n) {
          d_.report(DK::kVectorSize, g.range, what, g.diag.size(), reason);
          return std::nullopt;
        }
        Eigen::VectorXd diagonal(n);
        bool ok = true;
        for (int i = 0; i < n; ++i) {
          ok = quantity_ok(g.diag[i], Dimension::kNone, what) && ok;
          diagonal[i] = g.diag[i].si();
        }
        if (!ok) return std::nullopt;
        return Eigen::MatrixXd(diagonal.asDiagonal());
      }
      case ast::Gain::Kind::kMatrix:
        return matrix(g.matrix, n, what, reason);
    }
    return std::nullopt;
  }

  // Symmetric positive definite, by Cholesky; the message gives the
  // smallest eigenvalue, which says how far off the matrix is.
  bool spd(const Eigen::MatrixXd& m, const std::string& what,
           const ast::SourceRange& range) {
    // A 0x0 gain (an arm whose tip is its base has no joints) has no
    // eigenvalue to check; the size checks report the real mistake.
    if (m.size() == 0) return true;
    Eigen::LLT<Eigen::MatrixXd> llt(m);
    const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(
                                m, Eigen::EigenvaluesOnly)
                                .eigenvalues()
                                .minCoeff();
    if (llt.info() == Eigen::Success && smallest > 0) return true;
    d_.report(DK::kMatrixNotPositiveDefinite, range, what, number(smallest));
    return false;
  }

  std::optional<Eigen::MatrixXd> spd_gain(const ast::Gain& g, int n,
                                          const std::string& what,
                                          const std::string& reason) {
    auto m = gain(g, n, what, reason);
    if (!m || !spd(*m, what, g.range)) return std::nullopt;
    return m;
  }

  // ---- Shapes and scenes ----

  bool shape_ok(const ast::Shape& shape, SceneObject& object) {
    object.shape = &shape;
    const char* kind = ast::shape_name(shape.kind);
    const std::string label =
        shape.name.text.empty() ? std::string("the ") + kind
                                : fmt::format("{} '{}'", kind, shape.name.text);
    std::vector<std::string> allowed, required;
    switch (shape.kind) {
      case ast::ShapeKind::kBox:
        allowed = {"at", "size", "rpy"};
        required = {"at", "size"};
        break;
      case ast::ShapeKind::kSphere:
        allowed = {"at", "radius"};
        required = {"at", "radius"};
        break;
      case ast::ShapeKind::kCylinder:
        allowed = {"at", "radius", "length", "axis", "rpy"};
        required = {"at", "radius", "length"};
        break;
    }
    bool ok = true;
    std::map<std::string, int> count;
    Eigen::Vector3d at = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
    std::optional<Eigen::Vector3d> axis;
    for (const ast::ShapeProperty& p : shape.properties) {
      if (std::find(allowed.begin(), allowed.end(), p.key) == allowed.end()) {
        d_.report(DK::kShapePropertyNotApplicable, p.key_range, p.key, kind,
                  kind, join(allowed));
        ok = false;
        continue;
      }
      if (++count[p.key] > 1) {
        d_.report(DK::kDuplicateProperty, p.key_range, p.key);
        ok = false;
        continue;
      }
      const std::string what = fmt::format("the {} of {}", p.key, label);
      if (p.key == "at") {
        auto v =
            vector3(*p.vector, Dimension::kLength, what, "a position has 3");
        ok = v.has_value() && ok;
        if (v) at = *v;
      } else if (p.key == "rpy") {
        auto v = vector3(*p.vector, Dimension::kAngle, what,
                         "roll, pitch, yaw are 3");
        ok = v.has_value() && ok;
        if (v) rpy = *v;
      } else if (p.key == "axis") {
        axis = vector3(*p.vector, Dimension::kNone, what, "a direction has 3");
        if (axis && axis->norm() == 0) {
          d_.report(DK::kNotPositive, p.vector->range, "the length of " + what,
                    "0");
          axis.reset();
        }
        ok = axis.has_value() && ok;
      } else if (p.key == "size") {
        auto v =
            vector3(*p.vector, Dimension::kLength, what, "a box has 3 edges");
        if (v) {
          for (int i = 0; i < 3; ++i) {
            if (!positive(p.vector->elements[i], what)) v.reset();
            if (!v) break;
          }
        }
        ok = v.has_value() && ok;
        if (v) object.size = *v;
      } else {  // radius, length
        const bool good = quantity_ok(*p.quantity, Dimension::kLength, what) &&
                          positive(*p.quantity, what);
        ok = good && ok;
        (p.key == "radius" ? object.radius : object.length) = p.quantity->si();
      }
    }
    for (const std::string& key : required) {
      if (!count[key]) {
        d_.report(DK::kMissingShapeProperty, shape.range, label, key);
        ok = false;
      }
    }
    object.pose = Eigen::Isometry3d::Identity();
    object.pose.translate(at);
    Eigen::Matrix3d rotation = rpy_matrix(rpy);
    if (axis) {
      rotation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(),
                                                    axis->normalized())
                     .toRotationMatrix();
    }
    object.pose.rotate(rotation);
    object.solid =
        shape.kind == ast::ShapeKind::kBox
            ? Solid::box(object.pose, object.size)
        : shape.kind == ast::ShapeKind::kSphere
            ? Solid::sphere(object.pose.translation(), object.radius)
            : Solid::cylinder(object.pose, object.radius, object.length);
    object.bound = shape.kind == ast::ShapeKind::kBox ? object.size.norm() / 2
                   : shape.kind == ast::ShapeKind::kSphere
                       ? object.radius
                       : std::hypot(object.radius, object.length / 2);
    return ok;
  }

  void check_scene(ast::SceneDecl& scene) {
    if (scene.from_file) {
      const std::string path =
          relative_to(scene.from_file->range, scene.from_file->text);
      SceneYamlResult read = read_scene_yaml(path, scene.from_file->range);
      // The path as written: the resolved one depends on the folder natmo
      // runs in.
      const std::string& written = scene.from_file->text;
      if (!read.error.empty()) {
        d_.report(DK::kSceneFileError, scene.from_file->range, written,
                  read.error);
        return;
      }
      for (const auto& [id, type] : read.skipped) {
        d_.report(DK::kSceneFileSkipped, scene.from_file->range, written, id,
                  type);
      }
      scene.objects = std::move(read.objects);
    }
    std::map<std::string, ast::SourceRange> names;
    std::vector<SceneObject>& objects = scene_objects_[scene.name.text];
    for (const ast::Shape& shape : scene.objects) {
      define(names, ast::shape_name(shape.kind), shape.name);
      SceneObject object;
      if (shape_ok(shape, object)) objects.push_back(object);
    }
  }

  // ---- Tasks ----

  void check_task(ast::TaskDecl& task) {
    const std::string& name = task.name.text;
    // Statements that a task has at most once.
    std::map<std::string, ast::SourceRange> once;
    auto single = [&](const char* keyword, const ast::SourceRange& range) {
      auto [it, inserted] = once.emplace(keyword, range);
      if (!inserted) {
        d_.report(DK::kDuplicateStatement, range, "task", name, keyword);
        d_.report(DK::kPreviousStatement, it->second, keyword);
      }
      return inserted;
    };

    const ast::SceneDecl* scene = nullptr;
    for (const ast::TaskStmt& stmt : task.body) {
      if (const auto* ref = std::get_if<ast::SceneRef>(&stmt)) {
        if (!single("scene", ref->range)) continue;
        scene = c_.find_scene(ref->scene.text);
        if (!scene) {
          d_.report(DK::kUnknownScene, ref->scene.range, ref->scene.text);
          std::vector<std::string> names;
          for (const ast::SceneDecl* s : c_.scenes)
            names.push_back(s->name.text);
          did_you_mean(ref->scene, names);
        }
      }
    }

    if (!c_.arm) {
      if (!c_.use_robot) {
        d_.report(DK::kNoRobot, task.name.range, name,
                  join(builtin_robot_names()));
      }
      // Without a model nothing that depends on the robot can be checked.
      return;
    }
    const int dof = c_.arm->dof();
    const std::string task_label = fmt::format("task '{}'", name);

    bool has_terms = false;
    bool has_damping = false;
    std::map<std::string, ast::SourceRange> potentials;
    for (ast::TaskStmt& stmt : task.body) {
      if (auto* start = std::get_if<ast::Start>(&stmt)) {
        if (!single("start", start->range)) continue;
        if (auto q = joint_vector(start->q, "start q")) {
          if (scene) check_start_collision(*q, *scene, start->q.range);
        }
      } else if (auto* goal = std::get_if<ast::JointGoal>(&stmt)) {
        has_terms = true;
        joint_vector(goal->q, "goal q");
        spd_gain(goal->stiffness, dof, "the stiffness of `goal q`",
                 joints_reason());
      } else if (auto* goal = std::get_if<ast::PointGoal>(&stmt)) {
        has_terms = true;
        const std::string label =
            fmt::format("`goal {}`", goal->point.frame.text);
        goal->point.frame_index = resolve_frame(goal->point.frame);
        if (goal->point.offset) {
          vector3(*goal->point.offset, Dimension::kLength,
                  "the offset of " + label, "a position has 3");
        }
        vector3(goal->target, Dimension::kLength, "the target of " + label,
                "a position has 3");
        spd_gain(goal->stiffness, 3, "the stiffness of " + label,
                 "a position goal has 3 coordinates (3x3)");
      } else if (auto* orient = std::get_if<ast::Orient>(&stmt)) {
        has_terms = true;
        const std::string label =
            fmt::format("`orient {}`", orient->frame.text);
        orient->frame_index = resolve_frame(orient->frame);
        vector3(orient->rpy, Dimension::kAngle, "the rpy of " + label,
                "roll, pitch, yaw are 3");
        spd_gain(orient->stiffness, 3, "the stiffness of " + label,
                 "an orientation has 3 axes (3x3)");
      } else if (auto* avoid = std::get_if<ast::Avoid>(&stmt)) {
        check_avoid(*avoid, scene, name);
      } else if (auto* limits = std::get_if<ast::LimitsBarrier>(&stmt)) {
        if (!single("limits", limits->range)) continue;
        bool all_prismatic = true;
        for (const Joint& joint : c_.arm->joints) {
          all_prismatic = all_prismatic && joint.type == JointType::kPrismatic;
        }
        const char* what = "the limits margin";
        if (quantity_ok(limits->margin,
                        all_prismatic ? Dimension::kLength : Dimension::kAngle,
                        what)) {
          positive(limits->margin, what);
        }
        if (quantity_ok(limits->gain, Dimension::kNone, "the limits gain")) {
          positive(limits->gain, "the limits gain");
        }
      } else if (auto* potential = std::get_if<ast::Potential>(&stmt)) {
        has_terms = true;
        define(potentials, "potential", potential->name);
        check_expr(potential->body, potential->name.text);
      } else if (auto* damping = std::get_if<ast::Damping>(&stmt)) {
        if (!single("damping", damping->range)) continue;
        has_damping = true;
        auto m = gain(damping->gain, dof, "the damping of " + task_label,
                      joints_reason());
        if (!m) continue;
        if (m->isZero(0.0)) {
          d_.report(DK::kZeroDamping, damping->gain.range, name);
        } else {
          spd(*m, "the damping of " + task_label, damping->gain.range);
        }
      } else if (auto* gravity = std::get_if<ast::GravityMode>(&stmt)) {
        single("gravity", gravity->range);
      } else if (auto* payload = std::get_if<ast::PlantPayload>(&stmt)) {
        if (!single("plant payload", payload->range)) continue;
        check_plant_payload(*payload);
      } else if (auto* feature = std::get_if<ast::PlantFeature>(&stmt)) {
        single(feature->kind == ast::PlantFeature::Kind::kStops
                   ? "plant stops"
                   : "plant friction",
               feature->range);
      } else if (auto* stall = std::get_if<ast::OnStall>(&stmt)) {
        if (!single("on stall", stall->range)) continue;
        check_on_stall(*stall);
      } else if (auto* expect = std::get_if<ast::Expect>(&stmt)) {
        check_expect(*expect, name, task.find<ast::OnStall>() != nullptr);
      }
    }
    if (!task.find<ast::Start>()) {
      d_.report(DK::kMissingStart, task.name.range, name);
    }
    if (!has_terms) d_.report(DK::kNoTerms, task.name.range, name);
    if (!has_damping) d_.report(DK::kMissingDamping, task.name.range, name);
  }

  // The plant's payload is rigidly attached to the tip body (the simulator's
  // with_payload), so the tip must move; its inertia, when given, is a
  // physical one: symmetric positive definite.
  void check_plant_payload(const ast::PlantPayload& payload) {
    const std::string what = "the payload mass";
    if (quantity_ok(payload.mass, Dimension::kMass, what)) {
      positive(payload.mass, what);
    }
    if (payload.com) {
      vector3(*payload.com, Dimension::kLength, "the payload's centre of mass",
              "a position has 3");
    }
    if (payload.inertia) {
      const std::string inertia_what = "the payload inertia";
      if (auto m =
              gain(*payload.inertia, 3, inertia_what, "an inertia is 3x3")) {
        spd(*m, inertia_what, payload.inertia->range);
      }
    }
    const ArmModel& arm = *c_.arm;
    const bool tip_moves =
        arm.tip_frame >= 0 &&
        arm.tip_frame < static_cast<int>(arm.frames.size()) &&
        arm.frames[arm.tip_frame].body >= 0;
    if (!tip_moves) {
      const std::string tip =
          arm.tip_frame >= 0 &&
                  arm.tip_frame < static_cast<int>(arm.frames.size())
              ? arm.frames[arm.tip_frame].name
              : arm.tip_link;
      d_.report(DK::kPayloadOnFixedBase, payload.range, tip, c_.robot_name,
                c_.robot_name);
    }
  }

  void check_on_stall(const ast::OnStall& stall) {
    const auto& planners = known_planners();
    if (!stall.planner.text.empty() &&
        std::find(planners.begin(), planners.end(), stall.planner.text) ==
            planners.end()) {
      d_.report(DK::kUnknownPlanner, stall.planner.range, stall.planner.text,
                join(planners));
      did_you_mean(stall.planner, planners);
    }
    if (stall.within && quantity_ok(*stall.within, Dimension::kTime,
                                    "the planning time of `on stall`")) {
      positive(*stall.within, "the planning time of `on stall`");
    }
    if (stall.attempts && quantity_ok(*stall.attempts, Dimension::kNone,
                                      "the number of attempts")) {
      if (positive(*stall.attempts, "the number of attempts")) {
        whole(*stall.attempts, "the number of attempts");
      }
    }
  }

  bool whole(const ast::Quantity& q, const std::string& what) {
    if (q.value == std::floor(q.value) && std::abs(q.value) < 2e9) return true;
    d_.report(DK::kNotWholeNumber, q.range, what, show(q));
    return false;
  }

  // One word of `words` (a stall class, a run status), else an error with
  // the list and a "did you mean".
  void known_word(const ast::Name& word, const std::vector<std::string>& words,
                  DK unknown) {
    if (std::find(words.begin(), words.end(), word.text) != words.end()) return;
    d_.report(unknown, word.range, word.text, join(words));
    did_you_mean(word, words);
  }

  void check_expect(const ast::Expect& e, const std::string& task,
                    bool has_replan) {
    using Kind = ast::Expect::Kind;
    const std::string label = fmt::format(
        "`expect {}`", e.kind == Kind::kConverged ? "converged"
                       : e.kind == Kind::kEnergyNonincreasing
                           ? "energy nonincreasing"
                       : e.kind == Kind::kFinalQNear ? "final q near"
                                                     : "max torque");
    switch (e.kind) {
      case Kind::kConverged:
        if (e.within && quantity_ok(*e.within, Dimension::kTime,
                                    "the time limit of `expect converged`")) {
          positive(*e.within, "the time limit of `expect converged`");
        }
        // A length bounds point goals, an angle joint and orientation goals;
        // the SI number applies to each goal in its own unit.
        if (e.tolerance &&
            (e.tolerance->dimension() == Dimension::kAngle ||
             quantity_ok(*e.tolerance, Dimension::kLength,
                         "the tolerance of `expect converged`"))) {
          positive(*e.tolerance, "the tolerance of `expect converged`");
        }
        break;
      case Kind::kNoCollision:
        break;
      case Kind::kStalled:
        if (e.word) {
          known_word(*e.word, known_stall_classes(), DK::kUnknownStallClass);
        }
        break;
      case Kind::kEnergyNonincreasing:
        if (e.tolerance && quantity_ok(*e.tolerance, Dimension::kEnergy,
                                       "the tolerance of " + label)) {
          positive(*e.tolerance, "the tolerance of " + label);
        }
        break;
      case Kind::kReplans: {
        const std::string what = "the number of replans";
        if (quantity_ok(*e.bound, Dimension::kNone, what) &&
            whole(*e.bound, what) && e.bound->value < 0) {
          d_.report(DK::kNegative, e.bound->range, what, show(*e.bound));
        }
        if (!has_replan) {
          d_.report(DK::kExpectWithoutReplan, e.range,
                    c_.sources.statement_text(e.range), "is always met", task);
        }
        break;
      }
      case Kind::kStatus: {
        known_word(*e.word, known_run_statuses(), DK::kUnknownRunStatus);
        const std::optional<ir::RunStatus> status =
            parse_enum<ir::RunStatus>(e.word->text);
        if (!has_replan && status && ir::is_replanning_outcome(*status)) {
          d_.report(DK::kExpectWithoutReplan, e.range,
                    c_.sources.statement_text(e.range), "can never hold", task);
        }
        break;
      }
      case Kind::kFinalQNear: {
        joint_vector(*e.q, label);
        bool all_prismatic = true;
        for (const Joint& joint : c_.arm->joints) {
          all_prismatic = all_prismatic && joint.type == JointType::kPrismatic;
        }
        const std::string what = "the tolerance of " + label;
        if (quantity_ok(*e.tolerance,
                        all_prismatic ? Dimension::kLength : Dimension::kAngle,
                        what)) {
          positive(*e.tolerance, what);
        }
        break;
      }
      case Kind::kMaxTorque: {
        const ast::Quantity& bound = *e.bound;
        const std::string what = "the bound of " + label;
        const Dimension dim = bound.dimension();
        if (dim != Dimension::kNone && dim != Dimension::kTorque &&
            dim != Dimension::kForce) {
          d_.report(DK::kUnitMismatch, bound.range, what,
                    "a torque (Nm) or a force (N)", show(bound),
                    ast::dimension_name(dim));
        } else {
          positive(bound, what);
        }
        break;
      }
    }
    if (e.sampling) check_sampling(*e.sampling);
  }

  void check_sampling(const ast::Sampling& sampling) {
    const std::string what = "the number of random starts";
    if (quantity_ok(sampling.count, Dimension::kNone, what) &&
        positive(sampling.count, what)) {
      whole(sampling.count, what);
    }
    const ast::Quantity& seed = sampling.seed;
    std::uint64_t value = 0;
    const char* first = seed.text.data();
    const char* last = first + seed.text.size();
    const auto [end, error] = std::from_chars(first, last, value);
    if (seed.unit != ast::Unit::kNone || seed.text.empty() ||
        !std::isdigit(static_cast<unsigned char>(seed.text[0])) ||
        error != std::errc() || end != last) {
      d_.report(DK::kInvalidSeed, seed.range, show(seed));
    }
  }

  int resolve_frame(const ast::Name& frame) {
    if (auto index = c_.arm->find_frame(frame.text)) return *index;
    if (frame.text == "tip") return c_.arm->tip_frame;
    d_.report(DK::kUnknownFrame, frame.range, c_.robot_name, frame.text);
    did_you_mean(frame, frame_names());
    return -1;
  }

  void check_avoid(const ast::Avoid& avoid, const ast::SceneDecl* scene,
                   const std::string& task) {
    if (!scene) {
      d_.report(DK::kNoSceneToAvoid, avoid.target.range, avoid.target.text,
                task);
    } else if (!avoid.whole_scene) {
      bool found = false;
      std::vector<std::string> names;
      for (const ast::Shape& shape : scene->objects) {
        found = found || shape.name.text == avoid.target.text;
        names.push_back(shape.name.text);
      }
      if (!found) {
        d_.report(DK::kUnknownSceneObject, avoid.target.range, scene->name.text,
                  avoid.target.text);
        did_you_mean(avoid.target, names);
      }
    }
    if (quantity_ok(avoid.influence, Dimension::kLength,
                    "the influence distance")) {
      positive(avoid.influence, "the influence distance");
    }
    if (quantity_ok(avoid.gain, Dimension::kNone, "the avoidance gain")) {
      positive(avoid.gain, "the avoidance gain");
    }
  }

  // Exact tests of each collision primitive of a moving body at the start
  // (spheres, boxes, cylinders, capsules) against each checked object of the
  // scene, with the runtime's signed distances (natmo::distance: closed forms
  // for spheres, FCL otherwise); reports the deepest overlap. The fixed base
  // is skipped: it stands on the scene (a table, a floor) and no motion can
  // change that.
  void check_start_collision(const Eigen::VectorXd& q,
                             const ast::SceneDecl& scene,
                             const ast::SourceRange& range) {
    const ArmModel& arm = *c_.arm;
    auto it = scene_objects_.find(scene.name.text);
    if (it == scene_objects_.end() || it->second.empty()) return;
    std::vector<Solid> solids;
    for (const SceneObject& object : it->second) solids.push_back(object.solid);
    const Penetration worst = deepest_penetration(arm, solids, q);
    if (worst.collision >= 0) {
      d_.report(DK::kStartInCollision, range,
                arm.collisions[worst.collision].link,
                it->second[worst.object].shape->name.text,
                fmt::format("{:.3g}", worst.depth));
    }
  }

  // ---- Expressions ----

  // Checks names, calls, indices and units; returns the dimension of the
  // value (kNone when plain or mixed).
  Dimension check_expr(const ast::Expr& e, const std::string& potential) {
    switch (e.kind) {
      case ast::ExprKind::kNumber:
        return ast::unit_dimension(e.unit);
      case ast::ExprKind::kName: {
        if (e.text == "pi") return Dimension::kNone;
        d_.report(DK::kUnknownVariable, e.range, e.text, potential);
        std::vector<std::string> names = {"pi", "q"};
        did_you_mean(ast::Name{e.text, e.range}, names);
        return Dimension::kNone;
      }
      case ast::ExprKind::kIndex: {
        const ast::Expr& base = e.args[0];
        const ast::Expr& index = e.args[1];
        if (base.kind != ast::ExprKind::kName || base.text != "q") {
          d_.report(
              DK::kNotIndexable, base.range,
              base.kind == ast::ExprKind::kName ? base.text : "expression");
          return Dimension::kNone;
        }
        if (index.kind != ast::ExprKind::kNumber ||
            index.unit != ast::Unit::kNone ||
            index.number != std::floor(index.number)) {
          d_.report(
              DK::kJointIndexNotInteger, index.range,
              index.kind == ast::ExprKind::kNumber ? index.text : "expression");
          return Dimension::kNone;
        }
        const int i = static_cast<int>(index.number);
        if (i >= c_.arm->dof()) {
          d_.report(DK::kJointIndexOutOfRange, index.range, i, c_.robot_name,
                    c_.arm->dof() - 1);
          return Dimension::kNone;
        }
        return joint_dimension(i);
      }
      case ast::ExprKind::kMember: {
        const ast::Expr& base = e.args[0];
        if (base.kind != ast::ExprKind::kName) {
          d_.report(DK::kUnknownVariable, base.range, "expression", potential);
          return Dimension::kNone;
        }
        const bool is_frame =
            c_.arm->find_frame(base.text) || base.text == "tip";
        if (!is_frame) {
          d_.report(DK::kUnknownFrame, base.range, c_.robot_name, base.text);
          did_you_mean(ast::Name{base.text, base.range}, frame_names());
          return Dimension::kNone;
        }
        if (e.text != "x" && e.text != "y" && e.text != "z") {
          d_.report(DK::kUnknownCoordinate, e.name_range, e.text, base.text);
          return Dimension::kNone;
        }
        return Dimension::kLength;
      }
      case ast::ExprKind::kCall: {
        std::vector<Dimension> dims;
        for (const ast::Expr& arg : e.args)
          dims.push_back(check_expr(arg, potential));
        const auto& functions = known_functions();
        auto f = std::find_if(
            functions.begin(), functions.end(),
            [&](const FunctionInfo& info) { return info.name == e.text; });
        if (f == functions.end()) {
          std::vector<std::string> names;
          for (const FunctionInfo& info : functions) names.push_back(info.name);
          d_.report(DK::kUnknownFunction, e.name_range, e.text, join(names));
          did_you_mean(ast::Name{e.text, e.name_range}, names);
          return Dimension::kNone;
        }
        if (static_cast<int>(e.args.size()) != f->arity) {
          d_.report(DK::kWrongArgumentCount, e.range, e.text, f->arity,
                    f->arity == 1 ? "" : "s",
                    e.args.size() == 1 ? std::string("1 is")
                                       : fmt::format("{} are", e.args.size()));
          return Dimension::kNone;
        }
        if (e.text == "abs" || e.text == "min" || e.text == "max")
          return dims[0];
        if (e.text == "atan2") return Dimension::kAngle;
        return Dimension::kNone;
      }
      case ast::ExprKind::kUnary:
        return check_expr(e.args[0], potential);
      case ast::ExprKind::kBinary: {
        const Dimension a = check_expr(e.args[0], potential);
        const Dimension b = check_expr(e.args[1], potential);
        if (e.op == '+' || e.op == '-') {
          if (a != Dimension::kNone && b != Dimension::kNone && a != b) {
            d_.report(DK::kExprUnitMismatch, e.range,
                      e.op == '+' ? "add" : "subtract", ast::dimension_name(a),
                      ast::dimension_name(b), std::string(1, e.op));
            return Dimension::kNone;
          }
          return a != Dimension::kNone ? a : b;
        }
        if (e.op == '*' || e.op == '/') {
          if (a == Dimension::kNone) return e.op == '*' ? b : Dimension::kNone;
          if (b == Dimension::kNone) return a;
        }
        return Dimension::kNone;
      }
    }
    return Dimension::kNone;
  }

  Compilation& c_;
  DiagnosticEngine& d_;
  std::vector<ast::RobotDecl*> robot_decls_;
  std::vector<ast::SceneDecl*> scenes_;
  std::vector<ast::TaskDecl*> tasks_;
  std::map<std::string, std::vector<SceneObject>> scene_objects_;
};

}  // namespace

void check(Compilation& compilation) { Checker(compilation).run(); }

}  // namespace natmo::compiler
