// natmo inspect ROBOT: what natmo knows about an arm (joints and limits) and
// its kinematics and dynamics at one state (q, qd), as a table or as JSON.
#include <fmt/core.h>
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "json_output.hpp"
#include "natmo/ir/read_file.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "number_list.hpp"
#include "output_file.hpp"
#include "text_table.hpp"

namespace natmo::cli {
namespace {

struct InspectOptions {
  std::string robot;
  std::string tip;
  std::string q_text;
  std::string qd_text;
  bool json = false;
  bool spheres = false;
  std::string write_urdf;
  CLI::Option* q_option = nullptr;
  CLI::Option* qd_option = nullptr;
};

// Everything inspect reports, computed once for both output formats.
struct Inspection {
  ArmModel model;
  std::string tip;
  Eigen::VectorXd q, qd;
  Eigen::Matrix4d tip_pose;
  Eigen::MatrixXd jacobian;  // 6 x dof, base frame, linear rows first
  Eigen::MatrixXd mass_matrix;
  Eigen::VectorXd gravity, coriolis;
};

Eigen::VectorXd joint_vector(const CLI::Option* option, const std::string& text,
                             const ArmModel& model) {
  if (option->count() == 0) return Eigen::VectorXd::Zero(model.dof());
  Eigen::VectorXd values = parse_number_list(option->get_name(), text);
  check_joint_count(option->get_name(), values, model.name, model.dof());
  return values;
}

Inspection inspect(const InspectOptions& options) {
  Inspection result;
  result.model = load_robot(options.robot, options.tip);
  const ArmModel& model = result.model;
  if (model.tip_frame < 0 ||
      model.tip_frame >= static_cast<int>(model.frames.size())) {
    throw std::logic_error(
        fmt::format("robot '{}' was loaded without a tip frame", model.name));
  }
  result.tip = model.frames[model.tip_frame].name;
  // The dynamics need a body to work on.
  if (model.dof() == 0) {
    throw UsageError(fmt::format(
        "robot '{}' has no moving joint between its base '{}' and the tip '{}': there is nothing to inspect; choose a tip below a moving joint with --tip",
        model.name, model.base_link, result.tip));
  }
  result.q = joint_vector(options.q_option, options.q_text, model);
  result.qd = joint_vector(options.qd_option, options.qd_text, model);

  // Each algorithm reuses the workspace: copy each result out at once.
  ArmData data(model);
  forward_kinematics(model, data, result.q);
  result.tip_pose = frame_pose(model, data, model.tip_frame).matrix();
  result.jacobian.resize(6, model.dof());
  frame_jacobian(model, data, model.tip_frame, result.jacobian);
  result.mass_matrix = mass_matrix(model, data, result.q);
  result.gravity = gravity(model, data, result.q);
  result.coriolis = coriolis(model, data, result.q, result.qd);
  // Finite values can still overflow: C(q,qd) qd grows with qd squared and a
  // prismatic joint's offset enters the pose as it is.
  const auto finite = [](const auto& values) { return values.allFinite(); };
  if (!finite(result.tip_pose) || !finite(result.jacobian) ||
      !finite(result.mass_matrix) || !finite(result.gravity)) {
    throw UsageError(fmt::format(
        "--q: the positions {} overflow the kinematics (a result is not a finite number); give smaller positions",
        options.q_text));
  }
  if (!finite(result.coriolis)) {
    throw UsageError(fmt::format(
        "--qd: the velocities {} overflow C(q,qd) qd, which grows with their square (a result is not a finite number); give smaller velocities",
        options.qd_text));
  }
  return result;
}

// URDF's "no limit" is stored as +-1e300 (see arm_model.hpp).
bool is_unlimited(double value) { return std::abs(value) >= 1e299; }

// --- JSON -------------------------------------------------------------------

using Json = nlohmann::ordered_json;

Json limit_json(double value) {
  return is_unlimited(value) ? Json(nullptr) : Json(value);
}

Json vector_json(const Eigen::VectorXd& v) {
  Json array = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) array.push_back(v[i]);
  return array;
}

Json matrix_json(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    rows.push_back(vector_json(m.row(r).transpose()));
  }
  return rows;
}

