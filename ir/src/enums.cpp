#include "natmo/ir/enums.hpp"

namespace natmo::ir {

namespace {

constexpr detail::EnumEntry<RunStatus> kRunStatusEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {RunStatus::name, text},
#include "natmo/ir/enums/run_status.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<StallClass> kStallClassEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {StallClass::name, text},
#include "natmo/ir/enums/stall_class.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<Planner> kPlannerEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {Planner::name, text},
#include "natmo/ir/enums/planner.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<PlanStatus> kPlanStatusEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {PlanStatus::name, text},
#include "natmo/ir/enums/plan_status.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<ReplanOutcome> kReplanOutcomeEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {ReplanOutcome::name, text},
#include "natmo/ir/enums/replan_outcome.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<FindingId> kFindingIdEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {FindingId::name, text},
#include "natmo/ir/enums/finding_id.def"
#undef NATMO_ENUM_ENTRY
};

}  // namespace

NATMO_DEFINE_ENUM_FUNCTIONS(RunStatus, kRunStatusEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(StallClass, kStallClassEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(Planner, kPlannerEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(PlanStatus, kPlanStatusEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(ReplanOutcome, kReplanOutcomeEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(FindingId, kFindingIdEntries)

bool is_replanning_outcome(RunStatus status) {
  switch (status) {
    case RunStatus::kFailed:
    case RunStatus::kPlannerTimeout:
    case RunStatus::kNoIkSolution:
    case RunStatus::kStartInCollision:
      return true;
    case RunStatus::kConverged:
    case RunStatus::kStalled:
    case RunStatus::kCollided:
    case RunStatus::kTimeout:
    case RunStatus::kDiverged:
    case RunStatus::kInterrupted:
    case RunStatus::kLimitExceeded:
      return false;
  }
  return false;
}

}  // namespace natmo::ir
