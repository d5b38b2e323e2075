// Path lengths, without OMPL headers.
#include "natmo/planning/planning.hpp"

namespace natmo {

double path_length(const std::vector<Eigen::VectorXd>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    length += (path[k] - path[k - 1]).norm();
  }
  return length;
}

}  // namespace natmo
