// Enums declared once, in a .def list (natmo/ir/enums/*.def and the like):
// each entry
//   NATMO_ENUM_ENTRY(kName, "name")
// gives the enumerator and the word that the language, the IR text and JSON,
// the summaries and the reports use for it. From the list come the enum, its
// to_string, its parser (natmo::parse_enum<E>) and its values in order
// (natmo::enum_values<E>); natmo::enum_names<E>() lists the words.
//
// Declaring one (in a header, in any namespace):
//   enum class RunStatus {
//   #define NATMO_ENUM_ENTRY(name, text) name,
//   #include "natmo/ir/enums/run_status.def"
//   #undef NATMO_ENUM_ENTRY
//   };
//   NATMO_DECLARE_ENUM_FUNCTIONS(RunStatus)
// and defining its functions (in one .cpp, in the same namespace):
//   constexpr detail::EnumEntry<RunStatus> kRunStatusEntries[] = {
//   #define NATMO_ENUM_ENTRY(name, text) {RunStatus::name, text},
//   #include "natmo/ir/enums/run_status.def"
//   #undef NATMO_ENUM_ENTRY
//   };
//   NATMO_DEFINE_ENUM_FUNCTIONS(RunStatus, kRunStatusEntries)
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace natmo {

namespace detail {
template <typename E>
struct EnumEntry {
  E value;
  std::string_view text;
};
}  // namespace detail

// The value whose word is `text`, if any.
template <typename E>
std::optional<E> parse_enum(std::string_view text) {
  for (const auto& entry : enum_entries(static_cast<E*>(nullptr)))
    if (entry.text == text) return entry.value;
  return std::nullopt;
}

// Every value, in the list's order.
template <typename E>
std::vector<E> enum_values() {
  std::vector<E> values;
  for (const auto& entry : enum_entries(static_cast<E*>(nullptr)))
    values.push_back(entry.value);
  return values;
}

// The words of every value, in order (for "expected one of ..." messages).
template <typename E>
std::vector<std::string> enum_names() {
  std::vector<std::string> names;
  for (const auto& entry : enum_entries(static_cast<E*>(nullptr)))
    names.emplace_back(entry.text);
  return names;
}

}  // namespace natmo

// The entries (found by argument-dependent lookup) and to_string.
#define NATMO_DECLARE_ENUM_FUNCTIONS(Enum)                               \
  std::span<const ::natmo::detail::EnumEntry<Enum>> enum_entries(Enum*); \
  std::string_view to_string(Enum value);

// `entries` is a constexpr array of detail::EnumEntry<Enum> made from the
// list (#define NATMO_ENUM_ENTRY(name, text) {Enum::name, text},).
#define NATMO_DEFINE_ENUM_FUNCTIONS(Enum, entries)                        \
  std::span<const ::natmo::detail::EnumEntry<Enum>> enum_entries(Enum*) { \
    return entries;                                                       \
  }                                                                       \
  std::string_view to_string(Enum value) {                                \
    for (const auto& entry : entries)                                     \
      if (entry.value == value) return entry.text;                        \
    return "?";                                                           \
  }
