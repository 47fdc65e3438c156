// Dryden turbulence and the sensor models.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/model/attitude.hpp"
#include "slung/model/wind.hpp"
#include "slung/sim/config.hpp"
#include "slung/sim/scenario.hpp"
#include "slung/sim/sensors.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {
namespace {

constexpr double kPi = std::numbers::pi;

DrydenParams gusty(std::uint64_t seed = 7) {
  DrydenParams p;
  p.wind_speed_20ft = 5.0;
  p.altitude = 10.0;
  p.airspeed = 3.5;
  p.seed = seed;
  return p;
}

TEST(Dryden, ScalesFollowMilF8785cLowAltitude) {
  const DrydenScales s = dryden_scales(gusty());
  const double h = 10.0 / 0.3048, k = 0.177 + 0.000823 * h;
  EXPECT_NEAR(s.L_w, 10.0, 1e-12);
  EXPECT_NEAR(s.L_u, h / std::pow(k, 1.2) * 0.3048, 1e-9);
  EXPECT_NEAR(s.sigma_w, 0.5, 1e-15);
  EXPECT_NEAR(s.sigma_u, 0.5 / std::pow(k, 0.4), 1e-12);
  // each one-sided PSD integrates to its variance
  for (int c = 0; c < 3; ++c) {
    double integral = 0.0;
    for (double w = 0.0; w < 2000.0; w += 1e-3) integral += dryden_psd(gusty(), c, w + 5e-4) * 1e-3;
    const double sigma = c == 0 ? s.sigma_u : c == 1 ? s.sigma_v : s.sigma_w;
    EXPECT_NEAR(integral, sigma * sigma, 0.01 * sigma * sigma) << c;
  }
}

TEST(Dryden, SameSeedSameGustsAndTheRightVariance) {
  DrydenTurbulence a(gusty(7), 0.02), b(gusty(7), 0.02), c(gusty(8), 0.02);
  double diff = 0.0;
  std::vector<double> su(3, 0.0);
  const int n = 400000;  // 8000 s: the u channel's correlation time is 19 s, so ~400 times it
  for (int i = 0; i < n; ++i) {
    const Vec3 ga = a.update();
    ASSERT_EQ(ga, b.update());
    diff = std::max(diff, (ga - c.update()).norm());
    for (int k = 0; k < 3; ++k) su[k] += ga(k) * ga(k);
  }
  EXPECT_GT(diff, 0.5);
  const DrydenScales s = a.scales();
  // the sample variance of a correlated series: a few % over 400 correlation times
  EXPECT_NEAR(std::sqrt(su[0] / n), s.sigma_u, 0.08 * s.sigma_u);
  EXPECT_NEAR(std::sqrt(su[1] / n), s.sigma_v, 0.08 * s.sigma_v);
  EXPECT_NEAR(std::sqrt(su[2] / n), s.sigma_w, 0.05 * s.sigma_w);
  // reset replays the same gusts
  a.reset();
  b.reset();
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.update(), b.update());
}

// one-sided Welch PSD per rad/s at angular frequency w, Hann segments of length m
double welch_at(const std::vector<double>& x, double fs, std::size_t m, double w) {
  double acc = 0.0, wsum = 0.0;
  const double md = static_cast<double>(m);
  std::vector<double> hann(m);
  for (std::size_t j = 0; j < m; ++j) {
    hann[j] = 0.5 - 0.5 * std::cos(2 * kPi * static_cast<double>(j) / md);
    wsum += hann[j] * hann[j];
  }
  int segments = 0;
  for (std::size_t s = 0; s + m <= x.size(); s += m / 2, ++segments) {
    std::complex<double> sum = 0.0;
    for (std::size_t j = 0; j < m; ++j)
      sum += hann[j] * x[s + j] *
             std::exp(std::complex<double>(0.0, -w * static_cast<double>(j) / fs));
    acc += std::norm(sum);
  }
  // per Hz one-sided: 2 |X|^2 / (fs sum h^2); per rad/s: divide by 2 pi
  return 2.0 * acc / segments / (fs * wsum) / (2 * kPi);
}

