#include "natmo/compiler/lexer.hpp"

#include <fmt/format.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <system_error>

namespace natmo::compiler {

const char* token_kind_name(TokenKind kind) {
  switch (kind) {
    case TokenKind::kIdentifier:
      return "a name";
    case TokenKind::kNumber:
      return "a number";
    case TokenKind::kString:
      return "a string";
    case TokenKind::kNewline:
      return "a new line";
    case TokenKind::kLeftBrace:
      return "`{`";
    case TokenKind::kRightBrace:
      return "`}`";
    case TokenKind::kLeftBracket:
      return "`[`";
    case TokenKind::kRightBracket:
      return "`]`";
    case TokenKind::kLeftParen:
      return "`(`";
    case TokenKind::kRightParen:
      return "`)`";
    case TokenKind::kComma:
      return "`,`";
    case TokenKind::kEquals:
      return "`=`";
    case TokenKind::kPlus:
      return "`+`";
    case TokenKind::kMinus:
      return "`-`";
    case TokenKind::kStar:
      return "`*`";
    case TokenKind::kSlash:
      return "`/`";
    case TokenKind::kCaret:
      return "`^`";
    case TokenKind::kDot:
      return "`.`";
    case TokenKind::kLessEqual:
      return "`<=`";
    case TokenKind::kEnd:
      return "the end of the file";
  }
  return "a token";
}

std::string describe(const Token& token) {
  switch (token.kind) {
    case TokenKind::kIdentifier:
      return fmt::format("`{}`", token.text);
    case TokenKind::kNumber:
      return fmt::format("the number `{}`", token.text);
    case TokenKind::kString:
      return fmt::format("the string \"{}\"", token.text);
    default:
      return token_kind_name(token.kind);
  }
}

std::string string_value(const Token& token) {
  std::string value;
  for (std::size_t i = 0; i < token.text.size(); ++i) {
    char c = token.text[i];
    if (c == '\\' && i + 1 < token.text.size()) {
      c = token.text[++i];
      if (c == 'n') c = '\n';
      if (c == 't') c = '\t';
    }
    value += c;
  }
  return value;
}

namespace {

bool is_ident_start(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) || c == '_';
}
bool is_ident_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}
bool is_digit(char c) { return c >= '0' && c <= '9'; }

class Lexer {
 public:
  Lexer(const SourceManager& sources, int file, DiagnosticEngine& diags)
      : sources_(sources),
        file_(file),
        text_(sources.file(file).text),
        diags_(diags) {}

  LexResult run() {
    while (true) {
      skip_blanks();
      if (pos_ >= size()) break;
      const int start = pos_;
      const char c = text_[pos_];
      if (c == '#') {
        lex_comment();
      } else if (c == '\n') {
        ++pos_;
        if (nesting_ == 0) add(TokenKind::kNewline, start);
      } else if (is_ident_start(c)) {
        while (pos_ < size() && is_ident_char(text_[pos_])) ++pos_;
        add(TokenKind::kIdentifier, start);
      } else if (is_digit(c) ||
                 (c == '.' && pos_ + 1 < size() && is_digit(text_[pos_ + 1]))) {
        lex_number();
      } else if (c == '"') {
        lex_string();
      } else {
        lex_punctuation();
      }
    }
    add(TokenKind::kEnd, pos_);
    return std::move(result_);
  }

 private:
  int size() const { return static_cast<int>(text_.size()); }

  ast::SourceRange range(int begin, int end) const {
    return {sources_.location(file_, begin), sources_.location(file_, end)};
  }

  Token& add(TokenKind kind, int begin) {
    Token token;
    token.kind = kind;
    token.text = std::string_view(text_).substr(begin, pos_ - begin);
    token.range = range(begin, pos_);
    result_.tokens.push_back(token);
    return result_.tokens.back();
  }

