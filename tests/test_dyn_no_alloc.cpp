// After ArmData is built, no kinematics or dynamics algorithm may allocate:
// the global operator new/delete are replaced here by counting versions that
// count while `g_counting` is set. Eigen allocates with std::malloc, not
// operator new, so on glibc malloc/calloc/realloc are counted too.
#include <catch2/catch.hpp>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <random>
#include <string>

#include "natmo/model/dynamics.hpp"
#include "natmo/model/kinematics.hpp"
#include "natmo/model/robots.hpp"
#include "sanitizer_build.hpp"
#include "test_dyn_models.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};         // operator new
std::atomic<long> g_malloc_allocations{0};  // malloc family (Eigen)

#if !defined(NATMO_ADDRESS_SANITIZER)
void* counted_allocate(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
  // Not through malloc() while counting, so that one new counts once.
  const bool counting = g_counting.exchange(false);
  void* p = std::malloc(size == 0 ? 1 : size);
  g_counting = counting;
  if (p) return p;
  throw std::bad_alloc();
}

void* counted_allocate_aligned(std::size_t size, std::align_val_t alignment) {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
  const std::size_t align = static_cast<std::size_t>(alignment);
  const std::size_t rounded = (size + align - 1) / align * align;
  const bool counting = g_counting.exchange(false);
  void* p = std::aligned_alloc(align, rounded == 0 ? align : rounded);
  g_counting = counting;
  if (p) return p;
  throw std::bad_alloc();
}
#endif
}  // namespace

#if defined(NATMO_ADDRESS_SANITIZER)
// The sanitizer's allocator runs one hook for malloc and operator new alike:
// every allocation counts in both.
namespace {
void on_allocate(const volatile void*, std::size_t) {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    g_malloc_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}
void on_free(const volatile void*) {}
const int g_hook_installed =
    __sanitizer_install_malloc_and_free_hooks(on_allocate, on_free);
}  // namespace
constexpr bool kCountsMalloc = true;
#else
#if defined(__GLIBC__)
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);

void* malloc(std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_malloc_allocations.fetch_add(1, std::memory_order_relaxed);
  }
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_malloc_allocations.fetch_add(1, std::memory_order_relaxed);
  }
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_malloc_allocations.fetch_add(1, std::memory_order_relaxed);
  }
  return __libc_realloc(p, size);
}
}  // extern "C"
constexpr bool kCountsMalloc = true;
#else
constexpr bool kCountsMalloc = false;
#endif

void* operator new(std::size_t size) { return counted_allocate(size); }
void* operator new[](std::size_t size) { return counted_allocate(size); }
void* operator new(std::size_t size, std::align_val_t alignment) {
  return counted_allocate_aligned(size, alignment);
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  return counted_allocate_aligned(size, alignment);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
#endif  // NATMO_ADDRESS_SANITIZER

namespace {

struct Allocations {
  long new_calls = 0;
  long malloc_calls = 0;
};

// Runs every algorithm once on a prepared state; returns the allocations.
Allocations allocations_of_all_algorithms(
    const natmo::ArmModel& model, natmo::ArmData& data,
    const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
    const Eigen::VectorXd& qdd, const Eigen::VectorXd& tau,
    Eigen::MatrixXd& jacobian6, Eigen::MatrixXd& jacobian3) {
  g_allocations = 0;
  g_malloc_allocations = 0;
  g_counting = true;
  double sink = 0.0;
  natmo::forward_kinematics(model, data, q);
  const Eigen::Isometry3d tip = natmo::frame_pose(model, data, model.tip_frame);
  sink += tip.translation().x();
  natmo::frame_jacobian(model, data, model.tip_frame, jacobian6);
  natmo::point_jacobian(model, data, model.dof() - 1,
                        Eigen::Vector3d(0.1, 0.2, 0.3), jacobian3);
  natmo::frame_jacobian(model, data, model.tip_frame, data.jacobian);
  sink += natmo::rnea(model, data, q, qd, qdd)[0];
  sink += natmo::gravity(model, data, q)[0];
  sink += natmo::coriolis(model, data, q, qd)[0];
  sink += natmo::nonlinear_effects(model, data, q, qd)[0];
  sink += natmo::mass_matrix(model, data, q)(0, 0);
  sink += natmo::forward_dynamics(model, data, q, qd, tau)[0];
  sink += natmo::forward_dynamics_aba(model, data, q, qd, tau)[0];
  sink += natmo::forward_dynamics_crba(model, data, q, qd, tau)[0];
  sink += natmo::kinetic_energy(model, data, q, qd);
  sink += natmo::gravity_potential(model, data, q);
  g_counting = false;
  INFO("sink " << sink);
  CHECK(std::isfinite(sink));
  return {g_allocations.load(), g_malloc_allocations.load()};
}

}  // namespace

TEST_CASE("the counting allocators see allocations", "[no_alloc]") {
  // Guards the test itself: a std::string and an Eigen vector of a runtime
  // size must be counted.
  g_allocations = 0;
  g_malloc_allocations = 0;
  g_counting = true;
  std::string text(100 + g_allocations.load(), 'x');
  Eigen::VectorXd v(static_cast<Eigen::Index>(17 + g_allocations.load()));
  v.setZero();
  g_counting = false;
  CHECK(g_allocations.load() >= 1);
  CHECK(text.size() >= 100);
  if (kCountsMalloc) CHECK(g_malloc_allocations.load() >= 1);
}

TEST_CASE("no algorithm allocates after ArmData is built", "[no_alloc]") {
  std::vector<std::pair<std::string, natmo::ArmModel>> models;
  models.emplace_back("random 7-dof", natmo::testing::random_arm(51));
  for (const std::string& name : natmo::builtin_robot_names()) {
    models.emplace_back(name, natmo::builtin_robot(name));
  }
  std::mt19937 rng(52);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  for (auto& [name, model] : models) {
    INFO(name);
    natmo::ArmData data(model);
    const int n = model.dof();
    Eigen::VectorXd q(n), qd(n), qdd(n), tau(n);
    for (int i = 0; i < n; ++i) {
      q[i] = uniform(rng);
      qd[i] = uniform(rng);
      qdd[i] = uniform(rng);
      tau[i] = 10.0 * uniform(rng);
    }
    Eigen::MatrixXd jacobian6(6, n), jacobian3(3, n);
    // Twice: the first call must not allocate either (nothing is lazy).
    for (int round = 0; round < 2; ++round) {
      const Allocations counted = allocations_of_all_algorithms(
          model, data, q, qd, qdd, tau, jacobian6, jacobian3);
      CHECK(counted.new_calls == 0);
      CHECK(counted.malloc_calls == 0);
    }
  }
}
