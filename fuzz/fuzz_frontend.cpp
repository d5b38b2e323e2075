// The fuzz target of the front end: any bytes go through lex, parse, check
// and format; none may crash, hang or trip the sanitizers. The input is
// loaded as a file of fuzz/fixtures, so that its strings reach imports,
// URDF robots and scene files there (fixtures/README.md); built-in robots
// are loaded and checked too.
// Built two ways: with libFuzzer (clang, -DNATMO_BUILD_FUZZ=ON: fuzz_frontend
// CORPUS -dict=fuzz/natmo.dict), and as the seeded smoke run of the test
// suite (fuzz_smoke.cpp, any compiler).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "natmo/compiler/driver.hpp"
#include "natmo/compiler/formatter.hpp"
#include "natmo/compiler/parser.hpp"
#include "natmo/compiler/sema.hpp"

namespace {

// Strings name files relative to the input's folder. Only the fixtures'
// folder itself: no '/' (nor '\'), and no name starting with '.'.
bool names_only_fixtures(std::string_view text) {
  std::size_t open = text.find('"');
  while (open != std::string_view::npos) {
    std::size_t close = text.find('"', open + 1);
    if (close == std::string_view::npos) close = text.size();
    const std::string_view name = text.substr(open + 1, close - open - 1);
    if (name.find_first_of("/\\") != std::string_view::npos ||
        (!name.empty() && name.front() == '.')) {
      return false;
    }
    if (close == text.size()) return true;
    open = text.find('"', close + 1);
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (!names_only_fixtures(text)) return 0;
  const std::string name = NATMO_FUZZ_FIXTURES "/fuzz.natmo";
  auto c = natmo::compiler::load_string(name, text);
  natmo::compiler::check_if_parsed(*c);
  (void)c->diags.render();
  if (!c->files.empty()) {
    const std::string formatted =
        natmo::compiler::format(c->files[0], c->sources);
    // What parses must format to text that parses again.
    if (!c->diags.has_errors()) {
      auto again = natmo::compiler::load_string(name, formatted);
      if (again->diags.has_errors()) __builtin_trap();
    }
  }
  return 0;
}
