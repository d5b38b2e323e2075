// The compiled law (Law::torque) of a full panda task against the same law
// assembled from Orocos KDL's solvers and FCL distance calls, and the
// simulation of that task (natmo::Simulator, RK4 at 1 kHz, 10 s).
//
// The task: a point goal and an orientation goal at the tip, joint-limit
// barriers, gravity compensation, damping, and FIRAS terms for every
// (collision sphere, scene object) pair: 59 spheres x 10 objects = 590.
// The scene mixes spheres, boxes and cylinders around the workspace so that
// at the benchmark states a few pairs are within the 10 cm influence distance
// and most are not (printed at startup).
//
// The peer computes the same torque the plain way, without culling: KDL FK
// of every segment and the tip, KDL Jacobians (one per segment, shifted to
// each sphere centre with changeRefPoint), KDL's gravity, and FCL for all 590
// distances. The scalar potentials (FIRAS, barrier, orientation) are the same
// formulas from natmo::ir on both sides: what is compared is kinematics,
// dynamics and geometry. Both are checked to agree to 1e-6 before timing.
//
// Besides: one governed control sample of the task without obstacles under
// `gravity adaptive` (Law::observe, torque, adapt) against the same under
// `gravity compensate`, the cost of identifying a payload online.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "bench_reporter.hpp"
#include "kdl_chain.hpp"
#include "natmo/ir/ir.hpp"
#include "natmo/model/geometry.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/potentials.hpp"
#include "natmo/runtime/simulation.hpp"

