// natmo's kinematics and dynamics against Orocos KDL on the same arms, in the
// same run, on the same seeded random states (cycled through so that no
// branch predictor or cache learns one state). KDL reads the same URDF text
// through tests/kdl_chain.cpp, with natmo's armature as its joint inertia so
// that both compute the same quantities. The final table gives the medians
// over repetitions of the CPU time per call and the targets of the
// foundation issue (panda_arm).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "bench_reporter.hpp"
#include "kdl_chain.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"

namespace {

constexpr int kStateCount = 64;  // a power of two: cycled with a mask

struct State {
  Eigen::VectorXd q, qd, qdd, tau;
  KDL::JntArray kq, kqd, kqdd, ktau;
};

// Everything one robot needs for both libraries, built before timing.
struct RobotBench {
  explicit RobotBench(const std::string& robot_name)
      : name(robot_name),
        model(natmo::builtin_robot(robot_name)),
        data(model),
        kdl(make_kdl_chain(model, natmo::builtin_robot_urdf(robot_name))),
        gravity(model.gravity.x(), model.gravity.y(), model.gravity.z()),
        fk(kdl.chain),
        jac_solver(kdl.chain),
        dyn(kdl.chain, gravity),
        rne(kdl.chain, gravity),
        fd(natmo::testing::kdl_forward_dynamics(kdl.chain, gravity)),
        jacobian(6, model.dof()),
        kdl_jacobian(static_cast<unsigned>(model.dof())),
        kdl_mass(static_cast<unsigned>(model.dof())),
        kdl_out(static_cast<unsigned>(model.dof())),
        no_external_force(kdl.chain.getNrOfSegments(), KDL::Wrench::Zero()) {
    tip_frame = *model.find_frame(model.tip_link);
    std::mt19937 rng(4242);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const int n = model.dof();
    for (int k = 0; k < kStateCount; ++k) {
      State s;
      s.q.resize(n);
      s.qd.resize(n);
      s.qdd.resize(n);
      for (int i = 0; i < n; ++i) {
        const natmo::Joint& joint = model.joints[i];
        const double lo = std::max(joint.lower, -M_PI);
        const double hi = std::min(joint.upper, M_PI);
        s.q[i] = 0.5 * (lo + hi) + 0.5 * (hi - lo) * unit(rng);
        s.qd[i] = std::min(joint.velocity_limit, 3.0) * unit(rng);
        s.qdd[i] = 5.0 * unit(rng);
      }
      s.tau = natmo::rnea(model, data, s.q, s.qd, s.qdd);
      s.kq = to_kdl(s.q);
      s.kqd = to_kdl(s.qd);
      s.kqdd = to_kdl(s.qdd);
      s.ktau = to_kdl(s.tau);
      states.push_back(std::move(s));
    }
  }

  static natmo::testing::KdlChain make_kdl_chain(const natmo::ArmModel& model,
                                                 const std::string& urdf) {
    natmo::testing::KdlChainOptions options;
    for (const natmo::Joint& joint : model.joints)
      options.joint_inertia[joint.name] = joint.armature;
    return natmo::testing::kdl_chain_from_urdf(urdf, model.base_link,
                                               model.tip_link, options);
  }
  static KDL::JntArray to_kdl(const Eigen::VectorXd& v) {
    KDL::JntArray out(static_cast<unsigned>(v.size()));
    out.data = v;
    return out;
  }

  // Both libraries on a few states: a benchmark of two different results
  // would be meaningless. Returns the worst relative disagreement.
  double cross_check() {
    double worst = 0.0;
    auto note = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
      worst = std::max(worst, (a - b).cwiseAbs().maxCoeff() /
                                  std::max(1.0, b.cwiseAbs().maxCoeff()));
    };
    for (int k = 0; k < 8; ++k) {
      const State& s = states[k];
      natmo::forward_kinematics(model, data, s.q);
      natmo::frame_jacobian(model, data, tip_frame, jacobian);
      jac_solver.JntToJac(s.kq, kdl_jacobian);
      note(jacobian, kdl_jacobian.data);
      dyn.JntToGravity(s.kq, kdl_out);
      note(natmo::gravity(model, data, s.q), kdl_out.data);
      rne.CartToJnt(s.kq, s.kqd, s.kqdd, no_external_force, kdl_out);
      note(natmo::rnea(model, data, s.q, s.qd, s.qdd), kdl_out.data);
      dyn.JntToMass(s.kq, kdl_mass);
      note(natmo::mass_matrix(model, data, s.q), kdl_mass.data);
      fd.CartToJnt(s.kq, s.kqd, s.ktau, no_external_force, kdl_out);
      note(natmo::forward_dynamics(model, data, s.q, s.qd, s.tau),
           kdl_out.data);
      note(natmo::forward_dynamics_aba(model, data, s.q, s.qd, s.tau),
           kdl_out.data);
      note(natmo::forward_dynamics_crba(model, data, s.q, s.qd, s.tau),
           kdl_out.data);
    }
    return worst;
  }

