// Compiles a task from text, builds its law and steps the arm's dynamics
// under it until the joints reach the goal. Exit 0 when they do, 1 when not,
// 2 when the task does not compile.
#include <Eigen/Core>
#include <iostream>

#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/lower.hpp"
#include "natmo/model/arm_data.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/runtime/law.hpp"

int main() {
  const char* text = R"(use robot planar2r
task swing {
  start q [0, 0]
  goal q [0.8, -0.5] stiffness 900
  damping 120
  gravity compensate
}
)";
  auto compilation = natmo::compiler::load_string("swing.natmo", text);
  natmo::compiler::check_if_parsed(*compilation);
  if (compilation->diags.has_errors()) {
    std::cerr << compilation->diags.render();
    return 2;
  }
  const natmo::ir::Program program = natmo::compiler::lower(*compilation, {});
  const natmo::ir::Task& task = program.tasks.front();
  const natmo::ArmModel& arm = *compilation->arm;

  natmo::Law law(arm, task);
  natmo::ArmData data(arm);
  Eigen::VectorXd q = task.start;
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(arm.dof());
  // Semi-implicit Euler at 1 kHz for 2 s: the slowest mode's time constant
  // is about 0.13 s, so the error falls far below the tolerance.
  const double dt = 1e-3;
  for (int step = 0; step < 2000; ++step) {
    const Eigen::VectorXd& tau = law.torque(q, qd);
    qd += dt * natmo::forward_dynamics(arm, data, q, qd, tau);
    q += dt * qd;
  }
  const Eigen::Vector2d goal(0.8, -0.5);
  const double error = (q - goal).norm();
  std::cout << "consumer: q = " << q.transpose() << ", error " << error
            << " rad\n";
  return error < 1e-4 ? 0 : 1;
}
