// The enums that cross a boundary between the compiler, the runtime, the
// planner and the reports, each declared once from its list in
// natmo/ir/enums/*.def (see natmo/ir/enum_list.hpp for what each list gives).
#pragma once

#include "natmo/ir/enum_list.hpp"

namespace natmo::ir {

// How a run ended.
enum class RunStatus {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/run_status.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(RunStatus)
// The statuses only a task with `on stall replan` can end with.
bool is_replanning_outcome(RunStatus status);

// What holds an arm at rest short of its goal.
enum class StallClass {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/stall_class.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(StallClass)

// The planners of `on stall replan with NAME`.
enum class Planner {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/planner.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(Planner)

// How one planning request ended.
enum class PlanStatus {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/plan_status.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(PlanStatus)

// How the arm left a replanned path.
enum class ReplanOutcome {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/replan_outcome.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(ReplanOutcome)

// The key of a finding of the stability analysis.
enum class FindingId {
#define NATMO_ENUM_ENTRY(name, text) name,
#include "natmo/ir/enums/finding_id.def"
#undef NATMO_ENUM_ENTRY
};
NATMO_DECLARE_ENUM_FUNCTIONS(FindingId)

}  // namespace natmo::ir
