// Expression DAG: construction with simplification, symbolic derivatives,
// evaluation, infix printing.
#include "natmo/ir/expr.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <stdexcept>

namespace natmo::ir {

namespace {

constexpr detail::EnumEntry<Op> kOpEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {Op::name, text},
#include "natmo/ir/enums/op.def"
#undef NATMO_ENUM_ENTRY
};

struct OpInfo {
  Op op;
  int arity;
  bool smooth;
};

// In the order of op.def, so that an op indexes its row.
constexpr OpInfo kOps[] = {
    {Op::kConst, 0, true}, {Op::kVar, 0, true},   {Op::kNeg, 1, true},
    {Op::kAdd, 2, true},   {Op::kSub, 2, true},   {Op::kMul, 2, true},
    {Op::kDiv, 2, true},   {Op::kPow, 2, true},   {Op::kSin, 1, true},
    {Op::kCos, 1, true},   {Op::kTan, 1, true},   {Op::kExp, 1, true},
    {Op::kLog, 1, true},   {Op::kSqrt, 1, true},  {Op::kAbs, 1, false},
    {Op::kAtan2, 2, true}, {Op::kMin, 2, false},  {Op::kMax, 2, false},
    {Op::kSign, 1, false}, {Op::kStep, 1, false},
};
constexpr bool ops_in_list_order() {
  if (std::size(kOps) != std::size(kOpEntries)) return false;
  for (std::size_t i = 0; i < std::size(kOps); ++i) {
    if (kOps[i].op != kOpEntries[i].value ||
        static_cast<std::size_t>(kOps[i].op) != i)
      return false;
  }
  return true;
}
static_assert(ops_in_list_order(), "kOps must list every op in op.def's order");

const OpInfo& info(Op op) { return kOps[static_cast<int>(op)]; }

bool is_function(Op op) { return op >= Op::kSin && op != Op::kPow; }

double apply(Op op, double a, double b) {
  switch (op) {
    case Op::kConst:
    case Op::kVar:
      break;
    case Op::kNeg:
      return -a;
    case Op::kAdd:
      return a + b;
    case Op::kSub:
      return a - b;
    case Op::kMul:
      return a * b;
    case Op::kDiv:
      return a / b;
    case Op::kPow:
      if (b == 2.0) return a * a;  // the common case, exact and fast
      return std::pow(a, b);
    case Op::kSin:
      return std::sin(a);
    case Op::kCos:
      return std::cos(a);
    case Op::kTan:
      return std::tan(a);
    case Op::kExp:
      return std::exp(a);
    case Op::kLog:
      return std::log(a);
    case Op::kSqrt:
      return std::sqrt(a);
    case Op::kAbs:
      return std::abs(a);
    case Op::kAtan2:
      return std::atan2(a, b);
    case Op::kMin:
      return a < b ? a : b;
    case Op::kMax:
      return a > b ? a : b;
    case Op::kSign:
      return a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0);
    case Op::kStep:
      return a > 0.0 ? 1.0 : 0.0;
  }
  throw std::logic_error("natmo::ir::apply: not an operation");
}

}  // namespace

NATMO_DEFINE_ENUM_FUNCTIONS(Op, kOpEntries)
int arity(Op op) { return info(op).arity; }
bool is_smooth(Op op) { return info(op).smooth; }

bool function_op(std::string_view name, Op* op) {
  const std::optional<Op> named = parse_enum<Op>(name);
  // sign and step are internal: users write abs/min/max.
  if (!named || !is_function(*named) || *named == Op::kSign ||
      *named == Op::kStep)
    return false;
  *op = *named;
  return true;
}

bool Expr::uses_non_smooth() const {
  for (const ExprNode& n : nodes) {
    if (!is_smooth(n.op)) return true;
  }
  return false;
}

std::size_t ExprBuilder::NodeHash::operator()(const ExprNode& n) const {
  std::size_t h = std::hash<double>()(n.value);
  h = h * 1000003u ^ static_cast<std::size_t>(n.op);
  h = h * 1000003u ^ static_cast<std::size_t>(n.a + 1);
  h = h * 1000003u ^ static_cast<std::size_t>(n.b + 1);
  h = h * 1000003u ^ static_cast<std::size_t>(n.var + 1);
  return h;
}

