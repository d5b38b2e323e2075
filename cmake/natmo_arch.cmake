# NATMO_ARCH: the instruction set natmo is compiled for.
#   auto (default): x86-64-v3 (AVX2, FMA, BMI2) when the configuring machine
#                   runs AVX2 + FMA code, else none;
#   none:           the compiler's default target (portable x86-64);
#   anything else:  passed as -march=<value> (e.g. x86-64-v3, native).
# Eigen's alignment is fixed at 16 bytes for every setting, so that the layout
# of Eigen's fixed-size types is the same in natmo, its consumers and the
# Debian libraries built for SSE2 (FCL, KDL): with AVX and Eigen's defaults
# Vector4d, Isometry3d, ... are 32-byte aligned and the layouts disagree.
#   EIGEN_MAX_ALIGN_BYTES=16: the layout of fixed-size types;
#   EIGEN_MALLOC_ALREADY_ALIGNED=0: Eigen aligns its heap blocks itself (the
#     original pointer stored before the block). Its internal buffers (the
#     packed blocks of a product or a solve, heap-allocated above
#     EIGEN_STACK_ALLOCATION_LIMIT) are written with aligned stores of its
#     widest packet, 32 bytes with AVX, which plain malloc (16 bytes on 64-bit
#     glibc) does not give: a 1,000-joint mass matrix crashed. The block format
#     does not depend on the alignment, so natmo and a consumer built for any
#     instruction set free each other's blocks. Libraries built with Eigen's
#     defaults (plain malloc) must not free natmo's blocks nor natmo theirs:
#     FCL and OMPL take and return no dynamic-size Eigen object; KDL, a test
#     dependency, is used through its own functions (tests/kdl_chain.hpp).
# natmo's symbols are hidden (-fvisibility=hidden): an executable exports the
# Eigen functions that it instantiates when a shared library (OMPL, KDL) has
# the same ones, and the library then runs natmo's copy (its heap blocks) next
# to its own inlined code (plain free): OMPL's projections crashed. A
# consumer that links natmo::planning and uses dynamic-size Eigen types
# compiles with -fvisibility=hidden as well.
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
    EIGEN_MALLOC_ALREADY_ALIGNED=0)
add_compile_definitions(${NATMO_EIGEN_ABI_DEFINITIONS})
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
message(STATUS "natmo: NATMO_ARCH=${NATMO_ARCH}: '${NATMO_ARCH_FLAGS}', "
               "Eigen: ${NATMO_EIGEN_ABI_DEFINITIONS}")
