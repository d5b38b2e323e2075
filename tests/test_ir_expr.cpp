// The expression DAG: every form's symbolic gradient against central finite
// differences, simplification, sharing, compaction and printing.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "natmo/ir/expr.hpp"

using natmo::ir::Expr;
using natmo::ir::ExprBuilder;
using natmo::ir::ExprNode;
using natmo::ir::NodeId;
using natmo::ir::Op;

namespace {

struct Form {
  std::string name;
  // Builds the form over variables x0 and x1.
  std::function<NodeId(ExprBuilder&, NodeId, NodeId)> build;
  // Draws a point in the form's smooth domain.
  std::function<Eigen::Vector2d(std::mt19937&)> sample;
};

Eigen::Vector2d uniform(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return {u(rng), u(rng)};
}

// Points away from |x0 - x1| < 0.1 and |x0| < 0.1 (the kinks of min, max
// and abs).
Eigen::Vector2d away_from_kinks(std::mt19937& rng) {
  for (;;) {
    Eigen::Vector2d p = uniform(rng, -2.0, 2.0);
    if (std::abs(p[0] - p[1]) > 0.1 && std::abs(p[0]) > 0.1) return p;
  }
}

std::vector<Form> all_forms() {
  auto any = [](std::mt19937& r) { return uniform(r, -2.0, 2.0); };
  auto positive = [](std::mt19937& r) { return uniform(r, 0.2, 3.0); };
  auto small = [](std::mt19937& r) { return uniform(r, -1.2, 1.2); };
  using B = ExprBuilder;
  return {
      {"const", [](B& b, NodeId, NodeId) { return b.constant(3.5); }, any},
      {"var", [](B&, NodeId x, NodeId) { return x; }, any},
      {"neg", [](B& b, NodeId x, NodeId) { return b.neg(x); }, any},
      {"add", [](B& b, NodeId x, NodeId y) { return b.add(x, y); }, any},
      {"sub", [](B& b, NodeId x, NodeId y) { return b.sub(x, y); }, any},
      {"mul", [](B& b, NodeId x, NodeId y) { return b.mul(x, y); }, any},
      {"div", [](B& b, NodeId x, NodeId y) { return b.div(x, y); }, positive},
      {"pow integer",
       [](B& b, NodeId x, NodeId) { return b.pow(x, b.constant(3.0)); }, any},
      {"pow negative integer",
       [](B& b, NodeId x, NodeId) { return b.pow(x, b.constant(-2.0)); },
       positive},
      {"pow real",
       [](B& b, NodeId x, NodeId) { return b.pow(x, b.constant(1.5)); },
       positive},
      {"pow variable exponent",
       [](B& b, NodeId x, NodeId y) { return b.pow(x, y); }, positive},
      {"sin", [](B& b, NodeId x, NodeId) { return b.unary(Op::kSin, x); }, any},
      {"cos", [](B& b, NodeId x, NodeId) { return b.unary(Op::kCos, x); }, any},
      {"tan", [](B& b, NodeId x, NodeId) { return b.unary(Op::kTan, x); },
       small},
      {"exp", [](B& b, NodeId x, NodeId) { return b.unary(Op::kExp, x); }, any},
      {"log", [](B& b, NodeId x, NodeId) { return b.unary(Op::kLog, x); },
       positive},
      {"sqrt", [](B& b, NodeId x, NodeId) { return b.unary(Op::kSqrt, x); },
       positive},
      {"abs", [](B& b, NodeId x, NodeId) { return b.unary(Op::kAbs, x); },
       away_from_kinks},
      {"atan2",
       [](B& b, NodeId x, NodeId y) { return b.binary(Op::kAtan2, x, y); },
       positive},
      {"min", [](B& b, NodeId x, NodeId y) { return b.binary(Op::kMin, x, y); },
       away_from_kinks},
      {"max", [](B& b, NodeId x, NodeId y) { return b.binary(Op::kMax, x, y); },
       away_from_kinks},
      {"sign (internal)",
       [](B& b, NodeId x, NodeId) { return b.unary(Op::kSign, x); },
       away_from_kinks},
      {"step (internal)",
       [](B& b, NodeId x, NodeId) { return b.unary(Op::kStep, x); },
       away_from_kinks},
      // Compositions exercise the chain and product rules together.
      {"composite 1",
       [](B& b, NodeId x, NodeId y) {
         const NodeId s = b.unary(Op::kSin, b.mul(x, y));
         return b.div(b.pow(s, b.constant(3.0)),
                      b.add(b.constant(1.0), b.unary(Op::kExp, x)));
       },
       any},
      {"composite 2 (shared subexpression)",
       [](B& b, NodeId x, NodeId y) {
         const NodeId r =
             b.unary(Op::kSqrt,
                     b.add(b.mul(x, x), b.add(b.mul(y, y), b.constant(1.0))));
         return b.mul(r, b.unary(Op::kLog, r));
       },
       any},
      {"composite 3 (user potential)",
       [](B& b, NodeId x, NodeId) {
         // 2.0 * (q - 45 deg)^2
         return b.mul(b.constant(2.0),
                      b.pow(b.sub(x, b.constant(M_PI / 4)), b.constant(2.0)));
       },
       any},
      {"composite 4",
       [](B& b, NodeId x, NodeId y) {
         return b.sub(
             b.binary(Op::kAtan2, b.unary(Op::kCos, y),
                      b.add(x, b.constant(3.0))),
             b.mul(b.unary(Op::kTan, b.div(x, b.constant(4.0))), b.neg(y)));
       },
       any},
  };
}

}  // namespace