ExprBuilder::ExprBuilder(Expr& expr) : expr_(expr) {
  for (NodeId i = 0; i < static_cast<NodeId>(expr_.nodes.size()); ++i) {
    interned_.emplace(expr_.nodes[i], i);
  }
}

NodeId ExprBuilder::intern(const ExprNode& node) {
  auto [it, inserted] =
      interned_.emplace(node, static_cast<NodeId>(expr_.nodes.size()));
  if (inserted) expr_.nodes.push_back(node);
  return it->second;
}

bool ExprBuilder::is_constant(NodeId id) const {
  return id != kNoNode && expr_.nodes[id].op == Op::kConst;
}

bool ExprBuilder::is_constant(NodeId id, double value) const {
  return is_constant(id) && expr_.nodes[id].value == value;
}

NodeId ExprBuilder::constant(double value) {
  if (value == 0.0) value = 0.0;  // one zero: -0.0 and 0.0 share a node
  ExprNode n;
  n.op = Op::kConst;
  n.value = value;
  return intern(n);
}

NodeId ExprBuilder::variable(const std::string& name, int input,
                             int component) {
  int index = -1;
  for (int v = 0; v < static_cast<int>(expr_.vars.size()); ++v) {
    if (expr_.vars[v].name == name) {
      index = v;
      break;
    }
  }
  if (index < 0) {
    index = static_cast<int>(expr_.vars.size());
    expr_.vars.push_back({name, input, component});
  }
  ExprNode n;
  n.op = Op::kVar;
  n.var = index;
  return intern(n);
}

NodeId ExprBuilder::unary(Op op, NodeId a) {
  if (arity(op) != 1) throw std::invalid_argument("ExprBuilder::unary: op");
  ExprNode n;
  n.op = op;
  n.a = a;
  return fold(n);
}

NodeId ExprBuilder::binary(Op op, NodeId a, NodeId b) {
  if (arity(op) != 2) throw std::invalid_argument("ExprBuilder::binary: op");
  ExprNode n;
  n.op = op;
  n.a = a;
  n.b = b;
  return fold(n);
}

// Constant folding and the identities that keep derivatives short. Only
// rewrites that hold for every finite input are applied (x/x is left alone).
NodeId ExprBuilder::fold(const ExprNode& in) {
  ExprNode n = in;
  const int k = arity(n.op);
  if (n.a < 0 || n.a >= static_cast<NodeId>(expr_.nodes.size()) ||
      (k == 2 && (n.b < 0 || n.b >= static_cast<NodeId>(expr_.nodes.size())))) {
    throw std::invalid_argument("ExprBuilder: child node out of range");
  }
  const bool ca = is_constant(n.a);
  const bool cb = k == 2 && is_constant(n.b);
  if (ca && (k == 1 || cb)) {
    const double v = apply(n.op, expr_.nodes[n.a].value,
                           k == 2 ? expr_.nodes[n.b].value : 0.0);
    if (std::isfinite(v)) return constant(v);
  }
  const ExprNode& na = expr_.nodes[n.a];
  switch (n.op) {
    case Op::kNeg:
      if (na.op == Op::kNeg) return na.a;
      if (na.op == Op::kSub) return sub(na.b, na.a);
      break;
    case Op::kAdd:
      if (is_constant(n.a, 0.0)) return n.b;
      if (is_constant(n.b, 0.0)) return n.a;
      if (expr_.nodes[n.b].op == Op::kNeg) return sub(n.a, expr_.nodes[n.b].a);
      if (na.op == Op::kNeg) return sub(n.b, na.a);
      if (ca) std::swap(n.a, n.b);  // constants last in sums
      break;
    case Op::kSub:
      if (is_constant(n.b, 0.0)) return n.a;
      if (is_constant(n.a, 0.0)) return neg(n.b);
      if (n.a == n.b) return constant(0.0);
      if (expr_.nodes[n.b].op == Op::kNeg) return add(n.a, expr_.nodes[n.b].a);
      break;
    case Op::kMul: {
      if (cb && !ca) std::swap(n.a, n.b);  // constants first in products
      const bool c0 = is_constant(n.a);
      if (is_constant(n.a, 0.0) || is_constant(n.b, 0.0)) return constant(0.0);
      if (is_constant(n.a, 1.0)) return n.b;
      if (is_constant(n.a, -1.0)) return neg(n.b);
      const ExprNode& nb = expr_.nodes[n.b];
      // c1 * (c2 * x) -> (c1 c2) * x
      if (c0 && nb.op == Op::kMul && is_constant(nb.a)) {
        return mul(constant(expr_.nodes[n.a].value * expr_.nodes[nb.a].value),
                   nb.b);
      }
      if (nb.op == Op::kNeg) return neg(mul(n.a, nb.a));
      if (expr_.nodes[n.a].op == Op::kNeg) {
        return neg(mul(expr_.nodes[n.a].a, n.b));
      }
      if (n.a == n.b) return pow(n.a, constant(2.0));
      break;
    }
    case Op::kDiv:
      if (is_constant(n.a, 0.0)) return constant(0.0);
      if (is_constant(n.b, 1.0)) return n.a;
      if (is_constant(n.b, -1.0)) return neg(n.a);
      if (na.op == Op::kNeg) return neg(div(na.a, n.b));
      break;
    case Op::kPow:
      if (is_constant(n.b, 0.0)) return constant(1.0);
      if (is_constant(n.b, 1.0)) return n.a;
      // (x^c1)^c2 -> x^(c1 c2) only for integer c1, c2 (keeps the sign).
      if (na.op == Op::kPow && is_constant(na.b) && cb) {
        const double c1 = expr_.nodes[na.b].value;
        const double c2 = expr_.nodes[n.b].value;
        if (c1 == std::round(c1) && c2 == std::round(c2)) {
          return pow(na.a, constant(c1 * c2));
        }
      }
      break;
    case Op::kSqrt:
      break;
    case Op::kAbs:
      if (na.op == Op::kAbs || na.op == Op::kNeg) {
        return na.op == Op::kAbs ? n.a : unary(Op::kAbs, na.a);
      }
      break;
    case Op::kMin:
    case Op::kMax:
      if (n.a == n.b) return n.a;
      break;
    case Op::kSign:
    case Op::kStep:
      break;
    default:
      break;
  }
  return intern(n);
}

