// The swing's frequency and damping by window (estimation/swing_modes.hpp) against analytic
// swings: a damped sinusoid of known frequency and damping ratio, sampled as a log is (jitter,
// noise), a growing one, one that does not swing, and breaks at gaps and restarts.
#include "slung/estimation/swing_modes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace slung {
namespace {

constexpr double kPi = std::numbers::pi;

// phi = A e^(-zeta wn t) cos(wd t), theta = the same at a quarter period later, at ~50 Hz
std::vector<LogEstimateRow> damped(double f_hz, double zeta, double seconds, double noise,
                                   double amplitude = 0.1) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double wn = 2.0 * kPi * f_hz / std::sqrt(1.0 - zeta * zeta);
  const double wd = 2.0 * kPi * f_hz;
  std::vector<LogEstimateRow> rows;
  for (int k = 0; k < static_cast<int>(seconds * 50.0); ++k) {
    LogEstimateRow r;
    r.t = k * 0.02 + 0.003 * n01(rng) * 0.3;  // 1 ms of jitter
    const double e = amplitude * std::exp(-zeta * wn * r.t);
    r.load.phi = e * std::cos(wd * r.t) + noise * n01(rng);
    r.load.theta = e * std::sin(wd * r.t) + noise * n01(rng);
    rows.push_back(r);
  }
  return rows;
}

TEST(SwingModes, ADampedSwingsFrequencyAndDampingComeBack) {
  // 0.22 Hz (a 5 m cable), zeta 0.02, 0.02 deg of noise on a swing decaying from 0.1 rad to
  // 0.02 (a signal-to-noise ratio of 40 to 200 over the windows). Without noise every window's
  // fit is exact to 1e-5; with it, the instrumental-variable fit is unbiased and its spread
  // over 50 seeds was at most 0.7 % of the frequency and 0.005 of the damping ratio: bounds
  // 1 % and 0.008. (Least squares, biased by the noise, gave 0.05 to 0.2 for zeta 0.05 here.)
  const auto exact = swing_segments(damped(0.22, 0.02, 60.0, 0.0));
  ASSERT_EQ(exact.size(), 6u);  // 3 windows x 2 angles
  for (const SwingSegment& x : exact) {
    EXPECT_NEAR(x.frequency_hz, 0.22, 1e-5);
    EXPECT_NEAR(x.damping_ratio, 0.02, 1e-5);
  }
  const auto rows = damped(0.22, 0.02, 60.0, 0.02 * kPi / 180.0);
  const auto s = swing_segments(rows);
  ASSERT_EQ(s.size(), 6u);
  for (const SwingSegment& x : s) {
    EXPECT_TRUE(x.oscillatory);
    EXPECT_NEAR(x.frequency_hz, 0.22, 0.0022) << x.t_begin << " " << x.axis;
    EXPECT_NEAR(x.damping_ratio, 0.02, 0.008) << x.t_begin << " " << x.axis;
    EXPECT_NEAR(x.natural_frequency_hz, 0.22 / std::sqrt(1.0 - 0.0004), 0.0022);
  }
  EXPECT_NEAR(s[0].t_begin, 0.0, 0.03);
  EXPECT_NEAR(s[2].t_begin, 20.0, 0.03);
}

TEST(SwingModes, AGrowingSwingHasANegativeDampingRatio) {
  const auto s = swing_segments(damped(0.5, -0.02, 20.0, 0.0, 0.01));
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[0].damping_ratio, -0.02, 0.002);
  EXPECT_NEAR(s[0].frequency_hz, 0.5, 0.005);
}

TEST(SwingModes, NoSwingIsNotOscillatory) {
  // hanging still under noise far below min_amplitude, and a slow lean with no swing in it
  auto still = damped(0.22, 0.05, 20.0, 1e-4, 0.0);
  for (const SwingSegment& x : swing_segments(still)) {
    EXPECT_FALSE(x.oscillatory);
    EXPECT_TRUE(std::isnan(x.frequency_hz));
  }
  std::vector<LogEstimateRow> lean;
  for (int k = 0; k < 1000; ++k) {
    LogEstimateRow r;
    r.t = k * 0.02;
    r.load.phi = 0.2 * (1.0 - std::exp(-r.t / 3.0));
    r.load.theta = r.load.phi;
    lean.push_back(r);
  }
  for (const SwingSegment& x : swing_segments(lean)) EXPECT_FALSE(x.oscillatory);
}

TEST(SwingModes, GapsAndRestartsBreakTheWindows) {
  auto rows = damped(0.3, 0.03, 60.0, 0.0);
  // a restart at 25 s and a gap at 52 s: windows [0,20) [20,25) [25,40) [40,52) [52,60); those
  // shorter than 10 s ([20,25), [52,60)) are left out
  for (LogEstimateRow& r : rows) {
    if (std::abs(r.t - 25.0) < 0.011) r.restarted = true;
    if (std::abs(r.t - 52.0) < 0.011) r.after_gap = true;
  }
  const auto s = swing_segments(rows);
  ASSERT_EQ(s.size(), 6u);
  EXPECT_NEAR(s[2].t_begin, 25.0, 0.03);
  EXPECT_NEAR(s[2].t_end, 40.0, 0.03);
  EXPECT_NEAR(s[4].t_begin, 40.0, 0.03);
  EXPECT_NEAR(s[4].t_end, 52.0, 0.03);
  for (const SwingSegment& x : s) EXPECT_NEAR(x.frequency_hz, 0.3, 0.003);
}

}  // namespace
}  // namespace slung
