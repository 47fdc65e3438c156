// Swing damping pieces: input shapers (59)-(62), delayed feedback (63)-(65), the sigmoid
// schedule (66)-(68) and the combined generator of Fig. 14.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/core/math.hpp"
#include "slung/model/wind.hpp"
#include "slung/shaping/swing_damping.hpp"

namespace slung {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Shaper, AmplitudesSumToOneAndTimesFollowTheDampedPeriod) {
  for (ShaperType type : {ShaperType::kZV, ShaperType::kZVD, ShaperType::kEI})
    for (double zeta : {0.0, 0.004, 0.05, 0.2}) {
      const double wn = std::sqrt(9.81 / 4.2);
      const ShaperImpulses s = design_shaper(type, wn, zeta);
      double sum = 0.0;
      for (int i = 0; i < s.count; ++i) {
        sum += s.amplitude[i];
        EXPECT_GT(s.amplitude[i], 0.0);
      }
      EXPECT_NEAR(sum, 1.0, 1e-15);
      EXPECT_NEAR(s.time[1], kPi / (wn * std::sqrt(1 - zeta * zeta)), 1e-12);  // (59)
    }
  // ZV amplitudes of (60)-(61)
  const double zeta = 0.1, K = std::exp(-zeta * kPi / std::sqrt(1 - zeta * zeta));
  const ShaperImpulses zv = design_shaper(ShaperType::kZV, 2.0, zeta);
  EXPECT_NEAR(zv.amplitude[0], 1 / (1 + K), 1e-15);
  EXPECT_NEAR(zv.amplitude[1], K / (1 + K), 1e-15);
}

TEST(Shaper, ClosedFormResidualVibrationAtAndAroundTheDesignFrequency) {
  for (double zeta : {0.0, 0.05}) {
    const double wn = 1.5;
    EXPECT_LT(residual_vibration(design_shaper(ShaperType::kZV, wn, zeta), wn, zeta), 1e-12);
    const ShaperImpulses zvd = design_shaper(ShaperType::kZVD, wn, zeta);
    EXPECT_LT(residual_vibration(zvd, wn, zeta), 1e-12);
    // ZVD: zero derivative with respect to frequency at w_n (V ~ (dw)^2)
    const double h = 1e-3;
    EXPECT_LT(residual_vibration(zvd, wn * (1 + h), zeta), 1e-4);
    // the unshaped move has V = 1
    EXPECT_NEAR(residual_vibration(ShaperImpulses{}, wn, zeta), 1.0, 1e-15);
  }
  // EI: V at w_n equals the tolerance (undamped), and is 0 at two frequencies around it
  const ShaperImpulses ei = design_shaper(ShaperType::kEI, 1.0, 0.0, 0.05);
  EXPECT_NEAR(residual_vibration(ei, 1.0, 0.0), 0.05, 1e-12);
  double min_low = 1.0, min_high = 1.0;
  for (double w = 0.6; w <= 1.4; w += 1e-4) {
    const double v = residual_vibration(ei, w, 0.0);
    if (w < 1.0) min_low = std::min(min_low, v);
    if (w > 1.0) min_high = std::min(min_high, v);
  }
  EXPECT_LT(min_low, 1e-3);
  EXPECT_LT(min_high, 1e-3);
  // EI stays under 5 % over a wider band than ZVD
  auto band = [](const ShaperImpulses& s) {  // measure of w in [0.3, 1.7] with V <= 5 %
    double width = 0.0;
    for (double w = 0.3; w <= 1.7; w += 1e-4)
      if (residual_vibration(s, w, 0.0) <= 0.05 + 1e-9) width += 1e-4;
    return width;
  };
  EXPECT_GT(band(ei), 1.3 * band(design_shaper(ShaperType::kZVD, 1.0, 0.0)));
}