NodeId ExprBuilder::derivative(NodeId node, int var) {
  const std::int64_t key =
      (static_cast<std::int64_t>(node) << 20) | static_cast<std::int64_t>(var);
  auto it = derivative_cache_.find(key);
  if (it != derivative_cache_.end()) return it->second;
  const NodeId d = derivative_uncached(node, var);
  derivative_cache_.emplace(key, d);
  return d;
}

NodeId ExprBuilder::derivative_uncached(NodeId node, int var) {
  // Copy: building nodes may reallocate expr_.nodes.
  const ExprNode n = expr_.nodes.at(node);
  if (n.op == Op::kConst) return constant(0.0);
  if (n.op == Op::kVar) return constant(n.var == var ? 1.0 : 0.0);
  const NodeId a = n.a, b = n.b;
  const NodeId da = derivative(a, var);
  const NodeId db = arity(n.op) == 2 ? derivative(b, var) : kNoNode;
  switch (n.op) {
    case Op::kConst:
    case Op::kVar:
      break;
    case Op::kNeg:
      return neg(da);
    case Op::kAdd:
      return add(da, db);
    case Op::kSub:
      return sub(da, db);
    case Op::kMul:
      return add(mul(da, b), mul(a, db));
    case Op::kDiv:
      // (a/b)' = a'/b - a b' / b^2
      return sub(div(da, b), div(mul(a, db), pow(b, constant(2.0))));
    case Op::kPow:
      if (is_constant(b)) {
        const double c = expr_.nodes[b].value;
        return mul(mul(constant(c), pow(a, constant(c - 1.0))), da);
      }
      // (a^b)' = a^b (b' log a + b a' / a)
      return mul(node, add(mul(db, unary(Op::kLog, a)), div(mul(b, da), a)));
    case Op::kSin:
      return mul(unary(Op::kCos, a), da);
    case Op::kCos:
      return neg(mul(unary(Op::kSin, a), da));
    case Op::kTan:
      return mul(add(constant(1.0), pow(node, constant(2.0))), da);
    case Op::kExp:
      return mul(node, da);
    case Op::kLog:
      return div(da, a);
    case Op::kSqrt:
      return div(da, mul(constant(2.0), node));
    case Op::kAbs:
      return mul(unary(Op::kSign, a), da);
    case Op::kAtan2: {
      // atan2(a, b)' = (b a' - a b') / (a^2 + b^2)
      const NodeId r2 = add(pow(a, constant(2.0)), pow(b, constant(2.0)));
      return div(sub(mul(b, da), mul(a, db)), r2);
    }
    case Op::kMin:
    case Op::kMax: {
      // The first argument's branch is taken where it is strictly smaller
      // (min) or larger (max); on a tie the second argument's.
      const NodeId s = n.op == Op::kMin ? unary(Op::kStep, sub(b, a))
                                        : unary(Op::kStep, sub(a, b));
      return add(mul(s, da), mul(sub(constant(1.0), s), db));
    }
    case Op::kSign:
    case Op::kStep:
      return constant(0.0);
  }
  throw std::logic_error("natmo::ir::derivative: not an operation");
}

