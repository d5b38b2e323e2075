// The planner names of planning.hpp and PlanStatus names, without OMPL
// headers, so that the compiler can check `on stall replan with NAME`.
#include <algorithm>

#include "natmo/runtime/planning.hpp"

namespace natmo {

std::string_view to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSolved:
      return "solved";
    case PlanStatus::kTimeout:
      return "timeout";
    case PlanStatus::kStartInCollision:
      return "start_in_collision";
    case PlanStatus::kGoalInCollision:
      return "goal_in_collision";
    case PlanStatus::kNoIkSolution:
      return "no_ik_solution";
    case PlanStatus::kUnknownPlanner:
      return "unknown_planner";
    case PlanStatus::kError:
      return "error";
  }
  return "?";
}

const std::vector<std::string>& planner_names() {
  static const std::vector<std::string> names = {
      "rrtconnect",  "rrt",    "rrtstar", "informedrrtstar",
      "bitstar",     "prm",    "prmstar", "lazyprm",
      "lazyprmstar", "kpiece", "bkpiece", "lbkpiece",
      "est",         "sbl",    "stride",  "fmt",
      "trrt"};
  return names;
}

bool is_planner_name(std::string_view name) {
  const auto& names = planner_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

double path_length(const std::vector<Eigen::VectorXd>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    length += (path[k] - path[k - 1]).norm();
  }
  return length;
}

}  // namespace natmo