// an undamped linearized pendulum theta'' = -w^2 theta - a / L driven by a reference
// acceleration (linear interpolation between control samples), RK4 at 1 ms
struct Pendulum {
  double w, L, theta = 0.0, rate = 0.0;
  void step(double a0, double a1, double dt) {
    const int n = 20;
    const double h = dt / n;
    for (int i = 0; i < n; ++i) {
      auto acc = [&](double th, double s) { return -w * w * th - (a0 + (a1 - a0) * s) / L; };
      const double s0 = static_cast<double>(i) / n, s1 = (i + 0.5) / n, s2 = (i + 1.0) / n;
      const double k1t = rate, k1r = acc(theta, s0);
      const double k2t = rate + 0.5 * h * k1r, k2r = acc(theta + 0.5 * h * k1t, s1);
      const double k3t = rate + 0.5 * h * k2r, k3r = acc(theta + 0.5 * h * k2t, s1);
      const double k4t = rate + h * k3r, k4r = acc(theta + h * k3t, s2);
      theta += h / 6 * (k1t + 2 * k2t + 2 * k3t + k4t);
      rate += h / 6 * (k1r + 2 * k2r + 2 * k3r + k4r);
    }
  }
  double amplitude() const { return std::hypot(theta, rate / w); }
};

double residual_amplitude(const ShaperImpulses* shaper, double w_true) {
  const double dt = 0.02;
  ReferenceModel ref(ReferenceModelParams{1.0, 1.0, 4.0, 3.0, 5.0, true});
  ref.reset(Vec3::Zero());
  InputShaper shaping(shaper ? *shaper : ShaperImpulses{}, dt);
  shaping.reset(ref.sample());
  Pendulum p{w_true, 4.2};
  const Vec3 target(20, 0, 0);
  double a_prev = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const ReferenceSample& nominal = ref.sample();
    const double a = shaping.update(nominal, ref.snap(nominal, target)).ddr.x();
    p.step(a_prev, a, dt);
    a_prev = a;
    ref.update(target, dt);
  }
  return p.amplitude();
}

TEST(Shaper, PendulumResidualMatchesTheSensitivityCurve) {
  // the shaped move leaves V(w) times the unshaped residual; the sampled (50 Hz) input and
  // the interpolation between samples cost about 1e-3 of the unshaped amplitude: 5e-3
  const double wn = std::sqrt(9.81 / 4.2);
  for (ShaperType type : {ShaperType::kZV, ShaperType::kZVD, ShaperType::kEI}) {
    const ShaperImpulses s = design_shaper(type, wn, 0.0);
    for (double ratio : {0.6, 0.8, 0.9, 1.0, 1.1, 1.25, 1.5}) {
      const double w = ratio * wn;
      const double unshaped = residual_amplitude(nullptr, w);
      const double shaped = residual_amplitude(&s, w);
      EXPECT_NEAR(shaped / unshaped, residual_vibration(s, w, 0.0), 5e-3)
          << to_string(type) << " ratio " << ratio;
    }
  }
}

TEST(DelayedFeedback, MatchesEquation63SampleForSample) {
  const double dt = 0.02, G = 0.325, L = 4.2;
  const double wd = std::sqrt(9.81 / L);
  const double tau = default_feedback_delay(wd);  // (64): 0.874 s
  DelayedFeedback df(G, tau, L, dt);
  EXPECT_EQ(df.delay_steps(), static_cast<std::size_t>(std::lround(tau / dt)));
  EXPECT_LE(std::abs(df.delay() - tau), dt / 2);
  df.reset(0.0, 0.0);
  auto theta = [&](double t) { return 0.2 * std::sin(wd * t) * std::exp(-0.05 * t); };
  auto phi = [&](double t) { return -0.1 * std::cos(0.8 * wd * t) + 0.1; };
  const std::size_t D = df.delay_steps();
  for (std::size_t k = 0; k < 1000; ++k) {
    const double t = static_cast<double>(k) * dt;
    const ReferenceSample& o = df.update(phi(t), theta(t));
    const double td = t - static_cast<double>(D) * dt;
    if (k < D + 1) continue;
    EXPECT_NEAR(o.r.x(), G * L * std::sin(theta(td)), 1e-15);  // x_r of (63), to round-off
    EXPECT_NEAR(o.r.y(), -G * L * std::sin(phi(td)), 1e-15);   // y_r
    EXPECT_EQ(o.r.z(), 0.0);
    // derivatives: central differences, error ~dt^2/6 |x'''| ~ 1e-4 m/s and dt^2/12 |x''''|
    const double h = 1e-5;
    auto xr = [&](double s) { return G * L * std::sin(theta(s)); };
    const double dx = (xr(td + h) - xr(td - h)) / (2 * h);
    const double ddx = (xr(td + h) - 2 * xr(td) + xr(td - h)) / (h * h);
    EXPECT_NEAR(o.dr.x(), dx, 2e-4);
    EXPECT_NEAR(o.ddr.x(), ddx, 2e-3);
  }
}

