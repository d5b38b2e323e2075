// The words of the task language, for editor grammars and their tests: every
// word terminal of grammar/natmo.ebnf, and the units. Keywords are not
// reserved (the parser reads them only where the grammar expects them); this
// list is what an editor should highlight.
#pragma once

#include <string_view>
#include <vector>

namespace natmo::compiler {

enum class KeywordKind {
  kStatement,    // starts an item or a statement: task, goal, expect, ...
  kClause,       // inside a statement: stiffness, within, tolerance, ...
  kShape,        // box, sphere, cylinder
  kVariable,     // q (the joint vector of potentials and goals)
  kDhParameter,  // a, alpha, d, theta: DH columns of a `joint` row
};

struct Keyword {
  std::string_view word;
  KeywordKind kind;
};

// Every word terminal of grammar/natmo.ebnf except the units, each once.
const std::vector<Keyword>& keywords();

// The unit words (UNIT in grammar/natmo.ebnf), as ast::unit_name spells them.
std::vector<std::string_view> unit_words();

}  // namespace natmo::compiler
