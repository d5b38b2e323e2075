// Curves for `follow`: the sampled spline passes through its points, the
// projection at the ends and corners, the curve potential's gradient against
// central differences (task space and, through the Panda's kinematics, joint
// space), the law's fast path against the reference evaluator, and the
// distance the law reports.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "natmo/model/curve.hpp"
#include "natmo/model/goals.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "natmo/runtime/law.hpp"
#include "natmo/runtime/potentials.hpp"
#include "natmo/runtime/simulation.hpp"

namespace ir = natmo::ir;

namespace {

Eigen::MatrixXd five_points() {
  Eigen::MatrixXd p(5, 3);
  p << 0.45, -0.2, 0.5,  //
      0.5, -0.1, 0.45,   //
      0.5, 0.0, 0.4,     //
      0.45, 0.1, 0.45,   //
      0.4, 0.2, 0.5;
  return p;
}

ir::Potential curve_potential_of(const Eigen::MatrixXd& points, double k,
                                 double pull) {
  ir::Potential p;
  p.kind = ir::PotentialKind::kCurve;
  p.curve_points = points;
  p.curve = natmo::sample_curve(points);
  p.curve_arc = natmo::curve_arc_lengths(p.curve);
  p.curve_radius = natmo::curve_min_radius(p.curve);
  p.target = points.row(points.rows() - 1).transpose();
  p.tube_stiffness = k;
  p.pull = pull;
  return p;
}

double phi(const ir::Potential& p, const Eigen::Vector3d& y) {
  Eigen::Vector3d g;
  return natmo::curve_potential(p, y, &g);
}

}  // namespace

TEST_CASE("a sampled curve passes through its points", "[curve]") {
  const Eigen::MatrixXd points = five_points();
  const Eigen::MatrixXd samples = natmo::sample_curve(points);
  REQUIRE(samples.rows() >= 4 * 16 + 1);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    double nearest = 1e9;
    for (Eigen::Index k = 0; k < samples.rows(); ++k)
      nearest = std::min(nearest, (samples.row(k) - points.row(i)).norm());
    CHECK(nearest == 0.0);
  }
  CHECK((samples.row(0) - points.row(0)).norm() == 0.0);
  CHECK((samples.row(samples.rows() - 1) - points.row(4)).norm() == 0.0);
  const Eigen::VectorXd arc = natmo::curve_arc_lengths(samples);
  CHECK(arc[0] == 0.0);
  for (Eigen::Index k = 1; k < arc.size(); ++k) CHECK(arc[k] > arc[k - 1]);
  // Longer than the chords, not by much: the spline does not wander.
  double chords = 0.0;
  for (Eigen::Index i = 1; i < 5; ++i)
    chords += (points.row(i) - points.row(i - 1)).norm();
  CHECK(arc[arc.size() - 1] >= chords);
  CHECK(arc[arc.size() - 1] <= 1.1 * chords);

  // A straight 2-point curve is its segment, radius "infinite".
  Eigen::MatrixXd line(2, 3);
  line << 0, 0, 0, 0.3, 0, 0;
  const Eigen::MatrixXd straight = natmo::sample_curve(line);
  CHECK(natmo::curve_min_radius(straight) == natmo::kStraightRadius);
  CHECK(natmo::curve_arc_lengths(straight).tail(1)[0] ==
        Approx(0.3).epsilon(1e-12));

  // Points on a half circle of radius 0.1: the smallest radius is of that
  // order (the end segments, shaped by mirrored end points, bend more).
  Eigen::MatrixXd circle(7, 3);
  for (int i = 0; i < 7; ++i) {
    const double a = M_PI * i / 6.0;
    circle.row(i) << 0.1 * std::cos(a), 0.1 * std::sin(a), 0.0;
  }
  const double r = natmo::curve_min_radius(natmo::sample_curve(circle));
  CHECK(r > 0.04);
  CHECK(r < 0.11);
}

