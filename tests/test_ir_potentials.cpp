// Potentials: every kind's task-space gradient against central differences,
// object distances, sphere covers, and the joint-space gradient of each term
// kind through the arm's kinematics.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "natmo/model/arm_data.hpp"
#include "natmo/model/arm_model.hpp"
#include "natmo/model/curve.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/runtime/potentials.hpp"

namespace ir = natmo::ir;

namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d skew_exp(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// Central difference of f along each coordinate of x.
template <class F>
Eigen::VectorXd central_difference(F f, const Eigen::VectorXd& x, double h) {
  Eigen::VectorXd g(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    Eigen::VectorXd p = x, m = x;
    p[i] += h;
    m[i] -= h;
    g[i] = (f(p) - f(m)) / (2 * h);
  }
  return g;
}

void require_close(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                   double tol) {
  INFO("analytic " << a.transpose() << "\nnumeric  " << b.transpose());
  REQUIRE(a.size() == b.size());
  REQUIRE((a - b).norm() <= tol * (1.0 + b.norm()));
}

}  // namespace

TEST_CASE("every potential kind's task-space gradient matches differences",
          "[ir][potentials]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int kinds = 0;
  for (int k = 0; k <= static_cast<int>(ir::PotentialKind::kCurve); ++k) {
    const auto kind = static_cast<ir::PotentialKind>(k);
    INFO("kind " << ir::to_string(kind));
    for (int trial = 0; trial < 25; ++trial) {
      switch (kind) {
        case ir::PotentialKind::kQuadratic: {
          const Eigen::MatrixXd a = Eigen::MatrixXd::Random(3, 3);
          const Eigen::MatrixXd stiffness =
              a * a.transpose() + Eigen::MatrixXd::Identity(3, 3);
          const Eigen::Vector3d target(u(rng), u(rng), u(rng));
          const Eigen::VectorXd y = Eigen::Vector3d(u(rng), u(rng), u(rng));
          Eigen::VectorXd grad(3), scratch(3);
          natmo::quadratic_potential(y, target, stiffness, grad);
          auto f = [&](const Eigen::VectorXd& v) {
            return natmo::quadratic_potential(v, target, stiffness, scratch);
          };
          require_close(grad, central_difference(f, y, 1e-6), 1e-7);
          break;
        }
        case ir::PotentialKind::kFiras: {
          const double rho0 = 0.12, eta = 0.05;
          // From past contact through the linear continuation to beyond rho0.
          const double rho = -0.01 + 0.15 * (trial + 0.5) / 25.0;
          double d = 0.0;
          natmo::firas_potential(rho, eta, rho0, &d);
          auto f = [&](const Eigen::VectorXd& v) {
            double s;
            return natmo::firas_potential(v[0], eta, rho0, &s);
          };
          const double h = 1e-7;
          require_close(
              Eigen::VectorXd::Constant(1, d),
              central_difference(f, Eigen::VectorXd::Constant(1, rho), h),
              1e-5);
          if (rho >= rho0) CHECK(d == 0.0);
          if (rho < rho0) CHECK(d < 0.0);  // pushes away
          break;
        }
        case ir::PotentialKind::kBarrier: {
          const double lower = -1.0, upper = 2.0, margin = 0.2, gain = 2.0;
          // Sweep across both margins and a little past each limit.
          const double q = -1.05 + 3.1 * (trial + 0.5) / 25.0;
          double d = 0.0;
          natmo::barrier_potential(q, lower, upper, margin, gain, &d);
          auto f = [&](const Eigen::VectorXd& v) {
            double s;
            return natmo::barrier_potential(v[0], lower, upper, margin, gain,
                                            &s);
          };
          require_close(
              Eigen::VectorXd::Constant(1, d),
              central_difference(f, Eigen::VectorXd::Constant(1, q), 1e-7),
              1e-5);
          if (q > lower + margin && q < upper - margin) CHECK(d == 0.0);
          break;
        }
        case ir::PotentialKind::kOrientation: {
          const Eigen::Matrix3d r = random_rotation(rng);
          const Eigen::Matrix3d target = random_rotation(rng);
          // Scalar stiffness: k (1 - cos angle).
          const double k = 10.0;
          Eigen::Vector3d g;
          const double value = natmo::orientation_potential(
              r, target, k * Eigen::Matrix3d::Identity(), &g);
          const double angle =
              Eigen::AngleAxisd(target.transpose() * r).angle();
          CHECK(value == Approx(k * (1 - std::cos(angle))).margin(1e-12));
          // A full SPD stiffness (largest eigenvalue below the sum of the
          // others): gradient by differences along base-frame rotation
          // vectors, R(w) = exp([w]x) R.
          const Eigen::Matrix3d basis = random_rotation(rng);
          const Eigen::Matrix3d stiffness =
              basis * Eigen::Vector3d(10, 7, 4).asDiagonal() *
              basis.transpose();
          natmo::orientation_potential(r, target, stiffness, &g);
          auto f = [&](const Eigen::VectorXd& w) {
            Eigen::Vector3d unused;
            return natmo::orientation_potential(skew_exp(w) * r, target,
                                                stiffness, &unused);
          };
          require_close(
              g, central_difference(f, Eigen::VectorXd::Zero(3), 1e-6), 1e-7);
          // Near the goal it is 1/2 theta^T K theta (theta in the target
          // frame).
          const Eigen::Vector3d theta =
              1e-4 * Eigen::Vector3d(u(rng), u(rng), u(rng));
          Eigen::Vector3d unused;
          const double near = natmo::orientation_potential(
              target * skew_exp(theta), target, stiffness, &unused);
          CHECK(near ==
                Approx(0.5 * theta.dot(stiffness * theta)).epsilon(1e-6));
          break;
        }
        case ir::PotentialKind::kExpression: {
          // phi = y: its task-space gradient is 1; the DAG's own gradients
          // are covered form by form in test_ir_expr.cpp.
          ir::Expr e;
          ir::ExprBuilder b(e);
          e.root = b.unary(ir::Op::kSin, b.variable("y", 0, 0));
          b.differentiate();
          std::vector<double> values;
          Eigen::VectorXd g(1);
          const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, u(rng));
          ir::evaluate_with_gradient(e, y, values, g);
          auto f = [&](const Eigen::VectorXd& v) {
            return ir::evaluate(e, v, values);
          };
          require_close(g, central_difference(f, y, 1e-6), 1e-8);
          break;
        }
        case ir::PotentialKind::kCurve: {
          // Points near a bent 4-point curve, off it by up to 5 cm: the
          // gradient where the closest point is inside a segment.
          ir::Potential pot;
          pot.kind = ir::PotentialKind::kCurve;
          pot.curve_points.resize(4, 3);
          pot.curve_points << 0.4, 0.0, 0.3, 0.45, 0.1, 0.35, 0.4, 0.2, 0.4,
              0.3, 0.25, 0.4;
          pot.curve = natmo::sample_curve(pot.curve_points);
          pot.curve_arc = natmo::curve_arc_lengths(pot.curve);
          pot.tube_stiffness = 800.0;
          pot.pull = 4.0;
          const int at =
              1 + trial * (static_cast<int>(pot.curve.rows()) - 3) / 25;
          const Eigen::Vector3d on =
              0.5 * (pot.curve.row(at) + pot.curve.row(at + 1)).transpose();
          const Eigen::VectorXd y =
              on + 0.05 * Eigen::Vector3d(u(rng), u(rng), u(rng));
          natmo::CurveProjection projection;
          Eigen::Vector3d grad;
          natmo::curve_potential(pot, y, &grad, &projection);
          if (projection.ds_dp.isZero(0.0)) break;  // closest at a sample
          auto f = [&](const Eigen::VectorXd& v) {
            Eigen::Vector3d unused;
            return natmo::curve_potential(pot, v, &unused);
          };
          require_close(grad, central_difference(f, y, 1e-7), 1e-5);
          break;
        }
      }
    }
    ++kinds;
  }
  CHECK(kinds == 6);
}