TEST(DelayedFeedback, TheDerivativeFitFiltersEncoderNoise) {
  // 0.1 deg of encoder noise: the plain second difference turns it into ~15 m/s^2 of ddr;
  // the 0.1 s half-window quadratic fit (m = 5) cuts that by far more than 10, while its
  // bias on a clean swing stays a few % of the swing's ddx
  const double dt = 0.02, G = 0.325, L = 4.2, w = std::sqrt(9.81 / L);
  NormalRandom rng(3);
  auto ddr_noise = [&](double smoothing, double noise) {
    DelayedFeedback df(G, 0.874, L, dt, smoothing);
    df.reset(0.0, 0.0);
    double sq = 0.0, bias = 0.0;
    int n = 0;
    for (int k = 0; k < 3000; ++k) {
      const double t = k * dt;
      const ReferenceSample& o = df.update(0.0, 0.2 * std::sin(w * t) + noise * rng.normal());
      if (k < 100) continue;
      const double td = t - static_cast<double>(df.delay_steps()) * dt;
      // x_r = G L sin(0.2 sin(w t)): its second derivative, by central differences of x_r
      const double h = 1e-4;
      auto xr = [&](double s) { return G * L * std::sin(0.2 * std::sin(w * s)); };
      const double exact = (xr(td + h) - 2 * xr(td) + xr(td - h)) / (h * h);
      sq += std::pow(o.ddr.x() - exact, 2);
      bias = std::max(bias, std::abs(o.ddr.x() - exact));
      ++n;
    }
    return noise > 0 ? std::sqrt(sq / n) : bias;
  };
  const double noise = 0.1 * kDegToRad;
  const double plain = ddr_noise(0.0, noise), fitted = ddr_noise(0.1, noise);
  EXPECT_EQ(DelayedFeedback(G, 0.874, L, dt, 0.1).half_window(), 5u);
  EXPECT_GT(plain, 5.0);
  EXPECT_LT(fitted, plain / 10.0);
  // bias on the clean swing: ddx amplitude ~ G L 0.2 w^2 = 0.64 m/s^2; measured bias < 4 %
  EXPECT_LT(ddr_noise(0.1, 0.0), 0.04 * G * L * 0.2 * w * w);
}

TEST(DelayedFeedback, NonFiniteMeasurementsKeepTheOutputFinite) {
  DelayedFeedback df(0.325, 0.1, 4.2, 0.02);
  df.reset(0.1, 0.1);
  for (int k = 0; k < 50; ++k) {
    const ReferenceSample& o = df.update(k % 3 ? NAN : 0.1, 0.1);
    ASSERT_TRUE(o.r.allFinite() && o.dr.allFinite() && o.ddr.allFinite());
  }
}

