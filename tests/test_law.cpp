// The compiled law: its potential gradient equals finite differences of its
// potential and the IR's generic (Jacobian-based) evaluation, for every term
// kind; culling changes nothing; the torque is g - K2 qd - grad, saturated.
#include <catch2/catch.hpp>
#include <random>

#include "natmo/ir/expr.hpp"
#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/law.hpp"
#include "sim_test_tasks.hpp"

namespace {

Eigen::VectorXd random_q(const natmo::ArmModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const double lo = std::max(model.joints[i].lower, -3.0);
    const double hi = std::min(model.joints[i].upper, 3.0);
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// The gradient of the law's potential at q by central differences (step
// 1e-6); leaves the law evaluated at q's last neighbour.
Eigen::VectorXd central_difference_gradient(natmo::Law& law,
                                            const Eigen::VectorXd& q) {
  const double h = 1e-6;
  Eigen::VectorXd fd(q.size());
  for (int i = 0; i < q.size(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    fd[i] = (law.evaluate(qp) - law.evaluate(qm)) / (2 * h);
  }
  return fd;
}

natmo::ir::SceneObject object(natmo::ir::ObjectShape shape,
                              Eigen::Vector3d at) {
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())
          .toRotationMatrix();
  return sim_test::solid(shape, sim_test::at(at, tilt), 0.08, 0.5,
                         Eigen::Vector3d(0.3, 0.2, 0.1));
}

// One term of every kind the law knows, on the given arm.
natmo::ir::Task every_kind_task(const natmo::ArmModel& model, double rho0) {
  using namespace natmo::ir;
  const int n = model.dof();
  Task task;
  task.name = "every_kind";
  task.start = Eigen::VectorXd::Zero(n);
  task.damping = Eigen::MatrixXd::Identity(n, n) * 3.0;
  task.objects = {object(ObjectShape::kSphere, {0.4, 0.2, 0.4}),
                  object(ObjectShape::kBox, {0.3, -0.3, 0.5}),
                  object(ObjectShape::kCylinder, {-0.2, 0.4, 0.3})};

  Term joints;
  joints.name = "joint_goal";
  joints.weight = 0.7;
  joints.map.kind = MapKind::kJoints;
  for (int i = 0; i < n; ++i) joints.map.joints.push_back(i);
  joints.potential.kind = PotentialKind::kQuadratic;
  joints.potential.target = Eigen::VectorXd::LinSpaced(n, -0.5, 0.5);
  Eigen::MatrixXd A = Eigen::MatrixXd::Random(n, n);
  joints.potential.stiffness =
      A * A.transpose() + Eigen::MatrixXd::Identity(n, n);
  task.terms.push_back(joints);

  // A pull-limited (`speed`) joint goal on two joints: quadratic near its
  // target, linear beyond.
  Term limited;
  limited.name = "speed_goal";
  limited.weight = 0.9;
  limited.map.kind = MapKind::kJoints;
  limited.map.joints = {0, n - 1};
  limited.potential.kind = PotentialKind::kQuadratic;
  limited.potential.target = Eigen::Vector2d(0.2, -0.4);
  limited.potential.stiffness = Eigen::Vector2d(40, 15).asDiagonal();
  limited.potential.pull_limit = Eigen::Vector2d(3.0, 0.5);
  task.terms.push_back(limited);

  Term point;
  point.name = "tip_goal";
  point.map.kind = MapKind::kPoint;
  point.map.frame = model.tip_link;
  point.map.frame_index = model.tip_frame;
  point.map.body = model.frames[model.tip_frame].body;
  point.map.offset = Eigen::Vector3d(0.01, 0.02, 0.03);
  point.map.point = model.frames[model.tip_frame].placement * point.map.offset;
  point.potential.kind = PotentialKind::kQuadratic;
  point.potential.target = Eigen::Vector3d(0.4, 0.1, 0.5);
  point.potential.stiffness = Eigen::Vector3d(300, 200, 100).asDiagonal();
  point.potential.stiffness(0, 1) = point.potential.stiffness(1, 0) = 20;
  task.terms.push_back(point);

  Term orient;
  orient.name = "tip_orientation";
  orient.weight = 1.3;
  orient.map.kind = MapKind::kOrientation;
  orient.map.frame = model.tip_link;
  orient.map.frame_index = model.tip_frame;
  orient.map.body = model.frames[model.tip_frame].body;
  orient.potential.kind = PotentialKind::kOrientation;
  orient.potential.target_rotation =
      Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, -1, 0.5).normalized())
          .toRotationMatrix();
  orient.potential.rotation_stiffness = Eigen::Vector3d(10, 8, 6).asDiagonal();
  task.terms.push_back(orient);

  Term barrier;
  barrier.name = "limits";
  barrier.map.kind = MapKind::kJoints;
  barrier.map.joints = joints.map.joints;
  barrier.potential.kind = PotentialKind::kBarrier;
  barrier.potential.margin = 0.3;
  barrier.potential.gain = 0.2;
  barrier.potential.lower = model.lower_limits().cwiseMax(-3.2);
  barrier.potential.upper = model.upper_limits().cwiseMin(3.2);
  task.terms.push_back(barrier);

  Term expression;
  expression.name = "wrist";
  expression.weight = 0.5;
  expression.map.kind = MapKind::kExpression;
  TaskMap q_input;
  q_input.kind = MapKind::kJoints;
  q_input.joints = joints.map.joints;
  expression.map.inputs.push_back(q_input);
  {
    ExprBuilder b(expression.map.expr);
    const NodeId q0 = b.variable("q[0]", 0, 0);
    const NodeId q1 = b.variable("q[1]", 0, n - 1);
    expression.map.expr.root =
        b.add(b.mul(b.constant(2.0),
                    b.pow(b.sub(q0, b.constant(0.3)), b.constant(2.0))),
              b.mul(b.unary(Op::kSin, q1), b.unary(Op::kCos, q0)));
    b.differentiate();
  }
  expression.potential.kind = PotentialKind::kExpression;
  task.terms.push_back(expression);

