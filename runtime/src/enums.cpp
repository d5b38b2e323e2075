// The runtime's own enums, from their lists in natmo/runtime/enums/*.def.
#include "natmo/runtime/expectations.hpp"
#include "natmo/runtime/simulation.hpp"

namespace natmo {

namespace {

constexpr detail::EnumEntry<Integrator> kIntegratorEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {Integrator::name, text},
#include "natmo/runtime/enums/integrator.def"
#undef NATMO_ENUM_ENTRY
};

constexpr detail::EnumEntry<Verdict> kVerdictEntries[] = {
#define NATMO_ENUM_ENTRY(name, text) {Verdict::name, text},
#include "natmo/runtime/enums/verdict.def"
#undef NATMO_ENUM_ENTRY
};

}  // namespace

NATMO_DEFINE_ENUM_FUNCTIONS(Integrator, kIntegratorEntries)
NATMO_DEFINE_ENUM_FUNCTIONS(Verdict, kVerdictEntries)

std::optional<Integrator> parse_integrator(std::string_view name) {
  if (name == "semi-implicit-euler" || name == "symplectic-euler")
    return Integrator::kSemiImplicitEuler;
  return parse_enum<Integrator>(name);
}

}  // namespace natmo