TEST(Dryden, SpectrumMatchesTheModel) {
  // 2^18 samples at 10 Hz; Welch with 2048-sample segments (255 of them, ~6 % scatter per
  // frequency); averaged over 4 neighbouring frequencies the estimate is within 20 % of the
  // model from 0.05 to 3 rad/s (above, the discrete filter's aliasing and the averaging
  // bias grow)
  const double fs = 10.0;
  DrydenTurbulence d(gusty(3), 1.0 / fs);
  std::vector<std::vector<double>> x(3);
  for (int i = 0; i < (1 << 18); ++i) {
    const Vec3 g = d.update();
    for (int c = 0; c < 3; ++c) x[c].push_back(g(c));
  }
  for (int c = 0; c < 3; ++c)
    for (double w0 : {0.05, 0.1, 0.3, 1.0, 3.0}) {
      double est = 0.0, model = 0.0;
      for (double w : {w0 * 0.94, w0 * 0.98, w0 * 1.02, w0 * 1.06}) {
        est += welch_at(x[c], fs, 2048, w);
        model += dryden_psd(gusty(), c, w);
      }
      EXPECT_NEAR(est / model, 1.0, 0.2) << "channel " << c << " w " << w0;
    }
}

TEST(Drag, QuadraticInTheAirspeed) {
  const Vec3 f = drag_force(Vec3(4, 0, 0), Vec3(1, 0, 0), 0.1, 1.2);
  EXPECT_NEAR(f.x(), 0.5 * 1.2 * 0.1 * 9.0, 1e-12);
  EXPECT_EQ(drag_force(Vec3(2, 1, 0), Vec3(2, 1, 0), 0.1, 1.2), Vec3::Zero());
}

PlantState moving_truth(double t) {
  return plant_state_from_angles(Vec3(std::sin(t), 2 * t, -10), Vec3(std::cos(t), 2, 0),
                                 LoadAngles{0.2 * std::sin(1.5 * t), 0.1 * std::cos(1.5 * t),
                                            0.3 * std::cos(1.5 * t), -0.15 * std::sin(1.5 * t)});
}

TEST(Sensors, LatencyIsExactAndRatesHold) {
  SensorParams p;
  p.enabled = true;
  p.gnss.latency = 0.1;  // 5 steps at 50 Hz
  SensorSuite s(p, 0.02);
  s.reset(moving_truth(0));
  EXPECT_EQ(s.gnss_delay_steps(), 5u);
  for (int k = 0; k < 500; ++k) {
    const Measurement& m = s.measure(moving_truth(0.02 * k), 0.02 * k);
    const int src = std::max(0, k - 5);
    ASSERT_EQ(m.p_N, k >= 5 ? moving_truth(0.02 * src).p_N : moving_truth(0).p_N) << k;
  }
  // 10 Hz GNSS at 50 Hz control: each sample held for 5 steps
  SensorParams q;
  q.enabled = true;
  q.gnss.rate = 10.0;
  SensorSuite h(q, 0.02);
  h.reset(moving_truth(0));
  int changes = 0;
  Vec3 prev = h.measure(moving_truth(0), 0).p_N;
  for (int k = 1; k < 500; ++k) {
    const Vec3 now = h.measure(moving_truth(0.02 * k), 0.02 * k).p_N;
    if (now != prev) {
      ++changes;
      ASSERT_EQ(k % 5, 0) << k;
      ASSERT_EQ(now, moving_truth(0.02 * k).p_N);
    }
    prev = now;
  }
  EXPECT_EQ(changes, 99);
}