void print_json(const Inspection& in) {
  Json joints = Json::array();
  for (const Joint& joint : in.model.joints) {
    joints.push_back({{"name", joint.name},
                      {"type", std::string(to_string(joint.type))},
                      {"lower", limit_json(joint.lower)},
                      {"upper", limit_json(joint.upper)},
                      {"velocity", limit_json(joint.velocity_limit)},
                      {"effort", limit_json(joint.effort_limit)},
                      {"armature", joint.armature}});
  }
  const Json out = {{"robot", in.model.name},
                    {"tip", in.tip},
                    {"dof", in.model.dof()},
                    {"joints", joints},
                    {"q", vector_json(in.q)},
                    {"qd", vector_json(in.qd)},
                    {"tip_pose", matrix_json(in.tip_pose)},
                    {"jacobian", matrix_json(in.jacobian)},
                    {"mass_matrix", matrix_json(in.mass_matrix)},
                    {"armature", vector_json(in.model.armature())},
                    {"gravity", vector_json(in.gravity)},
                    {"coriolis", vector_json(in.coriolis)}};
  fmt::print("{}\n", format_json(out));
}

// --- Table ------------------------------------------------------------------

using Align = TextTable::Align;

std::string limit_text(double value) {
  return is_unlimited(value) ? "-" : format_number(value);
}

// A matrix with column labels and, unless `row_labels` is empty, a first
// column of row labels.
void print_matrix(const Eigen::MatrixXd& m,
                  const std::vector<std::string>& row_labels,
                  const std::vector<std::string>& column_labels) {
  const bool labelled = !row_labels.empty();
  std::vector<std::string> headers;
  if (labelled) headers.emplace_back();
  headers.insert(headers.end(), column_labels.begin(), column_labels.end());
  std::vector<Align> aligns(headers.size(), Align::kRight);
  if (labelled) aligns[0] = Align::kLeft;
  TextTable table(headers, aligns);
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    std::vector<std::string> cells;
    if (labelled) cells.push_back(row_labels[static_cast<std::size_t>(r)]);
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      cells.push_back(format_number(m(r, c)));
    }
    table.add_row(std::move(cells));
  }
  table.print(stdout);
}

void print_table(const Inspection& in) {
  const ArmModel& model = in.model;
  const int dof = model.dof();
  fmt::print("robot  {}\n", model.name);
  fmt::print("dof    {}\n", dof);
  fmt::print("base   {}\n", model.base_link);
  fmt::print("tip    {}\n", in.tip);
  fmt::print("gravity vector [m/s^2]  {} {} {}\n",
             format_number(model.gravity.x()), format_number(model.gravity.y()),
             format_number(model.gravity.z()));
  fmt::print("(revolute joints in rad, N m; prismatic joints in m, N)\n");

  fmt::print("\njoints\n");
  TextTable joints(
      {"#", "name", "type", "lower [rad|m]", "upper [rad|m]",
       "velocity [rad/s|m/s]", "effort [N m|N]", "armature [kg m^2|kg]"},
      {Align::kRight, Align::kLeft, Align::kLeft, Align::kRight, Align::kRight,
       Align::kRight, Align::kRight, Align::kRight});
  for (int i = 0; i < dof; ++i) {
    const Joint& joint = model.joints[static_cast<std::size_t>(i)];
    joints.add_row({std::to_string(i + 1), joint.name,
                    std::string(to_string(joint.type)), limit_text(joint.lower),
                    limit_text(joint.upper), limit_text(joint.velocity_limit),
                    limit_text(joint.effort_limit),
                    format_number(joint.armature)});
  }
  joints.print(stdout);

  fmt::print("\nstate and torques\n");
  TextTable state({"#", "name", "q [rad|m]", "qd [rad/s|m/s]",
                   "gravity g(q) [N m|N]", "coriolis C(q,qd) qd [N m|N]"},
                  {Align::kRight, Align::kLeft, Align::kRight, Align::kRight,
                   Align::kRight, Align::kRight});
  for (int i = 0; i < dof; ++i) {
    state.add_row(
        {std::to_string(i + 1), model.joints[static_cast<std::size_t>(i)].name,
         format_number(in.q[i]), format_number(in.qd[i]),
         format_number(in.gravity[i]), format_number(in.coriolis[i])});
  }
  state.print(stdout);

  std::vector<std::string> joint_labels;
  for (int i = 1; i <= dof; ++i) joint_labels.push_back(fmt::format("q{}", i));

  fmt::print("\ntip pose ({} in the base frame {}; translation [m])\n", in.tip,
             model.base_link);
  print_matrix(in.tip_pose, {}, {"x axis", "y axis", "z axis", "origin [m]"});

  fmt::print(
      "\ntip Jacobian (base frame; rows vx vy vz [m/s], wx wy wz [rad/s] per unit joint rate)\n");
  print_matrix(in.jacobian, {"vx", "vy", "vz", "wx", "wy", "wz"}, joint_labels);

  fmt::print("\nmass matrix M(q), armature included [kg m^2 | kg]\n");
  print_matrix(in.mass_matrix, joint_labels, joint_labels);
}