TEST_CASE("every expression form's gradient matches central differences",
          "[ir][expr]") {
  std::mt19937 rng(20260613);
  int checked_ops = 0;
  bool seen[static_cast<int>(Op::kStep) + 1] = {};
  for (const Form& form : all_forms()) {
    INFO("form: " << form.name);
    Expr e;
    ExprBuilder b(e);
    const NodeId x = b.variable("x0", 0, 0);
    const NodeId y = b.variable("x1", 0, 1);
    e.root = form.build(b, x, y);
    b.differentiate();
    REQUIRE(natmo::ir::validate(e).empty());
    REQUIRE(e.gradient.size() == 2);
    for (const auto& n : e.nodes) seen[static_cast<int>(n.op)] = true;
    std::vector<double> values;
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Vector2d p = form.sample(rng);
      Eigen::VectorXd grad(2);
      const double value =
          natmo::ir::evaluate_with_gradient(e, p, values, grad);
      REQUIRE(std::isfinite(value));
      const double h = 1e-6;
      for (int v = 0; v < 2; ++v) {
        Eigen::VectorXd plus = p, minus = p;
        plus[v] += h;
        minus[v] -= h;
        const double fd = (natmo::ir::evaluate(e, plus, values) -
                           natmo::ir::evaluate(e, minus, values)) /
                          (2 * h);
        INFO("at (" << p[0] << ", " << p[1] << "), d/dx" << v << " = "
                    << natmo::ir::to_infix(e, e.gradient[v]));
        REQUIRE(grad[v] == Approx(fd).epsilon(1e-6).margin(1e-7));
      }
    }
    ++checked_ops;
  }
  CHECK(checked_ops == static_cast<int>(all_forms().size()));
  // The loop covers every operation of the DAG.
  for (int op = 0; op <= static_cast<int>(Op::kStep); ++op) {
    INFO(
        "operation not covered: " << natmo::ir::to_string(static_cast<Op>(op)));
    CHECK(seen[op]);
  }
}

TEST_CASE("builder folds constants and applies identities", "[ir][expr]") {
  Expr e;
  ExprBuilder b(e);
  const NodeId x = b.variable("x", 0, 0);
  CHECK(b.add(x, b.constant(0.0)) == x);
  CHECK(b.mul(b.constant(1.0), x) == x);
  CHECK(b.is_constant(b.mul(x, b.constant(0.0)), 0.0));
  CHECK(b.is_constant(b.sub(x, x), 0.0));
  CHECK(b.neg(b.neg(x)) == x);
  CHECK(b.pow(x, b.constant(1.0)) == x);
  CHECK(b.is_constant(b.pow(x, b.constant(0.0)), 1.0));
  CHECK(b.is_constant(b.add(b.constant(2.0), b.constant(3.0)), 5.0));
  CHECK(b.is_constant(b.unary(Op::kCos, b.constant(0.0)), 1.0));
  // Equal subexpressions are one node.
  const NodeId s1 = b.unary(Op::kSin, b.mul(b.constant(2.0), x));
  const NodeId s2 = b.unary(Op::kSin, b.mul(x, b.constant(2.0)));
  CHECK(s1 == s2);
  // log(-1) is not folded into a NaN constant.
  CHECK_FALSE(b.is_constant(b.unary(Op::kLog, b.constant(-1.0))));
}