TEST_CASE("object distances and their gradients", "[ir][potentials]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  std::vector<ir::SceneObject> objects(3);
  objects[0].shape = ir::ObjectShape::kSphere;
  objects[0].radius = 0.1;
  objects[1].shape = ir::ObjectShape::kBox;
  objects[1].size = {0.3, 0.2, 0.1};
  objects[2].shape = ir::ObjectShape::kCylinder;
  objects[2].radius = 0.05;
  objects[2].length = 0.4;
  for (ir::SceneObject& o : objects) {
    o.pose.linear() = random_rotation(rng);
    o.pose.translation() = Eigen::Vector3d(0.2, -0.1, 0.3);
  }
  // Exact values at known points (object frame).
  {
    Eigen::Vector3d g;
    const Eigen::Isometry3d& p1 = objects[1].pose;
    CHECK(natmo::object_distance(objects[1], p1 * Eigen::Vector3d(0.25, 0, 0),
                                 &g) == Approx(0.1));
    CHECK(natmo::object_distance(objects[1], p1 * Eigen::Vector3d(0.25, 0.2, 0),
                                 &g) == Approx(std::hypot(0.1, 0.1)));
    CHECK(natmo::object_distance(objects[1], p1 * Eigen::Vector3d(0, 0, 0),
                                 &g) == Approx(-0.05));
    const Eigen::Isometry3d& p2 = objects[2].pose;
    CHECK(natmo::object_distance(objects[2], p2 * Eigen::Vector3d(0, 0.15, 0),
                                 &g) == Approx(0.1));
    CHECK(natmo::object_distance(objects[2],
                                 p2 * Eigen::Vector3d(0, 0.08, 0.23),
                                 &g) == Approx(std::hypot(0.03, 0.03)));
  }
  for (const ir::SceneObject& o : objects) {
    INFO("shape " << ir::to_string(o.shape));
    int outside = 0;
    for (int trial = 0; trial < 200 && outside < 40; ++trial) {
      const Eigen::VectorXd p =
          o.pose.translation() + Eigen::Vector3d(u(rng), u(rng), u(rng));
      Eigen::Vector3d g;
      const double d = natmo::object_distance(o, p, &g);
      if (d < 0.01) continue;  // the gradient is continuous outside
      ++outside;
      CHECK(g.norm() == Approx(1.0));
      auto f = [&](const Eigen::VectorXd& v) {
        Eigen::Vector3d unused;
        return natmo::object_distance(o, v, &unused);
      };
      require_close(g, central_difference(f, p, 1e-7), 1e-6);
    }
    CHECK(outside == 40);
  }
}

