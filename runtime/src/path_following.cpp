// Following a replanned path with waypoint attractors (path_following.hpp).
#include "natmo/runtime/path_following.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/runtime/simulation.hpp"

namespace natmo {

Eigen::MatrixXd waypoint_stiffness(const ArmModel& model, const ir::Task& task,
                                   const Eigen::VectorXd& q) {
  const int n = model.dof();
  ArmData data(model);
  const Eigen::MatrixXd& mass = mass_matrix(model, data, q);
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) {
    const double m = mass(j, j);
    const double d = task.damping.size() == 0 ? 0.0 : task.damping(j, j);
    const double critical = d > 0.0 ? d / (2.0 * m) : kMinWaypointFrequency;
    const double w =
        std::clamp(critical, kMinWaypointFrequency, kMaxWaypointFrequency);
    k(j, j) = m * w * w;
  }
  return k;
}

ir::Task waypoint_task(const ir::Task& task, const Eigen::VectorXd& waypoint,
                       const Eigen::MatrixXd& stiffness,
                       std::vector<int>* term_of, double guard) {
  ir::Task copy = task;
  copy.terms.clear();
  if (term_of) term_of->clear();
  for (int t = 0; t < static_cast<int>(task.terms.size()); ++t) {
    if (is_goal_term(task.terms[t])) continue;
    copy.terms.push_back(task.terms[t]);
    ir::Potential& potential = copy.terms.back().potential;
    if (guard > 0.0 && potential.kind == ir::PotentialKind::kFiras &&
        potential.rho0 > guard) {
      potential.rho0 = guard;
    }
    if (term_of) term_of->push_back(t);
  }
  ir::Term goal;
  goal.name = "waypoint";
  goal.statement = "replan";
  goal.map.kind = ir::MapKind::kJoints;
  for (int j = 0; j < waypoint.size(); ++j) goal.map.joints.push_back(j);
  goal.potential.kind = ir::PotentialKind::kQuadratic;
  goal.potential.target = waypoint;
  goal.potential.stiffness = stiffness;
  goal.loc = task.replan.loc;
  copy.terms.push_back(std::move(goal));
  if (term_of) term_of->push_back(-1);
  return copy;
}

WaypointFollower::WaypointFollower(
    const ArmModel& model, const ir::Task& task,
    const std::vector<Eigen::VectorXd>& waypoints,
    const Eigen::MatrixXd& stiffness, int plan, const PathFollowOptions& options,
    double t_start, double guard)
    : options_(options), waypoints_(waypoints), since_(t_start) {
  if (waypoints_.empty()) {
    throw SimulationError("replan: a plan needs at least one waypoint");
  }
  for (size_t k = 0; k < waypoints_.size(); ++k) {
    tasks_.push_back(std::make_unique<ir::Task>(
        waypoint_task(task, waypoints_[k], stiffness, &term_of_, guard)));
    laws_.push_back(std::make_unique<Law>(model, *tasks_.back()));
    modes_.push_back(fmt::format("plan {} waypoint {}", plan, k + 1));
  }
}

void WaypointFollower::cap_influence(const Eigen::VectorXd& start,
                                     double fraction) {
  for (size_t k = 0; k < laws_.size(); ++k) {
    laws_[k]->cap_influence_at(waypoints_[k], fraction);
    laws_[k]->cap_influence_at(k == 0 ? start : waypoints_[k - 1], fraction);
  }
}

WaypointFollower::Step WaypointFollower::update(
    double t, const Eigen::Ref<const Eigen::VectorXd>& q,
    const Eigen::Ref<const Eigen::VectorXd>& qd) {
  const bool last = current_ + 1 == size();
  const double distance = (q - waypoints_[current_]).norm();
  const double reach =
      last ? options_.final_distance : options_.funnel_distance;
  const double speed = qd.norm();
  if ((distance < reach && speed < options_.funnel_speed) ||
      (distance < kRestDistance && speed < kRestSpeed &&
       t - since_ > kRestTime)) {
    if (last) return Step::kArrived;
    ++current_;
    since_ = t;
    return Step::kSwitched;
  }
  if (t - since_ > options_.waypoint_timeout) return Step::kTimedOut;
  return Step::kFollowing;
}

}  // namespace natmo
