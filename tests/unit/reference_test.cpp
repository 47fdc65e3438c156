// The reference model (53)-(58) and the waypoint route.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "slung/guidance/reference_model.hpp"
#include "slung/guidance/route.hpp"

namespace slung {
namespace {

ReferenceModelParams unsaturated(double omega0, double zeta) {
  return ReferenceModelParams{omega0, zeta, 1e9, 1e9, 1e9, true};
}

TEST(ReferenceModel, GainsReproduceTheFilterPolynomial) {
  // the cascade's characteristic polynomial is s^4 + k4 s^3 + k4 k3 s^2 + k4 k3 k2 s + k4 k3 k2 k1
  for (double zeta : {0.5, 1.0, 1.7})
    for (double w : {0.4, 1.0, 2.5}) {
      const ReferenceGains g = reference_gains(w, zeta);
      EXPECT_NEAR(g.k4, 4 * zeta * w, 1e-12);
      EXPECT_NEAR(g.k4 * g.k3, (2 + 4 * zeta * zeta) * w * w, 1e-12);
      EXPECT_NEAR(g.k4 * g.k3 * g.k2, 4 * zeta * w * w * w, 1e-12);
      EXPECT_NEAR(g.k4 * g.k3 * g.k2 * g.k1, std::pow(w, 4), 1e-12);
    }
}

TEST(ReferenceModel, UnsaturatedStepMatchesTheAnalyticSolution) {
  // zeta = 1: (s + w)^4 x = w^4 x_d, so x = x_d (1 - e^{-wt} (1 + wt + (wt)^2/2 + (wt)^3/6)).
  // RK4 at 5 ms: global error ~1e-9 m on a 20 m step; bound 1e-7 m.
  const double w = 0.8;
  ReferenceModel ref(unsaturated(w, 1.0));
  ref.reset(Vec3::Zero());
  const Vec3 xd(20.0, -5.0, 2.0);
  for (int k = 1; k <= 1000; ++k) {
    const ReferenceSample& s = ref.update(xd, 0.02);
    const double t = 0.02 * k, a = w * t, e = std::exp(-a);
    const double x = 1 - e * (1 + a + a * a / 2 + a * a * a / 6);
    const double v = w * e * a * a * a / 6;                      // dx/dt
    const double acc = w * w * e * (a * a / 2 - a * a * a / 6);  // d2x/dt2
    EXPECT_LT((s.r - x * xd).norm(), 1e-7) << t;
    EXPECT_LT((s.dr - v * xd).norm(), 1e-7) << t;
    EXPECT_LT((s.ddr - acc * xd).norm(), 1e-7) << t;
  }
}

TEST(ReferenceModel, UnsaturatedMatchesTheLinearFilterForOtherDamping) {
  // (53) in companion form, integrated independently with a 0.1 ms Euler-free RK4
  for (double zeta : {0.6, 1.4}) {
    const double w = 1.3;
    ReferenceModel ref(unsaturated(w, zeta));
    ref.reset(Vec3::Zero());
    Eigen::Vector4d x = Eigen::Vector4d::Zero();
    const double xd = 7.0;
    auto f = [&](const Eigen::Vector4d& s) {
      Eigen::Vector4d d;
      d << s(1), s(2), s(3),
          std::pow(w, 4) * (xd - s(0)) - 4 * zeta * w * w * w * s(1) -
              (2 + 4 * zeta * zeta) * w * w * s(2) - 4 * zeta * w * s(3);
      return d;
    };
    const double h = 1e-4;
    for (int k = 1; k <= 500; ++k) {
      ref.update(Vec3(xd, 0, 0), 0.02);
      for (int i = 0; i < 200; ++i) {
        const Eigen::Vector4d k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2),
                              k4 = f(x + h * k3);
        x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      const ReferenceSample& s = ref.sample();
      EXPECT_NEAR(s.r.x(), x(0), 1e-7);
      EXPECT_NEAR(s.dr.x(), x(1), 1e-7);
      EXPECT_NEAR(s.ddr.x(), x(2), 1e-7);
      EXPECT_NEAR(s.dddr.x(), x(3), 1e-7);
    }
  }
}

struct Peaks {
  double v = 0, a = 0, j = 0, final_error = 0;
};

Peaks run_saturated(const ReferenceModelParams& p, const Vec3& target, double duration) {
  ReferenceModel ref(p);
  ref.reset(Vec3::Zero());
  Peaks peaks;
  for (int k = 0; k < static_cast<int>(duration / 0.02); ++k) {
    const ReferenceSample& s = ref.update(target, 0.02);
    peaks.v = std::max(peaks.v, s.dr.norm());
    peaks.a = std::max(peaks.a, s.ddr.norm());
    peaks.j = std::max(peaks.j, s.dddr.norm());
  }
  peaks.final_error = (ref.sample().r - target).norm();
  return peaks;
}

TEST(ReferenceModel, StrictLimitsAreNeverExceededAndTheTargetIsReached) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    ReferenceModelParams p{0.5 + std::abs(u(rng)) * 2.0, 0.7 + std::abs(u(rng)),
                           1.0 + 4.0 * std::abs(u(rng)), 0.5 + 6.0 * std::abs(u(rng)),
                           0.5 + 9.0 * std::abs(u(rng)), true};
    const Vec3 target(40 * u(rng), 40 * u(rng), 10 * u(rng));
    const Peaks peaks = run_saturated(p, target, 150.0);
    EXPECT_LE(peaks.v, p.v_max * (1 + 1e-12));
    EXPECT_LE(peaks.a, p.a_max * (1 + 1e-12));
    EXPECT_LE(peaks.j, p.j_max * (1 + 1e-12));
    EXPECT_LT(peaks.final_error, 1e-3);
  }
}