// --- Spheres ----------------------------------------------------------------

// The collision spheres and primitives of each link, the meshes' spheres
// in the frame of the link they were declared on (as --write-urdf writes
// them).
struct LinkShape {
  const CollisionShape* shape;
  Eigen::Vector3d center;  // link frame
};

std::vector<LinkShape> link_shapes(const ArmModel& model) {
  std::vector<LinkShape> out;
  for (const CollisionShape& shape : model.collisions) {
    const std::optional<int> frame = model.find_frame(shape.link);
    const Eigen::Isometry3d body_T_link =
        frame ? model.frames[*frame].placement : Eigen::Isometry3d::Identity();
    out.push_back({&shape, body_T_link.inverse() * shape.origin.translation()});
  }
  return out;
}

// The spheres of each mesh cover, in model.mesh_covers order: a link's
// mesh spheres follow its collision elements' order, as its covers do, so
// each cover takes the next `spheres` of its link.
std::vector<std::vector<LinkShape>> cover_spheres(
    const ArmModel& model, const std::vector<LinkShape>& shapes) {
  std::map<std::string, std::size_t> cursor;  // by link, into shapes
  std::vector<std::vector<LinkShape>> out;
  for (const MeshCover& cover : model.mesh_covers) {
    std::vector<LinkShape>& spheres = out.emplace_back();
    std::size_t& at = cursor[cover.link];
    while (at < shapes.size() &&
           static_cast<int>(spheres.size()) < cover.spheres) {
      const LinkShape& s = shapes[at++];
      if (s.shape->link == cover.link && s.shape->mesh == cover.mesh)
        spheres.push_back(s);
    }
  }
  return out;
}

