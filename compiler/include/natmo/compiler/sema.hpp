// The semantic checks (src/sema/): resolve frames and names, and check
// sizes, units, limits and gains against the robot model, before lowering.
// Each problem is a diagnostic (diagnostic_kind.def); checking goes on after
// an error so that independent mistakes each report.
#pragma once

#include <string>
#include <vector>

#include "natmo/compiler/compilation.hpp"

namespace natmo::compiler {

// Checks every file of `compilation` and fills its resolved fields. The
// driver's resolve step (resolve_inputs) must have run: it loads the robot
// and scene files; check() throws std::logic_error otherwise.
void check(Compilation& compilation);

// The planners `on stall replan with NAME` accepts are the words of
// ir::Planner (enum_names<ir::Planner>()).
// The classes `expect stalled as CLASS` accepts (StallClass names).
const std::vector<std::string>& known_stall_classes();
// The statuses `expect status S` accepts (RunStatus names).
const std::vector<std::string>& known_run_statuses();
const std::vector<std::string>& known_sequence_outcomes();
// The functions a potential may call, with their argument counts.
struct FunctionInfo {
  std::string name;
  int arity;
};
const std::vector<FunctionInfo>& known_functions();

}  // namespace natmo::compiler
