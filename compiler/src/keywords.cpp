// The keyword list of keywords.hpp. tests/test_textmate.cpp checks it against
// the word terminals of grammar/natmo.ebnf in both directions, so a word added
// to the grammar must be added here (and to the TextMate grammar).
#include "natmo/compiler/keywords.hpp"

#include "natmo/compiler/ast.hpp"

namespace natmo::compiler {

const std::vector<Keyword>& keywords() {
  using K = KeywordKind;
  static const std::vector<Keyword> words = {
      // Items and statements.
      {"import", K::kStatement},
      {"use", K::kStatement},
      {"robot", K::kStatement},
      {"scene", K::kStatement},
      {"task", K::kStatement},
      {"sequence", K::kStatement},
      {"step", K::kStatement},
      {"start", K::kStatement},
      {"goal", K::kStatement},
      {"orient", K::kStatement},
      {"follow", K::kStatement},
      {"avoid", K::kStatement},
      {"limits", K::kStatement},
      {"potential", K::kStatement},
      {"damping", K::kStatement},
      {"gravity", K::kStatement},
      {"on", K::kStatement},
      {"expect", K::kStatement},
      {"plant", K::kStatement},
      // Robot blocks.
      {"dh", K::kStatement},
      {"tool", K::kStatement},
      {"joint", K::kStatement},
      {"mass", K::kStatement},
      {"com", K::kStatement},
      {"inertia", K::kStatement},
      {"velocity", K::kStatement},
      {"effort", K::kStatement},
      {"acceleration", K::kStatement},
      {"armature", K::kStatement},
      {"standard", K::kClause},
      {"modified", K::kClause},
      {"revolute", K::kClause},
      {"prismatic", K::kClause},
      {"a", K::kDhParameter},
      {"alpha", K::kDhParameter},
      {"d", K::kDhParameter},
      {"theta", K::kDhParameter},
      // Shapes and their properties.
      {"box", K::kShape},
      {"sphere", K::kShape},
      {"cylinder", K::kShape},
      {"at", K::kClause},
      {"size", K::kClause},
      {"axis", K::kClause},
      {"rpy", K::kClause},
      {"radius", K::kClause},
      {"length", K::kClause},
      // Clauses of statements.
      {"tip", K::kClause},
      {"from", K::kClause},
      {"q", K::kVariable},
      {"point", K::kClause},
      {"offset", K::kClause},
      {"to", K::kClause},
      {"stiffness", K::kClause},
      {"speed", K::kClause},
      {"along", K::kClause},
      {"pull", K::kClause},
      {"influence", K::kClause},
      {"gain", K::kClause},
      {"margin", K::kClause},
      {"compensate", K::kClause},
      {"none", K::kClause},
      {"adaptive", K::kClause},
      {"rate", K::kClause},
      {"identify", K::kClause},
      {"bound", K::kClause},
      // Sequences.
      {"grasp", K::kClause},
      {"release", K::kClause},
      {"known", K::kClause},
      {"until", K::kClause},
      {"time", K::kClause},
      {"then", K::kClause},
      {"end", K::kClause},
      {"else", K::kClause},
      {"in", K::kClause},
      {"outcome", K::kClause},
      {"estimate", K::kClause},
      {"diag", K::kClause},
      {"stall", K::kClause},
      {"replan", K::kClause},
      {"ahead", K::kClause},
      {"with", K::kClause},
      {"within", K::kClause},
      {"attempts", K::kClause},
      {"payload", K::kClause},
      {"stops", K::kClause},
      {"friction", K::kClause},
      {"limit", K::kClause},
      {"stop", K::kClause},
      {"report", K::kClause},
      {"govern", K::kClause},
      // Expectations.
      {"converged", K::kClause},
      {"tolerance", K::kClause},
      {"no", K::kClause},
      {"collision", K::kClause},
      {"stalled", K::kClause},
      {"as", K::kClause},
      {"energy", K::kClause},
      {"nonincreasing", K::kClause},
      {"replans", K::kClause},
      {"status", K::kClause},
      {"final", K::kClause},
      {"near", K::kClause},
      {"max", K::kClause},
      {"torque", K::kClause},
      {"tube", K::kClause},
      {"random", K::kClause},
      {"starts", K::kClause},
      {"seed", K::kClause},
  };
  return words;
}

std::vector<std::string_view> unit_words() {
  // The enumerators follow kNone without gaps; unit_name gives "" past the
  // last, so a unit added to ast::Unit is listed here without an edit.
  std::vector<std::string_view> out;
  for (int i = static_cast<int>(ast::Unit::kNone) + 1;; ++i) {
    const std::string_view name = ast::unit_name(static_cast<ast::Unit>(i));
    if (name.empty()) break;
    out.push_back(name);
  }
  return out;
}

}  // namespace natmo::compiler