TEST_CASE("derivatives are exact and simplified", "[ir][expr]") {
  Expr e;
  ExprBuilder b(e);
  const NodeId q = b.variable("q[6]", 0, 6);
  e.root =
      b.mul(b.constant(2.0), b.pow(b.sub(q, b.constant(0.5)), b.constant(2.0)));
  b.differentiate();
  CHECK(natmo::ir::to_infix(e, e.root) == "2 * (q[6] - 0.5)^2");
  CHECK(natmo::ir::to_infix(e, e.gradient[0]) == "4 * (q[6] - 0.5)");
  // d/dx sin(x) = cos(x); d/dx x^3 = 3 * x^2.
  Expr f;
  ExprBuilder fb(f);
  const NodeId x = fb.variable("x", 0, 0);
  CHECK(natmo::ir::to_infix(f, fb.derivative(fb.unary(Op::kSin, x), 0)) ==
        "cos(x)");
  CHECK(natmo::ir::to_infix(f, fb.derivative(fb.pow(x, fb.constant(3.0)), 0)) ==
        "3 * x^2");
}

TEST_CASE("compact keeps values and drops dead nodes", "[ir][expr]") {
  Expr e;
  ExprBuilder b(e);
  const NodeId x = b.variable("x", 0, 0);
  const NodeId y = b.variable("y", 0, 1);
  b.unary(Op::kExp, b.mul(x, y));  // dead
  e.root = b.mul(b.unary(Op::kSin, x), y);
  b.differentiate();
  const std::size_t before = e.nodes.size();
  std::vector<double> values;
  const Eigen::Vector2d p(0.3, -1.7);
  Eigen::VectorXd g1(2), g2(2);
  const double v1 = natmo::ir::evaluate_with_gradient(e, p, values, g1);
  b.compact();
  CHECK(e.nodes.size() < before);
  CHECK(natmo::ir::validate(e).empty());
  const double v2 = natmo::ir::evaluate_with_gradient(e, p, values, g2);
  CHECK(v1 == v2);
  CHECK(g1 == g2);
}

TEST_CASE("infix printing keeps meaning with few parentheses", "[ir][expr]") {
  Expr e;
  ExprBuilder b(e);
  const NodeId x = b.variable("x", 0, 0);
  const NodeId y = b.variable("y", 0, 1);
  const NodeId z = b.variable("z", 0, 2);
  CHECK(natmo::ir::to_infix(e, b.sub(x, b.sub(y, z))) == "x - (y - z)");
  CHECK(natmo::ir::to_infix(e, b.sub(b.sub(x, y), z)) == "x - y - z");
  CHECK(natmo::ir::to_infix(e, b.div(x, b.mul(y, z))) == "x / (y * z)");
  CHECK(natmo::ir::to_infix(e, b.mul(b.add(x, y), z)) == "(x + y) * z");
  CHECK(natmo::ir::to_infix(e, b.pow(b.neg(x), b.constant(2.0))) == "(-x)^2");
  CHECK(natmo::ir::to_infix(e, b.neg(b.pow(x, b.constant(2.0)))) == "-x^2");
  CHECK(natmo::ir::to_infix(e, b.pow(x, b.pow(y, z))) == "x^y^z");
  CHECK(natmo::ir::to_infix(e, b.pow(b.pow(x, y), z)) == "(x^y)^z");
  CHECK(natmo::ir::to_infix(e, b.binary(Op::kAtan2, x, y)) == "atan2(x, y)");
}

TEST_CASE("function names map to operations", "[ir][expr]") {
  Op op{};
  for (const char* name : {"sin", "cos", "tan", "exp", "log", "sqrt", "abs",
                           "atan2", "min", "max"}) {
    INFO(name);
    REQUIRE(natmo::ir::function_op(name, &op));
    CHECK(natmo::ir::to_string(op) == name);
  }
  CHECK_FALSE(natmo::ir::function_op("sign", &op));
  CHECK_FALSE(natmo::ir::function_op("sinh", &op));
  CHECK_FALSE(natmo::ir::is_smooth(Op::kAbs));
  CHECK(natmo::ir::is_smooth(Op::kAtan2));
}

TEST_CASE("validation bounds an expression's depth", "[ir][expr]") {
  // A chain x, sin(x), sin(sin(x)), ...: depth = nodes. Built by hand, as an
  // IR file could hold it (the builder would share nothing here either).
  auto chain = [](int depth) {
    Expr e;
    e.vars.push_back({"q[0]", 0, 0});
    ExprNode var;
    var.op = Op::kVar;
    var.var = 0;
    e.nodes.push_back(var);
    for (int i = 1; i < depth; ++i) {
      ExprNode node;
      node.op = Op::kSin;
      node.a = i - 1;
      e.nodes.push_back(node);
    }
    e.root = depth - 1;
    return e;
  };
  CHECK(natmo::ir::validate(chain(natmo::ir::kMaxExprDepth)).empty());
  CHECK(natmo::ir::validate(chain(natmo::ir::kMaxExprDepth + 1)) ==
        fmt::format("node {} is nested more than {} levels deep",
                    natmo::ir::kMaxExprDepth, natmo::ir::kMaxExprDepth));
}