  // Obstacle terms: a selection of every moving primitive against every
  // object (`avoid scene`), a listed one (every other primitive against two
  // objects, its own weight, gain and influence) and one single pair.
  const int objects = static_cast<int>(task.objects.size());
  Term avoid;
  avoid.name = "avoid_scene";
  avoid.map.kind = MapKind::kDistance;
  avoid.map.collision = kAll;
  avoid.map.object = kAll;
  avoid.map.pair_count = distance_pair_count(model, avoid.map, objects);
  avoid.potential.kind = PotentialKind::kFiras;
  avoid.potential.eta = 0.05;
  avoid.potential.rho0 = rho0;
  task.terms.push_back(avoid);

  Term listed = avoid;
  listed.name = "avoid_listed";
  listed.weight = 0.6;
  listed.map.collision = kListed;
  for (int c = 0; c < static_cast<int>(model.collisions.size()); c += 2) {
    listed.map.collisions.push_back(c);
  }
  listed.map.object = kListed;
  listed.map.objects = {2, 0};
  listed.map.pair_count = distance_pair_count(model, listed.map, objects);
  listed.potential.eta = 0.03;
  listed.potential.rho0 = 1.5 * rho0;
  task.terms.push_back(listed);

  if (!model.collisions.empty()) {
    const auto cover = natmo::sphere_cover(model.collisions[0]);
    Term pair;
    pair.name = "avoid_pair";
    pair.weight = 1.2;
    pair.map.kind = MapKind::kDistance;
    pair.map.body = model.collisions[0].body;
    pair.map.collision = 0;
    pair.map.sphere = 0;
    pair.map.point = cover[0].center;  // already in the body frame
    pair.map.radius = cover[0].radius;
    pair.map.object = 1;
    pair.potential = avoid.potential;
    task.terms.push_back(pair);
  }
  return task;
}

}  // namespace

TEST_CASE(
    "the law's gradient equals finite differences and the generic evaluation") {
  const std::string robot =
      GENERATE(as<std::string>{}, "panda", "iiwa14", "puma560", "planar3r");
  const natmo::ArmModel model = natmo::builtin_robot(robot);
  const natmo::ir::Task task = every_kind_task(model, 0.25);
  natmo::Law law(model, task);
  natmo::ArmData data(model);
  natmo::TermWorkspace work(model.dof());
  std::mt19937 rng(42);
  int active_pairs = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    const double phi = law.evaluate(q);
    const Eigen::VectorXd grad = law.gradient();
    active_pairs += law.measured_pairs();

    Eigen::VectorXd reference_grad(model.dof());
    const double reference =
        natmo::task_potential(model, data, task, q, reference_grad, work);
    INFO(robot << " trial " << trial);
    CHECK(phi == Approx(reference).epsilon(1e-9).margin(1e-9));
    CHECK((grad - reference_grad).norm() <=
          1e-8 * (1.0 + reference_grad.norm()));

    const Eigen::VectorXd fd = central_difference_gradient(law, q);
    CHECK((grad - fd).norm() <= 1e-5 * (1.0 + grad.norm()));
  }
  if (!model.collisions.empty()) CHECK(active_pairs > 0);
}

namespace {

// The task with each selection replaced by its pairs, one single-pair term
// each (object, then primitive on a moving link, then sphere), and for each
// term of the result the index of the term it came from.
natmo::ir::Task expanded_task(const natmo::ArmModel& model,
                              const natmo::ir::Task& task,
                              std::vector<int>* origin) {
  using namespace natmo::ir;
  Task out = task;
  out.terms.clear();
  origin->clear();
  for (int t = 0; t < static_cast<int>(task.terms.size()); ++t) {
    const Term& term = task.terms[t];
    if (term.map.kind != MapKind::kDistance || term.map.collision >= 0) {
      out.terms.push_back(term);
      origin->push_back(t);
      continue;
    }
    std::vector<int> objects = term.map.objects, collisions;
    if (term.map.object == kAll) {
      objects.clear();
      for (int o = 0; o < static_cast<int>(task.objects.size()); ++o)
        objects.push_back(o);
    }
    if (term.map.collision == kAll) {
      for (int c = 0; c < static_cast<int>(model.collisions.size()); ++c)
        collisions.push_back(c);
    } else {
      collisions = term.map.collisions;
    }
    for (int o : objects) {
      for (int c : collisions) {
        if (model.collisions[c].body < 0) continue;
        const auto cover = natmo::sphere_cover(model.collisions[c]);
        for (int s = 0; s < static_cast<int>(cover.size()); ++s) {
          Term pair = term;
          pair.map.collision = c;
          pair.map.collisions.clear();
          pair.map.sphere = s;
          pair.map.body = model.collisions[c].body;
          pair.map.point = cover[s].center;
          pair.map.radius = cover[s].radius;
          pair.map.object = o;
          pair.map.objects.clear();
          out.terms.push_back(pair);
          origin->push_back(t);
        }
      }
    }
  }
  return out;
}

}  // namespace

TEST_CASE("a pull-limited goal: quadratic near the target, bounded pull") {
  double dphi = 0.0;
  // Near: 1/2 k e^2 and k e.
  CHECK(natmo::pull_limited_potential(1e-4, 40.0, 2.0, &dphi) ==
        Approx(0.5 * 40.0 * 1e-8).epsilon(1e-6));
  CHECK(dphi == Approx(40.0 * 1e-4).epsilon(1e-5));
  // Far: the pull tends to its limit and never passes it; phi grows.
  double last = 0.0;
  for (double e = 0.01; e < 100.0; e *= 1.7) {
    const double phi = natmo::pull_limited_potential(-e, 40.0, 2.0, &dphi);
    CHECK(dphi < 0.0);
    CHECK(std::abs(dphi) < 2.0);
    CHECK(phi > last);
    last = phi;
  }
  CHECK(std::abs(dphi) > 1.99);
}

