// CollisionChecker: whole-arm validity of configurations for the planner.
// Robot primitives are placed by forward kinematics and tested against the
// scene objects (behind the obstacle broad phase, model/broad_phase.hpp) and
// against each other (behind two levels of bounding-sphere culling: one
// sphere per link, then one per primitive).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "natmo/model/broad_phase.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/planning/planning.hpp"
#include "natmo/runtime/potentials.hpp"

namespace natmo {
namespace {

bool is_allowed(const ArmModel& model, int body_a, int body_b) {
  const std::pair<int, int> key{std::min(body_a, body_b),
                                std::max(body_a, body_b)};
  return std::binary_search(model.allowed_collisions.begin(),
                            model.allowed_collisions.end(), key);
}

// Centres closer than `reach` (squared compare; reach <= 0 never culls).
bool near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double reach) {
  return (a - b).squaredNorm() < reach * reach;
}

// Signed distance of two robot primitives; sphere pairs in closed form.
double pair_distance(const Solid& a, const Solid& b) {
  if (a.kind == ShapeKind::kSphere && b.kind == ShapeKind::kSphere) {
    return (a.center() - b.center()).norm() - (a.radius + b.radius);
  }
  return natmo::distance(a, b).distance;
}

// "link panda_link5 touches object shelf (-3.1 mm)": objects by name when
// known, else by index.
std::string describe_contact(const Contact& contact, const ArmModel& model,
                             const std::vector<std::string>& names) {
  auto link = [&](int collision) -> std::string {
    if (collision < 0 || collision >= static_cast<int>(model.collisions.size()))
      return fmt::format("collision primitive {}", collision);
    return fmt::format("link {}", model.collisions[collision].link);
  };
  const double mm = contact.distance * 1e3;
  switch (contact.kind) {
    case Contact::Kind::kNone:
      return "no contact";
    case Contact::Kind::kLimit: {
      if (contact.joint < 0 || contact.joint >= model.dof())
        return fmt::format("joint {} is outside its limits", contact.joint);
      const Joint& j = model.joints[contact.joint];
      return fmt::format("joint {} is outside its limits [{:.4g}, {:.4g}]",
                         j.name, j.lower, j.upper);
    }
    case Contact::Kind::kObject: {
      const int k = contact.other;
      const std::string object =
          k >= 0 && k < static_cast<int>(names.size()) && !names[k].empty()
              ? names[k]
              : fmt::format("{}", k);
      if (contact.distance < 0.0) {
        return fmt::format("{} touches object {} ({:.1f} mm)",
                           link(contact.collision), object, mm);
      }
      return fmt::format("{} is within the margin of object {} ({:.1f} mm)",
                         link(contact.collision), object, mm);
    }
    case Contact::Kind::kSelf:
      return fmt::format("{} touches {} ({:.1f} mm)", link(contact.collision),
                         link(contact.other), mm);
  }
  return "?";
}

}  // namespace

std::string Contact::describe(
    const ArmModel& model, const std::vector<ir::SceneObject>* objects) const {
  std::vector<std::string> names;
  if (objects != nullptr) {
    for (const ir::SceneObject& object : *objects) names.push_back(object.name);
  }
  return describe_contact(*this, model, names);
}

std::string CollisionChecker::describe(const Contact& contact) const {
  return describe_contact(contact, model_, object_names_);
}

CollisionChecker::CollisionChecker(const ArmModel& model,
                                   const std::vector<ir::SceneObject>& objects,
                                   CollisionCheckOptions options)
    : CollisionChecker(model, scene_solids(objects), options) {
  for (const ir::SceneObject& object : objects) {
    object_names_.push_back(object.name);
  }
}