TEST(Sensors, NoiseStatisticsAndQuantization) {
  SensorParams p;
  p.enabled = true;
  p.gnss.position_noise = 0.02;
  p.gnss.velocity_noise = 0.05;
  p.encoders.noise = 0.002;
  p.encoders.resolution = 2 * kPi / 4096;
  SensorSuite s(p, 0.02);
  s.reset(moving_truth(0));
  const int n = 40000;
  double sp = 0.0, sv = 0.0, mean = 0.0, sa = 0.0;
  for (int k = 0; k < n; ++k) {
    const PlantState x = moving_truth(0.02 * k);
    const Measurement& m = s.measure(x, 0.02 * k);
    sp += (m.p_N - x.p_N).squaredNorm();
    sv += (m.v_N - x.v_N).squaredNorm();
    mean += (m.p_N - x.p_N).x();
    const double e = m.load.theta - load_angles(x).theta;
    sa += e * e;
    // quantized: a whole number of counts
    ASSERT_NEAR(std::remainder(m.load.theta, p.encoders.resolution), 0.0, 1e-12);
  }
  // 3n samples per sum: the standard error of a std estimate is sigma / sqrt(6n) = 0.2 %
  EXPECT_NEAR(std::sqrt(sp / (3 * n)), 0.02, 0.02 * 0.02);
  EXPECT_NEAR(std::sqrt(sv / (3 * n)), 0.05, 0.05 * 0.02);
  EXPECT_NEAR(mean / n, 0.0, 5 * 0.02 / std::sqrt(n));
  // angle error: noise and quantization add variances (res^2 / 12)
  const double expected = std::sqrt(0.002 * 0.002 + std::pow(p.encoders.resolution, 2) / 12);
  EXPECT_NEAR(std::sqrt(sa / n), expected, 0.03 * expected);
}

TEST(Sensors, QuantizationErrorIsBoundedByHalfAStep) {
  const double res = 2 * kPi / 4096;
  for (double a = -1.0; a < 1.0; a += 1e-4)
    EXPECT_LE(std::abs(quantize(a, res) - a), res / 2 + 1e-15);
}

TEST(Sensors, FilteredRatesTrackTheTrueRates) {
  // a 1.5 rad/s swing through a 3 Hz first-order differentiator: lag ~ 1 / (2 pi 3) s
  SensorParams p;
  p.enabled = true;
  SensorSuite s(p, 0.02);
  s.reset(moving_truth(0));
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const PlantState x = moving_truth(0.02 * k);
    const Measurement& m = s.measure(x, 0.02 * k);
    if (k > 100) worst = std::max(worst, std::abs(m.load.phi_dot - load_angles(x).phi_dot));
  }
  // amplitude 0.3 rad/s, phase lag atan(1.5 / (2 pi 3)) = 4.5 deg plus half a step: <= 0.04
  EXPECT_LT(worst, 0.04);
}

TEST(Sensors, DropoutFadesTheEstimateAndTheFeedbackAndTheControllerFlies) {
  Scenario s;
  s.wind_N = Vec3(1.5, -1, 0);
  s.damping.mode = *parse_damping_mode("zv+df+sigmoid");
  s.sensors.enabled = true;
  s.sensors.encoders.dropout_start = 20.0;
  s.sensors.encoders.dropout_end = 30.0;
  double min_gain_in = 1.0, max_est = 0.0;
  std::size_t invalid = 0;
  const RunMetrics m = run_scenario(s, [&](const StepRecord& r) {
    const bool in = r.t >= 20.0 && r.t < 30.0 - 1e-9;
    EXPECT_EQ(r.measured.load_valid, !in) << r.t;
    if (in) ++invalid;
    if (r.t > 22.5 && r.t < 30.0) {  // after the 2 s blend
      min_gain_in = std::min(min_gain_in, r.schedule_gain);
      max_est = std::max({max_est, std::abs(r.measured.load.phi), std::abs(r.measured.load.theta)});
      EXPECT_LE(r.schedule_gain, 1e-12);
    }
  });
  EXPECT_EQ(invalid, 500u);
  EXPECT_EQ(max_est, 0.0);  // faded to hanging straight after dropout_fade
  EXPECT_EQ(m.controller_faults, 0u);
  EXPECT_LT(m.final_position_error_m, 0.05);
}

}  // namespace
}  // namespace slung

// ---- the IMU ------------------------------------------------------------------------------