TEST_CASE("the speed profile's brake only takes energy out") {
  // Without effort limits, so that the torques compare exactly.
  natmo::ArmModel model = natmo::builtin_robot("panda");
  for (natmo::Joint& joint : model.joints) joint.effort_limit = 1e300;
  const int n = model.dof();
  natmo::ir::Task plain =
      sim_test::make_task(model, Eigen::VectorXd::Zero(n), 4);
  plain.terms.push_back(
      sim_test::joint_goal(model, Eigen::VectorXd::Constant(n, 0.3), 20));
  natmo::ir::Task braked = plain;
  natmo::ir::SpeedProfile& p = braked.speed_profile;
  p.term = 0;
  p.speed = Eigen::VectorXd::LinSpaced(n, 0.5, 1.5);
  p.deceleration = Eigen::VectorXd::LinSpaced(n, 2.0, 8.0);
  p.approach = Eigen::VectorXd::LinSpaced(n, 20.0, 3.0);
  p.rate = 40.0;
  p.brake_limit = Eigen::VectorXd::Constant(n, 30.0);
  natmo::Law without(model, plain), with(model, braked);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> speed(-3.0, 3.0);
  int braking = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    Eigen::VectorXd qd(n);
    for (int j = 0; j < n; ++j) qd[j] = speed(rng);
    const Eigen::VectorXd brake = with.torque(q, qd) - without.torque(q, qd);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < n; ++j) {
      const double e = std::abs(q[j] - 0.3);
      const double allowed =
          std::min({p.speed[j], std::sqrt(2.0 * p.deceleration[j] * e),
                    p.approach[j] * e});
      const double excess =
          std::min(std::abs(qd[j]) - allowed, p.brake_limit[j] / p.rate);
      if (excess > 0.0) x[j] = std::copysign(excess, qd[j]);
    }
    INFO("trial " << trial);
    CHECK(brake.dot(qd) <= 1e-9);  // dissipative
    if (x.isZero()) {
      CHECK(brake.norm() <= 1e-9);
      continue;
    }
    ++braking;
    // -rate M x, or its diagonal where that would add energy.
    natmo::ArmData data(model);
    const Eigen::MatrixXd mass = natmo::mass_matrix(model, data, q);
    Eigen::VectorXd expected = -p.rate * (mass * x);
    if (expected.dot(qd) > 0.0)
      expected = -p.rate * mass.diagonal().cwiseProduct(x);
    CHECK((brake - expected).norm() <= 1e-9 * (1.0 + expected.norm()));
  }
  CHECK(braking > 0);
  // A profile whose term is not a goal on every joint is refused.
  braked.speed_profile.term = 5;
  CHECK_THROWS_AS(natmo::Law(model, braked), natmo::LawError);
}

TEST_CASE("a selection term acts exactly as its pairs written one by one") {
  const std::string robot =
      GENERATE(as<std::string>{}, "panda", "iiwa14", "ur5e");
  const natmo::ArmModel model = natmo::builtin_robot(robot);
  const natmo::ir::Task task = every_kind_task(model, 0.25);
  std::vector<int> origin;
  const natmo::ir::Task pairs = expanded_task(model, task, &origin);
  REQUIRE(pairs.terms.size() > task.terms.size());
  natmo::Law compact(model, task), expanded(model, pairs);
  std::mt19937 rng(17);
  int measured = 0;
  for (int trial = 0; trial < 20; ++trial) {
    INFO(robot << " trial " << trial);
    const Eigen::VectorXd q = random_q(model, rng);
    const double phi = compact.evaluate(q);
    CHECK(phi == Approx(expanded.evaluate(q)).epsilon(1e-12).margin(1e-14));
    CHECK((compact.gradient() - expanded.gradient()).norm() <=
          1e-12 * (1.0 + expanded.gradient().norm()));
    CHECK(compact.measured_pairs() == expanded.measured_pairs());
    measured += compact.measured_pairs();
    Eigen::VectorXd summed =
        Eigen::VectorXd::Zero(compact.term_values().size());
    for (size_t i = 0; i < origin.size(); ++i) {
      summed[origin[i]] += expanded.term_values()[static_cast<Eigen::Index>(i)];
    }
    CHECK((compact.term_values() - summed).norm() <=
          1e-12 * (1.0 + summed.norm()));
  }
  CHECK(measured > 0);
}

TEST_CASE("a selection that does not fit the arm is refused") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  natmo::ir::Task task = every_kind_task(model, 0.25);
  natmo::ir::Term& avoid = task.terms[6];
  REQUIRE(avoid.name == "avoid_scene");
  avoid.map.pair_count += 1;  // compiled for other collision geometry
  CHECK_THROWS_WITH(natmo::Law(model, task),
                    Catch::Contains("avoid_scene") && Catch::Contains("pairs"));
  avoid.map.pair_count -= 1;
  task.terms[7].map.collisions.push_back(
      static_cast<int>(model.collisions.size()));
  CHECK_THROWS_WITH(natmo::Law(model, task),
                    Catch::Contains("avoid_listed") &&
                        Catch::Contains("collision primitive"));
}

TEST_CASE("culling far obstacles changes nothing") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  natmo::ir::Task task = every_kind_task(model, 0.1);
  natmo::ir::Task far = task;
  for (auto& o : far.objects) o.pose.translation() += Eigen::Vector3d(20, 0, 0);
  natmo::ir::Task without = task;
  without.terms.erase(std::remove_if(without.terms.begin(), without.terms.end(),
                                     [](const natmo::ir::Term& t) {
                                       return t.map.kind ==
                                              natmo::ir::MapKind::kDistance;
                                     }),
                      without.terms.end());
  natmo::Law law_far(model, far), law_without(model, without);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    CHECK(law_far.evaluate(q) ==
          Approx(law_without.evaluate(q)).epsilon(1e-12));
    CHECK(law_far.measured_pairs() == 0);
    CHECK((law_far.gradient() - law_without.gradient()).norm() < 1e-12);
  }
}

