// The TextMate grammar grammar/natmo.tmLanguage.json (editor highlighting):
// valid JSON with TextMate's structure, every include resolving, and every
// word of the language highlighted: the keywords (compiler::keywords(),
// itself checked against the word terminals of grammar/natmo.ebnf), units,
// functions, stall classes and run statuses, and comments.
//
// Highlighting is checked with a small tokenizer that follows TextMate's
// rule for single lines: at each position the pattern whose match starts
// first wins, ties go to the earlier pattern, `begin`/`end` rules span to
// their end on the same line. The patterns are compiled as std::regex
// ECMAScript, which covers what the grammar uses (\b, lookahead (?!...),
// classes, alternation); Oniguruma-only syntax (lookbehind, inline flags,
// possessive quantifiers) fails the test, which asks to keep to that subset.
#include <algorithm>
#include <catch2/catch.hpp>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "natmo/compiler/keywords.hpp"
#include "natmo/compiler/sema.hpp"
#include "natmo/runtime/simulation.hpp"
#include "natmo/runtime/stall.hpp"

namespace {

using nlohmann::json;
namespace nc = natmo::compiler;

std::string read_source_file(const std::string& relative) {
  const std::string path = std::string(NATMO_SOURCE_DIR) + "/" + relative;
  std::ifstream in(path, std::ios::binary);
  INFO("reading " << relative);
  REQUIRE(in.good());
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

json load_grammar() {
  return json::parse(read_source_file("grammar/natmo.tmLanguage.json"));
}

// One leaf rule of the grammar (includes and pattern lists flattened).
struct Rule {
  std::string name;  // the scope of the whole match ("" when none)
  std::regex match;  // `match`, or `begin` of a begin/end rule
  std::optional<std::regex> end;
  std::map<int, std::string> captures;  // group -> scope
  std::string source;                   // the pattern text, for messages
};

std::regex compile(const std::string& pattern) {
  try {
    return std::regex(pattern, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    FAIL(
        "the pattern `"
        << pattern << "` is not ECMAScript (" << e.what()
        << "): keep the grammar's patterns to the subset that std::regex compiles");
  }
  return {};
}

// Flattens `patterns` (resolving "#name" includes) into leaf rules, in
// order. `depth` guards against include cycles.
void flatten(const json& grammar, const json& patterns, std::vector<Rule>& out,
             int depth = 0) {
  REQUIRE(depth < 16);
  for (const json& p : patterns) {
    if (p.contains("include")) {
      const std::string ref = p["include"].get<std::string>();
      if (ref == "$self" || ref == "$base") continue;
      REQUIRE(ref.rfind('#', 0) == 0);
      const json& target = grammar["repository"][ref.substr(1)];
      flatten(grammar, json::array({target}), out, depth + 1);
      continue;
    }
    if (p.contains("match") || p.contains("begin")) {
      Rule rule;
      rule.name = p.value("name", "");
      rule.source = p.contains("match") ? p["match"].get<std::string>()
                                        : p["begin"].get<std::string>();
      rule.match = compile(rule.source);
      if (p.contains("begin")) rule.end = compile(p["end"].get<std::string>());
      if (p.contains("captures")) {
        for (const auto& [group, scope] : p["captures"].items()) {
          rule.captures[std::stoi(group)] = scope["name"].get<std::string>();
        }
      }
      out.push_back(std::move(rule));
      continue;
    }
    if (p.contains("patterns")) flatten(grammar, p["patterns"], out, depth + 1);
  }
}

struct Token {
  std::string text;
  std::string scope;
};

// TextMate's choice on one line (see the header comment); text no rule
// matches is left out.
std::vector<Token> tokenize(const std::vector<Rule>& rules,
                            const std::string& line) {
  std::vector<Token> tokens;
  std::size_t pos = 0;
  while (pos < line.size()) {
    const Rule* best = nullptr;
    std::smatch best_match;
    std::size_t best_start = line.size();
    for (const Rule& rule : rules) {
      std::smatch m;
      const auto flags = pos > 0 ? std::regex_constants::match_prev_avail
                                 : std::regex_constants::match_default;
      if (!std::regex_search(line.begin() + pos, line.end(), m, rule.match,
                             flags) ||
          m.length(0) == 0) {
        continue;
      }
      const std::size_t start = pos + m.position(0);
      if (start < best_start) {
        best = &rule;
        best_match = m;
        best_start = start;
      }
    }
    if (!best) break;
    std::size_t stop = best_start + best_match.length(0);
    if (best->end) {
      std::smatch e;
      if (std::regex_search(line.begin() + stop, line.end(), e, *best->end,
                            std::regex_constants::match_prev_avail)) {
        stop += e.position(0) + e.length(0);
      } else {
        stop = line.size();
      }
      tokens.push_back(
          {line.substr(best_start, stop - best_start), best->name});
    } else if (best->captures.empty()) {
      tokens.push_back({best_match.str(0), best->name});
    } else {
      for (const auto& [group, scope] : best->captures) {
        if (group < static_cast<int>(best_match.size()) &&
            best_match[group].matched && best_match.length(group) > 0) {
          tokens.push_back({best_match.str(group), scope});
        }
      }
    }
    pos = stop;
  }
  return tokens;
}

std::vector<Rule> top_level_rules(const json& grammar) {
  std::vector<Rule> rules;
  flatten(grammar, grammar["patterns"], rules);
  return rules;
}

// The scope the grammar gives `word` when it stands alone on a line.
std::string scope_of_word(const std::vector<Rule>& rules,
                          const std::string& word) {
  const std::vector<Token> tokens = tokenize(rules, word);
  if (tokens.size() != 1 || tokens[0].text != word) return "";
  return tokens[0].scope;
}

bool starts_with(const std::string& s, const std::string& prefix) {
  return s.rfind(prefix, 0) == 0;
}

// Scopes that an editor colours as language words.
bool is_keyword_scope(const std::string& scope) {
  return starts_with(scope, "keyword.") || starts_with(scope, "storage.") ||
         starts_with(scope, "support.") ||
         starts_with(scope, "variable.language.") ||
         starts_with(scope, "constant.language.");
}

// The keywords the grammar leaves unhighlighted on purpose: the DH columns
// a, d, alpha, theta are short words that users also give to objects and
// potentials, and they are keywords only after `joint revolute|prismatic`.
bool highlighted_on_purpose(const nc::Keyword& k) {
  return k.kind != nc::KeywordKind::kDhParameter;
}

// The keywords of compiler::keywords() that `grammar` does not colour.
std::vector<std::string> missing_keywords(const json& grammar) {
  const std::vector<Rule> rules = top_level_rules(grammar);
  std::vector<std::string> missing;
  for (const nc::Keyword& k : nc::keywords()) {
    if (!highlighted_on_purpose(k)) continue;
    const std::string word(k.word);
    if (!is_keyword_scope(scope_of_word(rules, word))) missing.push_back(word);
  }
  return missing;
}

// Every quoted word of grammar/natmo.ebnf outside comments; `units` gets
// those of the UNIT rule, `words` the others (the exponent letters of
// NUMBER are left out).
void ebnf_words(std::set<std::string>& words, std::set<std::string>& units) {
  std::string text = read_source_file("grammar/natmo.ebnf");
  text = std::regex_replace(text, std::regex(R"(\(\*[\s\S]*?\*\))"), " ");
  const std::regex rule_head(R"(^([A-Za-z_]+)\s*=)");
  const std::regex word(R"rx("([A-Za-z_][A-Za-z_0-9]*)")rx");
  std::istringstream lines(text);
  std::string line, rule;
  while (std::getline(lines, line)) {
    std::smatch head;
    if (std::regex_search(line, head, rule_head)) rule = head[1];
    if (rule == "NUMBER" || rule == "IDENT" || rule == "STRING") continue;
    for (auto it = std::sregex_iterator(line.begin(), line.end(), word);
         it != std::sregex_iterator(); ++it) {
      (rule == "UNIT" ? units : words).insert((*it)[1]);
    }
  }
}

std::string joined(const std::vector<std::string>& words) {
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : ", ") + w;
  return out;
}

}  // namespace

TEST_CASE("textmate: the grammar is valid JSON with TextMate's structure",
          "[textmate]") {
  const json grammar = load_grammar();
  REQUIRE(grammar.is_object());
  REQUIRE(grammar.contains("scopeName"));
  CHECK(grammar["scopeName"] == "source.natmo");
  REQUIRE(grammar.contains("patterns"));
  REQUIRE(grammar["patterns"].is_array());
  CHECK_FALSE(grammar["patterns"].empty());
  REQUIRE(grammar.contains("repository"));
  REQUIRE(grammar["repository"].is_object());
  CHECK(grammar.contains("fileTypes"));

  // Every include names a repository entry, and every entry is a rule: a
  // match, a begin/end pair, or a list of patterns.
  std::vector<std::string> unresolved;
  std::function<void(const json&, const std::string&)> walk =
      [&](const json& node, const std::string& where) {
        if (node.is_object()) {
          if (node.contains("include")) {
            const std::string ref = node["include"].get<std::string>();
            const bool ok = ref == "$self" || ref == "$base" ||
                            (starts_with(ref, "#") &&
                             grammar["repository"].contains(ref.substr(1)));
            if (!ok) unresolved.push_back(where + ": " + ref);
          }
          if (node.contains("begin")) {
            CHECK(node.contains("end"));
          }
          for (const auto& [key, value] : node.items()) {
            walk(value, where + "/" + key);
          }
        } else if (node.is_array()) {
          for (std::size_t i = 0; i < node.size(); ++i) {
            walk(node[i], where + "/" + std::to_string(i));
          }
        }
      };
  walk(grammar, "");
  INFO("unresolved includes: " << joined(unresolved));
  CHECK(unresolved.empty());
  for (const auto& [name, rule] : grammar["repository"].items()) {
    INFO("repository entry " << name);
    CHECK((rule.contains("match") || rule.contains("begin") ||
           rule.contains("patterns")));
    if (rule.contains("begin")) CHECK(rule.contains("end"));
  }
  // Every pattern compiles (as ECMAScript, see the header comment).
  const std::vector<Rule> rules = top_level_rules(grammar);
  CHECK(rules.size() >= 5);
}

TEST_CASE("textmate: the compiler's keyword list is the grammar's words",
          "[textmate]") {
  std::set<std::string> ebnf, ebnf_units;
  ebnf_words(ebnf, ebnf_units);
  REQUIRE(ebnf.size() > 40);
  std::set<std::string> listed;
  for (const nc::Keyword& k : nc::keywords()) {
    INFO("keyword " << k.word);
    CHECK(listed.insert(std::string(k.word)).second);  // each once
  }
  std::vector<std::string> unlisted, stale;
  std::set_difference(ebnf.begin(), ebnf.end(), listed.begin(), listed.end(),
                      std::back_inserter(unlisted));
  std::set_difference(listed.begin(), listed.end(), ebnf.begin(), ebnf.end(),
                      std::back_inserter(stale));
  INFO(
      "in grammar/natmo.ebnf but not in compiler::keywords() (compiler/src/keywords.cpp): "
      << joined(unlisted));
  CHECK(unlisted.empty());
  INFO("in compiler::keywords() but no longer in grammar/natmo.ebnf: "
       << joined(stale));
  CHECK(stale.empty());

  std::set<std::string> units;
  for (std::string_view u : nc::unit_words()) units.emplace(u);
  CHECK(units == ebnf_units);
}

TEST_CASE("textmate: every keyword is highlighted", "[textmate]") {
  const json grammar = load_grammar();
  const std::vector<std::string> missing = missing_keywords(grammar);
  INFO(
      "keywords that grammar/natmo.tmLanguage.json does not highlight (add them to a keyword pattern): "
      << joined(missing));
  CHECK(missing.empty());

  const std::vector<Rule> rules = top_level_rules(grammar);
  // A keyword inside a longer name is no keyword.
  for (const std::string name : {"goalpost", "my_task", "starts_here2"}) {
    INFO(name);
    const auto tokens = tokenize(rules, name);
    for (const Token& t : tokens) CHECK_FALSE(is_keyword_scope(t.scope));
  }
  // Declarations name their entity.
  const auto tokens = tokenize(rules, "task reach {");
  REQUIRE(tokens.size() >= 2);
  CHECK(tokens[0].text == "task");
  CHECK(tokens[1].text == "reach");
  CHECK(starts_with(tokens[1].scope, "entity.name."));
}

TEST_CASE("textmate: the check catches a keyword missing from the grammar",
          "[textmate]") {
  // Drop `nonincreasing` from every pattern: the check must name it.
  json grammar = load_grammar();
  std::function<void(json&)> drop = [&](json& node) {
    if (node.is_object()) {
      if (node.contains("match")) {
        std::string m = node["match"].get<std::string>();
        const std::string word = "|nonincreasing";
        for (auto at = m.find(word); at != std::string::npos;
             at = m.find(word)) {
          m.erase(at, word.size());
        }
        node["match"] = m;
      }
      for (auto& [key, value] : node.items()) drop(value);
    } else if (node.is_array()) {
      for (json& element : node) drop(element);
    }
  };
  drop(grammar);
  const std::vector<std::string> missing = missing_keywords(grammar);
  CHECK(std::find(missing.begin(), missing.end(), "nonincreasing") !=
        missing.end());
}

TEST_CASE("textmate: units, numbers, functions and constants", "[textmate]") {
  const std::vector<Rule> rules = top_level_rules(load_grammar());
  for (std::string_view unit : nc::unit_words()) {
    for (const std::string number : {"12", "0.5", "1.5e-3", ".25"}) {
      const std::string text = number + " " + std::string(unit);
      INFO(text);
      const auto tokens = tokenize(rules, text);
      REQUIRE(tokens.size() == 2);
      CHECK(tokens[0].text == number);
      CHECK(starts_with(tokens[0].scope, "constant.numeric."));
      CHECK(tokens[1].text == unit);
      CHECK(starts_with(tokens[1].scope, "keyword.other.unit."));
    }
  }
  {
    // A unit word on its own is a name, not a unit (`m` may name a mass).
    const auto tokens = tokenize(rules, "potential m = 3");
    for (const Token& t : tokens) {
      if (t.text == "m")
        CHECK_FALSE(starts_with(t.scope, "keyword.other.unit"));
    }
  }
  for (const nc::FunctionInfo& f : nc::known_functions()) {
    const std::string text = f.name + "(q[0])";
    INFO(text);
    const auto tokens = tokenize(rules, text);
    REQUIRE_FALSE(tokens.empty());
    CHECK(tokens[0].text == f.name);
    CHECK(starts_with(tokens[0].scope, "support.function."));
  }
  // Stall classes (`expect stalled as CLASS`) and run statuses (`expect
  // status S`), from the runtime's own names.
  std::vector<std::string> constants;
  for (int i = 0; i < 64; ++i) {
    const auto name = natmo::to_string(static_cast<natmo::RunStatus>(i));
    if (name == "?" || name.empty()) break;
    constants.emplace_back(name);
  }
  for (int i = 0; i < 64; ++i) {
    const auto kind = static_cast<natmo::StallClass>(i);
    const auto name = natmo::to_string(kind);
    if (name == "?" || name.empty()) break;
    if (kind != natmo::StallClass::kGoalReached) constants.emplace_back(name);
  }
  REQUIRE(constants.size() >= 15);
  for (const std::string& c : constants) {
    INFO(c);
    CHECK(is_keyword_scope(scope_of_word(rules, c)));
  }
}

TEST_CASE("textmate: comments and strings", "[textmate]") {
  const std::vector<Rule> rules = top_level_rules(load_grammar());
  {
    const auto tokens = tokenize(rules, "# a whole line: goal tip at [1, 2]");
    REQUIRE(tokens.size() == 1);
    CHECK(starts_with(tokens[0].scope, "comment."));
    CHECK(tokens[0].text == "# a whole line: goal tip at [1, 2]");
  }
  {
    const auto tokens =
        tokenize(rules, "  avoid scene influence 12 cm gain 0.05  # FIRAS");
    REQUIRE(tokens.size() >= 2);
    CHECK(tokens.front().text == "avoid");
    CHECK(starts_with(tokens.front().scope, "keyword."));
    CHECK(tokens.back().text == "# FIRAS");
    CHECK(starts_with(tokens.back().scope, "comment."));
  }
  {
    // A # inside a string starts no comment.
    const auto tokens = tokenize(rules, R"(import "cells/#2.natmo")");
    REQUIRE(tokens.size() == 2);
    CHECK(starts_with(tokens[1].scope, "string."));
    CHECK(tokens[1].text == R"("cells/#2.natmo")");
  }
}