TEST(Sigmoid, LogisticAndScheduleValues) {
  EXPECT_DOUBLE_EQ(logistic(0.7, 30, 0.7), 0.5);
  EXPECT_NEAR(logistic(1.0, 30, 0.7), 1 / (1 + std::exp(-9.0)), 1e-15);
  EXPECT_NEAR(logistic(0.0, 30, 0.7), 1 / (1 + std::exp(21.0)), 1e-20);
  SigmoidSchedule s(SigmoidScheduleParams{0.05, 2.0, 30, 0.7}, 0.02);
  EXPECT_EQ(s.window_samples(), 101u);  // N = 100, N + 1 samples (docs/model.md, correction 4)
  // long hover: S = S(1)
  for (int k = 0; k < 500; ++k) s.update(0.0);
  EXPECT_NEAR(s.gain(), logistic(1.0, 30, 0.7), 1e-15);
  // m samples above the threshold: p = (N + 1 - m) / (N + 1)
  for (int m = 1; m <= 40; ++m) {
    s.update(1.0);
    EXPECT_NEAR(s.fraction(), (101.0 - m) / 101.0, 1e-15);
  }
  // sustained acceleration: S ~ 0
  for (int k = 0; k < 200; ++k) s.update(1.0);
  EXPECT_LT(s.gain(), 1e-9);
  EXPECT_DOUBLE_EQ(s.fraction(), 0.0);
}

TEST(SwingTuning, DampingRatioOfThePendulum) {
  // fixed suspension: m_L L^2 theta'' + d theta' + m_L g L theta = 0, so 2 zeta w_n = d / (m_L L^2)
  double omega_n = 0.0, zeta = 0.0;
  swing_tuning(4.2, 0.25, 0.05, 9.81, omega_n, zeta);
  EXPECT_DOUBLE_EQ(omega_n, std::sqrt(9.81 / 4.2));
  EXPECT_EQ(zeta, swing_damping_ratio(4.2, 0.25, 0.05, omega_n));
  EXPECT_NEAR(2.0 * zeta * omega_n, 0.05 / (0.25 * 4.2 * 4.2), 1e-15);
  EXPECT_NEAR(zeta, 0.0037, 5e-5);  // Table 1 (docs/damping.md)
}

TEST(DampingMode, ParsesEveryCombination) {
  EXPECT_EQ(to_string(*parse_damping_mode("none")), "none");
  for (const char* m :
       {"zv", "zvd", "ei", "df", "df+sigmoid", "zv+df", "zvd+df", "ei+df", "zv+df+sigmoid",
        "zvd+df+sigmoid", "ei+df+sigmoid", "dfm", "zv+dfm", "zvd+dfm", "ei+dfm"})
    EXPECT_EQ(to_string(*parse_damping_mode(m)), m);
  EXPECT_EQ(to_string(*parse_damping_mode("df+zv")), "zv+df");
  EXPECT_EQ(to_string(*parse_damping_mode("dfm+zvd")), "zvd+dfm");
  for (const char* bad : {"", "zv+zvd", "sigmoid", "zv+sigmoid", "foo", "zv+", "df+df", "df+dfm",
                          "dfm+df", "dfm+sigmoid", "dfm+dfm"})
    EXPECT_FALSE(parse_damping_mode(bad)) << bad;
  EXPECT_EQ(damping_mode_names().size(), 16u);  // 4 shaper choices x (alone, df, df+sigmoid, dfm)
}

TEST(MotionFeedback, TheQuasiStaticDirectionIsThatOfTheApparentGravity) {
  // a pivot accelerating north at a: the load trails south, tan(theta) = -a / g exactly
  const double g = 9.81;
  EXPECT_EQ(quasi_static_direction(Vec3::Zero(), g), Vec2::Zero());
  for (double a : {0.5, 2.0, -3.0}) {
    const Vec2 s = quasi_static_direction(Vec3(a, 0.0, 0.0), g);
    EXPECT_NEAR(s(0), -a / std::hypot(a, g), 1e-15);
    EXPECT_NEAR(s(1), 0.0, 1e-15);
    // east: phi > 0 is the load west, so the y component -sin(phi) is -a_e / |g e3 - a|
    const Vec2 e = quasi_static_direction(Vec3(0.0, a, 0.0), g);
    EXPECT_NEAR(e(1), -a / std::hypot(a, g), 1e-15);
  }
  // and it is the direction load_angles() reads back: the same convention as the feedback
  const Vec3 acc(1.2, -0.7, 0.4);
  const Vec3 n = (g * Vec3::UnitZ() - acc).normalized();
  PlantState x;
  x.n_N = n;
  const LoadAngles l = load_angles(x);
  const Vec2 s = quasi_static_direction(acc, g);
  EXPECT_NEAR(s(0), std::sin(l.theta), 1e-14);
  EXPECT_NEAR(s(1), -std::sin(l.phi), 1e-14);
}