CollisionChecker::CollisionChecker(const ArmModel& model,
                                   std::vector<Solid> objects,
                                   CollisionCheckOptions options)
    : model_(model),
      objects_(std::move(objects)),
      options_(options),
      data_(model),
      object_phase_(primitive_broad_phase(
          model, objects_, PrimitiveClusters::kPerLink, options.margin)) {
  const int count = static_cast<int>(model.collisions.size());
  placed_.resize(count);
  primitive_bound_.assign(count, 0.0);

  // Group the primitives by URDF link (a body may carry several merged
  // links, e.g. link 7 with the hand and fingers: finer groups cull more),
  // in order of first appearance.
  std::vector<int> group_of(count), first_of_group;
  for (int c = 0; c < count; ++c) {
    const CollisionShape& shape = model.collisions[c];
    int g = 0;
    while (g < static_cast<int>(groups_.size()) &&
           !(groups_[g].body == shape.body &&
             model.collisions[first_of_group[g]].link == shape.link)) {
      ++g;
    }
    if (g == static_cast<int>(groups_.size())) {
      groups_.push_back({shape.body, Eigen::Vector3d::Zero(), 0.0, 0, 0});
      first_of_group.push_back(c);
    }
    group_of[c] = g;
  }
  for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
    BodyGroup& group = groups_[g];
    group.begin = static_cast<int>(primitives_.size());
    for (int c = 0; c < count; ++c) {
      const CollisionShape& shape = model.collisions[c];
      if (group_of[c] != g) continue;
      const double bound =
          Solid::placed(shape, Eigen::Isometry3d::Identity()).bounding_radius();
      primitives_.push_back({c, shape.origin.translation(), bound});
      primitive_bound_[c] = bound;
    }
    group.end = static_cast<int>(primitives_.size());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int p = group.begin; p < group.end; ++p) mean += primitives_[p].center;
    mean /= static_cast<double>(group.end - group.begin);
    double bound = 0.0;
    for (int p = group.begin; p < group.end; ++p) {
      bound = std::max(
          bound, (primitives_[p].center - mean).norm() + primitives_[p].bound);
    }
    group.center = mean;
    group.bound = bound;
  }
  group_center_.assign(groups_.size(), Eigen::Vector3d::Zero());

  // Self-collision pairs: primitives of two different bodies, at least one
  // moving (two base primitives never change), body pair not allowed.
  const int groups = static_cast<int>(groups_.size());
  for (int a = 0; a < groups; ++a) {
    for (int b = a + 1; b < groups; ++b) {
      const int body_a = groups_[a].body, body_b = groups_[b].body;
      if (body_a == body_b || (body_a < 0 && body_b < 0)) continue;
      if (is_allowed(model, body_a, body_b)) continue;
      GroupPair pair{a, b, static_cast<int>(self_pairs_.size()), 0};
      for (int i = groups_[a].begin; i < groups_[a].end; ++i) {
        for (int j = groups_[b].begin; j < groups_[b].end; ++j) {
          self_pairs_.emplace_back(primitives_[i].collision,
                                   primitives_[j].collision);
        }
      }
      pair.end = static_cast<int>(self_pairs_.size());
      group_pairs_.push_back(pair);
    }
  }
  // Every primitive placed once (kind and size; the base ones for good, the
  // base frame being the world); place() then moves the moving ones.
  for (int c = 0; c < count; ++c) {
    placed_[c] =
        Solid::placed(model.collisions[c], Eigen::Isometry3d::Identity());
  }
}

void CollisionChecker::place(const Eigen::Ref<const Eigen::VectorXd>& q) {
  forward_kinematics(model_, data_, q);
  const int count = static_cast<int>(model_.collisions.size());
  for (int c = 0; c < count; ++c) {
    const CollisionShape& shape = model_.collisions[c];
    if (shape.body < 0) continue;
    const Eigen::Isometry3d& pose = data_.body_pose[shape.body];
    if (shape.kind == ShapeKind::kSphere) {
      // A sphere needs only its centre.
      placed_[c].pose.translation() = pose * shape.origin.translation();
    } else {
      placed_[c] = Solid::placed(shape, pose);
    }
  }
  for (size_t g = 0; g < groups_.size(); ++g) {
    const int body = groups_[g].body;
    group_center_[g] =
        body < 0 ? groups_[g].center
                 : Eigen::Vector3d(data_.body_pose[body] * groups_[g].center);
  }
}

