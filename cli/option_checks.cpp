#include "option_checks.hpp"

#include "command.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <system_error>

namespace natmo::cli {

namespace {

// The whole of `text` as a double (nan and inf included, to be refused).
std::optional<double> read_double(const std::string& text) {
  double value = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  const auto [end, ec] = std::from_chars(first, last, value);
  if (end != last || first == last) return std::nullopt;
  if (ec == std::errc::result_out_of_range) {
    // Too large: report it as the infinite number it would become.
    return std::numeric_limits<double>::infinity();
  }
  if (ec != std::errc()) return std::nullopt;
  return value;
}

}  // namespace

CLI::Validator number_in(double lower, double upper, bool open_lower,
                         const std::string& unit) {
  const std::string range = fmt::format(
      "{}{}, {}{}", open_lower ? "(" : "[", lower,
      std::isinf(upper) ? std::string("inf)") : fmt::format("{}]", upper),
      unit.empty() ? std::string() : " " + unit);
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::optional<double> value = read_double(text);
        if (!value) return fmt::format("'{}' is not a number", text);
        const bool inside = std::isfinite(*value) &&
                            (open_lower ? *value > lower : *value >= lower) &&
                            *value <= upper;
        if (!inside) return fmt::format("{} is not in {}", text, range);
        return "";
      },
      "NUMBER in " + range);
}

CLI::Validator duration_range() {
  return number_in(0.0, kMaxDuration, /*open_lower=*/true, "s");
}

CLI::Validator positive(const std::string& unit) {
  return number_in(0.0, std::numeric_limits<double>::infinity(),
                   /*open_lower=*/true, unit);
}

CLI::Validator non_negative(const std::string& unit) {
  return number_in(0.0, std::numeric_limits<double>::infinity(),
                   /*open_lower=*/false, unit);
}

CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const std::optional<double> value = read_double(text);
        if (!value) return fmt::format("'{}' is not a number", text);
        if (!std::isfinite(*value))
          return fmt::format("{} is not a finite number", text);
        return "";
      },
      "NUMBER");
}

CLI::Validator seed_range() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const auto [end, ec] =
            std::from_chars(text.data(), text.data() + text.size(), value);
        if (text.empty() || ec != std::errc() ||
            end != text.data() + text.size()) {
          return fmt::format(
              "'{}' is not a whole number from 0 to 18446744073709551615",
              text);
        }
        return "";
      },
      "0..18446744073709551615");
}

CLI::Validator whole_number_in(long lower, long upper) {
  return CLI::Validator(
      [lower, upper](std::string& text) -> std::string {
        long value = 0;
        const auto [end, ec] =
            std::from_chars(text.data(), text.data() + text.size(), value);
        if (text.empty() || ec != std::errc() ||
            end != text.data() + text.size() || value < lower ||
            value > upper) {
          return fmt::format("'{}' is not a whole number from {} to {}", text,
                             lower, upper);
        }
        return "";
      },
      fmt::format("{}..{}", lower, upper));
}

ir::LimitAction limit_action_option(const std::string& text) {
  const std::optional<ir::LimitAction> action =
      parse_enum<ir::LimitAction>(text);
  if (!action) {
    throw UsageError(
        fmt::format("--limits: '{}' is not one of stop, report, govern", text));
  }
  return *action;
}

}  // namespace natmo::cli