namespace slung {
namespace {

TEST(Imu, NoiseBiasAndBiasWalkHaveTheirStatistics) {
  ImuParams p;
  p.enabled = true;
  p.accel_noise = 0.05;
  p.gyro_noise = 0.004;
  const double dt = 0.02;
  const int n = 40000;
  ImuTruth truth;
  truth.specific_force_B = Vec3(0.3, -0.2, -9.81);
  truth.rate_B = Vec3(0.01, 0.02, -0.03);
  // white noise only: its standard deviation (standard error sigma / sqrt(6n) = 0.2 %)
  {
    Imu imu(p, dt, 11);
    double sf = 0.0, sw = 0.0, mean = 0.0;
    Vec3 f, w;
    for (int k = 0; k < n; ++k) {
      imu.measure(truth, dt * k, f, w);
      sf += (f - truth.specific_force_B).squaredNorm();
      sw += (w - truth.rate_B).squaredNorm();
      mean += (f - truth.specific_force_B).x();
    }
    EXPECT_NEAR(std::sqrt(sf / (3 * n)), 0.05, 0.05 * 0.02);
    EXPECT_NEAR(std::sqrt(sw / (3 * n)), 0.004, 0.004 * 0.02);
    EXPECT_NEAR(mean / n, 0.0, 5 * 0.05 / std::sqrt(n));
  }
  // a constant bias, drawn once per run: over 400 runs (seeds) its spread is accel_bias
  {
    ImuParams b;
    b.enabled = true;
    b.accel_bias = 0.1;
    b.gyro_bias = 0.002;
    double sa = 0.0, sg = 0.0;
    const int runs = 400;
    for (int r = 0; r < runs; ++r) {
      Imu imu(b, dt, 1000 + r);
      Vec3 f0, w0, f1, w1;
      imu.measure(truth, 0.0, f0, w0);
      imu.measure(truth, 50.0, f1, w1);
      ASSERT_EQ(f0, f1);  // no walk, no noise: the same bias all run
      sa += (f0 - truth.specific_force_B).squaredNorm();
      sg += (w0 - truth.rate_B).squaredNorm();
    }
    // 3 x 400 draws: standard error of the std estimate 2 %; 10 % is five of them
    EXPECT_NEAR(std::sqrt(sa / (3 * runs)), 0.1, 0.01);
    EXPECT_NEAR(std::sqrt(sg / (3 * runs)), 0.002, 0.0002);
  }
  // the bias walk: after T seconds its variance is drift^2 T (over 400 runs)
  {
    ImuParams d;
    d.enabled = true;
    d.accel_bias_drift = 0.01;
    const double T = 100.0;
    double s2 = 0.0;
    const int runs = 400;
    for (int r = 0; r < runs; ++r) {
      Imu imu(d, dt, 5000 + r);
      Vec3 f, w;
      for (int k = 0; dt * k <= T + 1e-9; ++k) imu.measure(truth, dt * k, f, w);
      s2 += (f - truth.specific_force_B).squaredNorm();
    }
    EXPECT_NEAR(std::sqrt(s2 / (3 * runs)), 0.01 * std::sqrt(T), 0.1 * 0.01 * std::sqrt(T));
  }
}

TEST(Imu, SamplesAtItsRateAndHolds) {
  ImuParams p;
  p.enabled = true;
  p.rate = 10.0;  // every 5th step at 50 Hz
  p.accel_noise = 0.1;
  Imu imu(p, 0.02, 3);
  ImuTruth truth;
  Vec3 f, w, last;
  int changes = 0;
  for (int k = 0; k < 500; ++k) {
    imu.measure(truth, 0.02 * k, f, w);
    if (k > 0 && f != last) ++changes;
    last = f;
  }
  EXPECT_EQ(changes, 99);  // samples at 0, 0.1, ..., 9.9 s: 100, so 99 changes after the first
}

// The accelerometer of the simulated vehicle reads the cable's pull: with hover thrust on the
// ideal-force plant and a free swing, m_c (a - g) = F + T n + wind, so the period-averaged
// specific force equals the mean of (F + T n) / m_c over the period, computed here from the
// plant's own tension formula at the plant steps (an independent path: the IMU differences
// the velocity).
TEST(Imu, TheVehiclesAccelerometerReadsThePullOfTheCable) {
  VehicleConfig c;
  c.initial.position_N = Vec3(0, 0, -10);
  c.initial.load = LoadAngles{0.1, -0.15, 0.0, 0.0};
  c.system.load.damping = 0.0;
  VehicleModel v(c);
  const double g = c.system.gravity, mc = c.system.vehicle.mass;
  const Vec3 F(0.0, 0.0, -c.system.total_mass() * g);
  AttitudeSetpoint sp;
  // at rest before any step: -g vertically
  EXPECT_NEAR((v.imu_truth().specific_force_B - Vec3(0, 0, -g)).norm(), 0.0, 1e-15);
  double worst = 0.0, pull = 0.0;
  for (int k = 0; k < 200; ++k) {
    Vec3 mean = Vec3::Zero();
    // the same plant steps as advance() (RK4 at plant_period), tension at each step's start
    // and end (trapezoid)
    VehicleModel probe = v;
    for (int i = 0; i < c.substeps; ++i) {
      const PlantState& x0 = probe.plant();
      const Vec3 f0 = (F + cable_tension(x0, probe.wind_input(F), c.system) * x0.n_N) / mc;
      probe.advance(F, sp, 1);
      const PlantState& x1 = probe.plant();
      const Vec3 f1 = (F + cable_tension(x1, probe.wind_input(F), c.system) * x1.n_N) / mc;
      mean += 0.5 * (f0 + f1) / c.substeps;
    }
    v.advance(F, sp, c.substeps);
    const Vec3 imu = v.imu_truth().specific_force_B;  // level: body = NED
    worst = std::max(worst, (imu - mean).norm());
    pull = std::max(pull, mean.head<2>().norm());
  }
  EXPECT_GT(pull, 0.15);  // m_L g sin(0.18 rad) / m_c = 0.17 m/s^2 at the start
  // the trapezoid's error over a 1 ms step of a 1.5 rad/s swing is O(dt^2 w^2 |T n| / m_c):
  // about 1e-6 m/s^2; the swing's pull itself is about 0.1 m/s^2
  EXPECT_LT(worst, 1e-5);
}

TEST(Imu, TheAttitudeLoopsGyroAndAttitudeReachTheMeasurement) {
  Config cfg = resolve(Scenario{});
  cfg.vehicle.plant = kAttitudeLoopPlant;
  cfg.sensors.enabled = true;
  cfg.sensors.imu.enabled = true;
  SimulatedVehicle sim(cfg.vehicle, cfg.sensors, cfg.control_period);
  StepRecord rec;
  rec.attitude.roll = 0.1;
  rec.attitude.thrust = cfg.controller.attitude.hover_thrust;
  rec.attitude.thrust_force = cfg.controller.attitude.hover_force;
  for (int k = 0; k < 50; ++k) {
    rec.t = k * cfg.control_period;
    ASSERT_TRUE(sim.sense(rec));
    sim.actuate(rec, false);
  }
  rec.t = 50 * cfg.control_period;
  sim.sense(rec);
  const AttitudeState& a = sim.vehicle().attitude();
  EXPECT_TRUE(rec.measured.imu_valid);
  // no noise configured: the gyro reads the body rates, the attitude the autopilot's
  EXPECT_NEAR((rec.measured.rate_B - a.omega_B).norm(), 0.0, 1e-15);
  EXPECT_NEAR((rec.measured.attitude_rpy - euler_zyx(a.q_NB)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(rec.measured.attitude_rpy.x(), 0.1, 0.01);  // it rolled to the set-point
  // without an IMU the measurement says so
  cfg.sensors.imu.enabled = false;
  SimulatedVehicle blind(cfg.vehicle, cfg.sensors, cfg.control_period);
  rec.t = 0.0;
  blind.sense(rec);
  EXPECT_FALSE(rec.measured.imu_valid);
}

}  // namespace
}  // namespace slung
