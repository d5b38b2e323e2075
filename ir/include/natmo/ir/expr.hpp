// The expression DAG of user potentials: a flat list of nodes in topological
// order (every child precedes its parent), over numbered input variables.
// The compiler builds it with ExprBuilder, which folds constants, applies
// algebraic identities and shares equal subexpressions (hash-consing), and
// differentiates it symbolically into the same DAG, so the runtime evaluates
// a potential and its exact gradient in one pass over the nodes.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "natmo/ir/enum_list.hpp"

namespace natmo::ir {

// abs, min and max are accepted although they are not smooth: their
// derivatives are sign(a) (0 at a = 0) and the branch taken (the second
// argument on a tie). kSign and kStep only arise from differentiation; they
// are piecewise constant with derivative 0. The stability analysis warns when
// a potential uses a non-smooth function.
enum class Op : std::uint8_t {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/op.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(Op)
int arity(Op op);
bool is_smooth(Op op);
// The op of a function name as written in a task file ("sin", "atan2", ...).
bool function_op(std::string_view name, Op* op);

using NodeId = std::int32_t;
inline constexpr NodeId kNoNode = -1;

struct ExprNode {
  Op op = Op::kConst;
  NodeId a = kNoNode, b = kNoNode;
  double value = 0.0;  // kConst
  int var = -1;        // kVar: index into Expr::vars
  bool operator==(const ExprNode&) const = default;
};

// An input variable: component `component` of the task map `input` of the
// term that owns the expression (for a joint variable q[i]: the joint-vector
// map, component i). `name` is how the user wrote it ("q[6]", "tip.x").
struct ExprVar {
  std::string name;
  int input = 0;
  int component = 0;
  bool operator==(const ExprVar&) const = default;
};

struct Expr {
  std::vector<ExprNode> nodes;
  std::vector<ExprVar> vars;
  NodeId root = kNoNode;
  // gradient[v]: the node of d root / d vars[v], in the same DAG.
  std::vector<NodeId> gradient;
  bool operator==(const Expr&) const = default;

  bool empty() const { return root == kNoNode; }
  // Ops used by the value root and its gradient (for smoothness checks).
  bool uses_non_smooth() const;
};

// Builds and differentiates an Expr in place. Every builder function returns
// the id of an existing equal node when there is one.
class ExprBuilder {
 public:
  explicit ExprBuilder(Expr& expr);

  NodeId constant(double value);
  // The variable named `name`, added to expr.vars on first use.
  NodeId variable(const std::string& name, int input, int component);
  NodeId unary(Op op, NodeId a);
  NodeId binary(Op op, NodeId a, NodeId b);

  NodeId neg(NodeId a) { return unary(Op::kNeg, a); }
  NodeId add(NodeId a, NodeId b) { return binary(Op::kAdd, a, b); }
  NodeId sub(NodeId a, NodeId b) { return binary(Op::kSub, a, b); }
  NodeId mul(NodeId a, NodeId b) { return binary(Op::kMul, a, b); }
  NodeId div(NodeId a, NodeId b) { return binary(Op::kDiv, a, b); }
  NodeId pow(NodeId a, NodeId b) { return binary(Op::kPow, a, b); }

  // d node / d vars[var], symbolically, simplified.
  NodeId derivative(NodeId node, int var);
  // Fills expr.gradient for expr.root, one entry per variable.
  void differentiate();
  // Drops nodes unreachable from the root and the gradient, renumbering.
  void compact();

  bool is_constant(NodeId id, double value) const;
  bool is_constant(NodeId id) const;

 private:
  NodeId intern(const ExprNode& node);
  NodeId fold(const ExprNode& node);
  NodeId derivative_uncached(NodeId node, int var);

  struct NodeHash {
    std::size_t operator()(const ExprNode& n) const;
  };
  Expr& expr_;
  std::unordered_map<ExprNode, NodeId, NodeHash> interned_;
  std::unordered_map<std::int64_t, NodeId> derivative_cache_;
};

// Evaluates every node in order into `values` (resized once, then reused).
// Returns the root's value.
double evaluate(const Expr& expr, const Eigen::Ref<const Eigen::VectorXd>& x,
                std::vector<double>& values);
// Value and gradient (d root / d x, one entry per variable) in one pass.
double evaluate_with_gradient(const Expr& expr,
                              const Eigen::Ref<const Eigen::VectorXd>& x,
                              std::vector<double>& values,
                              Eigen::Ref<Eigen::VectorXd> gradient);

// Infix text of a node, with the fewest parentheses that keep its meaning.
// Constants print exactly (shortest round-trip form), or with `precision`
// significant digits when it is positive.
std::string to_infix(const Expr& expr, NodeId node, int precision = 0);

// The deepest expression accepted: differentiation and printing recurse
// over the DAG, so an IR from a file must not nest deeper. The compiler's
// own expressions stay far below it (the parser bounds a potential).
inline constexpr int kMaxExprDepth = 10000;

// Checks that nodes are topologically ordered, ids in range and the depth at
// most kMaxExprDepth; empty string when valid, else what is wrong.
std::string validate(const Expr& expr);

}  // namespace natmo::ir