namespace {

constexpr int kStateCount = 64;          // a power of two: cycled with a mask
constexpr double kControlPeriod = 1e-3;  // s
constexpr double kInfluence = 0.10;      // rho0 [m]
constexpr double kEta = 0.001;           // FIRAS gain

// The panda's "ready" configuration: the benchmark states scatter around it
// (random states over the full joint range would mostly fold the arm into
// the scene).
Eigen::VectorXd ready_pose() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

natmo::ir::SceneObject scene_object(natmo::ir::ObjectShape shape,
                                    const std::string& name,
                                    const Eigen::Vector3d& at,
                                    const Eigen::AngleAxisd& rotation,
                                    double radius, double length,
                                    const Eigen::Vector3d& size) {
  natmo::ir::SceneObject o;
  o.name = name;
  o.shape = shape;
  o.pose.translation() = at;
  o.pose.linear() = rotation.toRotationMatrix();
  o.radius = radius;
  o.length = length;
  o.size = size;
  return o;
}

std::vector<natmo::ir::SceneObject> scene() {
  using natmo::ir::ObjectShape;
  const Eigen::AngleAxisd upright(0.0, Eigen::Vector3d::UnitZ());
  const Eigen::AngleAxisd tilted(0.4, Eigen::Vector3d(1, 2, 0).normalized());
  const Eigen::AngleAxisd lying(M_PI / 2, Eigen::Vector3d::UnitX());
  const Eigen::Vector3d none = Eigen::Vector3d::Zero();
  return {
      // Near the hand and forearm at the ready pose.
      scene_object(ObjectShape::kSphere, "ball_front", {0.50, 0.05, 0.50},
                   upright, 0.05, 0, none),
      scene_object(ObjectShape::kCylinder, "post_left", {0.40, 0.33, 0.35},
                   upright, 0.04, 0.6, none),
      scene_object(ObjectShape::kBox, "block_right", {0.36, -0.36, 0.60},
                   tilted, 0, 0, {0.10, 0.08, 0.12}),
      // Around the workspace, mostly out of reach of the influence distance.
      scene_object(ObjectShape::kBox, "table", {0.55, 0.0, 0.05}, upright, 0, 0,
                   {0.6, 0.9, 0.04}),
      scene_object(ObjectShape::kSphere, "ball_back", {-0.35, -0.30, 0.80},
                   upright, 0.06, 0, none),
      scene_object(ObjectShape::kBox, "crate", {0.0, -0.50, 0.30}, tilted, 0, 0,
                   {0.15, 0.15, 0.15}),
      scene_object(ObjectShape::kCylinder, "bar", {0.20, -0.35, 1.00}, lying,
                   0.03, 0.5, none),
      scene_object(ObjectShape::kSphere, "ball_high", {0.65, 0.35, 0.85},
                   upright, 0.04, 0, none),
      scene_object(ObjectShape::kBox, "wall", {-0.45, 0.25, 0.40}, upright, 0,
                   0, {0.05, 0.4, 0.6}),
      scene_object(ObjectShape::kCylinder, "can", {0.60, -0.35, 0.25}, tilted,
                   0.05, 0.3, none),
  };
}

natmo::ir::Task panda_task(const natmo::ArmModel& model) {
  using namespace natmo::ir;
  const int n = model.dof();
  Task task;
  task.name = "bench_law";
  task.start = ready_pose();
  task.damping = Eigen::MatrixXd::Identity(n, n) * 4.0;
  task.gravity = GravityMode::kCompensate;
  task.objects = scene();

  Term point;
  point.name = "tip_goal";
  point.map.kind = MapKind::kPoint;
  point.map.frame = model.tip_link;
  point.map.frame_index = model.tip_frame;
  point.map.body = model.frames[model.tip_frame].body;
  point.map.offset = Eigen::Vector3d(0.0, 0.0, 0.05);
  point.map.point = model.frames[model.tip_frame].placement * point.map.offset;
  point.potential.kind = PotentialKind::kQuadratic;
  point.potential.target = Eigen::Vector3d(0.42, 0.10, 0.40);
  point.potential.stiffness = Eigen::Vector3d(150, 150, 120).asDiagonal();
  task.terms.push_back(point);

  Term orient;
  orient.name = "tip_orientation";
  orient.map.kind = MapKind::kOrientation;
  orient.map.frame = model.tip_link;
  orient.map.frame_index = model.tip_frame;
  orient.map.body = model.frames[model.tip_frame].body;
  orient.potential.kind = PotentialKind::kOrientation;
  // Pointing down, turned a little about the vertical.
  orient.potential.target_rotation =
      (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  orient.potential.rotation_stiffness = Eigen::Vector3d(6, 6, 4).asDiagonal();
  task.terms.push_back(orient);

  Term barrier;
  barrier.name = "limits";
  barrier.map.kind = MapKind::kJoints;
  for (int i = 0; i < n; ++i) barrier.map.joints.push_back(i);
  barrier.potential.kind = PotentialKind::kBarrier;
  barrier.potential.margin = 0.2;
  barrier.potential.gain = 0.02;
  barrier.potential.lower = model.lower_limits();
  barrier.potential.upper = model.upper_limits();
  task.terms.push_back(barrier);

  for (size_t c = 0; c < model.collisions.size(); ++c) {
    const auto cover = natmo::sphere_cover(model.collisions[c]);
    for (size_t s = 0; s < cover.size(); ++s) {
      for (size_t o = 0; o < task.objects.size(); ++o) {
        Term avoid;
        avoid.name = "avoid";
        avoid.map.kind = MapKind::kDistance;
        avoid.map.body = model.collisions[c].body;
        avoid.map.collision = static_cast<int>(c);
        avoid.map.sphere = static_cast<int>(s);
        avoid.map.point = cover[s].center;  // in the body frame
        avoid.map.radius = cover[s].radius;
        avoid.map.link = model.collisions[c].link;
        avoid.map.object = static_cast<int>(o);
        avoid.map.object_name = task.objects[o].name;
        avoid.potential.kind = PotentialKind::kFiras;
        avoid.potential.eta = kEta;
        avoid.potential.rho0 = kInfluence;
        task.terms.push_back(avoid);
      }
    }
  }
  return task;
}

KDL::Vector to_kdl(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d to_eigen(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }

// The law of the task assembled from KDL and FCL, term by term.
class KdlFclLaw {
 public:
  KdlFclLaw(const natmo::ArmModel& model, const natmo::ir::Task& task)
      : model_(model),
        kdl_(natmo::testing::kdl_chain_from_urdf(
            natmo::builtin_robot_urdf("panda"), model.base_link,
            model.tip_link)),
        fk_(kdl_.chain),
        jac_solver_(kdl_.chain),
        dyn_(kdl_.chain, KDL::Vector(model.gravity.x(), model.gravity.y(),
                                     model.gravity.z())),
        n_(model.dof()),
        q_(n_),
        gravity_(n_),
        tip_jacobian_(n_),
        point_jacobian_(n_),
        segment_frames_(kdl_.chain.getNrOfSegments()),
        torque_(n_) {
    if (kdl_.joint_names.size() != static_cast<size_t>(n_))
      throw std::runtime_error("KDL chain and natmo model differ in joints");
    for (int j = 0; j < n_; ++j) {
      if (kdl_.joint_names[j] != model.joints[j].name)
        throw std::runtime_error("KDL joint order differs from natmo's");
    }
    damping_ = task.damping;
    for (const natmo::ir::SceneObject& object : task.objects)
      objects_.push_back(natmo::scene_solid(object));
    // Each body's spheres are placed relative to the URDF link that the
    // body's joint moves, which is a KDL segment tip.
    auto segment_of = [&](int body) {
      const std::string& link = model.joints[body].child_link;
      for (size_t s = 0; s < kdl_.segment_links.size(); ++s)
        if (kdl_.segment_links[s] == link) return static_cast<int>(s);
      throw std::runtime_error("no KDL segment for link " + link);
    };
    for (const natmo::ir::Term& term : task.terms) {
      const natmo::ir::TaskMap& map = term.map;
      switch (term.potential.kind) {
        case natmo::ir::PotentialKind::kQuadratic:
          tip_offset_ = to_kdl(map.offset);
          point_target_ = term.potential.target;
          point_stiffness_ = term.potential.stiffness;
          point_weight_ = term.weight;
          break;
        case natmo::ir::PotentialKind::kOrientation:
          rotation_target_ = term.potential.target_rotation;
          rotation_stiffness_ = term.potential.rotation_stiffness;
          rotation_weight_ = term.weight;
          break;
        case natmo::ir::PotentialKind::kBarrier:
          barrier_ = term;
          break;
        case natmo::ir::PotentialKind::kFiras: {
          Pair pair;
          pair.object = map.object;
          pair.radius = map.radius;
          pair.eta = term.potential.eta;
          pair.rho0 = term.potential.rho0;
          pair.weight = term.weight;
          if (map.body < 0) {
            pair.segment = -1;  // on the fixed base
            pair.center = to_kdl(map.point);
          } else {
            pair.segment = segment_of(map.body);
            const int frame =
                *model.find_frame(model.joints[map.body].child_link);
            pair.center =
                to_kdl(model.frames[frame].placement.inverse() * map.point);
          }
          pairs_.push_back(pair);
          break;
        }
        default:
          throw std::runtime_error("the peer knows no term " + term.name);
      }
    }
    for (const Pair& pair : pairs_)
      if (pair.segment >= 0) used_segments_.push_back(pair.segment);
    std::sort(used_segments_.begin(), used_segments_.end());
    used_segments_.erase(
        std::unique(used_segments_.begin(), used_segments_.end()),
        used_segments_.end());
    segment_jacobians_.assign(kdl_.chain.getNrOfSegments(), KDL::Jacobian(n_));
  }

  int pair_count() const { return static_cast<int>(pairs_.size()); }
  // Pairs of moving spheres closer than their influence distance, and the
  // closest distances, at the last torque().
  int active_pairs() const { return active_pairs_; }
  double min_distance() const { return min_distance_; }
  const std::vector<double>& object_distance() const {
    return object_distance_;
  }

  const Eigen::VectorXd& torque(const Eigen::VectorXd& q,
                                const Eigen::VectorXd& qd) {
    q_.data = q;
    dyn_.JntToGravity(q_, gravity_);
    torque_.noalias() = gravity_.data - damping_ * qd;

    // Joint-limit barriers.
    for (size_t a = 0; a < barrier_.map.joints.size(); ++a) {
      const int j = barrier_.map.joints[a];
      double d = 0.0;
      natmo::barrier_potential(
          q[j], barrier_.potential.lower[a], barrier_.potential.upper[a],
          barrier_.potential.margin, barrier_.potential.gain, &d);
      torque_[j] -= barrier_.weight * d;
    }

    // Tip: point goal and orientation goal through the tip Jacobian.
    fk_.JntToCart(q_, tip_);
    jac_solver_.JntToJac(q_, tip_jacobian_);
    const KDL::Vector tip_point = tip_ * tip_offset_;
    changeRefPoint(tip_jacobian_, tip_point - tip_.p, point_jacobian_);
    const Eigen::Vector3d force =
        point_stiffness_ * (to_eigen(tip_point) - point_target_);
    torque_.noalias() -=
        point_weight_ * point_jacobian_.data.topRows<3>().transpose() * force;
    Eigen::Matrix3d rotation;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rotation(r, c) = tip_.M(r, c);
    Eigen::Vector3d moment;
    natmo::orientation_potential(rotation, rotation_target_,
                                 rotation_stiffness_, &moment);
    torque_.noalias() -= rotation_weight_ *
                         tip_jacobian_.data.bottomRows<3>().transpose() *
                         moment;

    // Obstacles: every pair, no culling.
    fk_.JntToCart(q_, segment_frames_);
    for (int s : used_segments_)
      jac_solver_.JntToJac(q_, segment_jacobians_[s], s + 1);
    active_pairs_ = 0;
    min_distance_ = 1e300;
    object_distance_.assign(objects_.size(), 1e300);
    for (const Pair& pair : pairs_) {
      const KDL::Vector center =
          pair.segment < 0 ? pair.center
                           : segment_frames_[pair.segment] * pair.center;
      const natmo::DistanceResult r = natmo::fcl_distance(
          natmo::Solid::sphere(to_eigen(center), pair.radius),
          objects_[pair.object]);
      double d = 0.0;
      natmo::firas_potential(r.distance, pair.eta, pair.rho0, &d);
      if (pair.segment < 0) continue;  // the base does not move
      min_distance_ = std::min(min_distance_, r.distance);
      object_distance_[pair.object] =
          std::min(object_distance_[pair.object], r.distance);
      if (r.distance < pair.rho0) ++active_pairs_;
      changeRefPoint(segment_jacobians_[pair.segment],
                     center - segment_frames_[pair.segment].p, point_jacobian_);
      torque_.noalias() -= (pair.weight * d) *
                           point_jacobian_.data.topRows<3>().transpose() *
                           r.normal;
    }

    for (int j = 0; j < n_; ++j) {
      const double limit = model_.joints[j].effort_limit;
      torque_[j] = std::clamp(torque_[j], -limit, limit);
    }
    return torque_;
  }

 private:
  struct Pair {
    int segment;         // KDL segment carrying the sphere; -1: base
    KDL::Vector center;  // in that segment's tip frame
    double radius;
    int object;
    double eta, rho0, weight;
  };

  const natmo::ArmModel& model_;
  natmo::testing::KdlChain kdl_;
  KDL::ChainFkSolverPos_recursive fk_;
  KDL::ChainJntToJacSolver jac_solver_;
  KDL::ChainDynParam dyn_;
  int n_;
  Eigen::MatrixXd damping_;
  std::vector<natmo::Solid> objects_;
  KDL::Vector tip_offset_;
  Eigen::Vector3d point_target_;
  Eigen::Matrix3d point_stiffness_;
  double point_weight_ = 1.0;
  Eigen::Matrix3d rotation_target_, rotation_stiffness_;
  double rotation_weight_ = 1.0;
  natmo::ir::Term barrier_;
  std::vector<Pair> pairs_;
  std::vector<int> used_segments_;
  // Scratch, preallocated.
  KDL::JntArray q_, gravity_;
  KDL::Frame tip_;
  KDL::Jacobian tip_jacobian_, point_jacobian_;
  std::vector<KDL::Frame> segment_frames_;
  std::vector<KDL::Jacobian> segment_jacobians_;
  Eigen::VectorXd torque_;
  int active_pairs_ = 0;
  double min_distance_ = 0.0;
  std::vector<double> object_distance_;  // per object
};

struct State {
  Eigen::VectorXd q, qd;
};

struct LawBench {
  LawBench()
      : model(natmo::builtin_robot("panda")),
        task(panda_task(model)),
        task_without_obstacles(without_obstacles(task)),
        law(model, task),
        law_without_obstacles(model, task_without_obstacles),
        task_adaptive(adaptive(task_without_obstacles)),
        governed(model, task_without_obstacles),
        governed_adaptive(model, task_adaptive),
        peer(model, task) {
    governed.govern_limits(kControlPeriod, 0.99);
    governed_adaptive.govern_limits(kControlPeriod, 0.99);
    std::mt19937 rng(2718);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const Eigen::VectorXd ready = ready_pose();
    for (int k = 0; k < kStateCount; ++k) {
      State s{ready, Eigen::VectorXd(model.dof())};
      for (int i = 0; i < model.dof(); ++i) {
        s.q[i] += 0.3 * unit(rng);
        s.qd[i] = 0.5 * unit(rng);
      }
      states.push_back(std::move(s));
    }
  }

  // Worst torque difference over all states [N m], and what the scene looks
  // like at them.
  double cross_check() {
    double worst = 0.0, min_distance = 1e300;
    long measured = 0, active = 0, saturated = 0;
    std::vector<double> object_distance(task.objects.size(), 1e300);
    for (const State& s : states) {
      const Eigen::VectorXd natmo_tau = law.torque(s.q, s.qd);
      const Eigen::VectorXd& peer_tau = peer.torque(s.q, s.qd);
      worst = std::max(worst, (natmo_tau - peer_tau).cwiseAbs().maxCoeff());
      measured += law.measured_pairs();
      if (law.saturated()) ++saturated;
      active += peer.active_pairs();
      min_distance = std::min(min_distance, peer.min_distance());
      for (size_t o = 0; o < object_distance.size(); ++o)
        object_distance[o] =
            std::min(object_distance[o], peer.object_distance()[o]);
    }
    std::printf("closest distance to the arm's moving spheres [m]:");
    for (size_t o = 0; o < object_distance.size(); ++o)
      std::printf(" %s %.3f", task.objects[o].name.c_str(), object_distance[o]);
    std::printf("\n");
    std::printf(
        "panda: %d obstacle pairs; per state on average %.1f within the influence distance (%.0f cm), %.1f measured exactly by natmo after culling; closest distance %.3f m; %ld of %d states saturate\n",
        peer.pair_count(), static_cast<double>(active) / kStateCount,
        100 * kInfluence, static_cast<double>(measured) / kStateCount,
        min_distance, saturated, kStateCount);
    return worst;
  }

  static natmo::ir::Task adaptive(natmo::ir::Task task) {
    task.gravity = natmo::ir::GravityMode::kAdaptive;
    return task;
  }

  static natmo::ir::Task without_obstacles(natmo::ir::Task task) {
    std::erase_if(task.terms, [](const natmo::ir::Term& term) {
      return term.map.kind == natmo::ir::MapKind::kDistance;
    });
    return task;
  }

  natmo::ArmModel model;
  natmo::ir::Task task;
  // The same task without its 590 obstacle terms: how much of the law's
  // time the obstacles take.
  natmo::ir::Task task_without_obstacles;
  natmo::Law law;
  natmo::Law law_without_obstacles;
  // That task under the limit governor, with gravity compensated and with
  // gravity adaptive: what one control sample of the adaptive law (its
  // observation, command and fit) costs against the plain one.
  natmo::ir::Task task_adaptive;
  natmo::Law governed;
  natmo::Law governed_adaptive;
  KdlFclLaw peer;
  std::vector<State> states;
};

// Times `torque(s)` over the benchmark states, cycled.
template <class Torque>
void time_over_states(benchmark::State& state, const LawBench& b,
                      Torque&& torque) {
  int k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(torque(b.states[k]).data());
    k = (k + 1) & (kStateCount - 1);
    benchmark::ClobberMemory();
  }
}

void bm_law_natmo(benchmark::State& state, LawBench* b) {
  time_over_states(state, *b, [&](const State& s) -> const Eigen::VectorXd& {
    return b->law.torque(s.q, s.qd);
  });
}

void bm_law_no_obstacles(benchmark::State& state, LawBench* b) {
  time_over_states(state, *b, [&](const State& s) -> const Eigen::VectorXd& {
    return b->law_without_obstacles.torque(s.q, s.qd);
  });
}

void bm_sample_governed(benchmark::State& state, LawBench* b) {
  time_over_states(state, *b, [&](const State& s) -> const Eigen::VectorXd& {
    return b->governed.torque(s.q, s.qd);
  });
}

void bm_sample_adaptive(benchmark::State& state, LawBench* b) {
  // Samples one period apart, so that every observe() measures and every
  // adapt() fits (the states are not a trajectory: the values are
  // meaningless, the work is the same).
  natmo::Law& law = b->governed_adaptive;
  double t = 0.0;
  time_over_states(state, *b, [&](const State& s) -> const Eigen::VectorXd& {
    law.observe(t, s.q, s.qd, kControlPeriod);
    const Eigen::VectorXd& tau = law.torque(s.q, s.qd);
    law.adapt(s.qd, kControlPeriod);
    t += kControlPeriod;
    return tau;
  });
}

void bm_law_peer(benchmark::State& state, LawBench* b) {
  time_over_states(state, *b, [&](const State& s) -> const Eigen::VectorXd& {
    return b->peer.torque(s.q, s.qd);
  });
}

natmo::SimulationOptions simulation_options() {
  natmo::SimulationOptions options;  // 10 s, RK4 at 1 kHz, control at 1 kHz
  options.duration = 10.0;
  options.dt = 1e-3;
  options.control_period = 1e-3;
  options.integrator = natmo::Integrator::kRk4;
  options.log_every = 0;
  options.stop_at_convergence = false;
  options.stop_on_stall = false;
  options.stop_on_collision = false;
  return options;
}

void bm_simulate(benchmark::State& state, LawBench* b) {
  natmo::Simulator simulator(b->model, b->task, simulation_options());
  for (auto _ : state) {
    const natmo::RunResult result = simulator.run();
    if (result.status != natmo::RunStatus::kTimeout ||
        result.end_time < 9.999) {
      state.SkipWithError("the run ended before 10 s");
      break;
    }
    benchmark::DoNotOptimize(result.final_q.data());
  }
}

constexpr double kLawTargetNs = 2000.0;
constexpr double kRealTimeTarget = 200.0;
constexpr double kAgreement = 1e-6;  // N m

}  // namespace

int main(int argc, char** argv) {
  if (!natmo::bench::initialize(argc, argv, 10, 0.1)) return 1;

  LawBench bench;
  const double disagreement = bench.cross_check();
  std::printf("panda: natmo vs KDL+FCL max torque difference %.1e N m\n",
              disagreement);
  if (!(disagreement <= kAgreement)) {
    std::fprintf(
        stderr,
        "bench_law: natmo and the KDL+FCL peer disagree by %.1e N m (> %.0e): the comparison is meaningless\n",
        disagreement, kAgreement);
    return 1;
  }
  {
    natmo::Simulator simulator(bench.model, bench.task, simulation_options());
    const natmo::RunResult result = simulator.run();
    std::printf(
        "simulation: %s at t = %.3f s, %ld steps, %ld control samples, %zu collisions, %ld saturated samples, final speed %.2e rad/s\n",
        std::string(natmo::to_string(result.status)).c_str(), result.end_time,
        result.steps, result.control_samples, result.collisions.size(),
        result.saturated_samples, result.final_speed);
  }

  benchmark::RegisterBenchmark("law_torque/natmo", bm_law_natmo, &bench)
      ->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("law_no_obstacles/natmo", bm_law_no_obstacles,
                               &bench)
      ->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("law_torque/kdl_fcl", bm_law_peer, &bench)
      ->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("sample_governed/compensate", bm_sample_governed,
                               &bench)
      ->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("sample_governed/adaptive", bm_sample_adaptive,
                               &bench)
      ->Unit(benchmark::kNanosecond);
  // One iteration is a whole 10 s run; a few per repetition suffice.
  benchmark::RegisterBenchmark("simulate_10s/natmo", bm_simulate, &bench)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3)
      ->UseRealTime();