TEST_CASE("the projection clamps at the ends and holds still at corners",
          "[curve]") {
  Eigen::MatrixXd corner(3, 3);  // an L: no spline, its polyline
  corner << 0, 0, 0, 1, 0, 0, 1, 1, 0;
  const Eigen::VectorXd arc = natmo::curve_arc_lengths(corner);

  // Before the start and past the end: the end points, s constant.
  auto before = natmo::project_on_curve(corner, arc, {-0.5, 0.2, 0});
  CHECK(before.s == 0.0);
  CHECK(before.closest.isZero());
  CHECK(before.ds_dp.isZero());
  auto after = natmo::project_on_curve(corner, arc, {1.1, 1.5, 0.0});
  CHECK(after.s == Approx(2.0));
  CHECK((after.closest - Eigen::Vector3d(1, 1, 0)).norm() < 1e-15);
  CHECK(after.ds_dp.isZero());
  CHECK(after.distance == Approx(std::sqrt(0.01 + 0.25)));

  // Inside a segment: s grows along its direction.
  auto inside = natmo::project_on_curve(corner, arc, {0.3, -0.2, 0.1});
  CHECK(inside.s == Approx(0.3));
  CHECK(inside.segment == 0);
  CHECK((inside.ds_dp - Eigen::Vector3d::UnitX()).norm() < 1e-15);
  CHECK(inside.distance == Approx(std::sqrt(0.05)));

  // Outside the corner: the corner itself, s constant there.
  auto outside = natmo::project_on_curve(corner, arc, {1.2, -0.3, 0});
  CHECK(outside.s == Approx(1.0));
  CHECK((outside.closest - Eigen::Vector3d(1, 0, 0)).norm() < 1e-15);
  CHECK(outside.ds_dp.isZero());
  // Inside the corner, nearer the second leg: on it.
  auto inner = natmo::project_on_curve(corner, arc, {0.9, 0.5, 0});
  CHECK(inner.segment == 1);
  CHECK(inner.s == Approx(1.5));
  CHECK((inner.ds_dp - Eigen::Vector3d::UnitY()).norm() < 1e-15);
}

TEST_CASE("the curve potential: its gradient, the pull bound, the end",
          "[curve]") {
  const ir::Potential p = curve_potential_of(five_points(), 2000.0, 15.0);
  const double length = p.curve_arc[p.curve_arc.size() - 1];

  std::mt19937 rng(11);
  std::uniform_int_distribution<int> pick(0,
                                          static_cast<int>(p.curve.rows()) - 1);
  std::normal_distribution<double> n(0.0, 0.01);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d y = p.curve.row(pick(rng)).transpose() +
                              Eigen::Vector3d(n(rng), n(rng), n(rng));
    Eigen::Vector3d g;
    natmo::CurveProjection c;
    const double value = natmo::curve_potential(p, y, &g, &c);
    const double h = 1e-7;
    Eigen::Vector3d fd;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d a = y, b = y;
      a[i] += h;
      b[i] -= h;
      fd[i] = (phi(p, a) - phi(p, b)) / (2 * h);
    }
    INFO("trial " << trial << " y " << y.transpose() << " s " << c.s);
    CHECK((g - fd).norm() <= 1e-4 * (1.0 + g.norm()));
    // The distance part and the progress part, each >= 0.
    CHECK(value >= 0.5 * 2000.0 * c.distance * c.distance - 1e-12);
    // Along the curve the pull is at most F.
    CHECK(std::abs(g.dot(c.ds_dp)) <= 15.0 + 1e-9);
  }

  // On the curve, far from the end: the full pull F along the tangent.
  const int k = 10;
  const Eigen::Vector3d on =
      p.curve.row(k).transpose() +
      0.5 * (p.curve.row(k + 1) - p.curve.row(k)).transpose();
  Eigen::Vector3d g;
  natmo::CurveProjection c;
  natmo::curve_potential(p, on, &g, &c);
  CHECK(c.distance < 1e-12);
  CHECK(g.norm() == Approx(15.0).epsilon(1e-3));
  CHECK(g.dot(c.ds_dp) < 0.0);  // -grad phi points towards the end

  // At the end: zero, the only point with grad phi = 0 on the curve; near it
  // a quadratic goal at stiffness k.
  const Eigen::Vector3d end = p.target;
  CHECK(natmo::curve_potential(p, end, &g) == 0.0);
  CHECK(g.isZero());
  const Eigen::Vector3d off = end + Eigen::Vector3d(0.0, 0.0, 1e-4);
  natmo::curve_potential(p, off, &g);
  CHECK(g.z() == Approx(2000.0 * 1e-4).epsilon(1e-6));
  CHECK(length > 0.4);
}

