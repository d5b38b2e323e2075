// natmo_law_probe FILE TASK Q QD [OBJECT X,Y,Z]: the C++ law's torque at
// (Q, QD) (comma-separated, SI), one value per line, to 17 digits, for the
// Python module's tests to compare with law.torque. With OBJECT, the scene
// object of that name is first moved to (X, Y, Z). Exit 2 on bad input.
#include <fmt/format.h>

#include <Eigen/Core>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/runtime/law.hpp"

namespace {

Eigen::VectorXd numbers(const std::string& text) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) values.push_back(std::stod(item));
  return Eigen::Map<Eigen::VectorXd>(values.data(),
                                     static_cast<Eigen::Index>(values.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5 && argc != 7) {
    std::cerr << "usage: natmo_law_probe FILE TASK Q QD [OBJECT X,Y,Z]\n";
    return 2;
  }
  try {
    auto c = natmo::compiler::load_file(argv[1]);
    natmo::compiler::check_if_parsed(*c);
    if (c->diags.has_errors()) {
      std::cerr << c->diags.render();
      return 2;
    }
    const natmo::ir::Program program = natmo::compiler::lower(*c, {});
    const natmo::ir::Task* task = program.find_task(argv[2]);
    if (!task) {
      std::cerr << "no task " << argv[2] << "\n";
      return 2;
    }
    natmo::Law law(*c->arm, *task);
    // As natmo.Program.law does, with its default control period.
    if (task->on_limit == natmo::ir::LimitAction::kGovern)
      law.govern_limits(1e-3, 0.99);
    if (argc == 7) {
      const int k = law.object_index(argv[5]);
      if (k < 0) {
        std::cerr << "no object " << argv[5] << "\n";
        return 2;
      }
      Eigen::Isometry3d pose = law.objects()[k].pose;
      pose.translation() = numbers(argv[6]);
      law.set_object_pose(k, pose);
    }
    const Eigen::VectorXd& tau = law.torque(numbers(argv[3]), numbers(argv[4]));
    for (double t : tau) std::cout << fmt::format("{:.17g}\n", t);
  } catch (const std::exception& e) {
    std::cerr << "natmo_law_probe: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
