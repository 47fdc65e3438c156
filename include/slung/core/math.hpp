#pragma once
// Units and small helpers shared across slung (header only, constexpr).

#include <numbers>

namespace slung {

/// Degrees to radians and back. x * kRadToDeg can differ in the last bit from
/// x * 180 / pi (one rounding instead of two).
inline constexpr double kDegToRad = std::numbers::pi / 180.0;
inline constexpr double kRadToDeg = 180.0 / std::numbers::pi;

/// Smoothstep x^2 (3 - 2 x): 0 at 0, 1 at 1, zero slope at both ends (blends, x in [0, 1]).
constexpr double smoothstep(double x) { return x * x * (3.0 - 2.0 * x); }

}  // namespace slung
