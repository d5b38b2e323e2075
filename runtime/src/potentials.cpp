// Potentials in task space and their composition with the task maps: the
// reference evaluator of a task's potential (see potentials.hpp).
#include "natmo/runtime/potentials.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "natmo/model/kinematics.hpp"

namespace natmo {

using ir::Expr;
using ir::ExprVar;
using ir::MapKind;
using ir::Potential;
using ir::PotentialKind;
using ir::SceneObject;
using ir::Task;
using ir::TaskMap;
using ir::Term;

namespace {

// 1/2 gain (1/s - 1/range)^2 for s < range, continued linearly below
// range / 1000 so that it stays finite (and C1) at and past contact.
double reciprocal_barrier(double s, double gain, double range, double* ds) {
  if (!(range > 0.0) || s >= range) {
    *ds = 0.0;
    return 0.0;
  }
  const double s_min = range * 1e-3;
  const double sc = std::max(s, s_min);
  const double u = 1.0 / sc - 1.0 / range;
  const double value = 0.5 * gain * u * u;
  const double slope = -gain * u / (sc * sc);
  *ds = slope;
  return s >= s_min ? value : value + slope * (s - s_min);
}

Eigen::Vector3d vex(const Eigen::Matrix3d& m) {
  return {m(2, 1), m(0, 2), m(1, 0)};
}

constexpr double kNoLimit = 1e299;

Eigen::Vector3d world_point(const ArmData& data, int body,
                            const Eigen::Vector3d& point) {
  return body < 0 ? point : Eigen::Vector3d(data.body_pose[body] * point);
}

void check_object(const TaskMap& map, const std::vector<SceneObject>& objects) {
  if (map.is_selection()) {
    throw std::invalid_argument(
        "natmo::ir: a distance selection has no single value (only a FIRAS term on it is evaluated, pair by pair)");
  }
  if (map.object < 0 || map.object >= static_cast<int>(objects.size())) {
    throw std::invalid_argument(fmt::format(
        "natmo::ir: distance map refers to object {} of a scene with {} objects",
        map.object, objects.size()));
  }
}

// FIRAS of one pair; adds scale * its gradient into grad.
double pair_firas(const ArmModel& model, const ArmData& data,
                  const DistancePair& pair, const SceneObject& object,
                  const Potential& pot, double scale,
                  Eigen::Ref<Eigen::VectorXd> grad, TermWorkspace& work) {
  const Eigen::Vector3d c = world_point(data, pair.body, pair.center);
  Eigen::Vector3d normal;
  const double rho = object_distance(object, c, &normal) - pair.radius;
  double d = 0.0;
  const double value = firas_potential(rho, pot.eta, pot.rho0, &d);
  if (d != 0.0) {
    point_jacobian(model, data, pair.body, pair.center, work.jacobian3);
    grad.noalias() += (scale * d) * (work.jacobian3.transpose() * normal);
  }
  return value;
}

// Value and Jacobian rows of a non-expression, non-orientation map. `jac`
// must not alias work.jacobian3.
void map_value(const ArmModel& model, const ArmData& data, const TaskMap& map,
               const std::vector<SceneObject>& objects,
               const Eigen::Ref<const Eigen::VectorXd>& q,
               Eigen::Ref<Eigen::VectorXd> y, Eigen::Ref<Eigen::MatrixXd> jac,
               TermWorkspace& work) {
  switch (map.kind) {
    case MapKind::kJoints:
      jac.setZero();
      for (int i = 0; i < static_cast<int>(map.joints.size()); ++i) {
        y[i] = q[map.joints[i]];
        jac(i, map.joints[i]) = 1.0;
      }
      return;
    case MapKind::kPoint:
      y = world_point(data, map.body, map.point);
      point_jacobian(model, data, map.body, map.point, jac);
      return;
    case MapKind::kDistance: {
      check_object(map, objects);
      Eigen::Vector3d normal;
      const Eigen::Vector3d c = world_point(data, map.body, map.point);
      y[0] = object_distance(objects[map.object], c, &normal) - map.radius;
      point_jacobian(model, data, map.body, map.point, work.jacobian3);
      jac.row(0) = normal.transpose() * work.jacobian3;
      return;
    }
    case MapKind::kOrientation:
    case MapKind::kExpression:
      break;
  }
  throw std::invalid_argument(
      fmt::format("natmo::ir: a {} map cannot be an expression input",
                  to_string(map.kind)));
}

// Value of an expression map and its Jacobian row d expr / d q.
double expression_value(const ArmModel& model, const ArmData& data,
                        const TaskMap& map,
                        const std::vector<SceneObject>& objects,
                        const Eigen::Ref<const Eigen::VectorXd>& q,
                        Eigen::Ref<Eigen::VectorXd> grad_row,
                        TermWorkspace& work) {
  const Expr& e = map.expr;
  const int n = static_cast<int>(e.vars.size());
  const int dof = static_cast<int>(q.size());
  if (work.input_rows.rows() < n || work.input_rows.cols() != dof) {
    work.input_rows.resize(std::max<Eigen::Index>(n, 8), dof);
  }
  if (work.x.size() < n) {
    work.x.resize(std::max(n, 8));
    work.dx.resize(std::max(n, 8));
  }
  for (int in = 0; in < static_cast<int>(map.inputs.size()); ++in) {
    const TaskMap& input = map.inputs[in];
    const bool joints = input.kind == MapKind::kJoints;
    const int dim = joints ? 0 : input.dim();
    Eigen::Vector3d y3;
    if (!joints) {
      map_value(model, data, input, objects, q, y3.head(dim),
                work.jacobian6.topRows(dim), work);
    }
    for (int v = 0; v < n; ++v) {
      const ExprVar& var = e.vars[v];
      if (var.input != in) continue;
      if (joints) {
        const int j = input.joints.empty() ? var.component
                                           : input.joints.at(var.component);
        work.x[v] = q[j];
        work.input_rows.row(v).setZero();
        work.input_rows(v, j) = 1.0;
      } else {
        work.x[v] = y3[var.component];
        work.input_rows.row(v) = work.jacobian6.row(var.component);
      }
    }
  }
  const double value =
      evaluate_with_gradient(e, work.x.head(n), work.values, work.dx.head(n));
  grad_row.noalias() = work.input_rows.topRows(n).transpose() * work.dx.head(n);
  return value;
}

}  // namespace

double quadratic_potential(const Eigen::Ref<const Eigen::VectorXd>& y,
                           const Eigen::Ref<const Eigen::VectorXd>& target,
                           const Eigen::Ref<const Eigen::MatrixXd>& stiffness,
                           Eigen::Ref<Eigen::VectorXd> grad) {
  if (y.size() != target.size() || stiffness.rows() != y.size() ||
      stiffness.cols() != y.size() || grad.size() != y.size()) {
    throw std::invalid_argument(fmt::format(
        "natmo::quadratic_potential: y has {} entries, target {}, stiffness {}x{}, grad {}",
        y.size(), target.size(), stiffness.rows(), stiffness.cols(),
        grad.size()));
  }
  grad.noalias() = stiffness * (y - target);
  return 0.5 * (y - target).dot(grad);
}

double pull_limited_potential(double e, double k, double f, double* dphi) {
  const double u = k * e / f;
  const double root = std::sqrt(1.0 + u * u);
  *dphi = k * e / root;
  // f^2 / k (root - 1), written as f^2 / k u^2 / (root + 1) so that it keeps
  // its digits near the target.
  return (f * f / k) * (u * u) / (root + 1.0);
}

double firas_potential(double rho, double eta, double rho0, double* dphi) {
  return reciprocal_barrier(rho, eta, rho0, dphi);
}

double barrier_potential(double q, double lower, double upper, double margin,
                         double gain, double* dphi) {
  double value = 0.0, d_lower = 0.0, d_upper = 0.0;
  if (lower > -kNoLimit)
    value += reciprocal_barrier(q - lower, gain, margin, &d_lower);
  if (upper < kNoLimit)
    value += reciprocal_barrier(upper - q, gain, margin, &d_upper);
  *dphi = d_lower - d_upper;
  return value;
}

double orientation_potential(const Eigen::Matrix3d& rotation,
                             const Eigen::Matrix3d& target,
                             const Eigen::Matrix3d& stiffness,
                             Eigen::Vector3d* grad) {
  const Eigen::Matrix3d g =
      0.5 * stiffness.trace() * Eigen::Matrix3d::Identity() - stiffness;
  const Eigen::Matrix3d a = rotation * g * target.transpose();
  *grad = vex(a - a.transpose());
  return g.trace() - (g * target.transpose() * rotation).trace();
}

double curve_potential(const Potential& pot, const Eigen::Vector3d& p,
                       Eigen::Vector3d* grad, CurveProjection* projection) {
  const CurveProjection c = project_on_curve(pot.curve, pot.curve_arc, p);
  const double k = pot.tube_stiffness;
  const double length = pot.curve_arc[pot.curve_arc.size() - 1];
  const double left = std::max(0.0, length - c.s);
  double dphi = 0.0;
  const double progress = pull_limited_potential(left, k, pot.pull, &dphi);
  *grad = k * (p - c.closest) - dphi * c.ds_dp;
  if (projection) *projection = c;
  return 0.5 * k * c.distance * c.distance + progress;
}

TermWorkspace::TermWorkspace(int dof)
    : jacobian6(6, dof),
      jacobian3(3, dof),
      task_grad(std::max(dof, 3)),
      y(std::max(dof, 3)),
      input_rows(8, dof),
      x(8),
      dx(8) {
  values.reserve(256);
}

void evaluate_map(const ArmModel& model, const ArmData& data,
                  const TaskMap& map, const std::vector<SceneObject>& objects,
                  const Eigen::Ref<const Eigen::VectorXd>& q,
                  Eigen::Ref<Eigen::VectorXd> y,
                  Eigen::Ref<Eigen::MatrixXd> jacobian, TermWorkspace& work) {
  if (map.kind == MapKind::kExpression) {
    y[0] = expression_value(model, data, map, objects, q,
                            work.task_grad.head(q.size()), work);
    jacobian.row(0) = work.task_grad.head(q.size()).transpose();
    return;
  }
  map_value(model, data, map, objects, q, y, jacobian, work);
}

double term_potential(const ArmModel& model, const ArmData& data,
                      const Term& term, const std::vector<SceneObject>& objects,
                      const Eigen::Ref<const Eigen::VectorXd>& q, double scale,
                      Eigen::Ref<Eigen::VectorXd> grad, TermWorkspace& work) {
  const TaskMap& map = term.map;
  const Potential& pot = term.potential;
  const auto unsupported = [&]() {
    return std::invalid_argument(fmt::format(
        "natmo::ir: term '{}' ({}): a {} potential on a {} map is not supported",
        term.name, term.loc.str(), to_string(pot.kind), to_string(map.kind)));
  };
  switch (pot.kind) {
    case PotentialKind::kQuadratic: {
      const int dim = map.dim();
      if (map.kind == MapKind::kJoints && pot.pull_limit.size() == dim) {
        double value = 0.0;
        for (int i = 0; i < dim; ++i) {
          const int j = map.joints[i];
          double dphi = 0.0;
          value +=
              pull_limited_potential(q[j] - pot.target[i], pot.stiffness(i, i),
                                     pot.pull_limit[i], &dphi);
          grad[j] += scale * dphi;
        }
        return value;
      }
      if (map.kind == MapKind::kJoints) {
        for (int i = 0; i < dim; ++i) work.y[i] = q[map.joints[i]];
        const double value =
            quadratic_potential(work.y.head(dim), pot.target, pot.stiffness,
                                work.task_grad.head(dim));
        for (int i = 0; i < dim; ++i) {
          grad[map.joints[i]] += scale * work.task_grad[i];
        }
        return value;
      }
      if (map.kind == MapKind::kPoint) {
        work.y.head(3) = world_point(data, map.body, map.point);
        const double value = quadratic_potential(
            work.y.head(3), pot.target, pot.stiffness, work.task_grad.head(3));
        point_jacobian(model, data, map.body, map.point, work.jacobian3);
        grad.noalias() +=
            scale * (work.jacobian3.transpose() * work.task_grad.head(3));
        return value;
      }
      throw unsupported();
    }
    case PotentialKind::kCurve: {
      if (map.kind != MapKind::kPoint) throw unsupported();
      work.y.head(3) = world_point(data, map.body, map.point);
      Eigen::Vector3d g;
      const double value = curve_potential(pot, work.y.head<3>(), &g);
      point_jacobian(model, data, map.body, map.point, work.jacobian3);
      grad.noalias() += scale * (work.jacobian3.transpose() * g);
      return value;
    }
    case PotentialKind::kBarrier: {
      if (map.kind != MapKind::kJoints) throw unsupported();
      double value = 0.0;
      for (int i = 0; i < static_cast<int>(map.joints.size()); ++i) {
        double d = 0.0;
        value += barrier_potential(q[map.joints[i]], pot.lower[i], pot.upper[i],
                                   pot.margin, pot.gain, &d);
        grad[map.joints[i]] += scale * d;
      }
      return value;
    }
    case PotentialKind::kOrientation: {
      if (map.kind != MapKind::kOrientation) throw unsupported();
      const Eigen::Matrix3d rotation =
          frame_pose(model, data, map.frame_index).linear();
      Eigen::Vector3d g;
      const double value = orientation_potential(rotation, pot.target_rotation,
                                                 pot.rotation_stiffness, &g);
      frame_jacobian(model, data, map.frame_index, work.jacobian6);
      grad.noalias() +=
          scale * (work.jacobian6.bottomRows<3>().transpose() * g);
      return value;
    }
    case PotentialKind::kFiras: {
      if (map.kind != MapKind::kDistance) throw unsupported();
      if (!map.is_selection()) check_object(map, objects);
      double value = 0.0;
      for (const DistancePair& pair :
           distance_pairs(model, map, static_cast<int>(objects.size()))) {
        value += pair_firas(model, data, pair, objects[pair.object], pot, scale,
                            grad, work);
      }
      return value;
    }
    case PotentialKind::kExpression: {
      if (map.kind != MapKind::kExpression) throw unsupported();
      const Eigen::Index dof = q.size();
      const double value = expression_value(model, data, map, objects, q,
                                            work.task_grad.head(dof), work);
      grad += scale * work.task_grad.head(dof);
      return value;
    }
  }
  throw unsupported();
}

double task_potential(const ArmModel& model, ArmData& data, const Task& task,
                      const Eigen::Ref<const Eigen::VectorXd>& q,
                      Eigen::Ref<Eigen::VectorXd> grad, TermWorkspace& work) {
  forward_kinematics(model, data, q);
  grad.setZero();
  double value = 0.0;
  for (const Term& term : task.terms) {
    value += term.weight * term_potential(model, data, term, task.objects, q,
                                          term.weight, grad, work);
  }
  return value;
}

double evaluate_task_potential(const ArmModel& model, const ir::Task& task,
                               const Eigen::VectorXd& q,
                               Eigen::VectorXd& grad) {
  ArmData data(model);
  TermWorkspace work(model.dof());
  grad.resize(model.dof());
  return task_potential(model, data, task, q, grad, work);
}

}  // namespace natmo