  natmo::bench::SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);

  std::printf(
      "\nMedians over the repetitions, natmo and peer in the same run.\n"
      "law_torque: CPU time per Law::torque (panda, 590 obstacle pairs); "
      "peer = KDL + FCL without culling.\n"
      "simulate_10s: wall time of a 10 s run (RK4 at 1 kHz, control at "
      "1 kHz); real-time factor = 10 s / median wall time.\n\n");
  std::printf("%-14s %12s %12s %9s %10s  %s\n", "benchmark", "natmo", "peer",
              "ratio", "target", "result");
  bool all_pass = true, any_row = false;
  const auto natmo_ns = reporter.median_cpu("law_torque/natmo");
  const auto peer_ns = reporter.median_cpu("law_torque/kdl_fcl");
  if (natmo_ns && peer_ns) {
    const bool pass = *natmo_ns <= kLawTargetNs;
    all_pass = all_pass && pass;
    any_row = true;
    std::printf("%-14s %9.0f ns %9.0f ns %9.1f %7.0f ns  %s\n", "law_torque",
                *natmo_ns, *peer_ns, *peer_ns / *natmo_ns, kLawTargetNs,
                pass ? "pass" : "FAIL (over target)");
  }
  if (const auto bare_ns = reporter.median_cpu("law_no_obstacles/natmo")) {
    std::printf("%-14s %9.0f ns %12s %9s %10s  %s\n", "  no obstacles",
                *bare_ns, "-", "-", "-",
                "(the same law without its 590 obstacle terms)");
  }
  const auto plain_ns = reporter.median_cpu("sample_governed/compensate");
  const auto adaptive_ns = reporter.median_cpu("sample_governed/adaptive");
  if (plain_ns && adaptive_ns) {
    std::printf("%-14s %9.0f ns %9.0f ns %9.2f %10s  %s\n", "  adaptive",
                *adaptive_ns, *plain_ns, *adaptive_ns / *plain_ns, "-",
                "(one governed control sample without obstacles, gravity "
                "adaptive against gravity compensate; ratio = cost)");
  }
  if (const auto wall_ms = reporter.median_real("simulate_10s/natmo")) {
    const double factor = 10.0 / (*wall_ms * 1e-3);
    const bool pass = factor >= kRealTimeTarget;
    all_pass = all_pass && pass;
    any_row = true;
    const double cpu_ms = *reporter.median_cpu("simulate_10s/natmo");
    std::printf(
        "%-14s %9.1f ms %12s %8.0fx %9.0fx  %s   (CPU %.1f ms: %.0fx)\n",
        "simulate_10s", *wall_ms, "-", factor, kRealTimeTarget,
        pass ? "pass" : "FAIL (under target)", cpu_ms, 10.0 / (cpu_ms * 1e-3));
  }
  if (any_row)
    std::printf("\n%s\n", all_pass ? "all targets met" : "some targets missed");
  benchmark::Shutdown();
  return 0;
}
