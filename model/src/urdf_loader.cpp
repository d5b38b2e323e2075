// URDF import: urdfdom parses the standard part, tinyxml2 reads the document
// order (so that ties in the default tip are broken as the author wrote the
// file) and natmo's own <natmo> extension element, which standard parsers
// ignore:
//
//   <robot name="...">
//     ...links and joints...
//     <natmo>
//       <tip link="tool0"/>                        default tip link
//       <gravity xyz="0 0 -9.81"/>                 base-frame gravity [m/s^2]
//       <armature joint="j1" value="0.25"/>        reflected rotor inertia
//       <capsule link="l" radius="0.05" length="0.3" xyz="0 0 0" rpy="0 0 0"/>
//       <disable_collisions link1="a" link2="b" reason="Adjacent"/>
//     </natmo>
//   </robot>
#include <console_bridge/console.h>
#include <fmt/format.h>
#include <tinyxml2.h>

#include <urdf_parser/urdf_parser.h>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>

#include "natmo/ir/read_file.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/mesh.hpp"
#include "natmo/model/robots.hpp"

namespace natmo {
namespace {

// console_bridge's output handler is one process-wide global with no
// locking, so only one parse at a time may install its own (natmo test loads
// models from several threads).
std::mutex& console_capture_mutex() {
  static std::mutex mutex;
  return mutex;
}

// Collects urdfdom's console_bridge messages during one parse, so that its
// reason for rejecting a file becomes part of our error instead of stray
// stderr output. Holds console_capture_mutex() for its whole life.
class CapturedLog : public console_bridge::OutputHandler {
 public:
  CapturedLog() : lock_(console_capture_mutex()) {
    console_bridge::useOutputHandler(this);
  }
  ~CapturedLog() override { console_bridge::restorePreviousOutputHandler(); }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level,
           const char* /*filename*/, int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR)
      errors_.push_back(text);
  }
  std::string joined() const {
    std::string out;
    for (const std::string& e : errors_) out += (out.empty() ? "" : "; ") + e;
    return out;
  }

 private:
  // Declared first: locked before the handler is installed, released after
  // it is restored.
  std::lock_guard<std::mutex> lock_;
  std::vector<std::string> errors_;
};

// tinyxml2's ErrorStr() ends in "XMLElement name=<tag>" when it knows the
// element at fault.
std::string describe_xml_error(const tinyxml2::XMLDocument& document) {
  const std::string detail =
      document.ErrorStr() != nullptr ? document.ErrorStr() : "";
  const std::string marker = "XMLElement name=";
  const size_t at = detail.find(marker);
  const std::string element =
      at == std::string::npos
          ? std::string("an element")
          : fmt::format("<{}>", detail.substr(at + marker.size()));
  switch (document.ErrorID()) {
    case tinyxml2::XML_ERROR_EMPTY_DOCUMENT:
      return "the document is empty";
    case tinyxml2::XML_ERROR_MISMATCHED_ELEMENT:
      return element + ", which starts there, is closed by the wrong end tag";
    case tinyxml2::XML_ERROR_PARSING_ELEMENT:
      return element + " is malformed";
    case tinyxml2::XML_ERROR_PARSING_ATTRIBUTE:
      return "an attribute of " + element +
             " is malformed (each needs name=\"value\")";
    case tinyxml2::XML_ERROR_PARSING_COMMENT:
      return "a comment is not closed (<!-- needs -->)";
    case tinyxml2::XML_ERROR_PARSING:
      return "an element is not closed, or text follows the root element";
    default:
      return "the text is not well-formed XML";
  }
}

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x,
                                    pose.rotation.y, pose.rotation.z)
                     .normalized()
                     .toRotationMatrix();
  out.translation() << pose.position.x, pose.position.y, pose.position.z;
  return out;
}

// URDF rpy: fixed-axis roll about x, then pitch about y, then yaw about z.
Eigen::Isometry3d pose_from_xyz_rpy(const Eigen::Vector3d& xyz,
                                    const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
  out.translation() = xyz;
  return out;
}

Inertial to_inertial(const urdf::Inertial& in) {
  // URDF gives the inertia about the COM in the <inertial><origin> frame;
  // natmo keeps it about the COM in the link frame.
  const Eigen::Isometry3d link_T_inertial = to_isometry(in.origin);
  Inertial local;
  local.mass = in.mass;
  local.com = Eigen::Vector3d::Zero();
  local.inertia << in.ixx, in.ixy, in.ixz,  //
      in.ixy, in.iyy, in.iyz,               //
      in.ixz, in.iyz, in.izz;
  return local.transformed(link_T_inertial);
}