TEST_CASE(
    "the torque is gravity minus damping minus the gradient, saturated at the limits") {
  const natmo::ArmModel model = natmo::builtin_robot("panda_arm");
  natmo::ir::Task task = every_kind_task(model, 0.1);
  natmo::Law law(model, task);
  natmo::ArmData data(model);
  std::mt19937 rng(9);
  const Eigen::VectorXd q = random_q(model, rng);
  const Eigen::VectorXd qd = Eigen::VectorXd::LinSpaced(model.dof(), -0.2, 0.3);
  const Eigen::VectorXd tau = law.torque(q, qd);
  Eigen::VectorXd expected =
      natmo::gravity(model, data, q) - task.damping * qd - law.gradient();
  for (int j = 0; j < model.dof(); ++j) {
    expected[j] = std::clamp(expected[j], -model.joints[j].effort_limit,
                             model.joints[j].effort_limit);
  }
  CHECK((tau - expected).norm() < 1e-9);

  task.gravity = natmo::ir::GravityMode::kNone;
  task.terms[0].potential.stiffness *= 1e4;  // far beyond the effort limits
  natmo::Law stiff(model, task);
  const Eigen::VectorXd saturated = stiff.torque(q, qd);
  CHECK(stiff.saturated());
  for (int j = 0; j < model.dof(); ++j) {
    CHECK(std::abs(saturated[j]) <= model.joints[j].effort_limit + 1e-12);
  }
}

TEST_CASE("a task that does not fit the arm is refused with a clear message") {
  const natmo::ArmModel model = natmo::builtin_robot("panda_arm");
  natmo::ir::Task task = every_kind_task(model, 0.1);
  task.start = Eigen::VectorXd::Zero(6);
  CHECK_THROWS_WITH(
      natmo::Law(model, task),
      "task 'every_kind' starts from 6 joint values, but the arm has 7 joints");
}

TEST_CASE("scaled saturation keeps the feedback torque's direction") {
  const natmo::ArmModel model = natmo::builtin_robot("panda_arm");
  // A joint goal far away with a stiff gain: the raw command exceeds the
  // effort limits (87 N m, 12 N m for joints 5-7) on several joints.
  natmo::ir::Task task;
  task.name = "saturate";
  task.start = Eigen::VectorXd::Zero(7);
  task.damping = Eigen::MatrixXd::Identity(7, 7) * 5.0;
  natmo::ir::Term goal;
  goal.name = "goal";
  goal.statement = "goal";
  goal.map.kind = natmo::ir::MapKind::kJoints;
  for (int j = 0; j < 7; ++j) goal.map.joints.push_back(j);
  goal.potential.kind = natmo::ir::PotentialKind::kQuadratic;
  goal.potential.target = Eigen::VectorXd::Constant(7, 1.0);
  goal.potential.target[3] = -1.5;
  goal.potential.stiffness = Eigen::MatrixXd::Identity(7, 7) * 200.0;
  task.terms.push_back(goal);

  Eigen::VectorXd q(7), qd(7);
  q << 0.1, -0.4, 0.2, -2.0, 0.3, 1.5, 0.2;
  qd << 0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1;
  natmo::Law clipped(model, task);
  natmo::Law scaled(model, task);
  scaled.set_scaled_saturation(true);
  const Eigen::VectorXd tau_clip = clipped.torque(q, qd);
  const Eigen::VectorXd tau_scale = scaled.torque(q, qd);
  REQUIRE(clipped.saturated());
  REQUIRE(scaled.saturated());
  natmo::ArmData data(model);
  const Eigen::VectorXd g = natmo::gravity(model, data, q);
  const Eigen::VectorXd raw = -(scaled.gradient() + task.damping * qd);
  const Eigen::VectorXd feedback = tau_scale - g;
  // Parallel to the raw feedback, shorter, and within every limit, with
  // at least one joint exactly at its limit.
  const double s = feedback.dot(raw) / raw.squaredNorm();
  CHECK(s > 0.0);
  CHECK(s < 1.0);
  CHECK((feedback - s * raw).norm() < 1e-9 * raw.norm());
  bool at_limit = false;
  for (int j = 0; j < 7; ++j) {
    const double limit = model.joints[j].effort_limit;
    CHECK(std::abs(tau_scale[j]) <= limit * (1 + 1e-12));
    at_limit = at_limit || std::abs(std::abs(tau_scale[j]) - limit) < 1e-9;
  }
  CHECK(at_limit);
  // Clipping changes the direction.
  const Eigen::VectorXd clipped_feedback = tau_clip - g;
  const double cosine =
      clipped_feedback.dot(raw) / (clipped_feedback.norm() * raw.norm());
  CHECK(cosine < 1.0 - 1e-6);
}

TEST_CASE("the limit governor's bend never adds energy") {
  // A stiff goal far away, obstacles and states near the joint limits at up
  // to the velocity limits: the governor holds joints and scales the rest,
  // and dE/dt = qd^T (tau - g + grad phi) must stay as the law's own: <= 0.
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const int n = model.dof();
  natmo::ir::Task task = every_kind_task(model, 0.2);
  task.damping = Eigen::MatrixXd::Identity(n, n) * 0.5;
  natmo::Law governed(model, task), plain(model, task);
  governed.govern_limits(1e-3, 0.99);
  natmo::ArmData data(model);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int bent = 0, at_limits = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Eigen::VectorXd q(n), qd(n);
    for (int j = 0; j < n; ++j) {
      const natmo::Joint& joint = model.joints[j];
      // Within 0.2 rad of a limit half of the time.
      const double edge = unit(rng) > 0.0 ? joint.upper : joint.lower;
      const double inner = edge == joint.upper ? -1.0 : 1.0;
      q[j] = unit(rng) > 0.0
                 ? edge + inner * 0.1 * (1.0 + unit(rng))
                 : 0.5 * (joint.lower + joint.upper) +
                       0.4 * (joint.upper - joint.lower) * unit(rng);
      qd[j] = joint.velocity_limit * unit(rng);
    }
    const Eigen::VectorXd tau = governed.torque(q, qd);
    if (!governed.governed() || governed.saturated()) continue;
    const Eigen::VectorXd tau0 = plain.torque(q, qd);
    const Eigen::VectorXd g = natmo::gravity(model, data, q);
    const double own = qd.dot(tau0 - g + plain.gradient());
    const double power = qd.dot(tau - g + governed.gradient());
    if (own > 0.0) continue;  // the plain law saturated
    ++bent;
    // Where no deceleration within the acceleration limits takes the excess
    // out (a fast approach to a barrier), the brake is at those limits.
    const Eigen::VectorXd a =
        natmo::forward_dynamics_crba(model, data, q, qd, tau);
    double peak = 0.0;
    for (int j = 0; j < n; ++j)
      peak =
          std::max(peak, std::abs(a[j]) / model.joints[j].acceleration_limit);
    INFO("trial " << trial << ": the law's own dE/dt " << own << ", governed "
                  << power << ", peak acceleration ratio " << peak);
    if (power > 1e-9 * (1.0 + std::abs(own))) {
      // Then the drive is gone and all that is left is the brake -lambda qd.
      ++at_limits;
      const double lambda = -a.dot(qd) / qd.squaredNorm();
      CHECK(lambda > 0.0);
      CHECK((a + lambda * qd).norm() <= 1e-6 * (1.0 + a.norm()));
      CHECK(peak >= 0.99 - 1e-6);
    }
  }
  CHECK(bent > 20);
  CHECK(at_limits < bent / 10);
}