bool CollisionChecker::valid(const Eigen::Ref<const Eigen::VectorXd>& q) {
  ++checks_;
  return first_contact(q).kind == Contact::Kind::kNone;
}

Contact CollisionChecker::first_contact(
    const Eigen::Ref<const Eigen::VectorXd>& q) {
  Contact contact;
  if (options_.check_limits) {
    for (int i = 0; i < model_.dof(); ++i) {
      const Joint& joint = model_.joints[i];
      if (!(q[i] >= joint.lower && q[i] <= joint.upper)) {
        contact.kind = Contact::Kind::kLimit;
        contact.joint = i;
        return contact;
      }
    }
  }
  place(q);

  // The first pair closer than the margin, in the broad phase's order.
  const double margin = options_.margin;
  object_phase_.for_each_candidate(
      data_.body_pose, [&](int, const BroadPhase::Element& element, int object,
                           const Eigen::Isometry3d&) {
        const double d =
            natmo::distance(placed_[element.id], objects_[object]).distance;
        if (!(d < margin)) return true;
        contact.kind = Contact::Kind::kObject;
        contact.collision = element.id;
        contact.other = object;
        contact.distance = d;
        return false;
      });
  if (contact.kind != Contact::Kind::kNone) return contact;

  if (!options_.self_collision) return contact;
  for (const GroupPair& pair : group_pairs_) {
    const BodyGroup& a = groups_[pair.a];
    const BodyGroup& b = groups_[pair.b];
    const Eigen::Vector3d& center_b = group_center_[pair.b];
    if (!near(group_center_[pair.a], center_b, a.bound + b.bound)) continue;
    // Each primitive of a against b's bounding sphere first, then against
    // b's primitives (the pairs of self_pairs_, in the same order).
    for (int p = a.begin; p < a.end; ++p) {
      const int i = primitives_[p].collision;
      const Solid& solid_i = placed_[i];
      if (!near(solid_i.center(), center_b, primitives_[p].bound + b.bound))
        continue;
      for (int o = b.begin; o < b.end; ++o) {
        const int j = primitives_[o].collision;
        const Solid& solid_j = placed_[j];
        // Sphere pairs (the common case) are culled by their overlap test.
        const double reach = solid_i.kind == ShapeKind::kSphere &&
                                     solid_j.kind == ShapeKind::kSphere
                                 ? solid_i.radius + solid_j.radius
                                 : primitives_[p].bound + primitives_[o].bound;
        if (!near(solid_i.center(), solid_j.center(), reach)) continue;
        const double d = pair_distance(solid_i, solid_j);
        if (d < 0.0) {
          contact.kind = Contact::Kind::kSelf;
          contact.collision = i;
          contact.other = j;
          contact.distance = d;
          return contact;
        }
      }
    }
  }
  return contact;
}

double CollisionChecker::min_object_clearance(
    const Eigen::Ref<const Eigen::VectorXd>& q) {
  place(q);
  double clearance = std::numeric_limits<double>::infinity();
  for (int c = 0; c < static_cast<int>(model_.collisions.size()); ++c) {
    if (model_.collisions[c].body < 0) continue;
    for (const Solid& object : objects_) {
      clearance =
          std::min(clearance, natmo::distance(placed_[c], object).distance);
    }
  }
  return clearance;
}

double CollisionChecker::min_self_clearance(
    const Eigen::Ref<const Eigen::VectorXd>& q) {
  double clearance = std::numeric_limits<double>::infinity();
  if (!options_.self_collision) return clearance;
  place(q);
  for (const auto& [i, j] : self_pairs_) {
    clearance = std::min(clearance, pair_distance(placed_[i], placed_[j]));
  }
  return clearance;
}

}  // namespace natmo