  void skip_blanks() {
    while (pos_ < size() &&
           (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\r')) {
      ++pos_;
    }
  }

  void lex_comment() {
    const int start = pos_;
    while (pos_ < size() && text_[pos_] != '\n') ++pos_;
    int end = pos_;
    while (end > start && (text_[end - 1] == ' ' || text_[end - 1] == '\t' ||
                           text_[end - 1] == '\r')) {
      --end;
    }
    ast::Comment comment;
    comment.text = text_.substr(start, end - start);
    comment.range = range(start, end);
    // Own line: nothing but blanks since the previous newline.
    int before = start;
    while (before > 0 &&
           (text_[before - 1] == ' ' || text_[before - 1] == '\t')) {
      --before;
    }
    comment.own_line = before == 0 || text_[before - 1] == '\n';
    result_.comments.push_back(std::move(comment));
  }

  // NUMBER = digits [ "." digits ] [ exponent ]
  void lex_number() {
    const int start = pos_;
    while (pos_ < size() && is_digit(text_[pos_])) ++pos_;
    if (pos_ < size() && text_[pos_] == '.') {
      ++pos_;
      while (pos_ < size() && is_digit(text_[pos_])) ++pos_;
    }
    bool valid = true;
    if (pos_ < size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      // An exponent only when digits follow; `2 em` is not ours to judge,
      // but `1e` or `1e+` is a broken number.
      int look = pos_ + 1;
      if (look < size() && (text_[look] == '+' || text_[look] == '-')) ++look;
      if (look < size() && is_digit(text_[look])) {
        pos_ = look;
        while (pos_ < size() && is_digit(text_[pos_])) ++pos_;
      } else if (look >= size() || !is_ident_char(text_[look]) ||
                 look != pos_ + 1) {
        pos_ = look;
        valid = false;
      }
    }
    // `1.2.3` and `1.5e3.2`: a second point makes the whole run invalid.
    if (pos_ < size() && text_[pos_] == '.' && pos_ + 1 < size() &&
        is_digit(text_[pos_ + 1])) {
      while (pos_ < size() && (is_digit(text_[pos_]) || text_[pos_] == '.')) {
        ++pos_;
      }
      valid = false;
    }
    Token& token = add(TokenKind::kNumber, start);
    if (!valid) {
      diags_.report(DiagnosticKind::kInvalidNumber, token.range,
                    std::string(token.text));
      return;
    }
    const char* first = text_.data() + start;
    const char* last = text_.data() + pos_;
    std::from_chars_result parsed{};
    if (*first == '.') {
      // from_chars wants a leading digit.
      std::string padded(1, '0');
      padded.append(first, last);
      parsed = std::from_chars(padded.data(), padded.data() + padded.size(),
                               token.number);
    } else {
      parsed = std::from_chars(first, last, token.number);
    }
    // 1e400 would be inf and 1e-400 a silent zero: every number of a task
    // file is a finite double as written.
    if (parsed.ec == std::errc::result_out_of_range ||
        !std::isfinite(token.number)) {
      token.number = 0.0;
      diags_.report(DiagnosticKind::kNumberOutOfRange, token.range,
                    std::string(token.text));
    }
  }

  void lex_string() {
    const int start = pos_;
    ++pos_;
    while (pos_ < size() && text_[pos_] != '"' && text_[pos_] != '\n') {
      if (text_[pos_] == '\\' && pos_ + 1 < size() && text_[pos_ + 1] != '\n') {
        ++pos_;
      }
      ++pos_;
    }
    if (pos_ >= size() || text_[pos_] != '"') {
      diags_.report(DiagnosticKind::kUnterminatedString, range(start, pos_));
      Token& token = add(TokenKind::kString, start);
      token.text = std::string_view(text_).substr(start + 1, pos_ - start - 1);
      return;
    }
    ++pos_;
    Token& token = add(TokenKind::kString, start);
    token.text = std::string_view(text_).substr(start + 1, pos_ - start - 2);
  }

  void lex_punctuation() {
    const int start = pos_;
    const char c = text_[pos_++];
    switch (c) {
      case '{':
        nesting_ = 0;
        add(TokenKind::kLeftBrace, start);
        return;
      case '}':
        nesting_ = 0;
        add(TokenKind::kRightBrace, start);
        return;
      case '[':
        ++nesting_;
        add(TokenKind::kLeftBracket, start);
        return;
      case ']':
        if (nesting_ > 0) --nesting_;
        add(TokenKind::kRightBracket, start);
        return;
      case '(':
        ++nesting_;
        add(TokenKind::kLeftParen, start);
        return;
      case ')':
        if (nesting_ > 0) --nesting_;
        add(TokenKind::kRightParen, start);
        return;
      case ',':
        add(TokenKind::kComma, start);
        return;
      case '=':
        add(TokenKind::kEquals, start);
        return;
      case '+':
        add(TokenKind::kPlus, start);
        return;
      case '-':
        add(TokenKind::kMinus, start);
        return;
      case '*':
        add(TokenKind::kStar, start);
        return;
      case '/':
        add(TokenKind::kSlash, start);
        return;
      case '^':
        add(TokenKind::kCaret, start);
        return;
      case '.':
        add(TokenKind::kDot, start);
        return;
      case '<':
        if (pos_ < size() && text_[pos_] == '=') {
          ++pos_;
          add(TokenKind::kLessEqual, start);
          return;
        }
        break;
      default:
        break;
    }
    // One message for a run of stray characters; a UTF-8 sequence counts as
    // one character.
    auto is_stray = [&](int p) {
      const char ch = text_[p];
      return !(ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n' ||
               ch == '#' || ch == '"' || is_ident_char(ch) ||
               std::string_view("{}[](),=+-*/^.").find(ch) !=
                   std::string_view::npos);
    };
    while (pos_ < size() && is_stray(pos_)) ++pos_;
    std::string shown = text_.substr(start, pos_ - start);
    diags_.report(DiagnosticKind::kUnexpectedCharacter, range(start, pos_),
                  shown);
  }

  const SourceManager& sources_;
  int file_;
  const std::string& text_;
  DiagnosticEngine& diags_;
  int pos_ = 0;
  int nesting_ = 0;  // depth of ( and [: newlines inside are blanks
  LexResult result_;
};

}  // namespace

LexResult lex(const SourceManager& sources, int file, DiagnosticEngine& diags) {
  return Lexer(sources, file, diags).run();
}

}  // namespace natmo::compiler
