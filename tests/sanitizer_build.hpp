// Whether this translation unit is built with AddressSanitizer (GCC defines
// __SANITIZE_ADDRESS__, clang has the feature test), and its allocation hook,
// which every malloc and operator new of the sanitizer's allocator runs.
// Declared here: GCC does not ship <sanitizer/allocator_interface.h>.
#pragma once

#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define NATMO_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define NATMO_ADDRESS_SANITIZER 1
#endif
#endif

#if defined(NATMO_ADDRESS_SANITIZER)
extern "C" int __sanitizer_install_malloc_and_free_hooks(
    void (*malloc_hook)(const volatile void*, std::size_t),
    void (*free_hook)(const volatile void*));
#endif
