// Lexer: token kinds, numbers, strings, comments, newline suppression inside
// brackets, and its error messages.
#include <catch2/catch.hpp>

#include "natmo/compiler/lexer.hpp"

using namespace natmo::compiler;

namespace {

struct Lexed {
  SourceManager sources;
  DiagnosticEngine diags{sources};
  LexResult result;
};

std::unique_ptr<Lexed> run(const std::string& text) {
  auto lexed = std::make_unique<Lexed>();
  const int id = lexed->sources.add("t.natmo", text);
  lexed->result = lex(lexed->sources, id, lexed->diags);
  return lexed;
}

std::vector<TokenKind> kinds(const Lexed& lexed) {
  std::vector<TokenKind> out;
  for (const Token& t : lexed.result.tokens) out.push_back(t.kind);
  return out;
}

}  // namespace

TEST_CASE("lexer: every token kind", "[front][lexer]") {
  auto lexed = run("goal { } [ ] ( ) , = + - * / ^ . 3 \"s\"\n");
  using K = TokenKind;
  CHECK(kinds(*lexed) ==
        std::vector<K>{K::kIdentifier, K::kLeftBrace, K::kRightBrace,
                       K::kLeftBracket, K::kRightBracket, K::kLeftParen,
                       K::kRightParen, K::kComma, K::kEquals, K::kPlus,
                       K::kMinus, K::kStar, K::kSlash, K::kCaret, K::kDot,
                       K::kNumber, K::kString, K::kNewline, K::kEnd});
  CHECK(lexed->diags.diagnostics().empty());
}

TEST_CASE("lexer: `<=` is one token, a lone `<` an error", "[front][lexer]") {
  auto lexed = run("replans <= 2 <=3");
  using K = TokenKind;
  CHECK(kinds(*lexed) == std::vector<K>{K::kIdentifier, K::kLessEqual,
                                        K::kNumber, K::kLessEqual, K::kNumber,
                                        K::kEnd});
  CHECK(lexed->result.tokens[1].text == "<=");
  CHECK(lexed->diags.diagnostics().empty());
  auto lone = run("replans < 2");
  REQUIRE(lone->diags.diagnostics().size() == 1);
  CHECK(lone->diags.diagnostics()[0].kind ==
        DiagnosticKind::kUnexpectedCharacter);
}

TEST_CASE("lexer: numbers", "[front][lexer]") {
  auto lexed = run("0 12 3.25 .5 1e3 2.5E-2 8cm");
  const auto& t = lexed->result.tokens;
  REQUIRE(t.size() == 9);
  CHECK(t[0].number == 0.0);
  CHECK(t[1].number == 12.0);
  CHECK(t[2].number == 3.25);
  CHECK(t[3].number == 0.5);
  CHECK(t[4].number == 1000.0);
  CHECK(t[5].number == Approx(0.025).epsilon(1e-15));
  // A unit may touch its number.
  CHECK(t[6].number == 8.0);
  CHECK(t[7].is_word("cm"));
  CHECK(lexed->diags.diagnostics().empty());
}

TEST_CASE("lexer: positions are 1-based line and column", "[front][lexer]") {
  auto lexed = run("use robot\n  panda");
  const auto& t = lexed->result.tokens;
  CHECK(t[0].range.begin.line == 1);
  CHECK(t[0].range.begin.column == 1);
  CHECK(t[1].range.begin.column == 5);
  CHECK(t[1].range.end.column == 10);
  CHECK(t[3].range.begin.line == 2);
  CHECK(t[3].range.begin.column == 3);
}

TEST_CASE("lexer: no newline tokens inside brackets and parentheses",
          "[front][lexer]") {
  auto lexed = run("a [1,\n 2]\n(3\n)\nb");
  int newlines = 0;
  for (const Token& t : lexed->result.tokens)
    newlines += t.is(TokenKind::kNewline);
  CHECK(newlines == 2);
}

TEST_CASE("lexer: a brace resets bracket nesting", "[front][lexer]") {
  // An unclosed `[` must not swallow the rest of the file's newlines.
  auto lexed = run("a [1,\n}\nb\nc");
  int newlines = 0;
  for (const Token& t : lexed->result.tokens)
    newlines += t.is(TokenKind::kNewline);
  CHECK(newlines == 2);
}

TEST_CASE("lexer: comments are kept aside", "[front][lexer]") {
  auto lexed = run("# head\ngoal  # trailing   \n");
  REQUIRE(lexed->result.comments.size() == 2);
  CHECK(lexed->result.comments[0].text == "# head");
  CHECK(lexed->result.comments[0].own_line);
  CHECK(lexed->result.comments[1].text == "# trailing");
  CHECK_FALSE(lexed->result.comments[1].own_line);
  CHECK(kinds(*lexed) ==
        std::vector<TokenKind>{TokenKind::kNewline, TokenKind::kIdentifier,
                               TokenKind::kNewline, TokenKind::kEnd});
}

TEST_CASE("lexer: strings and escapes", "[front][lexer]") {
  auto lexed = run(R"("a \"b\" \\ c")");
  REQUIRE(lexed->result.tokens[0].is(TokenKind::kString));
  CHECK(string_value(lexed->result.tokens[0]) == "a \"b\" \\ c");
}

TEST_CASE("lexer: errors", "[front][lexer]") {
  SECTION("a run of stray characters is one message") {
    auto lexed = run("goal @@$ x");
    REQUIRE(lexed->diags.diagnostics().size() == 1);
    CHECK(lexed->diags.diagnostics()[0].message ==
          "unexpected character '@@$'");
    CHECK(lexed->diags.diagnostics()[0].range.begin.column == 6);
  }
  SECTION("unterminated string") {
    auto lexed = run("import \"abc\nnext");
    REQUIRE(lexed->diags.diagnostics().size() == 1);
    CHECK(lexed->diags.diagnostics()[0].kind ==
          DiagnosticKind::kUnterminatedString);
    // The next line still lexes.
    CHECK(lexed->result.tokens[2].kind == TokenKind::kNewline);
  }
  SECTION("invalid numbers") {
    for (const char* text : {"1.2.3", "1e", "1e+", "2.5e3.1"}) {
      auto lexed = run(text);
      INFO(text);
      REQUIRE(lexed->diags.diagnostics().size() == 1);
      CHECK(lexed->diags.diagnostics()[0].kind ==
            DiagnosticKind::kInvalidNumber);
    }
  }
}

TEST_CASE("lexer: a byte-order mark and any line end are taken as written",
          "[front][lexer]") {
  using K = TokenKind;
  const std::vector<K> two_lines = {K::kIdentifier, K::kNumber, K::kNewline,
                                    K::kIdentifier, K::kEnd};
  for (const char* text : {"\xEF\xBB\xBFgoal 1\nnext", "goal 1\rnext",
                           "goal 1\r\nnext", "\xEF\xBB\xBFgoal 1\rnext"}) {
    INFO(std::string(text).size() << " bytes");
    auto lexed = run(text);
    CHECK(lexed->diags.diagnostics().empty());
    CHECK(kinds(*lexed) == two_lines);
    const Token& first = lexed->result.tokens[0];
    CHECK(first.text == "goal");
    CHECK(first.range.begin.line == 1);
    CHECK(first.range.begin.column == 1);
    CHECK(lexed->result.tokens[3].range.begin.line == 2);
    CHECK(lexed->sources.line_text(0, 2) == "next");
  }
}