// Where each collision mesh is written (by link and filename), for messages.
std::map<std::pair<std::string, std::string>, int> mesh_lines(
    const tinyxml2::XMLElement& robot) {
  std::map<std::pair<std::string, std::string>, int> lines;
  for (const tinyxml2::XMLElement* link = robot.FirstChildElement("link");
       link != nullptr; link = link->NextSiblingElement("link")) {
    const char* name = link->Attribute("name") ? link->Attribute("name") : "";
    for (const auto* c = link->FirstChildElement("collision"); c != nullptr;
         c = c->NextSiblingElement("collision")) {
      const auto* geometry = c->FirstChildElement("geometry");
      const auto* mesh =
          geometry ? geometry->FirstChildElement("mesh") : nullptr;
      if (mesh && mesh->Attribute("filename"))
        lines.try_emplace({name, mesh->Attribute("filename")},
                          mesh->GetLineNum());
    }
  }
  return lines;
}

// Where the meshes of a URDF are looked for, and where it is, for messages.
struct MeshContext {
  std::string source;
  std::string folder;  // relative mesh paths start here
  MeshSettings settings;
  std::map<std::pair<std::string, std::string>, int> lines;
  mutable std::vector<MeshCover> covers;
};

// A collision mesh as the spheres fitted to it, each a sphere primitive at
// the collision's origin.
void append_mesh_spheres(const urdf::Mesh& mesh, const std::string& link,
                         const Eigen::Isometry3d& origin,
                         const MeshContext& context,
                         std::vector<CollisionShape>& out) {
  const auto line = context.lines.find({link, mesh.filename});
  const std::string place =
      line == context.lines.end()
          ? fmt::format("{}: link '{}'", context.source, link)
          : fmt::format("{}: line {}: link '{}'", context.source, line->second,
                        link);
  SphereFit fit;
  std::string path;
  try {
    path = resolve_mesh_path(mesh.filename, context.folder, context.settings);
    fit = mesh_file_spheres(
        path, Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z),
        context.settings);
  } catch (const ModelError& e) {
    throw ModelError(fmt::format("{}: {}", place, e.what()));
  }
  context.covers.push_back({link, mesh.filename, path,
                            static_cast<int>(fit.spheres.size()), fit.tolerance,
                            fit.samples});
  for (const FittedSphere& sphere : fit.spheres) {
    CollisionShape shape;
    shape.kind = ShapeKind::kSphere;
    shape.origin = origin * Eigen::Translation3d(sphere.center);
    shape.radius = sphere.radius;
    shape.mesh = mesh.filename;
    out.push_back(shape);
  }
}

// A URDF collision element as natmo's primitives: itself, or a mesh's
// spheres. Throws ModelError for a geometry natmo does not know.
void append_shapes(const urdf::Collision& collision, const std::string& link,
                   const MeshContext& context,
                   std::vector<CollisionShape>& out) {
  if (!collision.geometry) return;
  CollisionShape shape;
  shape.origin = to_isometry(collision.origin);
  switch (collision.geometry->type) {
    case urdf::Geometry::SPHERE: {
      const auto& sphere =
          static_cast<const urdf::Sphere&>(*collision.geometry);
      shape.kind = ShapeKind::kSphere;
      shape.radius = sphere.radius;
      out.push_back(shape);
      return;
    }
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(*collision.geometry);
      shape.kind = ShapeKind::kBox;
      shape.size << box.dim.x, box.dim.y, box.dim.z;
      out.push_back(shape);
      return;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder =
          static_cast<const urdf::Cylinder&>(*collision.geometry);
      shape.kind = ShapeKind::kCylinder;
      shape.radius = cylinder.radius;
      shape.length = cylinder.length;
      out.push_back(shape);
      return;
    }
    case urdf::Geometry::MESH:
      append_mesh_spheres(static_cast<const urdf::Mesh&>(*collision.geometry),
                          link, shape.origin, context, out);
      return;
  }
  throw ModelError(fmt::format(
      "{}: link '{}' has a collision geometry natmo does not know; give a box, sphere, cylinder or mesh",
      context.source, link));
}

// Closest name by edit distance, for "did you mean" hints.
std::string closest_name(const std::string& name,
                         const std::vector<std::string>& names) {
  ArmModel probe;
  for (const std::string& n : names) probe.frames.push_back({n, -1, {}});
  return probe.closest_frame_name(name);
}

