#include "kdl_chain.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <algorithm>
#include <deque>
#include <kdl/frames.hpp>
#include <kdl/joint.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>
#include <stdexcept>

namespace natmo::testing {
namespace {

KDL::Vector to_kdl(const urdf::Vector3& v) {
  return KDL::Vector(v.x, v.y, v.z);
}

KDL::Frame to_kdl(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  return KDL::Frame(KDL::Rotation::Quaternion(r.x, r.y, r.z, r.w),
                    to_kdl(pose.position));
}

// The link's own inertial in its link frame. URDF gives the inertia about the
// COM in the <inertial> frame; KDL's operator* with a Frame moves it into the
// link frame (rotation and reference point).
KDL::RigidBodyInertia own_inertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  const KDL::RigidBodyInertia in_inertial_frame(
      in.mass, KDL::Vector::Zero(),
      KDL::RotationalInertia(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz));
  return to_kdl(in.origin) * in_inertial_frame;
}

// Inertia of `link` plus every subtree below it, in the link frame, with all
// joints below at zero. `skip` (may be null) is a child link left out: the
// next link on the chain.
KDL::RigidBodyInertia subtree_inertia(const urdf::Link& link,
                                      const urdf::Link* skip) {
  KDL::RigidBodyInertia total = own_inertia(link);
  for (const urdf::JointSharedPtr& joint : link.child_joints) {
    const urdf::LinkSharedPtr child = [&] {
      for (const urdf::LinkSharedPtr& l : link.child_links)
        if (l->name == joint->child_link_name) return l;
      return urdf::LinkSharedPtr();
    }();
    if (!child || child.get() == skip) continue;
    // Joint at zero: the child frame is the joint origin.
    total = total + to_kdl(joint->parent_to_joint_origin_transform) *
                        subtree_inertia(*child, nullptr);
  }
  return total;
}

}  // namespace

KdlChain kdl_chain_from_urdf(const std::string& urdf_xml,
                             const std::string& base, const std::string& tip,
                             const KdlChainOptions& options) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model)
    throw std::runtime_error("kdl_chain: urdfdom cannot parse the URDF");
  const urdf::LinkConstSharedPtr tip_link = model->getLink(tip);
  if (!tip_link) throw std::runtime_error("kdl_chain: no link '" + tip + "'");
  if (!model->getLink(base))
    throw std::runtime_error("kdl_chain: no link '" + base + "'");

  // Walk up from the tip to the base, then build the chain downwards.
  std::vector<const urdf::Link*> path;  // tip ... first link below base
  for (const urdf::Link* link = tip_link.get(); link->name != base;) {
    path.push_back(link);
    const urdf::LinkSharedPtr parent = link->getParent();
    if (!parent)
      throw std::runtime_error("kdl_chain: link '" + base +
                               "' is not an ancestor of '" + tip + "'");
    link = parent.get();
  }
  std::reverse(path.begin(), path.end());

  KdlChain out;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const urdf::Link& link = *path[i];
    const urdf::Joint& joint = *link.parent_joint;
    const urdf::Link* next = i + 1 < path.size() ? path[i + 1] : nullptr;
    // Joint origin = the child link frame at q = 0, in the parent link frame.
    const KDL::Frame parent_to_child =
        to_kdl(joint.parent_to_joint_origin_transform);
    // URDF gives the axis in the joint (= child) frame; KDL wants it in the
    // parent frame.
    const KDL::Vector axis_in_parent = parent_to_child.M * to_kdl(joint.axis);
    const auto inertia_it = options.joint_inertia.find(joint.name);
    const double rotor =
        inertia_it == options.joint_inertia.end() ? 0.0 : inertia_it->second;

    KDL::Joint kdl_joint(joint.name, KDL::Joint::None);
    switch (joint.type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
        kdl_joint = KDL::Joint(joint.name, parent_to_child.p, axis_in_parent,
                               KDL::Joint::RotAxis, 1.0, 0.0, rotor);
        break;
      case urdf::Joint::PRISMATIC:
        kdl_joint = KDL::Joint(joint.name, parent_to_child.p, axis_in_parent,
                               KDL::Joint::TransAxis, 1.0, 0.0, rotor);
        break;
      case urdf::Joint::FIXED:
        break;
      default:
        throw std::runtime_error(
            "kdl_chain: joint '" + joint.name +
            "' is neither revolute, continuous, prismatic nor fixed");
    }
    // The inertia of a KDL segment is expressed in its tip frame, which is
    // the child link frame here.
    out.chain.addSegment(KDL::Segment(link.name, kdl_joint, parent_to_child,
                                      subtree_inertia(link, next)));
    out.segment_links.push_back(link.name);
    const bool moves = joint.type != urdf::Joint::FIXED;
    out.segment_moves.push_back(moves);
    if (moves) out.joint_names.push_back(joint.name);
  }
  return out;
}

KDL::ChainFdSolver_RNE& kdl_forward_dynamics(const KDL::Chain& chain,
                                             const KDL::Vector& gravity) {
  // Reachable from these statics to the end, so a leak checker does not
  // count them. The solver holds a reference to its chain: the copies stay.
  static auto* const chains = new std::deque<KDL::Chain>;
  static auto* const solvers = new std::deque<KDL::ChainFdSolver_RNE*>;
  chains->push_back(chain);
  solvers->push_back(new KDL::ChainFdSolver_RNE(chains->back(), gravity));
  return *solvers->back();
}

}  // namespace natmo::testing