TEST_CASE("sphere covers contain their primitive", "[ir][potentials]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<natmo::CollisionShape> shapes(4);
  shapes[0].kind = natmo::ShapeKind::kSphere;
  shapes[0].radius = 0.07;
  shapes[1].kind = natmo::ShapeKind::kCapsule;
  shapes[1].radius = 0.06;
  shapes[1].length = 0.3;
  shapes[2].kind = natmo::ShapeKind::kCylinder;
  shapes[2].radius = 0.04;
  shapes[2].length = 0.25;
  shapes[3].kind = natmo::ShapeKind::kBox;
  shapes[3].size = {0.1, 0.35, 0.06};
  for (natmo::CollisionShape& s : shapes) {
    s.origin.linear() = random_rotation(rng);
    s.origin.translation() = Eigen::Vector3d(0.1, 0.0, -0.2);
  }
  for (const natmo::CollisionShape& s : shapes) {
    INFO("shape " << natmo::to_string(s.kind));
    const std::vector<natmo::CoverSphere> cover = natmo::sphere_cover(s);
    REQUIRE(!cover.empty());
    for (int trial = 0; trial < 2000; ++trial) {
      // A random point of the primitive, in its local frame.
      Eigen::Vector3d local(u(rng), u(rng), u(rng));
      bool inside = false;
      switch (s.kind) {
        case natmo::ShapeKind::kSphere:
          local *= s.radius;
          inside = local.norm() <= s.radius;
          break;
        case natmo::ShapeKind::kCapsule: {
          local = Eigen::Vector3d(local.x() * s.radius, local.y() * s.radius,
                                  local.z() * (0.5 * s.length + s.radius));
          const double z =
              std::clamp(local.z(), -0.5 * s.length, 0.5 * s.length);
          inside = (local - Eigen::Vector3d(0, 0, z)).norm() <= s.radius;
          break;
        }
        case natmo::ShapeKind::kCylinder:
          local = Eigen::Vector3d(local.x() * s.radius, local.y() * s.radius,
                                  local.z() * 0.5 * s.length);
          inside = std::hypot(local.x(), local.y()) <= s.radius;
          break;
        case natmo::ShapeKind::kBox:
          local = local.cwiseProduct(0.5 * s.size);
          inside = true;
          break;
      }
      if (!inside) continue;
      const Eigen::Vector3d p = s.origin * local;
      bool covered = false;
      for (const natmo::CoverSphere& c : cover) {
        covered = covered || (p - c.center).norm() <= c.radius + 1e-12;
      }
      INFO("point " << local.transpose());
      REQUIRE(covered);
    }
  }
}

