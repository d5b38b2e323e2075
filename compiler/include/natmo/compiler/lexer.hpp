// The lexer: turns a source file into tokens. Newlines are tokens (they end
// statements) except inside ( ) and [ ]; comments are collected on the side
// for the formatter.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "natmo/compiler/ast.hpp"
#include "natmo/compiler/diagnostic.hpp"
#include "natmo/compiler/source.hpp"

namespace natmo::compiler {

enum class TokenKind {
  kIdentifier,
  kNumber,
  kString,
  kNewline,
  kLeftBrace,
  kRightBrace,
  kLeftBracket,
  kRightBracket,
  kLeftParen,
  kRightParen,
  kComma,
  kEquals,
  kPlus,
  kMinus,
  kStar,
  kSlash,
  kCaret,
  kDot,
  kLessEqual,  // `<=`, in `expect replans <= 2`
  kEnd,
};
const char* token_kind_name(TokenKind kind);  // "identifier", "`{`", ...

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string_view text;  // into the source; a string's text has no quotes
                          // and its escapes are not yet resolved
  double number = 0.0;    // kNumber
  ast::SourceRange range;

  bool is(TokenKind k) const { return kind == k; }
  bool is_word(std::string_view word) const {
    return kind == TokenKind::kIdentifier && text == word;
  }
};

// How a token reads in a message: "`stiffness`", "the number `3`", "a new
// line", "the end of the file".
std::string describe(const Token& token);

struct LexResult {
  std::vector<Token> tokens;  // always ends with kEnd
  std::vector<ast::Comment> comments;
};

LexResult lex(const SourceManager& sources, int file, DiagnosticEngine& diags);

// The value of a string token: escapes \" \\ \n \t resolved.
std::string string_value(const Token& token);

}  // namespace natmo::compiler
