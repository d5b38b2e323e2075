// The value checks of numeric options, one set for every subcommand: CLI11
// runs them while parsing, so a bad value exits 2 with a message that names
// the option and the valid range (e.g. "--dt: 0 is not in [1e-09, 1] s").
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "natmo/ir/ir.hpp"
#include "natmo/ir/limits.hpp"

namespace natmo::cli {

// The longest simulated time any command accepts, in seconds.
inline constexpr double kMaxDuration = kMaxSimulatedTime;
inline constexpr double kMinStep = 1e-9;  // s, the smallest --dt

// A finite number in [lower, upper] (or (lower, upper] when `open_lower`;
// an infinite upper means no bound), `unit` appended to the range in the
// message ("" for none).
CLI::Validator number_in(double lower, double upper, bool open_lower,
                         const std::string& unit);

// A positive duration up to kMaxDuration.
CLI::Validator duration_range();
// A finite number > 0, with its unit.
CLI::Validator positive(const std::string& unit);
// A finite number >= 0, with its unit.
CLI::Validator non_negative(const std::string& unit);
// A finite number, any sign (one item of a list like --payload).
CLI::Validator finite_number();
// A whole number from 0 to 2^64 - 1, as CLI11 would otherwise wrap -1.
CLI::Validator seed_range();
// A whole number in [lower, upper] (a count: --planner-budget).
CLI::Validator whole_number_in(long lower, long upper);

// The value of --limits (stop, report, govern); throws UsageError naming
// the choices.
ir::LimitAction limit_action_option(const std::string& text);

// The largest --planner-budget, in state checks.
inline constexpr long kMaxPlannerBudget = 1000000000000L;

}  // namespace natmo::cli
