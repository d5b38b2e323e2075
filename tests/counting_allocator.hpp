// Counting replacements of the global allocation functions, for the
// no-allocation tests: while g_counting is set, every operator new and (on
// glibc, where Eigen allocates with malloc) every malloc/calloc/realloc adds
// one to g_allocations. The definitions replace the process-wide ones, so
// include this header in exactly one translation unit of a test executable
// that has no other tests.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

#include "sanitizer_build.hpp"

namespace counting_allocator {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

void count() {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
}
}  // namespace counting_allocator

using counting_allocator::g_allocations;
using counting_allocator::g_counting;

// Under AddressSanitizer the allocator is the sanitizer's: replacing malloc
// would bypass it (and crash its start-up), so the count comes from its
// allocation hook.
#if defined(NATMO_ADDRESS_SANITIZER)
namespace counting_allocator {
inline void on_allocate(const volatile void*, std::size_t) { count(); }
inline void on_free(const volatile void*) {}
const int g_hook_installed =
    __sanitizer_install_malloc_and_free_hooks(on_allocate, on_free);
}  // namespace counting_allocator
#else

#if defined(__GLIBC__)
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) noexcept {
  counting_allocator::count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  counting_allocator::count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  counting_allocator::count();
  return __libc_realloc(p, size);
}
}  // extern "C"
#endif

// operator new goes through malloc (counted there on glibc, here elsewhere).
// GCC flags free() inside a replaced operator delete as a mismatched pair
// once they are inlined together; here the pair is malloc/free by design.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
#if !defined(__GLIBC__)
  counting_allocator::count();
#endif
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif  // NATMO_ADDRESS_SANITIZER
