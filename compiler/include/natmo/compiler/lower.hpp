// The lowering: a checked Compilation (AST + resolved robot) -> ir::Program,
// as a fixed sequence of named passes over plain IR structs (Halide's
// Lower.cpp style). Each pass can be dumped: `natmo compile --dump-after
// PASS` prints the IR text after it.
//
//   build          robot reference, scenes, tasks and their settings (start,
//                  damping, gravity, stall, replanning, expectations)
//   terms          one term per goal/orient/avoid/limits/potential statement;
//                  avoid terms still have wildcards, expressions are DAGs
//                  without gradients
//   resolve        frames -> body + point in body, joint limits of barriers,
//                  effort limits
//   speed          a joint goal's `speed`: its pull limits, the task's speed
//                  profile (and damping, when the task gives none)
//   avoid_pairs    each avoid term stays one distance term, a selection of
//                  (collision sphere of a moving body, scene object) pairs
//                  that the runtime expands; this counts its pairs on the
//                  arm and notes an avoid that has none
//   differentiate  exact symbolic gradients of the expression terms
//   validate       the IR invariants the runtime relies on (ir::validate)
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "natmo/compiler/compilation.hpp"
#include "natmo/ir/ir.hpp"

namespace natmo::compiler {

// The passes, in order.
const std::vector<std::string>& lowering_passes();
bool is_lowering_pass(std::string_view name);

struct LowerOptions {
  // Lower only this task ("" = every task); unknown names throw LowerError.
  std::string task;
  // Called after each pass with its name and the IR so far (for
  // --dump-after); may be empty.
  std::function<void(std::string_view pass, const ir::Program&)> after_pass;
  // Stop after this pass ("" = run all).
  std::string stop_after;
};

// A request that cannot be met: an unknown task or pass, a compilation that
// is unchecked, has errors or no robot. `loc` is the place in the task file
// when the problem has one; what() is "file:line:col: error: message" then,
// else the message.
class LowerError : public std::runtime_error {
 public:
  explicit LowerError(const std::string& message, ir::SourceLoc loc = {});
  const ir::SourceLoc& loc() const { return loc_; }
  const std::string& message() const { return message_; }

 private:
  std::string message_;
  ir::SourceLoc loc_;
};

// An impossible state: something the checks guarantee (sizes, names, words)
// does not hold, or the lowered IR is invalid. A bug in natmo, not in the
// task file; the CLI reports it as an internal error.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

// Lowers `compilation`, which must be checked and free of errors.
ir::Program lower(const Compilation& compilation,
                  const LowerOptions& options = {});

// The IR text after pass `pass` (for `--dump-after`); throws LowerError
// naming the passes when `pass` is not one.
std::string dump_after(const Compilation& compilation, const std::string& pass,
                       const std::string& task = "");

}  // namespace natmo::compiler
