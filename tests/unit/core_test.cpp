// The shared helpers of include/slung/core: the RK4 step, units and smoothstep.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "slung/core/math.hpp"
#include "slung/core/rk4.hpp"
#include "slung/core/types.hpp"

namespace slung {
namespace {

TEST(Rk4, ExactOnACubic) {
  // x' = 3 t^2 as the autonomous system (x, t)' = (3 t^2, 1): RK4 integrates cubics exactly
  const auto f = [](const Vec2& x) { return Vec2(3.0 * x(1) * x(1), 1.0); };
  Vec2 x(0.0, 0.0);
  for (int i = 0; i < 8; ++i) x = rk4_step(x, 0.25, f);
  EXPECT_NEAR(x(0), 8.0, 1e-12);
  EXPECT_NEAR(x(1), 2.0, 1e-15);
}

TEST(Rk4, FourthOrderOnExponentialGrowth) {
  // x' = x on doubles: halving h divides the error at t = 1 by about 2^4
  const auto error = [](int n) {
    double x = 1.0;
    for (int i = 0; i < n; ++i) x = rk4_step(x, 1.0 / n, [](double y) { return y; });
    return std::abs(x - std::exp(1.0));
  };
  EXPECT_NEAR(error(10) / error(20), 16.0, 0.8);
}

TEST(Rk4, SameBitsAsTheHandWrittenFormula) {
  // the order of operations is part of the contract: each stage x + c k, then
  // x + (h / 6) (((k1 + 2 k2) + 2 k3) + k4)
  const auto f = [](const Vec3& x) { return Vec3(std::sin(x(1)), x(0) * x(2), -x(1)); };
  const Vec3 x(0.3, -1.1, 2.7);
  const double h = 0.013;
  const Vec3 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
  const Vec3 expected = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  const Vec3 got = rk4_step(x, h, f);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(got(i), expected(i));
}

TEST(Rk4, CustomAdvance) {
  // a state type with its own x + c k (here: a struct holding a scalar)
  struct S {
    double v;
  };
  const auto advance = [](const S& s, double k, double c) { return S{s.v + c * k}; };
  S s{1.0};
  for (int i = 0; i < 100; ++i)
    s = rk4_step(
        s, 0.01, [](const S& y) { return -y.v; }, advance);
  EXPECT_NEAR(s.v, std::exp(-1.0), 1e-10);
}

// the 35 deg default tilt limit is the literal it replaced
static_assert(35.0 * kDegToRad == 0.6108652381980153);

TEST(Units, DegreesAndRadians) {
  EXPECT_DOUBLE_EQ(180.0 * kDegToRad, std::numbers::pi);
  EXPECT_DOUBLE_EQ(std::numbers::pi * kRadToDeg, 180.0);
  EXPECT_DOUBLE_EQ(kDegToRad * kRadToDeg, 1.0);
}

TEST(Smoothstep, EndsAndSlopes) {
  static_assert(smoothstep(0.0) == 0.0 && smoothstep(1.0) == 1.0 && smoothstep(0.5) == 0.5);
  const double h = 1e-6;
  EXPECT_NEAR((smoothstep(h) - smoothstep(0.0)) / h, 0.0, 1e-5);
  EXPECT_NEAR((smoothstep(1.0) - smoothstep(1.0 - h)) / h, 0.0, 1e-5);
  EXPECT_NEAR((smoothstep(0.5 + h) - smoothstep(0.5 - h)) / (2 * h), 1.5, 1e-8);  // peak
}

}  // namespace
}  // namespace slung