TEST(MotionFeedback, FeedsBackTheOscillationNotTheDeflection) {
  // dfm against df on three inputs (generator at 50 Hz, Table 1 tuning):
  // 1. the reference accelerating steadily north at 1 m/s^2 and the load hanging at its
  //    quasi-static angle: df feeds the deflection back (an offset G_d L sin theta), dfm
  //    nothing; 2. a steady drag deflection of 5 deg in calm flight: dfm's washout lets it
  //    through at first and drains it (time constant 4 pi / w_n = 8.2 s: under 1 % of df's
  //    offset after 45 s); 3. a swing at w_n: dfm passes it as df does (washout gain
  //    w tau / sqrt(1 + (w tau)^2) = 0.997)
  auto generator = [](const char* mode) {
    SwingDampingParams p;
    p.mode = *parse_damping_mode(mode);
    p.motion_washout = 2.0 * 2.0 * std::numbers::pi / p.omega_n;
    p.switch_time = 0.0;
    return SwingDampingGenerator(p, 0.02);
  };
  const double a = 1.0, g = 9.81;
  const double theta_qs = std::asin(-a / std::hypot(a, g));
  {
    SwingDampingGenerator df = generator("df"), dfm = generator("dfm");
    ReferenceSample ref;
    ref.ddr = Vec3(a, 0.0, 0.0);
    df.reset(ref, 0.0, theta_qs);
    dfm.reset(ref, 0.0, theta_qs);
    for (int k = 0; k < 500; ++k) {
      df.update(ref, Vec3::Zero(), 0.0, theta_qs);
      dfm.update(ref, Vec3::Zero(), 0.0, theta_qs);
    }
    EXPECT_NEAR(df.output().r.x(), 0.325 * 4.2 * std::sin(theta_qs), 1e-12);
    EXPECT_NEAR(dfm.output().r.x(), 0.0, 1e-12);
  }
  {
    SwingDampingGenerator df = generator("df"), dfm = generator("dfm");
    const ReferenceSample ref;
    const double d = 5.0 * std::numbers::pi / 180.0;
    df.reset(ref, 0.0, 0.0);
    dfm.reset(ref, 0.0, 0.0);
    for (int k = 0; k < 2250; ++k) {  // 45 s
      df.update(ref, Vec3::Zero(), 0.0, d);
      dfm.update(ref, Vec3::Zero(), 0.0, d);
    }
    EXPECT_LT(std::abs(dfm.output().r.x()), 0.01 * std::abs(df.output().r.x()));
  }
  {
    SwingDampingGenerator df = generator("df"), dfm = generator("dfm");
    const ReferenceSample ref;
    const double w = std::sqrt(9.81 / 4.2), A = 2.0 * std::numbers::pi / 180.0;
    df.reset(ref, 0.0, 0.0);
    dfm.reset(ref, 0.0, 0.0);
    double peak_df = 0.0, peak_dfm = 0.0;
    for (int k = 0; k < 6000; ++k) {  // 120 s; the last 30 s measured
      const double th = A * std::sin(w * 0.02 * k);
      df.update(ref, Vec3::Zero(), 0.0, th);
      dfm.update(ref, Vec3::Zero(), 0.0, th);
      if (k >= 4500) {
        peak_df = std::max(peak_df, std::abs(df.output().r.x()));
        peak_dfm = std::max(peak_dfm, std::abs(dfm.output().r.x()));
      }
    }
    EXPECT_NEAR(peak_dfm / peak_df, 0.997, 0.005);
  }
}

Scenario damped_step(const char* mode) {
  Scenario s;
  s.wind_N = Vec3(1.5, -1.0, 0.0);
  s.damping.mode = *parse_damping_mode(mode);
  return s;
}

