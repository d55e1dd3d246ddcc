// core/math/angles.h: plain angle arithmetic in radians.
//
// Thread safety: pure functions.
#pragma once

#include <cmath>
#include <numbers>

namespace pb {

// `a` wrapped to (-pi, pi]. Cheap for angles already in range (the common
// case in the solvers' inner loops): no remainder() then.
inline double WrapPi(double a) {
  constexpr double kPi = std::numbers::pi;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  if (a > -kPi && a <= kPi) return a;
  a = std::remainder(a, kTwoPi);
  return a <= -kPi ? a + kTwoPi : a;
}

}  // namespace pb
