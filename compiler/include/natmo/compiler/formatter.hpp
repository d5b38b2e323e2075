// The canonical text of a task file (`natmo fmt`) and a structural dump of
// the syntax tree (`natmo compile --dump-after parse`).
#pragma once

#include <string>

#include "natmo/compiler/ast.hpp"
#include "natmo/compiler/source.hpp"

namespace natmo::compiler {

// Canonical formatting: two-space indentation, one statement per line,
// single spaces between words, `[a, b]` vectors, matrices on one line unless
// written one row per line (then aligned rows), comments kept where they
// were (own line or trailing), at most one blank line in a row. Formatting
// is idempotent: format(parse(format(x))) == format(x).
std::string format(const ast::File& file, const SourceManager& sources);

// Pieces, also used by messages and the dump.
std::string format_quantity(const ast::Quantity& q);
std::string format_vector(const ast::Vector& v);
std::string format_gain(const ast::Gain& g);
// Infix with the fewest parentheses that keep the tree.
std::string format_expr(const ast::Expr& e);
// Fully parenthesised prefix form, (op a b), that shows the tree's shape.
std::string sexpr(const ast::Expr& e);

// One line per node, indented by nesting, with line:col of each.
std::string dump_ast(const ast::File& file, const SourceManager& sources);

}  // namespace natmo::compiler
