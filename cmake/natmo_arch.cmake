# NATMO_ARCH: the instruction set natmo is compiled for.
#   auto (default): x86-64-v3 (AVX2, FMA, BMI2) when the configuring machine
#                   runs AVX2 + FMA code, else none;
#   none:           the compiler's default target (portable x86-64);
#   anything else:  passed as -march=<value> (e.g. x86-64-v3, native).
# Eigen's alignment is fixed at 16 bytes for every setting, so that Eigen types
# and their heap blocks are the same (ABI) in natmo, its consumers and the
# Debian libraries built for SSE2 (FCL, KDL): with AVX and Eigen's defaults
# they disagree and crash.
#   EIGEN_MAX_ALIGN_BYTES=16: the layout of fixed-size types (Vector4d, ...);
#   EIGEN_MALLOC_ALREADY_ALIGNED=1: dynamic-size heap blocks come from plain
#     malloc/free (16-byte aligned on 64-bit glibc) as in an SSE2 build;
#     without it an AVX build over-aligns them by hand (the original pointer
#     stored before the block), and freeing a block that the other side
#     allocated (a KDL::JntArray's, say) corrupts the heap.
set(NATMO_ARCH "auto" CACHE STRING
    "Instruction set: auto (x86-64-v3 if AVX2+FMA run here), none, or a -march value")

set(NATMO_ARCH_FLAGS "")
if(NATMO_ARCH STREQUAL "auto")
  include(CheckCXXSourceRuns)
  include(CMakePushCheckState)
  cmake_push_check_state(RESET)
  set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
  set(CMAKE_REQUIRED_QUIET ON)
  check_cxx_source_runs([=[
    int main() {
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                     __builtin_cpu_supports("bmi2") ? 0 : 1;
    }
  ]=] NATMO_HAVE_X86_64_V3)
  cmake_pop_check_state()
  if(NATMO_HAVE_X86_64_V3)
    set(NATMO_ARCH_FLAGS "-march=x86-64-v3")
  endif()
elseif(NOT NATMO_ARCH STREQUAL "none")
  set(NATMO_ARCH_FLAGS "-march=${NATMO_ARCH}")
endif()

if(NATMO_ARCH_FLAGS)
  add_compile_options(${NATMO_ARCH_FLAGS})
endif()
set(NATMO_EIGEN_ABI_DEFINITIONS EIGEN_MAX_ALIGN_BYTES=16
    EIGEN_MALLOC_ALREADY_ALIGNED=1)
add_compile_definitions(${NATMO_EIGEN_ABI_DEFINITIONS})
message(STATUS "natmo: NATMO_ARCH=${NATMO_ARCH}: '${NATMO_ARCH_FLAGS}', "
               "Eigen: ${NATMO_EIGEN_ABI_DEFINITIONS}")