namespace {

// A 4-joint arm with mixed axes and a tool frame, built in code so that the
// test does not depend on the robot files.
natmo::ArmModel test_arm() {
  using B = natmo::ArmModelBuilder;
  B builder("ir_test_arm");
  auto link = [](std::string name) {
    B::LinkSpec spec;
    spec.name = std::move(name);
    natmo::Inertial in;
    in.mass = 1.0;
    in.com = Eigen::Vector3d(0, 0, 0.1);
    in.inertia = Eigen::Matrix3d::Identity() * 0.01;
    spec.inertial = in;
    return spec;
  };
  builder.add_link(link("base"));
  const char* names[] = {"l1", "l2", "l3", "l4"};
  const Eigen::Vector3d axes[] = {
      Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(),
      Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX()};
  std::string parent = "base";
  for (int i = 0; i < 4; ++i) {
    builder.add_link(link(names[i]));
    B::JointSpec j;
    j.name = std::string("j") + std::to_string(i + 1);
    j.parent = parent;
    j.child = names[i];
    j.axis = axes[i];
    j.origin.translation() = Eigen::Vector3d(0.05 * i, 0.0, 0.25);
    j.lower = -2.5;
    j.upper = 2.5;
    builder.add_joint(j);
    parent = names[i];
  }
  B::LinkSpec tool;
  tool.name = "tool";
  builder.add_link(tool);
  B::JointSpec fixed;
  fixed.name = "tool_joint";
  fixed.kind = B::JointKind::kFixed;
  fixed.parent = "l4";
  fixed.child = "tool";
  fixed.origin.translation() = Eigen::Vector3d(0.0, 0.02, 0.1);
  fixed.origin.linear() =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized())
          .toRotationMatrix();
  builder.add_joint(fixed);
  return builder.build("base", "tool");
}

}  // namespace

