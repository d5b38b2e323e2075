#include "natmo/compiler/source.hpp"

#include <algorithm>

namespace natmo::compiler {

namespace {

// Editors may save a UTF-8 byte-order mark, and old Mac files end their
// lines with a lone CR. Both are taken as written: the mark is dropped and a
// lone CR becomes a newline (CRLF stays, the lexer skips its CR), so that
// every later stage sees one kind of line end.
std::string normalized_line_ends(std::string text) {
  static const std::string kByteOrderMark = "\xEF\xBB\xBF";
  if (text.compare(0, kByteOrderMark.size(), kByteOrderMark) == 0) {
    text.erase(0, kByteOrderMark.size());
  }
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\r' && (i + 1 == text.size() || text[i + 1] != '\n')) {
      text[i] = '\n';
    }
  }
  return text;
}

}  // namespace

int SourceManager::add(std::string name, std::string text) {
  SourceFile file;
  file.name = std::move(name);
  file.text = normalized_line_ends(std::move(text));
  file.line_starts.push_back(0);
  for (int i = 0; i < static_cast<int>(file.text.size()); ++i) {
    if (file.text[i] == '\n') file.line_starts.push_back(i + 1);
  }
  files_.push_back(std::move(file));
  return static_cast<int>(files_.size()) - 1;
}

std::string_view SourceManager::line_text(int file_id, int line) const {
  const SourceFile& f = file(file_id);
  if (line < 1 || line > static_cast<int>(f.line_starts.size())) return {};
  const int begin = f.line_starts[line - 1];
  int end = line < static_cast<int>(f.line_starts.size())
                ? f.line_starts[line] - 1
                : static_cast<int>(f.text.size());
  if (end > begin && f.text[end - 1] == '\r') --end;  // CRLF files
  return std::string_view(f.text).substr(begin, std::max(0, end - begin));
}

ast::SourceLoc SourceManager::location(int file_id, int offset) const {
  const SourceFile& f = file(file_id);
  auto it =
      std::upper_bound(f.line_starts.begin(), f.line_starts.end(), offset);
  const int line = static_cast<int>(it - f.line_starts.begin());
  ast::SourceLoc loc;
  loc.file = file_id;
  loc.line = line;
  loc.column = offset - f.line_starts[line - 1] + 1;
  loc.offset = offset;
  return loc;
}

std::string SourceManager::statement_text(const ast::SourceRange& range) const {
  if (range.begin.file < 0 || range.begin.file >= size()) return {};
  const std::string& text = file(range.begin.file).text;
  const int end = std::min(range.end.offset, static_cast<int>(text.size()));
  std::string out;
  bool blank = false;
  for (int i = range.begin.offset; i < end; ++i) {
    char c = text[i];
    if (c == '#') {  // a comment inside a bracketed vector
      while (i + 1 < end && text[i + 1] != '\n') ++i;
      c = ' ';
    }
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
      blank = true;
      continue;
    }
    if (blank && !out.empty()) out += ' ';
    blank = false;
    out += c;
  }
  return out;
}

}  // namespace natmo::compiler
