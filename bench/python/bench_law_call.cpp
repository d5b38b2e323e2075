// bench_law_call FILE [TASK]: the median time of one Law::torque call of the
// task's law, in ns, over 51 batches of 10,000 calls at its start (qd 0.1
// rad/s on every joint), as law_overhead.py calls it from Python.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <vector>

#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/runtime/law.hpp"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: bench_law_call FILE [TASK]\n";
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
    const natmo::ir::Task* task =
        argc == 3 ? program.find_task(argv[2]) : &program.tasks.front();
    if (!task) {
      std::cerr << "bench_law_call: no task " << argv[2] << "\n";
      return 2;
    }
    natmo::Law law(*c->arm, *task);
    // As natmo.Program.law builds it.
    if (task->on_limit == natmo::ir::LimitAction::kGovern)
      law.govern_limits(1e-3, 0.99);
    const Eigen::VectorXd q = task->start;
    const Eigen::VectorXd qd = Eigen::VectorXd::Constant(law.dof(), 0.1);
    constexpr int kBatches = 51, kCalls = 10000;
    std::vector<double> per_call;
    // Summed and checked, so that the calls cannot be optimised away.
    double sum = 0.0;
    for (int b = 0; b < kBatches; ++b) {
      const auto start = std::chrono::steady_clock::now();
      for (int i = 0; i < kCalls; ++i) sum += law.torque(q, qd)[0];
      const std::chrono::duration<double, std::nano> elapsed =
          std::chrono::steady_clock::now() - start;
      per_call.push_back(elapsed.count() / kCalls);
    }
    std::nth_element(per_call.begin(), per_call.begin() + kBatches / 2,
                     per_call.end());
    std::cout << fmt::format("{:.1f}\n", per_call[kBatches / 2]);
    if (!std::isfinite(sum)) {
      std::cerr << "bench_law_call: the torque is not finite\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << "bench_law_call: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