namespace {

// A rigid motion of `pose` by a seeded random shift (up to 10 cm per axis)
// and rotation (up to 0.5 rad).
Eigen::Isometry3d moved(const Eigen::Isometry3d& pose, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector3d shift(0.1 * unit(rng), 0.1 * unit(rng),
                              0.1 * unit(rng));
  const Eigen::Vector3d axis =
      Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
  Eigen::Isometry3d out = pose;
  out.translation() += shift;
  out.linear() = Eigen::AngleAxisd(0.5 * unit(rng), axis).toRotationMatrix() *
                 pose.linear();
  return out;
}

}  // namespace

TEST_CASE(
    "a moved scene object acts as if the task had placed it there, and the gradient stays that of the potential") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  natmo::ir::Task task = every_kind_task(model, 0.25);
  natmo::Law law(model, task);
  std::mt19937 rng(7);
  const Eigen::VectorXd qd = Eigen::VectorXd::Constant(model.dof(), 0.1);
  int changed = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    const int k = trial % static_cast<int>(task.objects.size());
    const Eigen::VectorXd before = law.torque(q, qd);
    task.objects[k].pose = moved(task.objects[k].pose, rng);
    law.set_object_pose(k, task.objects[k].pose);
    const Eigen::VectorXd after = law.torque(q, qd);
    const double phi = law.evaluate(q);
    const Eigen::VectorXd grad = law.gradient();

    natmo::Law placed(model, task);  // the task with the object moved
    INFO("trial " << trial << ", object " << task.objects[k].name);
    CHECK((after - placed.torque(q, qd)).norm() <= 1e-12 * (1 + after.norm()));
    CHECK(placed.evaluate(q) == Approx(phi).epsilon(1e-12).margin(1e-12));
    CHECK(law.objects()[k].pose.isApprox(task.objects[k].pose, 1e-15));

    const Eigen::VectorXd fd = central_difference_gradient(law, q);
    CHECK((grad - fd).norm() <= 1e-5 * (1.0 + grad.norm()));
    if ((after - before).norm() > 1e-9) ++changed;
  }
  // The moves matter: some of them bring an object into or out of reach.
  CHECK(changed > 0);
}

TEST_CASE("retargeting a goal acts as if the task had written the new goal") {
  const natmo::ArmModel model = natmo::builtin_robot("iiwa14");
  natmo::ir::Task task = every_kind_task(model, 0.25);
  natmo::Law law(model, task);
  const int n = model.dof();
  const int joint_goal = law.term_index("joint_goal");
  const int tip_goal = law.term_index("tip_goal");
  const int orientation = law.term_index("tip_orientation");
  REQUIRE(joint_goal >= 0);
  REQUIRE(tip_goal >= 0);
  REQUIRE(orientation >= 0);
  CHECK(law.term_index("no_such_term") == -1);
  CHECK(law.object_index("box") == 1);
  CHECK(law.object_index("ball") == -1);

  const Eigen::VectorXd joint_target = Eigen::VectorXd::LinSpaced(n, 0.3, -0.2);
  const Eigen::Vector3d point_target(0.3, -0.2, 0.6);
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(-1.0, Eigen::Vector3d(0.2, 1, 0).normalized())
          .toRotationMatrix();
  const Eigen::Matrix3d point_stiffness =
      Eigen::Vector3d(50, 60, 70).asDiagonal();
  law.set_goal_target(joint_goal, joint_target);
  law.set_goal_target(tip_goal, point_target);
  law.set_goal_rotation(orientation, rotation);
  law.set_goal_stiffness(tip_goal, point_stiffness);
  task.terms[joint_goal].potential.target = joint_target;
  task.terms[tip_goal].potential.target = point_target;
  task.terms[tip_goal].potential.stiffness = point_stiffness;
  task.terms[orientation].potential.target_rotation = rotation;
  natmo::Law written(model, task);

  CHECK(law.goal_target(tip_goal).isApprox(point_target, 1e-15));
  CHECK(law.goal_target(orientation).reshaped(3, 3).isApprox(rotation, 1e-15));
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    const Eigen::VectorXd qd = Eigen::VectorXd::Constant(n, -0.2);
    const Eigen::VectorXd tau = law.torque(q, qd);
    CHECK((tau - written.torque(q, qd)).norm() <= 1e-12 * (1 + tau.norm()));
  }
}

