// Bounds that several layers check against, stated once.
#pragma once

namespace natmo {

// The longest simulated time, in seconds (about 11.6 days): a task's time
// limits and --duration. With the smallest step (1e-9 s) the step count
// stays far inside a 64-bit integer; 1e19 s or 1e300 s would overflow it.
inline constexpr double kMaxSimulatedTime = 1e6;

}  // namespace natmo
