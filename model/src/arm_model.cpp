#include "natmo/model/arm_model.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

namespace natmo {

std::optional<int> ArmModel::find_frame(std::string_view frame_name) const {
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].name == frame_name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> ArmModel::find_joint(std::string_view joint_name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == joint_name) return static_cast<int>(i);
  }
  return std::nullopt;
}

namespace {

size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                         diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string ArmModel::closest_frame_name(std::string_view frame_name) const {
  std::string best;
  size_t best_distance = std::numeric_limits<size_t>::max();
  for (const Frame& frame : frames) {
    const size_t d = edit_distance(frame_name, frame.name);
    if (d < best_distance) {
      best_distance = d;
      best = frame.name;
    }
  }
  return best;
}

Eigen::VectorXd ArmModel::lower_limits() const {
  Eigen::VectorXd out(dof());
  for (int i = 0; i < dof(); ++i) out[i] = joints[i].lower;
  return out;
}

Eigen::VectorXd ArmModel::upper_limits() const {
  Eigen::VectorXd out(dof());
  for (int i = 0; i < dof(); ++i) out[i] = joints[i].upper;
  return out;
}

Eigen::VectorXd ArmModel::armature() const {
  Eigen::VectorXd out(dof());
  for (int i = 0; i < dof(); ++i) out[i] = joints[i].armature;
  return out;
}

ArmModelBuilder& ArmModelBuilder::add_link(LinkSpec link) {
  links_.push_back(std::move(link));
  return *this;
}

ArmModelBuilder& ArmModelBuilder::add_joint(JointSpec joint) {
  joints_.push_back(std::move(joint));
  return *this;
}

ArmModelBuilder& ArmModelBuilder::set_gravity(const Eigen::Vector3d& g) {
  gravity_ = g;
  return *this;
}

ArmModelBuilder& ArmModelBuilder::allow_collision(std::string link_a,
                                                  std::string link_b) {
  allowed_.emplace_back(std::move(link_a), std::move(link_b));
  return *this;
}

namespace {

// A rotation taking +z onto `axis` (unit), with the smallest angle.
Eigen::Matrix3d rotation_z_to(const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis)
      .toRotationMatrix();
}

bool is_moving(ArmModelBuilder::JointKind kind) {
  return kind != ArmModelBuilder::JointKind::kFixed;
}

std::string list_names(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ", ";
    out += "'" + names[i] + "'";
  }
  return out;
}

// The values of one link, checked before they reach the dynamics: NaN or
// inf would poison every result, and a negative mass or an inertia no rigid
// body has makes M(q) indefinite.
void check_link(const ArmModelBuilder::LinkSpec& link) {
  for (const CollisionShape& shape : link.collisions) {
    if (!shape.origin.matrix().allFinite() || !std::isfinite(shape.radius) ||
        !std::isfinite(shape.length) || !shape.size.allFinite() ||
        shape.radius < 0.0 || shape.length < 0.0 ||
        (shape.size.array() < 0.0).any()) {
      throw ModelError(fmt::format(
          "link '{}': a collision shape has a negative or non-finite size or pose",
          link.name));
    }
  }
  if (!link.inertial) return;
  const Inertial& in = *link.inertial;
  if (!std::isfinite(in.mass) || in.mass < 0.0) {
    throw ModelError(fmt::format(
        "link '{}': the mass is {}; a mass must be finite and not negative (kg)",
        link.name, in.mass));
  }
  if (!in.com.allFinite() || !in.inertia.allFinite()) {
    throw ModelError(fmt::format(
        "link '{}': the centre of mass and the inertia must be finite numbers",
        link.name));
  }
  const double scale = std::max(1e-300, in.inertia.cwiseAbs().maxCoeff());
  if ((in.inertia - in.inertia.transpose()).cwiseAbs().maxCoeff() >
      1e-9 * scale) {
    throw ModelError(
        fmt::format("link '{}': the inertia is not symmetric", link.name));
  }
  const Eigen::Vector3d moments =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(in.inertia,
                                                     Eigen::EigenvaluesOnly)
          .eigenvalues();  // ascending
  const double tolerance = 1e-9 * scale;
  if (moments[0] < -tolerance) {
    throw ModelError(fmt::format(
        "link '{}': the inertia is not positive semi-definite (its smallest principal moment is {}); give moments of inertia >= 0 about the centre of mass",
        link.name, moments[0]));
  }
  // The triangle inequality of the principal moments is not required: the
  // published Puma 560 parameters (Armstrong, Corke) break it at link 3,
  // and M(q) needs only positive semi-definite inertias.
}