  std::string name;
  natmo::ArmModel model;
  natmo::ArmData data;
  int tip_frame = -1;
  natmo::testing::KdlChain kdl;
  KDL::Vector gravity;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac_solver;
  KDL::ChainDynParam dyn;
  KDL::ChainIdSolver_RNE rne;
  KDL::ChainFdSolver_RNE& fd;  // natmo::testing::kdl_forward_dynamics
  std::vector<State> states;
  // Outputs, preallocated.
  Eigen::MatrixXd jacobian;
  KDL::Frame kdl_tip;
  KDL::Jacobian kdl_jacobian;
  KDL::JntSpaceInertiaMatrix kdl_mass;
  KDL::JntArray kdl_out;
  KDL::Wrenches no_external_force;
};

using Op = std::function<void(RobotBench&, const State&)>;

struct OpSpec {
  std::string name;
  Op natmo, kdl;
  double target_ns;  // panda_arm median target; 0: none
};

std::vector<OpSpec> operations() {
  const Op kdl_forward_dynamics = [](RobotBench& b, const State& s) {
    b.fd.CartToJnt(s.kq, s.kqd, s.ktau, b.no_external_force, b.kdl_out);
    benchmark::DoNotOptimize(b.kdl_out.data.data());
  };
  return {
      {"fk+jacobian",
       [](RobotBench& b, const State& s) {
         natmo::forward_kinematics(b.model, b.data, s.q);
         natmo::frame_jacobian(b.model, b.data, b.tip_frame, b.jacobian);
         benchmark::DoNotOptimize(b.jacobian.data());
       },
       [](RobotBench& b, const State& s) {
         b.fk.JntToCart(s.kq, b.kdl_tip);
         b.jac_solver.JntToJac(s.kq, b.kdl_jacobian);
         benchmark::DoNotOptimize(b.kdl_tip);
         benchmark::DoNotOptimize(b.kdl_jacobian.data.data());
       },
       250.0},
      {"gravity",
       [](RobotBench& b, const State& s) {
         benchmark::DoNotOptimize(natmo::gravity(b.model, b.data, s.q).data());
       },
       [](RobotBench& b, const State& s) {
         b.dyn.JntToGravity(s.kq, b.kdl_out);
         benchmark::DoNotOptimize(b.kdl_out.data.data());
       },
       250.0},
      {"rnea",
       [](RobotBench& b, const State& s) {
         benchmark::DoNotOptimize(
             natmo::rnea(b.model, b.data, s.q, s.qd, s.qdd).data());
       },
       [](RobotBench& b, const State& s) {
         b.rne.CartToJnt(s.kq, s.kqd, s.kqdd, b.no_external_force, b.kdl_out);
         benchmark::DoNotOptimize(b.kdl_out.data.data());
       },
       250.0},
      {"mass_matrix",
       [](RobotBench& b, const State& s) {
         benchmark::DoNotOptimize(
             natmo::mass_matrix(b.model, b.data, s.q).data());
       },
       [](RobotBench& b, const State& s) {
         b.dyn.JntToMass(s.kq, b.kdl_mass);
         benchmark::DoNotOptimize(b.kdl_mass.data.data());
       },
       300.0},
      {"forward_dynamics",
       [](RobotBench& b, const State& s) {
         benchmark::DoNotOptimize(
             natmo::forward_dynamics(b.model, b.data, s.q, s.qd, s.tau).data());
       },
       kdl_forward_dynamics, 500.0},
      // The two forward dynamics algorithms behind forward_dynamics(), for
      // the choice between them; no targets of their own.
      {"fd_aba",
       [](RobotBench& b, const State& s) {
         benchmark::DoNotOptimize(
             natmo::forward_dynamics_aba(b.model, b.data, s.q, s.qd, s.tau)
                 .data());
       },
       kdl_forward_dynamics, 0.0},
      {"fd_crba",
       [](RobotBench& b, const State& s) {
         benchmark::DoNotOptimize(
             natmo::forward_dynamics_crba(b.model, b.data, s.q, s.qd, s.tau)
                 .data());
       },
       kdl_forward_dynamics, 0.0},
  };
}