// Reader of the <natmo> extension element; all errors name the source, the
// element and the fix.
class ExtensionReader {
 public:
  ExtensionReader(const std::string& source,
                  const std::vector<std::string>& links,
                  const std::vector<std::string>& joints)
      : source_(source), links_(links), joints_(joints) {}

  std::string required(const tinyxml2::XMLElement& e,
                       const char* attribute) const {
    const char* value = e.Attribute(attribute);
    if (value == nullptr) {
      throw ModelError(
          fmt::format("{}: line {}: <natmo><{}> needs the attribute {}=\"...\"",
                      source_, e.GetLineNum(), e.Name(), attribute));
    }
    return value;
  }

  double number(const tinyxml2::XMLElement& e, const char* attribute) const {
    const std::string text = required(e, attribute);
    std::istringstream in(text);
    double value = 0.0;
    std::string rest;
    if (!(in >> value) || (in >> rest) || !std::isfinite(value)) {
      throw ModelError(
          fmt::format("{}: line {}: <natmo><{}> {}=\"{}\" is not a number",
                      source_, e.GetLineNum(), e.Name(), attribute, text));
    }
    return value;
  }

  double non_negative(const tinyxml2::XMLElement& e,
                      const char* attribute) const {
    const double value = number(e, attribute);
    if (value < 0.0) {
      throw ModelError(fmt::format(
          "{}: line {}: <natmo><{}> {}=\"{}\" must not be negative", source_,
          e.GetLineNum(), e.Name(), attribute, required(e, attribute)));
    }
    return value;
  }

  // "x y z" (optional: zero when absent).
  Eigen::Vector3d vector3(const tinyxml2::XMLElement& e, const char* attribute,
                          bool needed) const {
    if (e.Attribute(attribute) == nullptr && !needed)
      return Eigen::Vector3d::Zero();
    const std::string text = required(e, attribute);
    std::istringstream in(text);
    Eigen::Vector3d v;
    std::string rest;
    if (!(in >> v.x() >> v.y() >> v.z()) || (in >> rest) || !v.allFinite()) {
      throw ModelError(fmt::format(
          "{}: line {}: <natmo><{}> {}=\"{}\" must be three numbers separated by spaces",
          source_, e.GetLineNum(), e.Name(), attribute, text));
    }
    return v;
  }

  std::string link(const tinyxml2::XMLElement& e, const char* attribute) const {
    return known(e, attribute, links_, "link");
  }
  std::string joint(const tinyxml2::XMLElement& e,
                    const char* attribute) const {
    return known(e, attribute, joints_, "joint");
  }

 private:
  std::string known(const tinyxml2::XMLElement& e, const char* attribute,
                    const std::vector<std::string>& names,
                    const char* what) const {
    const std::string name = required(e, attribute);
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      throw ModelError(fmt::format(
          "{}: line {}: <natmo><{}> names unknown {} '{}' (did you mean '{}'?)",
          source_, e.GetLineNum(), e.Name(), what, name,
          closest_name(name, names)));
    }
    return name;
  }

  const std::string& source_;
  const std::vector<std::string>& links_;
  const std::vector<std::string>& joints_;
};

struct Extension {
  std::string default_tip;
  std::optional<Eigen::Vector3d> gravity;
  std::map<std::string, double> armature;                       // by joint
  std::map<std::string, std::vector<CollisionShape>> capsules;  // by link
  std::vector<std::pair<std::string, std::string>> disabled_collisions;
};

Extension read_extension(const tinyxml2::XMLElement& robot,
                         const std::string& source,
                         const std::vector<std::string>& links,
                         const std::vector<std::string>& joints) {
  Extension ext;
  const ExtensionReader reader(source, links, joints);
  for (const tinyxml2::XMLElement* natmo = robot.FirstChildElement("natmo");
       natmo != nullptr; natmo = natmo->NextSiblingElement("natmo")) {
    for (const tinyxml2::XMLElement* e = natmo->FirstChildElement();
         e != nullptr; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "tip") {
        ext.default_tip = reader.link(*e, "link");
      } else if (tag == "gravity") {
        ext.gravity = reader.vector3(*e, "xyz", true);
      } else if (tag == "armature") {
        const std::string joint = reader.joint(*e, "joint");
        ext.armature[joint] = reader.non_negative(*e, "value");
      } else if (tag == "capsule") {
        CollisionShape capsule;
        capsule.kind = ShapeKind::kCapsule;
        const std::string link = reader.link(*e, "link");
        capsule.radius = reader.non_negative(*e, "radius");
        capsule.length = reader.non_negative(*e, "length");
        capsule.origin = pose_from_xyz_rpy(reader.vector3(*e, "xyz", false),
                                           reader.vector3(*e, "rpy", false));
        ext.capsules[link].push_back(capsule);
      } else if (tag == "disable_collisions") {
        ext.disabled_collisions.emplace_back(reader.link(*e, "link1"),
                                             reader.link(*e, "link2"));
      } else {
        throw ModelError(fmt::format(
            "{}: line {}: unknown element <{}> in <natmo>; expected tip, gravity, armature, capsule or disable_collisions",
            source, e->GetLineNum(), tag));
      }
    }
  }
  return ext;
}