TEST_CASE("the law's curve term equals the reference evaluator and differences",
          "[curve][law]") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  ir::Task task;
  task.name = "follow";
  task.start = Eigen::VectorXd::Zero(model.dof());
  task.damping = Eigen::MatrixXd::Identity(model.dof(), model.dof());
  ir::Term t;
  t.name = "follow_tip";
  t.weight = 0.7;
  t.map.kind = ir::MapKind::kPoint;
  t.map.frame_index = model.tip_frame;
  t.map.body = model.frames[model.tip_frame].body;
  t.map.point =
      model.frames[model.tip_frame].placement * Eigen::Vector3d::Zero();
  t.potential = curve_potential_of(five_points(), 1500.0, 12.0);
  task.terms = {t};

  natmo::Law law(model, task);
  natmo::ArmData data(model);
  natmo::TermWorkspace work(model.dof());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  Eigen::VectorXd home(7);
  home << 0, 0, 0, -1.6, 0, 1.6, 0.8;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = home;
    for (int j = 0; j < 7; ++j) q[j] += u(rng);
    const double value = law.evaluate(q);
    const Eigen::VectorXd grad = law.gradient();
    Eigen::VectorXd reference(model.dof());
    const double expected =
        natmo::task_potential(model, data, task, q, reference, work);
    INFO("trial " << trial);
    CHECK(value == Approx(expected).epsilon(1e-12));
    CHECK((grad - reference).norm() <= 1e-9 * (1.0 + reference.norm()));
    // The distance the law reports: the tip's from the curve.
    forward_kinematics(model, data, q);
    const Eigen::Vector3d tip = natmo::map_point(t.map, data);
    const auto c =
        natmo::project_on_curve(t.potential.curve, t.potential.curve_arc, tip);
    CHECK(law.curve_distance() == Approx(c.distance).epsilon(1e-12));

    Eigen::VectorXd fd(model.dof()), scratch(model.dof());
    for (int j = 0; j < model.dof(); ++j) {
      Eigen::VectorXd a = q, b = q;
      a[j] += 1e-7;
      b[j] -= 1e-7;
      fd[j] = (natmo::task_potential(model, data, task, a, scratch, work) -
               natmo::task_potential(model, data, task, b, scratch, work)) /
              2e-7;
    }
    CHECK((grad - fd).norm() <= 1e-4 * (1.0 + grad.norm()));
  }

  // A task without a curve reports none.
  ir::Task none = task;
  none.terms.clear();
  natmo::Law plain(model, none);
  plain.evaluate(home);
  CHECK(plain.curve_distance() == -1.0);
}

TEST_CASE(
    "a run reports the largest distance from the curve and the speed "
    "along it",
    "[curve][simulation]") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  ir::Task task;
  task.name = "follow";
  task.start.resize(7);
  task.start << 0, -0.3, 0, -2.2, 0, 1.9, 0.785;
  Eigen::VectorXd damping(7);
  damping << 20, 20, 20, 15, 8, 6, 3;
  task.damping = damping.asDiagonal();
  ir::Term t;
  t.name = "follow_tip";
  t.map.kind = ir::MapKind::kPoint;
  t.map.frame_index = model.tip_frame;
  t.map.body = model.frames[model.tip_frame].body;
  t.map.point = model.frames[model.tip_frame].placement.translation();
  natmo::ArmData data(model);
  forward_kinematics(model, data, task.start);
  const Eigen::Vector3d tip = natmo::map_point(t.map, data);
  Eigen::MatrixXd points(3, 3);
  points.row(0) = tip.transpose();
  points.row(1) = (tip + Eigen::Vector3d(0.04, 0.08, 0.02)).transpose();
  points.row(2) = (tip + Eigen::Vector3d(0.04, 0.16, 0.06)).transpose();
  t.potential = curve_potential_of(points, 3000.0, 6.0);
  task.terms = {t};

  natmo::SimulationOptions options;
  options.duration = 1.0;
  natmo::Simulator simulator(model, task, options);
  const natmo::RunResult r = simulator.run();
  INFO("distance " << r.max_curve_distance << " speed " << r.max_curve_speed);
  CHECK(r.max_curve_distance >= 0.0);
  CHECK(r.max_curve_distance < 0.01);
  CHECK(r.max_curve_distance_time > 0.0);
  // It moves along the curve, slower than the energy could take it.
  CHECK(r.max_curve_speed > 0.01);
  CHECK(r.max_curve_speed < 1.0);
}
