// `expect` statements and their random-start sampling.
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>

#include "sema/checker.hpp"

namespace natmo::compiler::sema {

// One word of `words` (a stall class, a run status), else an error with
// the list and a "did you mean".
void Checker::known_word(const ast::Name& word,
                         const std::vector<std::string>& words, DK unknown) {
  if (std::find(words.begin(), words.end(), word.text) != words.end()) return;
  d_.report(unknown, word.range, word.text, join(words));
  did_you_mean(word, words);
}

void Checker::check_expect(const ast::Expect& e, const std::string& task,
                           bool has_replan, bool has_adaptive) {
  using Kind = ast::Expect::Kind;
  const std::string label =
      fmt::format("`expect {}`", e.kind == Kind::kConverged ? "converged"
                                 : e.kind == Kind::kEnergyNonincreasing
                                     ? "energy nonincreasing"
                                 : e.kind == Kind::kFinalQNear ? "final q near"
                                 : e.kind == Kind::kEstimate   ? "estimate"
                                 : e.kind == Kind::kTube       ? "tube"
                                                               : "max torque");
  switch (e.kind) {
    case Kind::kConverged:
      if (e.within && quantity_ok(*e.within, Dimension::kTime,
                                  "the time limit of `expect converged`")) {
        time_limit(*e.within, "the time limit of `expect converged`");
      }
      // A length bounds point goals, an angle joint and orientation goals;
      // the SI number applies to each goal in its own unit.
      for (const auto* tolerance : {&e.tolerance, &e.second_tolerance}) {
        if (*tolerance &&
            ((*tolerance)->dimension() == Dimension::kAngle ||
             quantity_ok(**tolerance, Dimension::kLength,
                         "the tolerance of `expect converged`"))) {
          positive(**tolerance, "the tolerance of `expect converged`");
        }
      }
      break;
    case Kind::kNoCollision:
      break;
    case Kind::kStalled:
      if (e.word) {
        known_word(*e.word, known_stall_classes(), DK::kUnknownStallClass);
      }
      break;
    case Kind::kEnergyNonincreasing:
      if (e.tolerance && quantity_ok(*e.tolerance, Dimension::kEnergy,
                                     "the tolerance of " + label)) {
        positive(*e.tolerance, "the tolerance of " + label);
      }
      break;
    case Kind::kReplans: {
      const std::string what = "the number of replans";
      if (quantity_ok(*e.bound, Dimension::kNone, what) &&
          whole(*e.bound, what) && e.bound->value < 0) {
        d_.report(DK::kNegative, e.bound->range, what, show(*e.bound));
      }
      if (!has_replan) {
        d_.report(DK::kExpectWithoutReplan, e.range,
                  c_.sources.statement_text(e.range), "is always met", task);
      }
      break;
    }
    case Kind::kStatus: {
      known_word(*e.word, known_run_statuses(), DK::kUnknownRunStatus);
      const std::optional<ir::RunStatus> status =
          parse_enum<ir::RunStatus>(e.word->text);
      if (!has_replan && status && ir::is_replanning_outcome(*status)) {
        d_.report(DK::kExpectWithoutReplan, e.range,
                  c_.sources.statement_text(e.range), "can never hold", task);
      }
      break;
    }
    case Kind::kFinalQNear: {
      joint_vector(*e.q, label);
      bool all_prismatic = true;
      for (const Joint& joint : c_.arm->joints) {
        all_prismatic = all_prismatic && joint.type == JointType::kPrismatic;
      }
      const std::string what = "the tolerance of " + label;
      if (quantity_ok(*e.tolerance,
                      all_prismatic ? Dimension::kLength : Dimension::kAngle,
                      what)) {
        positive(*e.tolerance, what);
      }
      break;
    }
    case Kind::kWithinLimits:
      break;
    case Kind::kTube: {
      const std::string what = "the bound of " + label;
      if (quantity_ok(*e.bound, Dimension::kLength, what))
        positive(*e.bound, what);
      break;
    }
    case Kind::kOutcome:
      known_word(*e.word, known_sequence_outcomes(), DK::kUnknownOutcome);
      break;
    case Kind::kEstimate: {
      const std::string what = "the tolerance of " + label;
      if (quantity_ok(*e.tolerance, Dimension::kNone, what))
        positive(*e.tolerance, what);
      if (!has_adaptive) {
        d_.report(DK::kEstimateWithoutAdaptive, e.range,
                  c_.sources.statement_text(e.range), task);
      }
      break;
    }
    case Kind::kMaxTorque: {
      const ast::Quantity& bound = *e.bound;
      const std::string what = "the bound of " + label;
      const Dimension dim = bound.dimension();
      if (dim != Dimension::kNone && dim != Dimension::kTorque &&
          dim != Dimension::kForce) {
        d_.report(DK::kUnitMismatch, bound.range, what,
                  "a torque (Nm) or a force (N)", show(bound),
                  ast::dimension_name(dim));
      } else {
        positive(bound, what);
      }
      break;
    }
  }
  if (e.sampling) check_sampling(*e.sampling);
}

// A point goal's tolerance is a length; a joint goal's an angle (a length
// when every joint is prismatic) and an orientation goal's an angle. A bare
// number is SI in each goal's own unit. A tolerance with a unit must not be
// read in another one (1 deg as 17.45 mm): a task with goals of both units
// gives both, `tolerance 5 mm, 1 deg`.
void Checker::check_goal_tolerances(const TaskContext& t,
                                    const ast::Expect& e) {
  if (!e.tolerance) return;
  const auto kind_of = [](Dimension dim) {
    return dim == Dimension::kAngle    ? "an angle"
           : dim == Dimension::kLength ? "a length"
                                       : "a plain number";
  };
  const auto fits = [](Dimension dim) {
    return dim == Dimension::kNone || dim == Dimension::kAngle ||
           dim == Dimension::kLength;
  };
  const Dimension first = e.tolerance->dimension();
  if (e.second_tolerance) {
    const Dimension second = e.second_tolerance->dimension();
    const bool pair = first != second && first != Dimension::kNone &&
                      second != Dimension::kNone;
    // Other units are reported by check_expect.
    if (!pair && fits(first) && fits(second)) {
      d_.report(DK::kTolerancePairUnits, e.second_tolerance->range,
                show(*e.tolerance), kind_of(first), show(*e.second_tolerance),
                kind_of(second));
    }
    return;
  }
  if (first != Dimension::kAngle && first != Dimension::kLength) return;
  bool all_prismatic = c_.arm != nullptr && !c_.arm->joints.empty();
  if (c_.arm != nullptr) {
    for (const Joint& joint : c_.arm->joints) {
      all_prismatic = all_prismatic && joint.type == JointType::kPrismatic;
    }
  }
  const Dimension joint_dim =
      all_prismatic ? Dimension::kLength : Dimension::kAngle;
  const auto mismatch = [&](const ast::SourceRange& goal, Dimension needs) {
    if (needs == first) return false;
    const std::string example =
        first == Dimension::kAngle
            ? fmt::format("1 mm, {}", show(*e.tolerance))
            : fmt::format("{}, 1 deg", show(*e.tolerance));
    d_.report(DK::kToleranceUnitForGoal, e.tolerance->range, kind_of(first),
              show(*e.tolerance), c_.sources.statement_text(goal),
              kind_of(needs), example);
    return true;
  };
  for (const ast::PointGoal* goal : t.task.find_all<ast::PointGoal>()) {
    if (mismatch(goal->range, Dimension::kLength)) return;
  }
  for (const ast::JointGoal* goal : t.task.find_all<ast::JointGoal>()) {
    if (mismatch(goal->range, joint_dim)) return;
  }
  for (const ast::Orient* goal : t.task.find_all<ast::Orient>()) {
    if (mismatch(goal->range, Dimension::kAngle)) return;
  }
  for (const ast::Follow* goal : t.task.find_all<ast::Follow>()) {
    if (mismatch(goal->range, Dimension::kLength)) return;
  }
}

void Checker::check_sampling(const ast::Sampling& sampling) {
  const std::string what = "the number of random starts";
  if (quantity_ok(sampling.count, Dimension::kNone, what) &&
      positive(sampling.count, what)) {
    whole(sampling.count, what);
  }
  const ast::Quantity& seed = sampling.seed;
  std::uint64_t value = 0;
  const char* first = seed.text.data();
  const char* last = first + seed.text.size();
  const auto [end, error] = std::from_chars(first, last, value);
  if (seed.unit != ast::Unit::kNone || seed.text.empty() ||
      !std::isdigit(static_cast<unsigned char>(seed.text[0])) ||
      error != std::errc() || end != last) {
    d_.report(DK::kInvalidSeed, seed.range, show(seed));
  }
}

}  // namespace natmo::compiler::sema