std::vector<std::string> child_names(const tinyxml2::XMLElement& robot,
                                     const char* tag) {
  std::vector<std::string> names;
  for (const tinyxml2::XMLElement* e = robot.FirstChildElement(tag);
       e != nullptr; e = e->NextSiblingElement(tag)) {
    if (const char* name = e->Attribute("name")) names.emplace_back(name);
  }
  return names;
}

// URDF files often write 0 for a velocity or effort limit they do not know;
// natmo reads that as "no limit" rather than "cannot move".
double limit_or_unlimited(double value) { return value > 0.0 ? value : 1e300; }

// urdfdom reads an <inertial> it cannot parse (a mass, an inertia or an
// origin of "nan", "inf", "1e400") as none at all and goes on; natmo refuses
// it, naming the link. `count` numbers separated by spaces.
void check_inertial_numbers(const tinyxml2::XMLElement& robot,
                            const std::string& source) {
  auto check = [&](const tinyxml2::XMLElement& e, const char* attribute,
                   const char* link, int count) {
    const char* text = e.Attribute(attribute);
    if (text == nullptr) return;
    const char* at = text;
    bool valid = true;
    for (int i = 0; i < count && valid; ++i) {
      char* end = nullptr;
      const double value = std::strtod(at, &end);
      valid = end != at && std::isfinite(value);
      at = end;
    }
    while (std::isspace(static_cast<unsigned char>(*at))) ++at;
    if (!valid || *at != '\0') {
      throw ModelError(
          fmt::format("{}: line {}: link '{}': <{} {}=\"{}\"> is not {}",
                      source, e.GetLineNum(), link, e.Name(), attribute, text,
                      count == 1 ? "a finite number" : "three finite numbers"));
    }
  };
  for (const tinyxml2::XMLElement* link = robot.FirstChildElement("link");
       link != nullptr; link = link->NextSiblingElement("link")) {
    const char* name = link->Attribute("name") ? link->Attribute("name") : "";
    const tinyxml2::XMLElement* inertial = link->FirstChildElement("inertial");
    if (inertial == nullptr) continue;
    if (const auto* mass = inertial->FirstChildElement("mass"))
      check(*mass, "value", name, 1);
    if (const auto* inertia = inertial->FirstChildElement("inertia")) {
      for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"})
        check(*inertia, a, name, 1);
    }
    if (const auto* origin = inertial->FirstChildElement("origin")) {
      check(*origin, "xyz", name, 3);
      check(*origin, "rpy", name, 3);
    }
  }
}

// Every joint must move some mass or inertia, or M(q) is singular and its
// acceleration undefined (a moving link with zero mass and inertia and
// nothing beyond it). Checked on M's diagonal at a configuration inside the
// limits: a zero there is how a degenerate URDF shows.
void check_mass_matrix(const ArmModel& model, const std::string& source) {
  if (model.dof() == 0) return;  // the tip is the base: nothing moves
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.dof());
  q = q.cwiseMax(model.lower_limits()).cwiseMin(model.upper_limits());
  ArmData data(model);
  const Eigen::MatrixXd& m = mass_matrix(model, data, q);
  const double scale = std::max(1.0, m.diagonal().cwiseAbs().maxCoeff());
  for (int i = 0; i < model.dof(); ++i) {
    if (!(m(i, i) > 1e-12 * scale)) {
      throw ModelError(fmt::format(
          "{}: joint '{}' moves no mass or inertia (M(q) is singular): give link '{}' or a link beyond it a positive <mass> and <inertia>",
          source, model.joints[i].name, model.joints[i].child_link));
    }
  }
}

}  // namespace

