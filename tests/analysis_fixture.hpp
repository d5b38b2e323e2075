// The stability analysis as the natmo command runs it: with the runtime's
// evaluator of the potential (cli/main.cpp installs the same).
#pragma once

#include "natmo/compiler/analysis.hpp"
#include "natmo/compiler/driver.hpp"
#include "natmo/runtime/potentials.hpp"

namespace natmo_test {

inline natmo::compiler::AnalysisOptions analysis_options() {
  natmo::compiler::AnalysisOptions options;
  options.task_potential = natmo::evaluate_task_potential;
  return options;
}

// Makes `check --explain` (compiler::explain_hook) analyse as natmo does.
inline void install_explain_hook() {
  natmo::compiler::explain_hook() = [](const natmo::compiler::Compilation& c) {
    return natmo::compiler::explain(c, analysis_options());
  };
}

}  // namespace natmo_test