void ExprBuilder::differentiate() {
  if (expr_.root == kNoNode) throw std::logic_error("differentiate: no root");
  expr_.gradient.clear();
  for (int v = 0; v < static_cast<int>(expr_.vars.size()); ++v) {
    expr_.gradient.push_back(derivative(expr_.root, v));
  }
}

void ExprBuilder::compact() {
  const auto count = static_cast<NodeId>(expr_.nodes.size());
  std::vector<char> live(count, 0);
  auto mark = [&](NodeId id) {
    if (id != kNoNode) live[id] = 1;
  };
  mark(expr_.root);
  for (NodeId g : expr_.gradient) mark(g);
  // Children precede parents, so one backward sweep marks everything.
  for (NodeId i = count - 1; i >= 0; --i) {
    if (!live[i]) continue;
    const ExprNode& n = expr_.nodes[i];
    mark(n.a);
    mark(n.b);
  }
  std::vector<NodeId> renumber(count, kNoNode);
  std::vector<ExprNode> kept;
  for (NodeId i = 0; i < count; ++i) {
    if (!live[i]) continue;
    ExprNode n = expr_.nodes[i];
    if (n.a != kNoNode) n.a = renumber[n.a];
    if (n.b != kNoNode) n.b = renumber[n.b];
    renumber[i] = static_cast<NodeId>(kept.size());
    kept.push_back(n);
  }
  expr_.nodes = std::move(kept);
  if (expr_.root != kNoNode) expr_.root = renumber[expr_.root];
  for (NodeId& g : expr_.gradient) g = renumber[g];
  interned_.clear();
  derivative_cache_.clear();
  for (NodeId i = 0; i < static_cast<NodeId>(expr_.nodes.size()); ++i) {
    interned_.emplace(expr_.nodes[i], i);
  }
}

double evaluate(const Expr& expr, const Eigen::Ref<const Eigen::VectorXd>& x,
                std::vector<double>& values) {
  if (expr.root == kNoNode) return 0.0;
  values.resize(expr.nodes.size());
  for (std::size_t i = 0; i < expr.nodes.size(); ++i) {
    const ExprNode& n = expr.nodes[i];
    switch (n.op) {
      case Op::kConst:
        values[i] = n.value;
        break;
      case Op::kVar: {
        // x holds one value per variable, in expr.vars order.
        if (n.var < 0 || n.var >= x.size()) {
          throw std::invalid_argument(fmt::format(
              "natmo::ir::evaluate: variable {} has no value ({} given)", n.var,
              x.size()));
        }
        values[i] = x[n.var];
        break;
      }
      default:
        values[i] = apply(n.op, values[n.a], n.b >= 0 ? values[n.b] : 0.0);
    }
  }
  return values[expr.root];
}

double evaluate_with_gradient(const Expr& expr,
                              const Eigen::Ref<const Eigen::VectorXd>& x,
                              std::vector<double>& values,
                              Eigen::Ref<Eigen::VectorXd> gradient) {
  if (gradient.size() != static_cast<Eigen::Index>(expr.vars.size()) ||
      expr.gradient.size() != expr.vars.size()) {
    throw std::invalid_argument(
        "natmo::ir::evaluate_with_gradient: gradient size differs from the number of variables (was the expression differentiated?)");
  }
  const double value = evaluate(expr, x, values);
  for (std::size_t v = 0; v < expr.gradient.size(); ++v) {
    gradient[static_cast<Eigen::Index>(v)] = values[expr.gradient[v]];
  }
  return value;
}