TEST_CASE("an online update that the compiler would refuse is refused") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  const natmo::ir::Task task = every_kind_task(model, 0.25);
  natmo::Law law(model, task);
  const int n = model.dof();
  const int joint_goal = law.term_index("joint_goal");
  const int speed_goal = law.term_index("speed_goal");
  const int tip_goal = law.term_index("tip_goal");
  const int orientation = law.term_index("tip_orientation");
  using Catch::Matchers::Contains;

  // Sizes, finiteness, the kind of goal, indices.
  CHECK_THROWS_WITH(law.set_goal_target(joint_goal, Eigen::VectorXd::Zero(3)),
                    Contains("takes 7 values") && Contains("not 3"));
  CHECK_THROWS_WITH(law.set_goal_target(tip_goal, Eigen::Vector3d(0, NAN, 0)),
                    Contains("not finite"));
  CHECK_THROWS_WITH(law.set_goal_target(orientation, Eigen::Vector3d::Zero()),
                    Contains("orientation goal"));
  CHECK_THROWS_WITH(
      law.set_goal_target(law.term_index("limits"), Eigen::VectorXd::Zero(n)),
      Contains("'limits'") && Contains("not a joint, point"));
  CHECK_THROWS_AS(law.set_goal_target(99, Eigen::Vector3d::Zero()),
                  std::out_of_range);
  CHECK_THROWS_AS(law.set_goal_rotation(tip_goal, Eigen::Matrix3d::Identity()),
                  std::invalid_argument);
  CHECK_THROWS_WITH(
      law.set_goal_rotation(orientation, 1.1 * Eigen::Matrix3d::Identity()),
      Contains("not orthonormal"));
  CHECK_THROWS_WITH(law.set_goal_rotation(
                        orientation, Eigen::Vector3d(1, 1, -1).asDiagonal()),
                    Contains("reflection"));

  // Stiffness: size, symmetry, positive definiteness, diagonal with a speed.
  CHECK_THROWS_WITH(
      law.set_goal_stiffness(tip_goal, Eigen::Matrix2d::Identity()),
      Contains("3x3 stiffness, not 2x2"));
  Eigen::Matrix3d skew = Eigen::Matrix3d::Identity();
  skew(0, 1) = 0.5;
  CHECK_THROWS_WITH(law.set_goal_stiffness(tip_goal, skew),
                    Contains("not symmetric"));
  CHECK_THROWS_WITH(
      law.set_goal_stiffness(
          tip_goal, Eigen::Vector3d(1, -2, 3).asDiagonal().toDenseMatrix()),
      Contains("not positive definite") && Contains("-2"));
  Eigen::Matrix2d coupled;
  coupled << 2, 1, 1, 2;
  CHECK_THROWS_WITH(law.set_goal_stiffness(speed_goal, coupled),
                    Contains("must be diagonal"));

  // Poses.
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  CHECK_THROWS_AS(law.set_object_pose(3, pose), std::out_of_range);
  CHECK_THROWS_AS(law.set_object_pose(-1, pose), std::out_of_range);
  pose.translation().x() = INFINITY;
  CHECK_THROWS_WITH(law.set_object_pose(0, pose), Contains("not finite"));
  pose.translation().x() = 0;
  pose.linear() *= 2.0;
  CHECK_THROWS_WITH(law.set_object_pose(0, pose), Contains("not orthonormal"));

  // A refused update changes nothing.
  natmo::Law fresh(model, task);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(n, 0.2);
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(n);
  const Eigen::VectorXd tau = law.torque(q, qd);
  CHECK((tau - fresh.torque(q, qd)).norm() <= 1e-12 * (1 + tau.norm()));
  // A diagonal stiffness is accepted for the speed goal.
  CHECK_NOTHROW(law.set_goal_stiffness(
      speed_goal, Eigen::Vector2d(5, 6).asDiagonal().toDenseMatrix()));
}

TEST_CASE("the payload's gravity regressor: Y theta is the payload's gravity") {
  const std::string robot =
      GENERATE(as<std::string>{}, "panda", "iiwa14", "ur5e", "planar3r");
  const natmo::ArmModel model = natmo::builtin_robot(robot);
  const int n = model.dof();
  natmo::Payload payload;
  payload.mass = 2.3;
  payload.com = Eigen::Vector3d(0.03, -0.02, 0.07);
  payload.inertia = Eigen::Vector3d(0.01, 0.02, 0.015).asDiagonal();
  const natmo::ArmModel plant = natmo::with_payload(model, payload);
  natmo::ArmData data(model), plant_data(plant);
  Eigen::MatrixXd jacobian(6, n), y(n, natmo::kPayloadParameters);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    const Eigen::VectorXd reference =
        natmo::gravity(plant, plant_data, q) - natmo::gravity(model, data, q);
    natmo::forward_kinematics(model, data, q);
    natmo::payload_gravity_regressor(model, data, jacobian, y);
    const Eigen::VectorXd fast = y * natmo::payload_parameters(payload);
    CHECK((fast - reference).norm() <= 1e-9 * (1.0 + reference.norm()));
  }
}

TEST_CASE(
    "adaptive gravity: the law adds Y theta_hat and the update descends") {
  natmo::ArmModel model = natmo::builtin_robot("panda");
  for (natmo::Joint& joint : model.joints) joint.effort_limit = 1e300;
  const int n = model.dof();
  natmo::ir::Task task =
      sim_test::make_task(model, Eigen::VectorXd::Zero(n), 4);
  task.terms.push_back(
      sim_test::joint_goal(model, Eigen::VectorXd::Constant(n, 0.3), 20));
  natmo::ir::Task adaptive = task;
  adaptive.gravity = natmo::ir::GravityMode::kAdaptive;
  natmo::Law plain(model, task), law(model, adaptive);
  REQUIRE(law.adaptive());
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(n, 0.1);
  const Eigen::VectorXd qd = Eigen::VectorXd::Zero(n);
  natmo::PayloadParameters theta;
  theta << 1.5, 0.01, 0.02, 0.05;
  law.set_payload_estimate(theta);
  const Eigen::VectorXd added = law.torque(q, qd) - plain.torque(q, qd);
  CHECK((added - law.payload_regressor() * theta).norm() <= 1e-9);
  // At rest the update is -T G lambda Y^T grad phi.
  law.adapt(qd, 1e-3);
  const natmo::PayloadParameters expected =
      theta - 1e-3 * adaptive.adaptation.rate *
                  adaptive.adaptation.position_gain *
                  (law.payload_regressor().transpose() * law.gradient());
  CHECK((law.payload_estimate() - expected).norm() <= 1e-12);
  // The projection keeps the mass inside [0, bound].
  theta[0] = -1.0;
  law.set_payload_estimate(theta);
  law.torque(q, qd);
  law.adapt(qd, 1e-3);
  CHECK(law.payload_estimate()[0] >= 0.0);
}