TEST(Generator, NoneIsTheNominalReference) {
  run_scenario(damped_step("none"), [](const StepRecord& r) {
    ASSERT_EQ(r.reference.r, r.nominal.r);
    ASSERT_EQ(r.reference.dr, r.nominal.dr);
    ASSERT_EQ(r.reference.ddr, r.nominal.ddr);
  });
}

TEST(Generator, ReferenceNeverJumps) {
  // r must be continuous: between control steps it moves by the trapezoid of dr up to
  // O(dt^3 jerk), except where S(p_k) changes the feedback's weight. S changes by at most
  // k / (4 (N + 1)) per step (the logistic's slope times one window sample), so the
  // step defect is bounded by that times |x_r| (plus 1e-4 m of curvature and ddr).
  for (const char* mode : {"zv", "df", "zv+df", "zv+df+sigmoid", "ei+df+sigmoid"}) {
    const Scenario s = damped_step(mode);
    const double dS = s.damping.sigmoid.k / (4.0 * 101.0);
    bool first = true;
    ReferenceSample prev;
    double worst_excess = 0.0, max_xr = 0.0;
    run_scenario(s, [&](const StepRecord& r) {
      max_xr = std::max(max_xr, r.feedback_offset_N.norm());
      if (!first) {
        const double dt = 0.02;
        const double defect =
            (r.reference.r - prev.r - 0.5 * dt * (r.reference.dr + prev.dr)).norm();
        worst_excess = std::max(worst_excess, defect - dS * r.feedback_offset_N.norm());
      }
      prev = r.reference;
      first = false;
    });
    EXPECT_LT(worst_excess, 1e-2) << mode;
  }
}

// largest step defect |r_k+1 - r_k - dt (dr_k + dr_k+1) / 2| over a flight with mode
// switches: none -> zv+df+sigmoid at 4 s (at 4 m/s), -> ei at 9 s, -> none at 30 s
double worst_step_defect(double switch_time) {
  Scenario s = damped_step("none");
  s.damping.switch_time = switch_time;
  Simulator sim(s);
  const double dt = 0.02;
  ReferenceSample prev;
  double worst = 0.0;
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    if (std::abs(r.t - 4.0) < 1e-9) sim.set_damping_mode(*parse_damping_mode("zv+df+sigmoid"));
    if (std::abs(r.t - 9.0) < 1e-9) sim.set_damping_mode(*parse_damping_mode("ei"));
    if (std::abs(r.t - 30.0) < 1e-9) sim.set_damping_mode(*parse_damping_mode("none"));
    if (r.k > 0)
      worst =
          std::max(worst, (r.reference.r - prev.r - 0.5 * dt * (r.reference.dr + prev.dr)).norm());
    prev = r.reference;
  }
  return worst;
}

TEST(Generator, ModeSwitchesInFlightAreBlended) {
  // a blend over T moves r by at most 1.5 dt / T |xi_I,i - xi| per step and part beyond its
  // own motion (smoothstep's peak slope); with T = 2 s that is 1.5 % of the shaper's lag
  // (up to ~4 m here) per step. Measured worst defect: 0.057 m with T = 2 s, 3.8 m at once.
  const double smooth = worst_step_defect(2.0);
  const double abrupt = worst_step_defect(0.0);
  EXPECT_LT(smooth, 0.1);
  EXPECT_GT(abrupt, 1.0);  // switching at once jumps by the shaper's lag: the check can fail
  EXPECT_LT(smooth, 0.05 * abrupt);
}