namespace {

int precedence(const Expr& expr, NodeId id) {
  const ExprNode& n = expr.nodes[id];
  switch (n.op) {
    case Op::kConst:
      return n.value < 0.0 ? 3 : 5;
    case Op::kAdd:
    case Op::kSub:
      return 1;
    case Op::kMul:
    case Op::kDiv:
      return 2;
    case Op::kNeg:
      return 3;
    case Op::kPow:
      return 4;
    default:
      return 5;
  }
}

void infix(const Expr& expr, NodeId id, int precision, std::string& out) {
  const ExprNode& n = expr.nodes.at(id);
  auto child = [&](NodeId c, bool parens) {
    if (parens) out += '(';
    infix(expr, c, precision, out);
    if (parens) out += ')';
  };
  const int p = precedence(expr, id);
  switch (n.op) {
    case Op::kConst:
      out += precision > 0 ? fmt::format("{:.{}g}", n.value, precision)
                           : fmt::format("{}", n.value);
      return;
    case Op::kVar:
      out += n.var >= 0 && n.var < static_cast<int>(expr.vars.size())
                 ? expr.vars[n.var].name
                 : fmt::format("x{}", n.var);
      return;
    case Op::kNeg:
      out += '-';
      child(n.a, precedence(expr, n.a) < p);
      return;
    case Op::kAdd:
    case Op::kSub:
    case Op::kMul:
    case Op::kDiv: {
      static constexpr std::string_view kSymbol[] = {" + ", " - ", " * ",
                                                     " / "};
      child(n.a, precedence(expr, n.a) < p);
      out += kSymbol[static_cast<int>(n.op) - static_cast<int>(Op::kAdd)];
      child(n.b, precedence(expr, n.b) <= p &&
                     (n.op == Op::kSub || n.op == Op::kDiv ||
                      precedence(expr, n.b) < p));
      return;
    }
    case Op::kPow:
      child(n.a, precedence(expr, n.a) <= p);  // right-associative
      out += '^';
      child(n.b, precedence(expr, n.b) < p);
      return;
    default:
      out += to_string(n.op);
      out += '(';
      infix(expr, n.a, precision, out);
      if (n.b != kNoNode) {
        out += ", ";
        infix(expr, n.b, precision, out);
      }
      out += ')';
  }
}

}  // namespace

std::string to_infix(const Expr& expr, NodeId node, int precision) {
  if (node == kNoNode) return "<none>";
  std::string out;
  infix(expr, node, precision, out);
  return out;
}

std::string validate(const Expr& expr) {
  const auto count = static_cast<NodeId>(expr.nodes.size());
  auto bad = [&](NodeId id) { return id < 0 || id >= count; };
  // Depth by node, in one pass: children precede their parents.
  std::vector<int> depth(expr.nodes.size(), 1);
  for (NodeId i = 0; i < count; ++i) {
    const ExprNode& n = expr.nodes[i];
    if (static_cast<int>(n.op) > static_cast<int>(Op::kStep)) {
      return fmt::format("node {} has an unknown operation", i);
    }
    const int k = arity(n.op);
    if (k >= 1 && (bad(n.a) || n.a >= i)) {
      return fmt::format("node {} ({}) has child {} out of order", i,
                         to_string(n.op), n.a);
    }
    if (k == 2 && (bad(n.b) || n.b >= i)) {
      return fmt::format("node {} ({}) has child {} out of order", i,
                         to_string(n.op), n.b);
    }
    if (n.op == Op::kVar &&
        (n.var < 0 || n.var >= static_cast<int>(expr.vars.size()))) {
      return fmt::format("node {} uses undeclared variable {}", i, n.var);
    }
    if (k >= 1) depth[i] = 1 + depth[n.a];
    if (k == 2) depth[i] = std::max(depth[i], 1 + depth[n.b]);
    if (depth[i] > kMaxExprDepth) {
      return fmt::format("node {} is nested more than {} levels deep", i,
                         kMaxExprDepth);
    }
  }
  if (expr.root != kNoNode && bad(expr.root)) return "root out of range";
  if (!expr.gradient.empty() && expr.gradient.size() != expr.vars.size()) {
    return "gradient size differs from the number of variables";
  }
  for (NodeId g : expr.gradient) {
    if (bad(g)) return "gradient node out of range";
  }
  return {};
}

}  // namespace natmo::ir