void run_op(benchmark::State& state, RobotBench* bench, const Op* op) {
  int k = 0;
  for (auto _ : state) {
    (*op)(*bench, bench->states[k]);
    k = (k + 1) & (kStateCount - 1);
    benchmark::ClobberMemory();
  }
}

constexpr double kMinSpeedup = 5.0;

}  // namespace

int main(int argc, char** argv) {
  if (!natmo::bench::initialize(argc, argv, 10, 0.1)) return 1;

  const std::vector<std::string> robot_names = {"panda_arm", "puma560"};
  std::vector<std::unique_ptr<RobotBench>> robots;
  for (const std::string& name : robot_names) {
    try {
      robots.push_back(std::make_unique<RobotBench>(name));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_dynamics: skipping %s: %s\n", name.c_str(),
                   e.what());
      continue;
    }
    const double disagreement = robots.back()->cross_check();
    std::printf("%s: natmo vs KDL worst relative disagreement %.1e\n",
                name.c_str(), disagreement);
    if (!(disagreement < 1e-8))
      std::fprintf(
          stderr,
          "bench_dynamics: WARNING: natmo and KDL disagree on %s; run test_kdl_oracle\n",
          name.c_str());
  }

  const std::vector<OpSpec> ops = operations();
  for (const OpSpec& op : ops) {
    for (const auto& robot : robots) {
      for (const auto& [library, fn] :
           {std::pair{"natmo", &op.natmo}, std::pair{"kdl", &op.kdl}}) {
        benchmark::RegisterBenchmark(
            (op.name + "/" + robot->name + "/" + library).c_str(), run_op,
            robot.get(), fn)
            ->Unit(benchmark::kNanosecond);
      }
    }
  }

  natmo::bench::SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  std::printf(
      "\nMedians of CPU time per call over the repetitions, natmo and KDL in the same run.\nTargets (panda_arm): natmo median <= target and KDL / natmo >= %.0f.\n\n",
      kMinSpeedup);
  std::printf("%-17s %-10s %10s %10s %8s %8s  %s\n", "op", "robot", "natmo ns",
              "KDL ns", "KDL/nat", "target", "result");
  bool all_pass = true;
  for (const OpSpec& op : ops) {
    for (const auto& robot : robots) {
      const std::string key = op.name + "/" + robot->name + "/";
      const auto natmo_ns = reporter.median_cpu(key + "natmo");
      const auto kdl_ns = reporter.median_cpu(key + "kdl");
      if (!natmo_ns || !kdl_ns) continue;  // filtered out
      const double ratio = *kdl_ns / *natmo_ns;
      std::string target = "-", result = "-";
      if (robot->name == "panda_arm" && op.target_ns > 0.0) {
        target = std::to_string(static_cast<int>(op.target_ns));
        const bool fast = *natmo_ns <= op.target_ns;
        const bool faster = ratio >= kMinSpeedup;
        if (fast && faster) {
          result = "pass";
        } else {
          all_pass = false;
          char why[96];
          std::snprintf(why, sizeof why, "FAIL (%s%s)",
                        fast ? "" : "over target",
                        faster ? "" : (fast ? "ratio < 5" : ", ratio < 5"));
          result = why;
        }
      }
      std::printf("%-17s %-10s %10.1f %10.1f %8.2f %8s  %s\n", op.name.c_str(),
                  robot->name.c_str(), *natmo_ns, *kdl_ns, ratio,
                  target.c_str(), result.c_str());
    }
  }
  std::printf("\n%s\n", all_pass ? "all targets met" : "some targets missed");
  benchmark::Shutdown();
  return 0;
}