std::string urdf_with_sphere_collisions(const std::string& urdf_xml,
                                        const ArmModel& model) {
  tinyxml2::XMLDocument document;
  if (document.Parse(urdf_xml.c_str(), urdf_xml.size()) !=
          tinyxml2::XML_SUCCESS ||
      document.FirstChildElement("robot") == nullptr) {
    throw ModelError("the URDF to write spheres into does not parse");
  }
  // Each mesh sphere in the frame of the link it was declared on.
  std::map<std::string, std::vector<std::pair<Eigen::Vector3d, double>>>
      by_link;
  for (const CollisionShape& shape : model.collisions) {
    if (shape.mesh.empty()) continue;
    const std::optional<int> frame = model.find_frame(shape.link);
    const Eigen::Isometry3d body_T_link =
        frame ? model.frames[*frame].placement : Eigen::Isometry3d::Identity();
    by_link[shape.link].emplace_back(
        body_T_link.inverse() * shape.origin.translation(), shape.radius);
  }
  tinyxml2::XMLElement* robot = document.FirstChildElement("robot");
  for (tinyxml2::XMLElement* link = robot->FirstChildElement("link");
       link != nullptr; link = link->NextSiblingElement("link")) {
    const char* name = link->Attribute("name");
    if (name == nullptr) continue;
    const auto spheres = by_link.find(name);
    if (spheres == by_link.end()) continue;
    for (tinyxml2::XMLElement* c = link->FirstChildElement("collision");
         c != nullptr;) {
      tinyxml2::XMLElement* next = c->NextSiblingElement("collision");
      const auto* geometry = c->FirstChildElement("geometry");
      if (geometry && geometry->FirstChildElement("mesh")) link->DeleteChild(c);
      c = next;
    }
    for (const auto& [center, radius] : spheres->second) {
      tinyxml2::XMLElement* collision = document.NewElement("collision");
      tinyxml2::XMLElement* origin = document.NewElement("origin");
      origin->SetAttribute(
          "xyz",
          fmt::format("{} {} {}", center.x(), center.y(), center.z()).c_str());
      collision->InsertEndChild(origin);
      tinyxml2::XMLElement* geometry = document.NewElement("geometry");
      tinyxml2::XMLElement* sphere = document.NewElement("sphere");
      sphere->SetAttribute("radius", fmt::format("{}", radius).c_str());
      geometry->InsertEndChild(sphere);
      collision->InsertEndChild(geometry);
      link->InsertEndChild(collision);
    }
  }
  tinyxml2::XMLPrinter printer;
  document.Print(&printer);
  return printer.CStr();
}

