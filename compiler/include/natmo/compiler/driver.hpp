// The front end's entry points: load a file and its imports (lex + parse),
// check it, and the commands built on them (check, fmt, dump), shared by the
// CLI and the golden tests.
#pragma once

#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "natmo/compiler/compilation.hpp"

namespace natmo::compiler {

// Reads and parses `path` and, recursively, the files it imports (paths
// relative to the importing file). Problems are diagnostics in the result.
std::unique_ptr<Compilation> load_file(const std::string& path);
// The same for text in memory; imports resolve relative to `name`'s folder.
std::unique_ptr<Compilation> load_string(const std::string& name,
                                         const std::string& text);

// The resolve step, before the checks: picks the first `use robot` and
// loads the robot it names (a built-in robot, cached per process, or a URDF
// file) and the files of `scene NAME from "FILE"` (relative paths start from
// the file that names them). What fails to load is kept for the checks to
// report in their order; nothing is reported here.
void resolve_inputs(Compilation& c);
// resolve_inputs, then the semantic checks (sema.hpp).
void resolve_and_check(Compilation& c);

// Resolves and checks unless loading already failed: after a syntax
// error the tree is incomplete (a dropped statement would read as missing),
// so checking it would report consequences of the same mistake.
void check_if_parsed(Compilation& c);

struct CheckOptions {
  bool explain = false;  // print the stability analysis of each task
};

// `natmo check FILE...`: loads and checks each file, writes diagnostics to
// `err` (and explanations to `out`). Returns 0 when clean (warnings allowed),
// 2 on any error.
int run_check(const std::vector<std::string>& paths,
              const CheckOptions& options, std::ostream& out,
              std::ostream& err);

struct CompileOptions {
  std::string path;
  std::string task;         // "" = every task
  std::string emit = "ir";  // "ir" (text) or "json"
  std::string dump_after;   // "parse", "check" or a lowering pass
};

// `natmo compile FILE ...`: checks, lowers and prints the IR (or the AST
// after parse/check, or the IR after a lowering pass). Returns 0, or 2 on
// errors (diagnostics on `err`).
int run_compile(const CompileOptions& options, std::ostream& out,
                std::ostream& err);

// The source of `text` after the compile pipeline for golden tests: like
// run_compile but on text in memory named `name`.
int compile_text(const std::string& name, const std::string& text,
                 const CompileOptions& options, std::ostream& out,
                 std::ostream& err);

// What `--explain` prints for a checked compilation. The lowering and
// stability analysis live in lower.cpp/analysis.cpp; by default the hook is
// compiler::explain(const Compilation&).
using ExplainHook = std::function<std::string(const Compilation&)>;
ExplainHook& explain_hook();

// `natmo fmt FILE [--check]`: writes the canonical form to `out`, or with
// `check_only` says nothing and returns 1 when the file is not formatted.
// Returns 2 when the file does not parse.
int run_fmt(const std::string& path, bool check_only, bool in_place,
            std::ostream& out, std::ostream& err);

}  // namespace natmo::compiler
