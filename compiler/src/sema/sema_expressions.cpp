// The bodies of `potential` statements: names, calls, indices and units.
#include <algorithm>
#include <cmath>

#include "sema/checker.hpp"

// Keeps a function out of its caller's frame (see Checker::check_expr).
#if defined(__GNUC__) || defined(__clang__)
#define NATMO_NOINLINE __attribute__((noinline))
#else
#define NATMO_NOINLINE
#endif

namespace natmo::compiler::sema {

// Checks names, calls, indices and units; returns the dimension of the
// value (kNone when plain or mixed). Only the operators recurse here: the
// leaves, calls and the operators' unit rules are functions of their own
// (never inlined), so that each level of a deep expression costs the stack
// one small frame, also in a sanitizer build.
Dimension Checker::check_expr(const ast::Expr& e,
                              const std::string& potential) {
  switch (e.kind) {
    case ast::ExprKind::kNumber:
    case ast::ExprKind::kName:
    case ast::ExprKind::kIndex:
    case ast::ExprKind::kMember:
      return check_leaf(e, potential);
    case ast::ExprKind::kCall:
      return check_call(e, potential);
    case ast::ExprKind::kUnary:
      return check_expr(e.args[0], potential);
    case ast::ExprKind::kBinary: {
      const Dimension a = check_expr(e.args[0], potential);
      const Dimension b = check_expr(e.args[1], potential);
      return binary_dimension(e, a, b);
    }
  }
  return Dimension::kNone;
}

NATMO_NOINLINE Dimension Checker::check_leaf(const ast::Expr& e,
                                             const std::string& potential) {
  switch (e.kind) {
    case ast::ExprKind::kNumber:
      return ast::unit_dimension(e.unit);
    case ast::ExprKind::kName: {
      if (e.text == "pi") return Dimension::kNone;
      d_.report(DK::kUnknownVariable, e.range, e.text, potential);
      std::vector<std::string> names = {"pi", "q"};
      did_you_mean(ast::Name{e.text, e.range}, names);
      return Dimension::kNone;
    }
    case ast::ExprKind::kIndex: {
      const ast::Expr& base = e.args[0];
      const ast::Expr& index = e.args[1];
      if (base.kind != ast::ExprKind::kName || base.text != "q") {
        d_.report(DK::kNotIndexable, base.range,
                  base.kind == ast::ExprKind::kName ? base.text : "expression");
        return Dimension::kNone;
      }
      if (index.kind != ast::ExprKind::kNumber ||
          index.unit != ast::Unit::kNone ||
          index.number != std::floor(index.number)) {
        d_.report(
            DK::kJointIndexNotInteger, index.range,
            index.kind == ast::ExprKind::kNumber ? index.text : "expression");
        return Dimension::kNone;
      }
      // Compared as a double: q[3000000000] or q[1e20] does not fit an int.
      if (index.number >= c_.arm->dof()) {
        d_.report(DK::kJointIndexOutOfRange, index.range, index.text,
                  c_.robot_name, c_.arm->dof() - 1);
        return Dimension::kNone;
      }
      return joint_dimension(static_cast<int>(index.number));
    }
    case ast::ExprKind::kMember: {
      const ast::Expr& base = e.args[0];
      if (base.kind != ast::ExprKind::kName) {
        d_.report(DK::kUnknownVariable, base.range, "expression", potential);
        return Dimension::kNone;
      }
      const bool is_frame = c_.arm->find_frame(base.text) || base.text == "tip";
      if (!is_frame) {
        d_.report(DK::kUnknownFrame, base.range, c_.robot_name, base.text);
        did_you_mean(ast::Name{base.text, base.range}, frame_names());
        return Dimension::kNone;
      }
      if (e.text != "x" && e.text != "y" && e.text != "z") {
        d_.report(DK::kUnknownCoordinate, e.name_range, e.text, base.text);
        return Dimension::kNone;
      }
      return Dimension::kLength;
    }
    default:
      return Dimension::kNone;
  }
}

NATMO_NOINLINE Dimension Checker::check_call(const ast::Expr& e,
                                             const std::string& potential) {
  std::vector<Dimension> dims;
  for (const ast::Expr& arg : e.args)
    dims.push_back(check_expr(arg, potential));
  const auto& functions = known_functions();
  auto f = std::find_if(
      functions.begin(), functions.end(),
      [&](const FunctionInfo& info) { return info.name == e.text; });
  if (f == functions.end()) {
    std::vector<std::string> names;
    for (const FunctionInfo& info : functions) names.push_back(info.name);
    d_.report(DK::kUnknownFunction, e.name_range, e.text, join(names));
    did_you_mean(ast::Name{e.text, e.name_range}, names);
    return Dimension::kNone;
  }
  if (static_cast<int>(e.args.size()) != f->arity) {
    d_.report(DK::kWrongArgumentCount, e.range, e.text, f->arity,
              f->arity == 1 ? "" : "s",
              e.args.size() == 1 ? std::string("1 is")
                                 : fmt::format("{} are", e.args.size()));
    return Dimension::kNone;
  }
  if (e.text == "abs" || e.text == "min" || e.text == "max") return dims[0];
  if (e.text == "atan2") return Dimension::kAngle;
  return Dimension::kNone;
}

NATMO_NOINLINE Dimension Checker::binary_dimension(const ast::Expr& e,
                                                   Dimension a, Dimension b) {
  if (e.op == '+' || e.op == '-') {
    if (a != Dimension::kNone && b != Dimension::kNone && a != b) {
      d_.report(DK::kExprUnitMismatch, e.range,
                e.op == '+' ? "add" : "subtract", ast::dimension_name(a),
                ast::dimension_name(b), std::string(1, e.op));
      return Dimension::kNone;
    }
    return a != Dimension::kNone ? a : b;
  }
  if (e.op == '*' || e.op == '/') {
    if (a == Dimension::kNone) return e.op == '*' ? b : Dimension::kNone;
    if (b == Dimension::kNone) return a;
  }
  return Dimension::kNone;
}

}  // namespace natmo::compiler::sema
