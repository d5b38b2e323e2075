// CollisionChecker::valid() and first_contact() do not allocate after
// construction (the planner calls them thousands of times per plan). Global
// operator new and (on glibc) malloc are replaced by counting versions, so
// this test has its own executable.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>
#include <random>

#include "natmo/runtime/planning.hpp"
#include "natmo/runtime/robots.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

void count() {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}
}  // namespace

#if defined(__GLIBC__)
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) noexcept {
  count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  count();
  return __libc_realloc(p, size);
}
}  // extern "C"
#endif

// operator new goes through malloc (counted there on glibc, here elsewhere).
void* operator new(std::size_t size) {
#if !defined(__GLIBC__)
  count();
#endif
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

TEST_CASE("valid() and first_contact() do not allocate") {
  const natmo::ArmModel model = natmo::builtin_robot("panda");
  std::vector<natmo::Solid> objects = {
      natmo::Solid::sphere({0.45, 0.2, 0.5}, 0.12),
      natmo::Solid::box(
          Eigen::Isometry3d(Eigen::Translation3d(0.5, -0.4, 0.15)),
          {0.4, 0.3, 0.3}),
      natmo::Solid::sphere({0.0, 0.0, 1.2}, 0.2)};
  natmo::CollisionChecker checker(model, objects, {.margin = 0.01});
  // The states first: generating them allocates.
  std::mt19937 rng(5);
  std::vector<Eigen::VectorXd> states;
  for (int k = 0; k < 500; ++k) {
    Eigen::VectorXd q(model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      std::uniform_real_distribution<double> u(model.joints[i].lower,
                                               model.joints[i].upper);
      q[i] = u(rng);
    }
    states.push_back(q);
  }
  int valid = 0, contacts = 0;
  g_allocations = 0;
  g_counting = true;
  for (const Eigen::VectorXd& q : states) {
    valid += checker.valid(q) ? 1 : 0;
    contacts += checker.first_contact(q).kind != natmo::Contact::Kind::kNone;
  }
  g_counting = false;
  const long during = g_allocations.load();
  // The counter counts: a vector of states allocates.
  g_allocations = 0;
  g_counting = true;
  std::vector<Eigen::VectorXd> copy = states;
  g_counting = false;
  CHECK(g_allocations.load() > 0);
  CHECK(during == 0);
  CHECK(valid > 0);
  CHECK(contacts > 0);
  CHECK(valid + contacts == 500);
}
