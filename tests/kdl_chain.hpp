// URDF -> KDL::Chain, for the oracle tests and the benchmark only (never
// linked into natmo_runtime). It reads the URDF with urdfdom and builds the
// chain with KDL's own algebra, so that the oracle shares no code with
// natmo's model builder: an error in one does not hide in the other.
#pragma once

#include <kdl/chain.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/frames.hpp>
#include <map>
#include <string>
#include <vector>

namespace natmo::testing {

struct KdlChain {
  KDL::Chain chain;
  // One entry per KDL segment, in chain order: the URDF link at the segment's
  // tip and whether its joint moves.
  std::vector<std::string> segment_links;
  std::vector<bool> segment_moves;
  // Names of the moving joints, in the order of KDL's joint arrays.
  std::vector<std::string> joint_names;
};

struct KdlChainOptions {
  // Rotor inertia per joint name, put into KDL::Joint's `inertia` (KDL adds it
  // on the diagonal of the mass matrix and to the RNE torque). Empty: none.
  std::map<std::string, double> joint_inertia;
};

// The chain from link `base` to link `tip` of the URDF text. Fixed joints on
// the path become KDL::Joint::None segments; revolute and continuous joints
// RotAxis, prismatic TransAxis. Subtrees hanging off the path (and everything
// beyond the tip) are merged rigidly, at their joints' zero positions, into
// the inertia of the link they hang from. Throws std::runtime_error naming
// the link or joint when the URDF cannot be turned into such a chain.
KdlChain kdl_chain_from_urdf(const std::string& urdf_xml,
                             const std::string& base, const std::string& tip,
                             const KdlChainOptions& options = {});

// KDL's forward-dynamics solver for a copy of `chain`, kept until the program
// ends and never destroyed. Its destructor is defined in KDL's header, so it
// would be compiled here, with natmo's Eigen heap blocks
// (cmake/natmo_arch.cmake), and free the Eigen members that libkdl allocated
// with plain malloc.
KDL::ChainFdSolver_RNE& kdl_forward_dynamics(const KDL::Chain& chain,
                                             const KDL::Vector& gravity);

}  // namespace natmo::testing