// Retuning to another cable in flight (the swing estimator's identified one): the impulses
// and the feedback delay become those of the new cable, and the cross-fade keeps r as
// continuous as a mode switch, where retuning at once jumps by the change of the shaper's
// lag. Measured on a 2 m/s ramp with a 6 deg swing, 4.2 m -> 5.04 m: worst step defect
// 0.0032 m blended, 0.187 m at once (the ZV's second impulse moves 0.20 s later: times
// 2 m/s, weighted 1/2, 0.20 m).
double worst_retune_defect(bool blend) {
  SwingDampingParams p;
  p.mode = *parse_damping_mode("zv+df");
  p.tuning_length = 4.2;
  p.tuning_mass = 0.25;
  p.omega_n = std::sqrt(9.81 / 4.2);
  p.feedback_delay = default_feedback_delay(p.omega_n);
  const double dt = 0.02;
  SwingDampingGenerator g(p, dt);
  ReferenceSample nominal;
  g.reset(nominal, 0.0, 0.0);
  ReferenceSample prev;
  double worst = 0.0;
  for (int k = 0; k < 1500; ++k) {
    const double t = k * dt;
    nominal.r = Vec3(2.0 * t, 0.0, -10.0);
    nominal.dr = Vec3(2.0, 0.0, 0.0);
    const double swing = 0.1 * std::sin(1.5 * t);
    if (k == 600) {
      EXPECT_TRUE(g.retune(5.04, 0.25, blend));
    }
    const ReferenceSample& r = g.update(nominal, Vec3::Zero(), swing, 0.5 * swing);
    if (k > 590) worst = std::max(worst, (r.r - prev.r - 0.5 * dt * (r.dr + prev.dr)).norm());
    prev = r;
  }
  return worst;
}

TEST(Generator, RetunesToAnotherCableInFlight) {
  SwingDampingParams p;
  p.tuning_length = 4.2;
  p.omega_n = std::sqrt(9.81 / 4.2);
  p.feedback_delay = default_feedback_delay(p.omega_n);
  SwingDampingGenerator g(p, 0.02);
  ASSERT_TRUE(g.retune(5.04, 0.25));
  const double w = std::sqrt(9.81 / 5.04);
  EXPECT_NEAR(g.params().omega_n, w, 1e-12);
  EXPECT_NEAR(g.impulses(ShaperType::kZV).time[1], std::numbers::pi / w, 1e-12);
  EXPECT_NEAR(g.feedback_delay(), default_feedback_delay(w), 0.5 * 0.02);
  EXPECT_DOUBLE_EQ(g.params().feedback_length, 5.04);
  // a second retune while the first one's cross-fade runs is refused (the fading-out
  // tuning would jump); at once (blend false) always applies
  EXPECT_FALSE(g.retune(4.6, 0.25));
  EXPECT_TRUE(g.retune(4.6, 0.25, false));
  // beyond what the delay lines hold (2x the configured cable, either way), or nonsense:
  // refused, nothing changed
  EXPECT_FALSE(g.retune(8.5, 0.25, false));
  EXPECT_FALSE(g.retune(2.0, 0.25, false));
  EXPECT_FALSE(g.retune(std::nan(""), 0.25, false));
  EXPECT_FALSE(g.retune(4.0, -1.0, false));
  EXPECT_DOUBLE_EQ(g.params().tuning_length, 4.6);
  EXPECT_TRUE(g.retune(8.4, 0.25, false));  // the longest it takes
  EXPECT_TRUE(g.retune(2.1, 0.25, false));  // the shortest
  // and back to the tuning it was built with, exactly
  g.restore_tuning();
  EXPECT_DOUBLE_EQ(g.params().omega_n, p.omega_n);
  EXPECT_DOUBLE_EQ(g.params().feedback_delay, p.feedback_delay);
  EXPECT_DOUBLE_EQ(g.impulses(ShaperType::kZV).time[1],
                   design_shaper(ShaperType::kZV, p.omega_n, p.zeta).time[1]);
  EXPECT_NEAR(g.feedback_delay(), p.feedback_delay, 0.5 * 0.02);

  const double blended = worst_retune_defect(true);
  const double abrupt = worst_retune_defect(false);
  std::printf(
      "retune 4.2 -> 5.04 m on a 2 m/s ramp: worst step defect %.4f m blended, %.4f m at once\n",
      blended, abrupt);
  EXPECT_GT(abrupt, 0.03);  // the check can fail: at once it jumps
  EXPECT_LT(blended, 0.1 * abrupt);
}

}  // namespace
}  // namespace slung
