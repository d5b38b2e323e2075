// The planner names of planning.hpp (the list is natmo/ir/enums/planner.def)
// and path lengths, without OMPL headers.
#include "natmo/planning/planning.hpp"

namespace natmo {

const std::vector<std::string>& planner_names() {
  static const std::vector<std::string> names = enum_names<ir::Planner>();
  return names;
}

bool is_planner_name(std::string_view name) {
  return parse_enum<ir::Planner>(name).has_value();
}

double path_length(const std::vector<Eigen::VectorXd>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    length += (path[k] - path[k - 1]).norm();
  }
  return length;
}

}  // namespace natmo
