// Values against the places they fill: units, sizes, limits, symmetry
// and definiteness of gains.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "natmo/ir/limits.hpp"
#include "sema/checker.hpp"

namespace natmo::compiler::sema {

bool Checker::quantity_ok(const ast::Quantity& q, Dimension expected,
                          const std::string& what) {
  if (expected == Dimension::kNone) {
    if (q.unit != ast::Unit::kNone) {
      d_.report(DK::kUnitNotAllowed, q.range, what, show(q),
                ast::unit_name(q.unit));
      return false;
    }
    return true;
  }
  if (q.dimension() != Dimension::kNone && q.dimension() != expected) {
    d_.report(DK::kUnitMismatch, q.range, what, ast::dimension_name(expected),
              show(q), ast::dimension_name(q.dimension()));
    return false;
  }
  return true;
}

bool Checker::positive(const ast::Quantity& q, const std::string& what) {
  if (q.si() > 0) return true;
  d_.report(DK::kNotPositive, q.range, what, show(q));
  return false;
}

bool Checker::time_limit(const ast::Quantity& q, const std::string& what) {
  if (!positive(q, what)) return false;
  if (q.si() <= kMaxSimulatedTime) return true;
  d_.report(DK::kTimeTooLong, q.range, what, kMaxSimulatedTime, show(q));
  return false;
}

bool Checker::whole(const ast::Quantity& q, const std::string& what) {
  if (q.value == std::floor(q.value) && std::abs(q.value) < 2e9) return true;
  d_.report(DK::kNotWholeNumber, q.range, what, show(q));
  return false;
}

std::optional<Eigen::Vector3d> Checker::vector3(const ast::Vector& v,
                                                Dimension dim,
                                                const std::string& what,
                                                const std::string& reason) {
  if (v.elements.size() != 3) {
    d_.report(DK::kVectorSize, v.range, what, v.elements.size(),
              reason.empty() ? "it takes 3" : reason);
    return std::nullopt;
  }
  Eigen::Vector3d out;
  bool ok = true;
  for (int i = 0; i < 3; ++i) {
    ok = quantity_ok(v.elements[i], dim, what) && ok;
    out[i] = v.elements[i].si();
  }
  if (!ok) return std::nullopt;
  return out;
}

Dimension Checker::joint_dimension(int i) const {
  return c_.arm->joints[i].type == JointType::kPrismatic ? Dimension::kLength
                                                         : Dimension::kAngle;
}

std::string Checker::joints_reason() const {
  return fmt::format("robot '{}' has {} joints", c_.robot_name, c_.arm->dof());
}

// A joint vector: dof values, each an angle or a length by joint type.
std::optional<Eigen::VectorXd> Checker::joint_vector(const ast::Vector& v,
                                                     const std::string& what) {
  const int dof = c_.arm->dof();
  if (static_cast<int>(v.elements.size()) != dof) {
    d_.report(DK::kVectorSize, v.range, what, v.elements.size(),
              joints_reason());
    return std::nullopt;
  }
  Eigen::VectorXd out(dof);
  bool ok = true;
  for (int i = 0; i < dof; ++i) {
    const ast::Quantity& q = v.elements[i];
    if (!quantity_ok(q, joint_dimension(i),
                     fmt::format("joint {} of {}", i, what))) {
      ok = false;
      continue;
    }
    out[i] = q.si();
    const Joint& joint = c_.arm->joints[i];
    const double tol = 1e-12;
    if (out[i] < joint.lower - tol || out[i] > joint.upper + tol) {
      // Limits in the unit the user wrote, so that they compare at sight.
      const double scale = ast::unit_to_si(q.unit);
      const char* unit =
          q.unit == ast::Unit::kNone ? "" : ast::unit_name(q.unit);
      auto in_unit = [&](double si) {
        return fmt::format("{:.4g}{}{}", si / scale, *unit ? " " : "", unit);
      };
      d_.report(DK::kOutsideJointLimits, q.range, what, i, joint.name, show(q),
                in_unit(joint.lower), in_unit(joint.upper));
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return out;
}

std::optional<Eigen::MatrixXd> Checker::matrix(const ast::Matrix& m, int n,
                                               const std::string& what,
                                               const std::string& reason) {
  const int rows = static_cast<int>(m.rows.size());
  const int cols = rows > 0 ? static_cast<int>(m.rows[0].elements.size()) : 0;
  for (int r = 1; r < rows; ++r) {
    if (static_cast<int>(m.rows[r].elements.size()) != cols) {
      d_.report(DK::kMatrixRagged, m.rows[r].range, r + 1, what,
                m.rows[r].elements.size(), cols);
      return std::nullopt;
    }
  }
  if (rows != n || cols != n) {
    d_.report(DK::kMatrixSize, m.range, what, rows, cols, reason);
    return std::nullopt;
  }
  Eigen::MatrixXd out(n, n);
  bool ok = true;
  for (int r = 0; r < n; ++r) {
    for (int col = 0; col < n; ++col) {
      ok = quantity_ok(m.rows[r].elements[col], Dimension::kNone, what) && ok;
      out(r, col) = m.rows[r].elements[col].si();
    }
  }
  if (!ok) return std::nullopt;
  for (int r = 0; r < n; ++r) {
    for (int col = r + 1; col < n; ++col) {
      const double scale =
          std::max({1.0, std::abs(out(r, col)), std::abs(out(col, r))});
      if (std::abs(out(r, col) - out(col, r)) > 1e-9 * scale) {
        d_.report(DK::kMatrixNotSymmetric, m.rows[r].elements[col].range, what,
                  r + 1, col + 1, m.rows[r].elements[col].text, col + 1, r + 1,
                  m.rows[col].elements[r].text);
        return std::nullopt;
      }
    }
  }
  return out;
}

// A gain as an n x n matrix (scalar: k I, diag: its diagonal).
std::optional<Eigen::MatrixXd> Checker::gain(const ast::Gain& g, int n,
                                             const std::string& what,
                                             const std::string& reason) {
  switch (g.kind) {
    case ast::Gain::Kind::kScalar:
      if (!quantity_ok(g.scalar, Dimension::kNone, what)) return std::nullopt;
      return Eigen::MatrixXd::Identity(n, n) * g.scalar.si();
    case ast::Gain::Kind::kDiag: {
      if (static_cast<int>(g.diag.size()) != n) {
        d_.report(DK::kVectorSize, g.range, what, g.diag.size(), reason);
        return std::nullopt;
      }
      Eigen::VectorXd diagonal(n);
      bool ok = true;
      for (int i = 0; i < n; ++i) {
        ok = quantity_ok(g.diag[i], Dimension::kNone, what) && ok;
        diagonal[i] = g.diag[i].si();
      }
      if (!ok) return std::nullopt;
      return Eigen::MatrixXd(diagonal.asDiagonal());
    }
    case ast::Gain::Kind::kMatrix:
      return matrix(g.matrix, n, what, reason);
  }
  return std::nullopt;
}

// Symmetric positive definite, by Cholesky; the message gives the
// smallest eigenvalue, which says how far off the matrix is.
bool Checker::spd(const Eigen::MatrixXd& m, const std::string& what,
                  const ast::SourceRange& range) {
  // A 0x0 gain (an arm whose tip is its base has no joints) has no
  // eigenvalue to check; the size checks report the real mistake.
  if (m.size() == 0) return true;
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  const double smallest =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m, Eigen::EigenvaluesOnly)
          .eigenvalues()
          .minCoeff();
  if (llt.info() == Eigen::Success && smallest > 0) return true;
  d_.report(DK::kMatrixNotPositiveDefinite, range, what, number(smallest));
  return false;
}

std::optional<Eigen::MatrixXd> Checker::spd_gain(const ast::Gain& g, int n,
                                                 const std::string& what,
                                                 const std::string& reason) {
  auto m = gain(g, n, what, reason);
  if (!m || !spd(*m, what, g.range)) return std::nullopt;
  return m;
}

}  // namespace natmo::compiler::sema