void check_joint(const ArmModelBuilder::JointSpec& joint) {
  const double values[] = {joint.lower,
                           joint.upper,
                           joint.velocity_limit,
                           joint.effort_limit,
                           joint.acceleration_limit,
                           joint.armature,
                           joint.viscous_friction,
                           joint.coulomb_friction};
  bool finite = joint.origin.matrix().allFinite() && joint.axis.allFinite();
  for (double v : values) finite = finite && std::isfinite(v);
  if (!finite) {
    throw ModelError(fmt::format(
        "joint '{}': its origin, axis, limits, armature and friction must be finite numbers",
        joint.name));
  }
  if (joint.armature < 0.0 || joint.viscous_friction < 0.0 ||
      joint.coulomb_friction < 0.0) {
    throw ModelError(fmt::format(
        "joint '{}': the armature and the friction must not be negative",
        joint.name));
  }
  if (!(joint.velocity_limit > 0.0) || !(joint.effort_limit > 0.0) ||
      !(joint.acceleration_limit > 0.0)) {
    throw ModelError(fmt::format(
        "joint '{}': the velocity, effort and acceleration limits must be positive",
        joint.name));
  }
}

}  // namespace

ArmModel ArmModelBuilder::build(const std::string& base_in,
                                const std::string& tip_in) const {
  // Index the tree.
  std::map<std::string, int> link_index;
  for (size_t i = 0; i < links_.size(); ++i) {
    if (!link_index.emplace(links_[i].name, static_cast<int>(i)).second) {
      throw ModelError(
          fmt::format("link '{}' is defined twice", links_[i].name));
    }
  }
  if (links_.empty())
    throw ModelError(fmt::format("robot '{}' has no links", name_));
  if (!gravity_.allFinite()) {
    throw ModelError(
        fmt::format("robot '{}': the gravity must be finite", name_));
  }
  for (const LinkSpec& link : links_) check_link(link);
  for (const JointSpec& joint : joints_) check_joint(joint);
  std::vector<int> parent_joint(links_.size(), -1);
  std::vector<std::vector<int>> child_joints(links_.size());
  std::set<std::string> joint_names;
  for (size_t j = 0; j < joints_.size(); ++j) {
    const JointSpec& joint = joints_[j];
    if (!joint_names.insert(joint.name).second) {
      throw ModelError(fmt::format("joint '{}' is defined twice", joint.name));
    }
    auto parent = link_index.find(joint.parent);
    auto child = link_index.find(joint.child);
    if (parent == link_index.end()) {
      throw ModelError(
          fmt::format("joint '{}' names parent link '{}', which is not defined",
                      joint.name, joint.parent));
    }
    if (child == link_index.end()) {
      throw ModelError(
          fmt::format("joint '{}' names child link '{}', which is not defined",
                      joint.name, joint.child));
    }
    if (parent_joint[child->second] != -1) {
      throw ModelError(fmt::format(
          "link '{}' is the child of two joints ('{}' and '{}')", joint.child,
          joints_[parent_joint[child->second]].name, joint.name));
    }
    parent_joint[child->second] = static_cast<int>(j);
    child_joints[parent->second].push_back(static_cast<int>(j));
  }

  auto link_names = [&]() {
    std::vector<std::string> names;
    for (const LinkSpec& link : links_) names.push_back(link.name);
    return names;
  };
  auto unknown_link = [&](const std::string& what, const std::string& name) {
    ArmModel probe;
    for (const LinkSpec& link : links_)
      probe.frames.push_back({link.name, -1, {}});
    return ModelError(fmt::format(
        "unknown {} link '{}' (did you mean '{}'?); links: {}", what, name,
        probe.closest_frame_name(name), list_names(link_names())));
  };

  // The base: the given link, or the tree's single root.
  int base = -1;
  if (!base_in.empty()) {
    auto it = link_index.find(base_in);
    if (it == link_index.end()) throw unknown_link("base", base_in);
    base = it->second;
  } else {
    std::vector<std::string> roots;
    for (size_t i = 0; i < links_.size(); ++i) {
      if (parent_joint[i] == -1) {
        roots.push_back(links_[i].name);
        base = static_cast<int>(i);
      }
    }
    if (roots.size() != 1) {
      throw ModelError(fmt::format(
          "robot '{}' has {} root links ({}): a model must be one tree", name_,
          roots.size(), list_names(roots)));
    }
  }

  // Moving-joint depth of every link below the base (-1: not below it).
  std::vector<int> depth(links_.size(), -1);
  std::vector<int> order{base};  // breadth-first from the base
  depth[base] = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    for (int j : child_joints[order[k]]) {
      const int child = link_index.at(joints_[j].child);
      if (depth[child] != -1) throw ModelError("the link tree has a cycle");
      depth[child] = depth[order[k]] + (is_moving(joints_[j].kind) ? 1 : 0);
      order.push_back(child);
    }
  }

  // The tip: the given link, or the deepest leaf by moving joints.
  int tip = -1;
  if (!tip_in.empty()) {
    auto it = link_index.find(tip_in);
    if (it == link_index.end()) throw unknown_link("tip", tip_in);
    tip = it->second;
    if (depth[tip] == -1) {
      throw ModelError(fmt::format(
          "no path from base link '{}' to tip link '{}': the tip must lie below the base in the link tree",
          links_[base].name, tip_in));
    }
  } else {
    for (int link : order) {
      if (child_joints[link].empty() && (tip == -1 || depth[link] > depth[tip]))
        tip = link;
    }
  }

  // The chain of joints from the base to the tip.
  std::vector<int> chain;
  for (int link = tip; link != base;
       link = link_index.at(joints_[parent_joint[link]].parent)) {
    chain.push_back(parent_joint[link]);
  }
  std::reverse(chain.begin(), chain.end());
  std::vector<bool> on_chain(joints_.size(), false);
  for (int j : chain) on_chain[j] = true;

  ArmModel model;
  model.name = name_;
  model.base_link = links_[base].name;
  model.tip_link = links_[tip].name;
  model.gravity = gravity_;

  // Where each link sits: body index and the link frame in that body frame.
  std::vector<int> link_body(links_.size(), -2);  // -2: not part of the model
  std::vector<Eigen::Isometry3d> body_T_link(links_.size(),
                                             Eigen::Isometry3d::Identity());
  link_body[base] = -1;
  for (int j : chain) {
    const JointSpec& spec = joints_[j];
    const int parent = link_index.at(spec.parent);
    const int child = link_index.at(spec.child);
    const Eigen::Isometry3d body_T_joint = body_T_link[parent] * spec.origin;
    if (!is_moving(spec.kind)) {
      link_body[child] = link_body[parent];
      body_T_link[child] = body_T_joint;
      continue;
    }
    const double axis_norm = spec.axis.norm();
    if (!(axis_norm > 1e-12) || !std::isfinite(axis_norm)) {
      throw ModelError(
          fmt::format("joint '{}' has a zero or invalid axis", spec.name));
    }
    const Eigen::Matrix3d align = rotation_z_to(spec.axis / axis_norm);
    Joint joint;
    joint.name = spec.name;
    joint.child_link = spec.child;
    joint.type = spec.kind == JointKind::kPrismatic ? JointType::kPrismatic
                                                    : JointType::kRevolute;
    joint.parent = link_body[parent];
    joint.placement = body_T_joint;
    joint.placement.linear() = body_T_joint.linear() * align;
    if (spec.kind != JointKind::kContinuous) {
      joint.lower = spec.lower;
      joint.upper = spec.upper;
      if (joint.lower > joint.upper) {
        throw ModelError(fmt::format(
            "joint '{}' has lower limit {} above its upper limit {}", spec.name,
            spec.lower, spec.upper));
      }
    }
    joint.velocity_limit = spec.velocity_limit;
    joint.effort_limit = spec.effort_limit;
    joint.acceleration_limit = spec.acceleration_limit;
    joint.armature = spec.armature;
    joint.viscous_friction = spec.viscous_friction;
    joint.coulomb_friction = spec.coulomb_friction;
    model.joints.push_back(joint);
    link_body[child] = model.dof() - 1;
    body_T_link[child] = Eigen::Isometry3d::Identity();
    body_T_link[child].linear() = align.transpose();
    if (!links_[child].inertial) {
      throw ModelError(fmt::format(
          "link '{}' has no <inertial>: every link moved by a joint needs mass and inertia for dynamics; add <inertial> with <mass>, <origin> and <inertia> to it",
          spec.child));
    }
  }

  // Subtrees hanging off the chain (and below the tip) ride rigidly on the
  // body they hang from, frozen at zero joint positions.
  for (int link : order) {
    if (link_body[link] == -2) continue;
    for (int j : child_joints[link]) {
      if (on_chain[j]) continue;
      const int child = link_index.at(joints_[j].child);
      link_body[child] = link_body[link];
      body_T_link[child] = body_T_link[link] * joints_[j].origin;
    }
  }

  // Frames, inertials and collision shapes of every link in the model.
  for (int link : order) {
    const int body = link_body[link];
    const LinkSpec& spec = links_[link];
    if (body == -2) {
      if (!spec.collisions.empty())
        model.collisions_beyond_tip.push_back(spec.name);
      continue;
    }
    model.frames.push_back({spec.name, body, body_T_link[link]});
    if (body >= 0 && spec.inertial) {
      model.joints[body].inertial =
          model.joints[body].inertial +
          spec.inertial->transformed(body_T_link[link]);
    }
    for (CollisionShape shape : spec.collisions) {
      shape.body = body;
      shape.link = spec.name;
      shape.origin = body_T_link[link] * shape.origin;
      model.collisions.push_back(shape);
    }
  }
  model.tip_frame = *model.find_frame(links_[tip].name);

  // Collision pairs not checked: adjacent bodies always, and the listed ones.
  std::set<std::pair<int, int>> allowed;
  for (int i = 0; i < model.dof(); ++i)
    allowed.insert({model.joints[i].parent, i});
  for (const auto& [a, b] : allowed_) {
    auto ia = link_index.find(a);
    auto ib = link_index.find(b);
    if (ia == link_index.end()) throw unknown_link("allowed-collision", a);
    if (ib == link_index.end()) throw unknown_link("allowed-collision", b);
    const int ba = link_body[ia->second], bb = link_body[ib->second];
    if (ba == -2 || bb == -2 || ba == bb) continue;
    allowed.insert({std::min(ba, bb), std::max(ba, bb)});
  }
  model.allowed_collisions.assign(allowed.begin(), allowed.end());
  return model;
}

}  // namespace natmo