ArmModel load_urdf_string(const std::string& urdf_xml,
                          const std::string& source, const std::string& base,
                          const std::string& tip,
                          const std::string& mesh_folder) {
  tinyxml2::XMLDocument document;
  if (document.Parse(urdf_xml.c_str(), urdf_xml.size()) !=
      tinyxml2::XML_SUCCESS) {
    throw ModelError(fmt::format(
        "{}: malformed XML at line {}: {}; fix the XML syntax there", source,
        document.ErrorLineNum(), describe_xml_error(document)));
  }
  const tinyxml2::XMLElement* robot = document.FirstChildElement("robot");
  if (robot == nullptr) {
    throw ModelError(fmt::format(
        "{}: not a URDF: the top-level element must be <robot name=\"...\">",
        source));
  }

  urdf::ModelInterfaceSharedPtr urdf_model;
  {
    CapturedLog log;
    urdf_model = urdf::parseURDF(urdf_xml);
    if (!urdf_model) {
      const std::string reason = log.joined();
      throw ModelError(
          fmt::format("{}: not a valid URDF: {}", source,
                      reason.empty() ? "urdfdom rejected it" : reason));
    }
  }

  check_inertial_numbers(*robot, source);
  const std::vector<std::string> link_order = child_names(*robot, "link");
  const std::vector<std::string> joint_order = child_names(*robot, "joint");
  const Extension ext = read_extension(*robot, source, link_order, joint_order);

  MeshContext meshes{
      source, mesh_folder, mesh_settings(), mesh_lines(*robot), {}};
  ArmModelBuilder builder(urdf_model->getName());
  if (ext.gravity) builder.set_gravity(*ext.gravity);
  for (const std::string& name : link_order) {
    const urdf::LinkConstSharedPtr link = urdf_model->getLink(name);
    if (!link) continue;
    ArmModelBuilder::LinkSpec spec;
    spec.name = name;
    if (link->inertial) spec.inertial = to_inertial(*link->inertial);
    for (const urdf::CollisionSharedPtr& collision : link->collision_array) {
      if (collision) append_shapes(*collision, name, meshes, spec.collisions);
    }
    if (auto it = ext.capsules.find(name); it != ext.capsules.end()) {
      spec.collisions.insert(spec.collisions.end(), it->second.begin(),
                             it->second.end());
    }
    builder.add_link(std::move(spec));
  }
  for (const std::string& name : joint_order) {
    const urdf::JointConstSharedPtr joint = urdf_model->getJoint(name);
    if (!joint) continue;
    ArmModelBuilder::JointSpec spec;
    spec.name = name;
    spec.parent = joint->parent_link_name;
    spec.child = joint->child_link_name;
    spec.origin = to_isometry(joint->parent_to_joint_origin_transform);
    spec.axis << joint->axis.x, joint->axis.y, joint->axis.z;
    switch (joint->type) {
      case urdf::Joint::REVOLUTE:
        spec.kind = ArmModelBuilder::JointKind::kRevolute;
        break;
      case urdf::Joint::CONTINUOUS:
        spec.kind = ArmModelBuilder::JointKind::kContinuous;
        break;
      case urdf::Joint::PRISMATIC:
        spec.kind = ArmModelBuilder::JointKind::kPrismatic;
        break;
      case urdf::Joint::FIXED:
        spec.kind = ArmModelBuilder::JointKind::kFixed;
        break;
      default:
        throw ModelError(fmt::format(
            "{}: joint '{}' is {}, which natmo does not support: an arm model has revolute, continuous, prismatic and fixed joints only",
            source, name,
            joint->type == urdf::Joint::FLOATING ? "floating" : "planar"));
    }
    if (joint->limits) {
      if (spec.kind != ArmModelBuilder::JointKind::kContinuous &&
          spec.kind != ArmModelBuilder::JointKind::kFixed) {
        spec.lower = joint->limits->lower;
        spec.upper = joint->limits->upper;
      }
      spec.velocity_limit = limit_or_unlimited(joint->limits->velocity);
      spec.effort_limit = limit_or_unlimited(joint->limits->effort);
    }
    if (joint->dynamics) {
      spec.viscous_friction = joint->dynamics->damping;
      spec.coulomb_friction = joint->dynamics->friction;
    }
    if (auto it = ext.armature.find(name); it != ext.armature.end()) {
      if (spec.kind == ArmModelBuilder::JointKind::kFixed) {
        throw ModelError(fmt::format(
            "{}: <natmo><armature joint=\"{}\"> names a fixed joint; armature belongs to moving joints",
            source, name));
      }
      spec.armature = it->second;
    }
    builder.add_joint(std::move(spec));
  }
  for (const auto& [a, b] : ext.disabled_collisions)
    builder.allow_collision(a, b);

  const bool moves = std::any_of(
      builder.joints().begin(), builder.joints().end(), [](const auto& joint) {
        return joint.kind != ArmModelBuilder::JointKind::kFixed;
      });
  if (!moves) {
    throw ModelError(fmt::format(
        "{}: robot '{}' has no revolute, continuous or prismatic joint: natmo needs at least one degree of freedom",
        source, urdf_model->getName()));
  }
  ArmModel model;
  try {
    model = builder.build(base, tip.empty() ? ext.default_tip : tip);
  } catch (const ModelError& error) {
    throw ModelError(fmt::format("{}: {}", source, error.what()));
  }
  // A mimic joint moves as a function of another, a constraint the chain's
  // dynamics do not have: as a joint of its own it would be commanded and
  // simulated as if it were free. Off the chain it is frozen like its subtree.
  for (const Joint& joint : model.joints) {
    const urdf::JointConstSharedPtr urdf_joint =
        urdf_model->getJoint(joint.name);
    if (urdf_joint && urdf_joint->mimic) {
      throw ModelError(fmt::format(
          "{}: joint '{}' mimics joint '{}' (<mimic>), which natmo does not support between the base and the tip: it would move as an independent joint; make it fixed, or choose a tip above it",
          source, joint.name, urdf_joint->mimic->joint_name));
    }
  }
  check_mass_matrix(model, source);
  model.mesh_covers = std::move(meshes.covers);
  return model;
}

ArmModel load_urdf_file(const std::string& path, const std::string& base,
                        const std::string& tip) {
  std::string text, why;
  if (!read_regular_file(path, &text, &why)) {
    throw ModelError(fmt::format(
        "cannot open URDF file '{}': {}; check the path", path, why));
  }
  return load_urdf_string(text, path, base, tip,
                          std::filesystem::path(path).parent_path().string());
}

}  // namespace natmo
