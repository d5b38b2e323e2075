// The source files of one compilation: their names as the user gave them,
// their text, and the line table that turns offsets into line:column.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "natmo/compiler/ast.hpp"

namespace natmo::compiler {

struct SourceFile {
  std::string name;  // as shown in messages (the path as given)
  std::string text;
  std::vector<int> line_starts;  // offset of each line's first byte
};

class SourceManager {
 public:
  // Adds a file and returns its id.
  int add(std::string name, std::string text);
  const SourceFile& file(int id) const { return files_.at(id); }
  int size() const { return static_cast<int>(files_.size()); }
  // The text of line `line` (1-based) without its newline.
  std::string_view line_text(int file, int line) const;
  // Line and column (1-based) of an offset.
  ast::SourceLoc location(int file, int offset) const;
  // The text of a statement as written, on one line: comments dropped and
  // each run of blanks and newlines one space (for reports).
  std::string statement_text(const ast::SourceRange& range) const;

 private:
  std::vector<SourceFile> files_;
};

}  // namespace natmo::compiler