namespace {

// The Panda holding a joint goal away from its singular poses, for the
// payload tests.
struct PandaHold {
  natmo::ArmModel model = natmo::builtin_robot("panda");
  Eigen::VectorXd goal;
  natmo::ir::Task task;
  PandaHold() : goal(7) {
    goal << 0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.7;
    task = sim_test::make_task(model, goal, 4);
    task.terms.push_back(sim_test::joint_goal(model, goal, 20));
  }
};

}  // namespace

TEST_CASE(
    "the limit governor takes a known payload's weight for the plant's, not for a drive") {
  // At rest on its goal the law's torque is the weight of the arm and of the
  // payload it knows: the plant does not accelerate, so the governor must
  // leave it as it is. Taking Y theta for a drive would predict the wrist
  // accelerating far beyond its limits under a 5 kg payload and bend it.
  const PandaHold hold;
  const natmo::ArmModel& model = hold.model;
  const int n = model.dof();
  const Eigen::VectorXd& goal = hold.goal;
  natmo::ir::Task task = hold.task;
  natmo::Payload payload;
  payload.mass = 5.0;
  payload.com = Eigen::Vector3d(0.0, 0.02, 0.08);
  const natmo::PayloadParameters theta = natmo::payload_parameters(payload);
  natmo::Law governed(model, task), plain(model, task);
  governed.govern_limits(1e-3, 0.99);
  governed.set_known_payload(theta);
  plain.set_known_payload(theta);
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(n);
  const Eigen::VectorXd tau = governed.torque(goal, rest);
  CHECK_FALSE(governed.governed());
  CHECK((tau - plain.torque(goal, rest)).norm() <= 1e-9);
  // The plant with the payload stays at rest under it.
  const natmo::ArmModel plant = natmo::with_payload(model, payload);
  natmo::ArmData plant_data(plant);
  const Eigen::VectorXd a =
      natmo::forward_dynamics_crba(plant, plant_data, goal, rest, tau);
  CHECK(a.norm() <= 1e-6);
  // An adaptive law's model is the arm with its estimate: an estimate that
  // is right leaves the command as it is too.
  natmo::ir::Task adaptive = task;
  adaptive.gravity = natmo::ir::GravityMode::kAdaptive;
  natmo::Law learning(model, adaptive);
  learning.govern_limits(1e-3, 0.99);
  learning.set_payload_estimate(theta);
  const Eigen::VectorXd learnt = learning.torque(goal, rest);
  CHECK_FALSE(learning.governed());
  CHECK((learnt - tau).norm() <= 1e-9);
}

TEST_CASE(
    "an adaptive law measures what its model lacks: its inverse dynamics less the command") {
  // The plant carries 2 kg the law does not know. Held at one pose, the arm
  // is driven by the law's command sample after sample (zero-order hold,
  // one Euler step of the plant per period): the prediction error observe()
  // measures, the model's inverse dynamics at the period's midpoint less the
  // command held, is minus the payload's torque there, and so is its
  // low-passed form after many periods.
  const PandaHold hold;
  const natmo::ArmModel& model = hold.model;
  const int n = model.dof();
  const Eigen::VectorXd& goal = hold.goal;
  natmo::ir::Task task = hold.task;
  task.gravity = natmo::ir::GravityMode::kAdaptive;
  natmo::Payload payload;
  payload.mass = 2.0;
  payload.com = Eigen::Vector3d(0.0, 0.02, 0.05);
  const natmo::ArmModel plant = natmo::with_payload(model, payload);
  natmo::ArmData plant_data(plant), model_data(model);
  natmo::Law law(model, task);
  law.govern_limits(1e-3, 0.99);
  const double period = 1e-3;
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd truth = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < 200; ++k) {
    law.observe(k * period, goal, qd, period);
    const Eigen::VectorXd tau = law.torque(goal, qd);
    const Eigen::VectorXd a =
        natmo::forward_dynamics_crba(plant, plant_data, goal, qd, tau);
    const Eigen::VectorXd qd_mid = qd + 0.5 * period * a;
    truth = natmo::rnea(model, model_data, goal, qd_mid, a) -
            natmo::rnea(plant, plant_data, goal, qd_mid, a);
    qd += period * a;
  }
  law.observe(200 * period, goal, qd, period);
  INFO("error " << law.prediction_error().transpose() << ", truth "
                << truth.transpose());
  CHECK((law.prediction_error() - truth).norm() <= 0.02 * truth.norm());
  CHECK((law.filtered_prediction_error() - truth).norm() <=
        0.02 * truth.norm());
  CHECK(truth.norm() > 1.0);  // the payload does show
  // A sample that is not one period after the last measures nothing.
  const Eigen::VectorXd kept = law.prediction_error();
  law.torque(goal, qd);
  law.observe(205 * period, goal, qd + Eigen::VectorXd::Ones(n), period);
  CHECK(law.prediction_error() == kept);
}

TEST_CASE("the projection onto the physical payloads is the nearest point") {
  // The set is 0 <= m <= M, |h| <= b m (h = m c): inside, a point stays;
  // outside, its projection p is in the set and no point z of the set is
  // nearer, (x - p) . (z - p) <= 0 (the variational inequality).
  const double big = 20.0, b = 0.3;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  auto inside = [&](const natmo::PayloadParameters& t) {
    return t[0] >= -1e-12 && t[0] <= big + 1e-12 &&
           t.tail<3>().norm() <= b * t[0] + 1e-12;
  };
  auto random_inside = [&]() {
    natmo::PayloadParameters z;
    do {
      z << big * 0.5 * (1.0 + unit(rng)), b * big * unit(rng),
          b * big * unit(rng), b * big * unit(rng);
    } while (!inside(z));
    return z;
  };
  int moved = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    natmo::PayloadParameters x;
    x << 30.0 * unit(rng), 10.0 * unit(rng), 10.0 * unit(rng), 10.0 * unit(rng);
    natmo::PayloadParameters p = x;
    natmo::project_onto_payloads(p, big, b);
    REQUIRE(inside(p));
    if (inside(x)) {
      CHECK(p == x);
      continue;
    }
    ++moved;
    for (int k = 0; k < 5; ++k) {
      const natmo::PayloadParameters z = random_inside();
      CHECK((x - p).dot(z - p) <= 1e-9 * (1.0 + (x - p).norm()));
    }
  }
  CHECK(moved > 1000);
  // The cases by name: a first moment without a mass goes to zero, a mass
  // beyond the bound to it, a centre beyond its bound onto the cone.
  natmo::PayloadParameters t;
  t << 0.0, 0.0, 0.0, 0.5;
  natmo::project_onto_payloads(t, big, b);
  CHECK(t.norm() <= 0.5 * b / std::sqrt(1.0 + b * b) + 1e-12);
  t << 25.0, 0.0, 0.0, 1.0;
  natmo::project_onto_payloads(t, big, b);
  CHECK(t[0] == big);
  CHECK(t[3] == 1.0);
  t << 2.0, 0.0, 0.0, 2.0;
  natmo::project_onto_payloads(t, big, b);
  CHECK(std::abs(t[3] - b * t[0]) <= 1e-12);
}