void print_spheres(const ArmModel& model, bool json) {
  const std::vector<LinkShape> shapes = link_shapes(model);
  const std::vector<std::vector<LinkShape>> covers =
      cover_spheres(model, shapes);
  if (json) {
    Json meshes = Json::array();
    for (std::size_t k = 0; k < covers.size(); ++k) {
      const MeshCover& cover = model.mesh_covers[k];
      Json spheres = Json::array();
      for (const LinkShape& s : covers[k]) {
        spheres.push_back(
            {{"center", vector_json(s.center)}, {"radius", s.shape->radius}});
      }
      meshes.push_back({{"link", cover.link},
                        {"mesh", cover.mesh},
                        {"path", cover.path},
                        {"tolerance", cover.tolerance},
                        {"samples", cover.samples},
                        {"spheres", spheres}});
    }
    Json primitives = Json::array();
    for (const LinkShape& s : shapes) {
      if (!s.shape->mesh.empty()) continue;
      primitives.push_back({{"link", s.shape->link},
                            {"kind", std::string(to_string(s.shape->kind))},
                            {"moving", s.shape->body >= 0}});
    }
    const Json out = {
        {"robot", model.name}, {"meshes", meshes}, {"primitives", primitives}};
    fmt::print("{}\n", format_json(out));
    return;
  }
  fmt::print("robot  {}\n", model.name);
  fmt::print("collision meshes as spheres (centres in the link frame [m])\n");
  for (std::size_t k = 0; k < covers.size(); ++k) {
    const MeshCover& cover = model.mesh_covers[k];
    fmt::print("\n{}  {}  ({} spheres, tolerance {} m, {} surface samples)\n",
               cover.link, cover.mesh, cover.spheres,
               format_number(cover.tolerance), cover.samples);
    TextTable table({"x", "y", "z", "radius"}, {Align::kRight, Align::kRight,
                                                Align::kRight, Align::kRight});
    for (const LinkShape& s : covers[k]) {
      table.add_row({format_number(s.center.x()), format_number(s.center.y()),
                     format_number(s.center.z()),
                     format_number(s.shape->radius)});
    }
    table.print(stdout);
  }
  if (model.mesh_covers.empty()) fmt::print("\n(none: no collision meshes)\n");
  int primitives = 0;
  for (const LinkShape& s : shapes) primitives += s.shape->mesh.empty();
  fmt::print("\nother collision primitives: {}\n", primitives);
  if (!model.collisions_beyond_tip.empty()) {
    fmt::print("collision geometry left out (not on the model): {}\n",
               fmt::join(model.collisions_beyond_tip, ", "));
  }
}

std::string robot_urdf_text(const std::string& robot) {
  if (is_builtin_robot(robot)) return builtin_robot_urdf(robot);
  std::string text, why;
  if (!read_regular_file(robot, &text, &why))
    throw UsageError(fmt::format("cannot read '{}': {}", robot, why));
  return text;
}

}  // namespace

Command add_inspect_command(CLI::App& natmo) {
  auto options = std::make_shared<InspectOptions>();
  CLI::App* app = natmo.add_subcommand(
      "inspect",
      "Show a robot's joints and its kinematics and dynamics at one state");
  app->add_option(
         "ROBOT", options->robot,
         "A built-in robot name (" +
             fmt::format("{}", fmt::join(builtin_robot_names(), ", ")) +
             ") or the path of a URDF file")
      ->required();
  app->add_option("--tip", options->tip,
                  "The tip link or frame (default: the robot's own tip)");
  options->q_option =
      app->add_option("--q", options->q_text,
                      "Joint positions v1,v2,... [rad or m] (default: zeros)");
  options->qd_option = app->add_option(
      "--qd", options->qd_text,
      "Joint velocities v1,v2,... [rad/s or m/s] (default: zeros)");
  app->add_flag("--json", options->json,
                "Print one JSON object instead of tables (SI units, radians)");
  app->add_flag("--spheres", options->spheres,
                "Show the spheres fitted to the collision meshes instead");
  app->add_option("--write-urdf", options->write_urdf,
                  "Write the URDF with its collision meshes replaced by the "
                  "fitted spheres to FILE ('-': standard output)");
  return Command{app, [options] {
                   if (options->spheres || !options->write_urdf.empty()) {
                     const ArmModel model =
                         load_robot(options->robot, options->tip);
                     if (!options->write_urdf.empty()) {
                       const std::string urdf = urdf_with_sphere_collisions(
                           robot_urdf_text(options->robot), model);
                       if (options->write_urdf == "-") {
                         fmt::print("{}", urdf);
                       } else {
                         write_output_file(options->write_urdf, urdf);
                       }
                     }
                     if (options->spheres) print_spheres(model, options->json);
                     return kExitOk;
                   }
                   const Inspection result = inspect(*options);
                   if (options->json) {
                     print_json(result);
                   } else {
                     print_table(result);
                   }
                   return kExitOk;
                 }};
}

}  // namespace natmo::cli
