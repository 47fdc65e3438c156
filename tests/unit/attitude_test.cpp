// Force to attitude, Appendix A.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "slung/control/force_to_attitude.hpp"
#include "slung/core/math.hpp"

namespace slung {
namespace {

AttitudeLimits wide() {
  AttitudeLimits l;
  l.max_tilt = 89.0 * kDegToRad;
  l.thrust_min = 1e-6;
  l.thrust_max = 1.0;
  return l;
}

TEST(ForceToAttitude, ExactMappingRoundTripsTheForce) {
  // within the limits, (69)-(71) evaluated at the set-point give F back to round-off
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const AttitudeLimits lim = wide();
  for (int i = 0; i < 10000; ++i) {
    const Vec3 F(15 * u(rng), 15 * u(rng), -27 + 20 * u(rng));
    const double yaw = M_PI * u(rng);
    const AttitudeSetpoint sp = force_to_attitude(F, yaw, lim, AttitudeMapping::kExact);
    ASSERT_FALSE(sp.tilt_limited || sp.thrust_limited);
    EXPECT_LT((attitude_to_force(sp) - F).norm(), 1e-12 * F.norm());
  }
}

TEST(ForceToAttitude, ApproximationIsExactAtZeroVerticalAccelerationAndBoundedOtherwise) {
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const AttitudeLimits lim = wide();
  const double mg = lim.hover_force;
  double worst_ratio = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double lambda = (i % 2 == 0) ? 1.0 : 1.0 + 0.5 * u(rng);  // -F_z / (m g)
    const Vec3 F(0.6 * mg * u(rng), 0.6 * mg * u(rng), -lambda * mg);
    const AttitudeSetpoint exact = force_to_attitude(F, 0.0, lim, AttitudeMapping::kExact);
    const AttitudeSetpoint approx = force_to_attitude(F, 0.0, lim, AttitudeMapping::kApproximate);
    const double err =
        std::max(std::abs(exact.roll - approx.roll), std::abs(exact.pitch - approx.pitch));
    const double bound = approximation_error_bound(F.z(), mg);
    if (lambda == 1.0) {
      EXPECT_LT(err, 1e-12);
    } else {
      EXPECT_LE(err, bound + 1e-12);
      worst_ratio = std::max(worst_ratio, err / bound);
    }
    // (71) for f keeps the vertical force
    EXPECT_NEAR(attitude_to_force(approx).z(), F.z(), 1e-9);
  }
  // the bound is attained (tight) for some horizontal forces
  EXPECT_GT(worst_ratio, 0.9);
}

TEST(ForceToAttitude, LimitsHold) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  AttitudeLimits lim;  // 35 deg, thrust in [0.05, 0.95]
  for (auto mapping : {AttitudeMapping::kExact, AttitudeMapping::kApproximate}) {
    for (int i = 0; i < 20000; ++i) {
      const Vec3 F(100 * u(rng), 100 * u(rng), 100 * u(rng));
      const AttitudeSetpoint sp = force_to_attitude(F, M_PI * u(rng), lim, mapping);
      const double tilt = std::acos(std::cos(sp.roll) * std::cos(sp.pitch));
      EXPECT_LE(tilt, lim.max_tilt + 1e-12);
      EXPECT_GE(sp.thrust, lim.thrust_min - 1e-15);
      EXPECT_LE(sp.thrust, lim.thrust_max + 1e-15);
    }
  }
  // a downward request gets the least thrust at the tilt limit, flagged
  const AttitudeSetpoint down = force_to_attitude(Vec3(5, 0, 10), 0.0, lim);
  EXPECT_TRUE(down.tilt_limited);
  EXPECT_NEAR(down.thrust, lim.thrust_min, 1e-12);
  // a tilt-limited request keeps its azimuth and its vertical component
  const AttitudeSetpoint tilted = force_to_attitude(Vec3(30, 30, -27), 0.0, lim);
  const Vec3 F = attitude_to_force(tilted);
  EXPECT_TRUE(tilted.tilt_limited);
  EXPECT_NEAR(F.x(), F.y(), 1e-9);
  EXPECT_NEAR(F.z(), -27.0, 1e-9);
  // non-finite input: hover, finite
  const AttitudeSetpoint bad = force_to_attitude(Vec3(NAN, 0, 0), 0.0, lim);
  EXPECT_TRUE(std::isfinite(bad.roll) && std::isfinite(bad.thrust));
}

TEST(ForceToAttitude, HoverIsLevelAtHoverThrust) {
  AttitudeLimits lim;
  const AttitudeSetpoint sp = force_to_attitude(Vec3(0, 0, -lim.hover_force), 0.3, lim);
  EXPECT_NEAR(sp.roll, 0.0, 1e-15);
  EXPECT_NEAR(sp.pitch, 0.0, 1e-15);
  EXPECT_NEAR(sp.yaw, 0.3, 1e-15);
  EXPECT_NEAR(sp.thrust, lim.hover_thrust, 1e-15);
  // a northward force at yaw 0 pitches nose down (theta < 0), eastward rolls right
  EXPECT_LT(force_to_attitude(Vec3(5, 0, -lim.hover_force), 0.0, lim).pitch, 0.0);
  EXPECT_GT(force_to_attitude(Vec3(0, 5, -lim.hover_force), 0.0, lim).roll, 0.0);
}

}  // namespace
}  // namespace slung
