// Four doubles in one register (AVX) or two (SSE2): GCC/Clang vector
// extensions, portable across NATMO_ARCH. Private to the runtime's sources.
// Three-vectors use lanes 0-2; what lane 3 holds is ignored by every store.
#pragma once

#include <cstring>

namespace natmo::detail {

using Double4 = double __attribute__((vector_size(32)));
using Int4 = long long __attribute__((vector_size(32)));
using Double2 = double __attribute__((vector_size(16)));
using Int2 = long long __attribute__((vector_size(16)));

// Lanes 0-3 from p[0..3] (all four must be readable).
inline Double4 load4(const double* p) {
  Double4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
// Lanes 0-2 from p[0..2], lane 3 zero: a 16-byte and an 8-byte load put
// together in registers (a vector assembled on the stack would be reloaded
// before its parts' stores complete: a store-forwarding stall per call).
// Lane 3 is cleared with a mask, not with an initializer's 0.0: GCC makes
// that a register-to-register vmovq, which valgrind 3.19 cannot decode.
inline Double4 load3(const double* p) {
  Double2 lo;
  std::memcpy(&lo, p, sizeof lo);
  const Double2 z = {p[2], p[2]};
  Int2 z_bits;
  std::memcpy(&z_bits, &z, sizeof z_bits);
  z_bits &= Int2{-1, 0};
  Double2 hi;
  std::memcpy(&hi, &z_bits, sizeof hi);
  return __builtin_shufflevector(lo, hi, 0, 1, 2, 3);
}
// Lanes 0-2 of v, lane 3 zero.
inline Double4 clear_lane3(Double4 v) {
  Int4 bits;
  std::memcpy(&bits, &v, sizeof bits);
  bits &= Int4{-1, -1, -1, 0};
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
// p[3..5], lane 3 zero, with a four-lane load from p + 2 (p[2..5] readable:
// the upper half of a spatial vector, the last column of a 3x3 matrix at
// p = m + 3).
inline Double4 load_upper3(const double* p) {
  const Double4 v = load4(p + 2);
  return clear_lane3(__builtin_shufflevector(v, v, 1, 2, 3, 0));
}
// The columns of a column-major 3x3 matrix (9 doubles), lane 3 zero: four-
// lane loads that stay within the 9 doubles.
inline void load_columns(const double* m, Double4& c0, Double4& c1,
                         Double4& c2) {
  c0 = clear_lane3(load4(m));
  c1 = clear_lane3(load4(m + 3));
  c2 = load_upper3(m + 3);
}
inline void store4(double* p, Double4 v) { std::memcpy(p, &v, sizeof v); }
inline void store3(double* p, Double4 v) {
  p[0] = v[0];
  p[1] = v[1];
  p[2] = v[2];
}
inline Double4 broadcast(double x) { return Double4{x, x, x, x}; }
// The cross product of lanes 0-2 (lane 3 of the result: a3 b3 - a3 b3).
inline Double4 cross(Double4 a, Double4 b) {
  const Double4 a_yzx = __builtin_shufflevector(a, a, 1, 2, 0, 3);
  const Double4 b_yzx = __builtin_shufflevector(b, b, 1, 2, 0, 3);
  const Double4 c = a * b_yzx - a_yzx * b;
  return __builtin_shufflevector(c, c, 1, 2, 0, 3);
}
// a0 b0 + a1 b1 + a2 b2.
inline double dot3(Double4 a, Double4 b) {
  const Double4 p = a * b;
  return p[0] + p[1] + p[2];
}
// v0 + v1 + v2 + v3 (lane 3 is expected to be zero): the two halves added,
// then the pair.
inline double sum4(Double4 v) {
  const Double2 lo = __builtin_shufflevector(v, v, 0, 1);
  const Double2 hi = __builtin_shufflevector(v, v, 2, 3);
  const Double2 s = lo + hi;
  return s[0] + s[1];
}

// (a . v, b . v, c . v) in lanes 0-2 for the columns a, b, c of a matrix:
// its transpose times v. Lane 3 of a, b and c must be 0.
inline Double4 transpose_times(Double4 a, Double4 b, Double4 c, Double4 v) {
  const Double4 pa = a * v, pb = b * v, pc = c * v;
  const Double4 ab = __builtin_shufflevector(pa, pb, 0, 4, 2, 6) +
                     __builtin_shufflevector(pa, pb, 1, 5, 3, 7);
  const Double4 cc = __builtin_shufflevector(pc, pc, 0, 0, 2, 2) +
                     __builtin_shufflevector(pc, pc, 1, 1, 3, 3);
  // ab = (a01, b01, a23, b23), cc = (c01, c01, c23, c23)
  return __builtin_shufflevector(ab, cc, 0, 1, 6, 7) +
         __builtin_shufflevector(ab, cc, 2, 3, 4, 5);
}

}  // namespace natmo::detail
