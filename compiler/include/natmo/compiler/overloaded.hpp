// An overload set of lambdas for std::visit over the syntax tree's variants:
//   std::visit(overloaded{[](const ast::Start& s) {...}, ...}, stmt);
// Without a catch-all, a statement kind that no lambda takes fails to
// compile, so a new kind cannot be forgotten.
#pragma once

namespace natmo::compiler {

template <class... Fs>
struct overloaded : Fs... {
  using Fs::operator()...;
};
template <class... Fs>
overloaded(Fs...) -> overloaded<Fs...>;

}  // namespace natmo::compiler