TEST_CASE(
    "the payload's dynamics regressor: W is the inverse dynamics' derivative in theta") {
  // Against central differences of the inverse dynamics of the arm with a
  // payload centred at the tip origin (where the second moment W takes is
  // the payload's), at random states; at rest W is the gravity regressor.
  const std::string robot =
      GENERATE(as<std::string>{}, "panda", "iiwa14", "ur5e", "planar3r");
  const natmo::ArmModel model = natmo::builtin_robot(robot);
  const int n = model.dof();
  natmo::ArmData data(model), reference_data(model);
  const natmo::Inertial tip =
      model.joints[model.frames[model.tip_frame].body].inertial;
  Eigen::MatrixXd w(n, natmo::kPayloadParameters),
      y(n, natmo::kPayloadParameters), jacobian(6, n);
  Eigen::VectorXd torque(n);
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double m0 = 1.5, delta = 1e-4;
  auto inverse_dynamics = [&](double m, const Eigen::Vector3d& h,
                              const Eigen::VectorXd& q,
                              const Eigen::VectorXd& qd,
                              const Eigen::VectorXd& qdd) {
    natmo::Payload p;
    p.mass = m;
    p.com = h / m;
    const natmo::ArmModel carrying = natmo::with_payload(model, p);
    natmo::ArmData carrying_data(carrying);
    return Eigen::VectorXd(natmo::rnea(carrying, carrying_data, q, qd, qdd));
  };
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = random_q(model, rng);
    Eigen::VectorXd qd(n), qdd(n);
    for (int j = 0; j < n; ++j) {
      qd[j] = 2.0 * unit(rng);
      qdd[j] = 10.0 * unit(rng);
    }
    natmo::payload_dynamics_regressor(model, data, tip, q, qd, qdd, torque, w);
    const Eigen::VectorXd bare = natmo::rnea(model, reference_data, q, qd, qdd);
    CHECK((torque - bare).norm() <= 1e-12 * (1.0 + bare.norm()));
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    const Eigen::VectorXd dm =
        (inverse_dynamics(m0 + delta, zero, q, qd, qdd) -
         inverse_dynamics(m0 - delta, zero, q, qd, qdd)) /
        (2.0 * delta);
    CHECK((w.col(0) - dm).norm() <= 1e-6 * (1.0 + dm.norm()));
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d h = delta * Eigen::Vector3d::Unit(k);
      const Eigen::VectorXd dh = (inverse_dynamics(m0, h, q, qd, qdd) -
                                  inverse_dynamics(m0, -h, q, qd, qdd)) /
                                 (2.0 * delta);
      INFO(robot << " column " << 1 + k << ": " << w.col(1 + k).transpose()
                 << " against " << dh.transpose());
      CHECK((w.col(1 + k) - dh).norm() <= 1e-6 * (1.0 + dh.norm()));
    }
    // The data's tip is as it was.
    CHECK((natmo::rnea(model, data, q, qd, qdd) - bare).norm() <=
          1e-12 * (1.0 + bare.norm()));
    const Eigen::VectorXd none = Eigen::VectorXd::Zero(n);
    natmo::payload_dynamics_regressor(model, data, tip, q, none, none, torque,
                                      w);
    natmo::forward_kinematics(model, reference_data, q);
    natmo::payload_gravity_regressor(model, reference_data, jacobian, y);
    CHECK((w - y).norm() <= 1e-9 * (1.0 + y.norm()));
  }
  Eigen::MatrixXd wrong(n, 3);
  CHECK_THROWS_AS(
      natmo::payload_dynamics_regressor(
          model, data, tip, Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n),
          Eigen::VectorXd::Zero(n), torque, wrong),
      std::invalid_argument);
}

TEST_CASE(
    "the governor lets the goal's pull take back an arm that drifts by a hair") {
  // A step that starts where the last one ended: the arm is at rest but for
  // a residual drift of 1e-4 rad/s away from the new goal, 0.5 rad away.
  // Bent to the limits, the pull still takes energy out over the period
  // (the drift is far below what one period at the limits changes), so the
  // governor must not trade it for a brake: with the brake alone the arm is
  // held where it is, sample after sample.
  const PandaHold hold;
  const natmo::ArmModel& model = hold.model;
  const int n = model.dof();
  const Eigen::VectorXd q =
      hold.goal + Eigen::VectorXd::Constant(n, 0.5 / std::sqrt(n));
  natmo::ir::Task task = hold.task;
  task.terms.back().potential.stiffness *= 5.0;  // stiff: the bend binds
  natmo::Law law(model, task);
  law.govern_limits(1e-3, 0.99);
  const Eigen::VectorXd away = (q - hold.goal).normalized();
  for (const double drift : {1e-4, -1e-4}) {
    const Eigen::VectorXd qd = drift * away;
    const Eigen::VectorXd tau = law.torque(q, qd);
    REQUIRE(law.governed());
    natmo::ArmData data(model);
    const Eigen::VectorXd a =
        natmo::forward_dynamics_crba(model, data, q, qd, tau);
    INFO("drift " << drift << ": acceleration " << a.transpose());
    CHECK(-away.dot(a) > 1.0);  // towards the goal, at the limits' scale
  }
}