TEST(ReferenceModel, PaperCascadeOvershootsWhereStrictLimitsHold) {
  // without the projection the underdamped inner loops overshoot (see ReferenceModelParams);
  // this is the case of the randomized set above with the largest speed overshoot (8 %)
  ReferenceModelParams p{1.49, 0.71, 4.06, 3.89, 8.91, false};
  const Vec3 target(30, -20, 5);
  const Peaks paper = run_saturated(p, target, 100.0);
  p.strict_limits = true;
  const Peaks strict = run_saturated(p, target, 100.0);
  EXPECT_GT(paper.v, 1.05 * p.v_max);
  EXPECT_LE(strict.v, p.v_max);
  EXPECT_LT(paper.final_error, 1e-3);
  EXPECT_LT(strict.final_error, 1e-3);
}

TEST(ReferenceModel, SaturationKeepsAStraightLineStraight) {
  ReferenceModel ref(ReferenceModelParams{1.0, 1.0, 3.0, 1.5, 3.0, false});
  ref.reset(Vec3::Zero());
  const Vec3 target(20.0, 10.0, -5.0);
  const Vec3 dir = target.normalized();
  for (int k = 0; k < 3000; ++k) {
    const ReferenceSample& s = ref.update(target, 0.02);
    EXPECT_LT((s.r - s.r.dot(dir) * dir).norm(), 1e-9);
  }
}

TEST(ReferenceModel, Fig4StepHonoursTheSection45Limits) {
  // Sec. 4.5: 20 m step with 3 m/s, 1.5 m/s^2, 3 m/s^3: slower than the linear filter
  const Peaks sat =
      run_saturated(ReferenceModelParams{1.0, 1.0, 3.0, 1.5, 3.0, true}, Vec3(20, 0, 0), 60.0);
  const Peaks lin = run_saturated(unsaturated(1.0, 1.0), Vec3(20, 0, 0), 60.0);
  EXPECT_LE(sat.v, 3.0);
  EXPECT_GT(lin.v, 4.0);  // 20 * 27 e^-3 / 6 = 4.48 m/s unsaturated
  EXPECT_NEAR(lin.v, 20 * 27 * std::exp(-3.0) / 6, 1e-3);
}

TEST(Route, AdvancesAfterTheHoldTime) {
  WaypointRoute route(RouteParams{{Vec3(0, 0, 0), Vec3(10, 0, 0)}, 0.5, 1.0});
  // inside the first waypoint's radius: advances after 1 s (50 steps of 20 ms)
  for (int k = 0; k < 49; ++k) {
    route.update(Vec3(0.1, 0, 0), 0.02);
    EXPECT_EQ(route.active_index(), 0u);
  }
  route.update(Vec3(0.1, 0, 0), 0.02);
  EXPECT_EQ(route.active_index(), 1u);
  // leaving the radius resets the hold timer
  route.update(Vec3(9.8, 0, 0), 0.5);
  route.update(Vec3(5.0, 0, 0), 0.02);
  route.update(Vec3(9.8, 0, 0), 0.6);
  EXPECT_FALSE(route.finished());
  route.update(Vec3(9.8, 0, 0), 0.5);
  EXPECT_TRUE(route.finished());
  EXPECT_EQ(route.target(), Vec3(10, 0, 0));
}

}  // namespace
}  // namespace slung