TEST_CASE("every term kind's joint-space gradient matches differences",
          "[ir][potentials][kinematics]") {
  natmo::ArmModel model = test_arm();
  // Collision geometry for the distance selections: a capsule and a sphere
  // on moving links, a box on the base (which no selection takes).
  {
    natmo::CollisionShape capsule, sphere, base;
    capsule.kind = natmo::ShapeKind::kCapsule;
    capsule.body = 2;
    capsule.link = "l3";
    capsule.radius = 0.03;
    capsule.length = 0.2;
    capsule.origin.translation() = Eigen::Vector3d(0.0, 0.01, 0.1);
    sphere.kind = natmo::ShapeKind::kSphere;
    sphere.body = 3;
    sphere.link = "l4";
    sphere.radius = 0.04;
    base.kind = natmo::ShapeKind::kBox;
    base.link = "base";
    base.size = Eigen::Vector3d(0.1, 0.1, 0.1);
    model.collisions = {capsule, base, sphere};
  }
  natmo::ArmData data(model);
  const int dof = model.dof();
  REQUIRE(dof == 4);
  const int tip = model.tip_frame;
  REQUIRE(tip >= 0);
  const int tip_body = model.frames[tip].body;

  ir::Task task;
  task.objects.resize(1);
  task.objects[0].name = "ball";
  task.objects[0].shape = ir::ObjectShape::kSphere;
  task.objects[0].radius = 0.05;
  task.objects[0].pose.translation() = Eigen::Vector3d(0.25, 0.1, 0.75);

  std::vector<ir::Term> terms;
  {  // joint-space quadratic (Theorem 1)
    ir::Term t;
    t.name = "goal_q";
    t.map.kind = ir::MapKind::kJoints;
    t.map.joints = {0, 1, 2, 3};
    t.potential.kind = ir::PotentialKind::kQuadratic;
    t.potential.target = Eigen::Vector4d(0.1, -0.2, 0.3, 0.4);
    t.potential.stiffness = Eigen::Vector4d(5, 6, 7, 8).asDiagonal();
    t.potential.stiffness(0, 1) = t.potential.stiffness(1, 0) = 1.0;
    terms.push_back(t);
  }
  {  // task-space point goal (Theorem 2)
    ir::Term t;
    t.name = "goal_tip";
    t.map.kind = ir::MapKind::kPoint;
    t.map.frame = "tool";
    t.map.frame_index = tip;
    t.map.body = tip_body;
    t.map.point = model.frames[tip].placement * Eigen::Vector3d(0.0, 0.0, 0.05);
    t.potential.kind = ir::PotentialKind::kQuadratic;
    t.potential.target = Eigen::Vector3d(0.3, 0.2, 0.6);
    t.potential.stiffness = Eigen::Vector3d(300, 200, 100).asDiagonal();
    terms.push_back(t);
  }
  {
    ir::Term t;
    t.name = "orient";
    t.map.kind = ir::MapKind::kOrientation;
    t.map.frame_index = tip;
    t.map.body = tip_body;
    t.potential.kind = ir::PotentialKind::kOrientation;
    t.potential.rotation_stiffness = Eigen::Vector3d(10, 8, 4).asDiagonal();
    t.potential.target_rotation =
        Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    terms.push_back(t);
  }
  {
    ir::Term t;
    t.name = "avoid";
    t.map.kind = ir::MapKind::kDistance;
    t.map.collision = 0;
    t.map.body = 2;
    t.map.point = Eigen::Vector3d(0.02, 0.0, 0.1);
    t.map.radius = 0.04;
    t.map.object = 0;
    t.potential.kind = ir::PotentialKind::kFiras;
    t.potential.eta = 0.05;
    t.potential.rho0 = 2.0;  // large, so the term is active everywhere tested
    terms.push_back(t);
  }
  {  // a selection: every sphere on a moving link (`avoid scene`)
    ir::Term t;
    t.name = "avoid_scene";
    t.map.kind = ir::MapKind::kDistance;
    t.map.collision = ir::kAll;
    t.map.object = ir::kAll;
    t.map.pair_count = natmo::distance_pair_count(model, t.map, 1);
    t.potential.kind = ir::PotentialKind::kFiras;
    t.potential.eta = 0.02;
    t.potential.rho0 = 2.0;
    terms.push_back(t);
    // The capsule's cover has several spheres, the base box none selected.
    CHECK(t.map.pair_count ==
          static_cast<int>(natmo::sphere_cover(model.collisions[0]).size() +
                           natmo::sphere_cover(model.collisions[2]).size()));
    CHECK(t.map.pair_count > 2);
  }
  {  // a listed selection: the sphere on l4 against the ball
    ir::Term t;
    t.name = "avoid_listed";
    t.map.kind = ir::MapKind::kDistance;
    t.map.collision = ir::kListed;
    t.map.collisions = {2, 1};
    t.map.object = ir::kListed;
    t.map.objects = {0};
    t.map.pair_count = natmo::distance_pair_count(model, t.map, 1);
    t.potential.kind = ir::PotentialKind::kFiras;
    t.potential.eta = 0.07;
    t.potential.rho0 = 1.5;
    terms.push_back(t);
    CHECK(t.map.pair_count == 1);
  }
  {
    ir::Term t;
    t.name = "limits";
    t.map.kind = ir::MapKind::kJoints;
    t.map.joints = {0, 1, 2, 3};
    t.potential.kind = ir::PotentialKind::kBarrier;
    t.potential.margin = 1.0;
    t.potential.gain = 2.0;
    t.potential.lower = Eigen::VectorXd::Constant(4, -2.5);
    t.potential.upper = Eigen::VectorXd::Constant(4, 2.5);
    terms.push_back(t);
  }
  {  // expression over q, the tip position and a distance
    ir::Term t;
    t.name = "expr";
    t.map.kind = ir::MapKind::kExpression;
    ir::TaskMap joints;
    joints.kind = ir::MapKind::kJoints;
    ir::TaskMap point = terms[1].map;
    ir::TaskMap dist = terms[3].map;
    t.map.inputs = {joints, point, dist};
    ir::ExprBuilder b(t.map.expr);
    const ir::NodeId q3 = b.variable("q[3]", 0, 3);
    const ir::NodeId tx = b.variable("tip.x", 1, 0);
    const ir::NodeId tz = b.variable("tip.z", 1, 2);
    const ir::NodeId d = b.variable("distance", 2, 0);
    t.map.expr.root =
        b.add(b.mul(b.constant(2.0),
                    b.pow(b.sub(q3, b.constant(0.7)), b.constant(2.0))),
              b.add(b.mul(b.unary(ir::Op::kSin, tx), tz),
                    b.div(b.constant(0.01), d)));
    b.differentiate();
    t.potential.kind = ir::PotentialKind::kExpression;
    terms.push_back(t);
  }

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  natmo::TermWorkspace work(dof);
  for (const ir::Term& term : terms) {
    INFO("term " << term.name);
    ir::Task one = task;
    one.terms = {term};
    for (int trial = 0; trial < 10; ++trial) {
      const Eigen::VectorXd q = Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng));
      Eigen::VectorXd grad(dof);
      natmo::task_potential(model, data, one, q, grad, work);
      Eigen::VectorXd scratch(dof);
      auto f = [&](const Eigen::VectorXd& x) {
        return natmo::task_potential(model, data, one, x, scratch, work);
      };
      require_close(grad, central_difference(f, q, 1e-6), 1e-6);
    }
  }

  // The weighted sum of all terms.
  task.terms = terms;
  task.terms[1].weight = 0.5;
  const Eigen::VectorXd q = Eigen::Vector4d(0.3, -0.4, 0.8, 0.1);
  Eigen::VectorXd grad(dof), scratch(dof);
  natmo::task_potential(model, data, task, q, grad, work);
  auto f = [&](const Eigen::VectorXd& x) {
    return natmo::task_potential(model, data, task, x, scratch, work);
  };
  require_close(grad, central_difference(f, q, 1e-6), 1e-6);
}
