// The swing estimator over 1,000 synthetic flight logs (issue 26's lock-up benchmark): the
// step_flight vehicle flying its step on slung's simulator in gusts (a seed a log), its IMU's
// specific force and attitude recorded at 50 Hz, then spoilt as a real log is: white
// accelerometer noise of 0.02-0.5 m/s^2 (log-uniform, a level a log), stamps with 5 ms RMS
// jitter, and up to three dropouts of up to 2 s each. The estimator runs with the scenario's
// defaults (estimator.type imu, accel_noise 0.05). A log locks up when for 10 s in a row the
// estimate is more than 10 deg from the truth, or does not move by 0.01 deg while the truth
// moves by more than 1 deg. Each recovery of the filter (restart, projection) is counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "slung/estimation/log_estimate.hpp"
#include "slung/io/estimate_job.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

struct Truth {
  double t;
  LoadAngles load;
};

struct Synthetic {
  std::vector<RecordedImu> samples;
  std::vector<Truth> truth;
};

Synthetic synthetic_log(const Scenario& base, std::uint64_t seed, double fixed_noise = 0.0) {
  std::mt19937_64 rng(seed);
  Scenario s = base;
  s.wind_field.turbulence.seed = seed;
  // the IMU as recorded, before the log spoils it
  s.sensors.enabled = true;
  s.sensors.imu.enabled = true;
  s.sensors.imu.accel_noise = s.sensors.imu.gyro_noise = 0.0;
  s.sensors.imu.accel_bias = s.sensors.imu.gyro_bias = 0.0;
  s.sensors.imu.accel_bias_drift = s.sensors.imu.gyro_bias_drift = 0.0;
  s.estimator.type = "encoders";  // the flight itself flies on the encoders
  const Config c = resolve(s);
  Simulator sim(c);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double drawn = 0.02 * std::pow(0.5 / 0.02, u01(rng));  // log-uniform 0.02..0.5
  const double noise = fixed_noise > 0.0 ? fixed_noise : drawn;
  std::normal_distribution<double> n01(0.0, 1.0);
  // dropouts: up to three, each up to 2 s, anywhere after the first 5 s
  std::vector<std::pair<double, double>> gaps;
  const int n_gaps = static_cast<int>(u01(rng) * 4.0);
  for (int i = 0; i < n_gaps; ++i) {
    const double at = 5.0 + u01(rng) * (c.analysis.duration - 10.0);
    gaps.emplace_back(at, at + 2.0 * u01(rng));
  }
  Synthetic out;
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    out.truth.push_back({r.t, r.load});
    bool dropped = false;
    for (const auto& [a, b] : gaps) dropped = dropped || (r.t >= a && r.t < b);
    if (dropped) continue;
    RecordedImu x;
    x.t = r.t + 0.005 * n01(rng);
    x.specific_force_B = r.measured.specific_force_B + noise * Vec3(n01(rng), n01(rng), n01(rng));
    x.attitude_rpy = r.measured.attitude_rpy;
    out.samples.push_back(x);
  }
  return out;
}

struct Verdict {
  bool locked = false;
  double worst_deg = 0.0;
};

// the estimate at each truth instant (the last estimate row at or before it)
Verdict judge(const LogEstimate& e, const std::vector<Truth>& truth) {
  Verdict v;
  std::size_t j = 0;
  double far_since = -1.0, still_since = -1.0;
  LoadAngles still_at{};
  double truth_min = 0.0, truth_max = 0.0;
  for (const Truth& t : truth) {
    while (j + 1 < e.rows.size() && e.rows[j + 1].t <= t.t) ++j;
    if (e.rows.empty() || e.rows[j].t > t.t || t.t < 5.0) continue;
    const LoadAngles& x = e.rows[j].load;
    const double err =
        std::max(std::abs(x.phi - t.load.phi), std::abs(x.theta - t.load.theta)) * kDeg;
    v.worst_deg = std::max(v.worst_deg, err);
    if (err > 10.0) {
      if (far_since < 0.0) far_since = t.t;
      if (t.t - far_since >= 10.0) v.locked = true;
    } else {
      far_since = -1.0;
    }
    const double moved =
        std::max(std::abs(x.phi - still_at.phi), std::abs(x.theta - still_at.theta)) * kDeg;
    const double swing = t.load.theta * kDeg;
    if (still_since < 0.0 || moved > 0.01) {
      still_since = t.t;
      still_at = x;
      truth_min = truth_max = swing;
    } else {
      truth_min = std::min(truth_min, swing);
      truth_max = std::max(truth_max, swing);
      if (t.t - still_since >= 10.0 && truth_max - truth_min > 1.0) v.locked = true;
    }
  }
  return v;
}

TEST(LogLockup, ThousandSyntheticLogsAndNoLockUp) {
  const Scenario base =
      io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_flight.yaml",
                        {"estimator.type=imu", "simulation.duration=60"});
  // the estimator's defaults (step_flight sets its simulated IMU's 0.05 m/s^2; a log's noise
  // is not known: the default, 0.2)
  SwingEstimatorParams params = io::estimator_params(base);
  params.accel_noise = SwingEstimatorParams{}.accel_noise;
  const int logs = 1000;
  // on two threads, each its own logs (the simulator and the estimator share nothing)
  struct Tally {
    int locked = 0;
    std::size_t restarts = 0, quasi_static = 0, projected = 0, gaps = 0, repeated = 0;
    double worst = 0.0;
    std::vector<int> locked_logs;
  };
  Tally part[2];
  auto work = [&](int half) {
    Tally& t = part[half];
    for (int i = half; i < logs; i += 2) {
      const Synthetic s = synthetic_log(base, 1000 + static_cast<std::uint64_t>(i));
      const LogEstimate e = estimate_recorded_swing(s.samples, params);
      const Verdict v = judge(e, s.truth);
      t.locked += v.locked;
      if (v.locked) t.locked_logs.push_back(i);
      t.worst = std::max(t.worst, v.worst_deg);
      t.restarts += e.restarts;
      t.quasi_static += e.quasi_static_restarts;
      t.projected += e.projected;
      t.gaps += e.gaps;
      t.repeated += e.repeated_or_back;
    }
  };
  std::thread other(work, 1);
  work(0);
  other.join();
  const int locked = part[0].locked + part[1].locked;
  const std::size_t restarts = part[0].restarts + part[1].restarts,
                    quasi_static = part[0].quasi_static + part[1].quasi_static,
                    projected = part[0].projected + part[1].projected,
                    gaps = part[0].gaps + part[1].gaps,
                    repeated = part[0].repeated + part[1].repeated;
  const double worst = std::max(part[0].worst, part[1].worst);
  for (const Tally& t : part)
    for (int i : t.locked_logs) ADD_FAILURE() << "log " << i << " locked up";
  std::printf(
      "%d logs: %d locked up; %zu restarts (%zu from the quasi-static direction), %zu "
      "projected, %zu gaps, %zu stamps repeated or back; worst error %.1f deg\n",
      logs, locked, restarts, quasi_static, projected, gaps, repeated, worst);
  RecordProperty("locked", locked);
  RecordProperty("restarts", static_cast<int>(restarts));
  RecordProperty("worst_error_deg", std::to_string(worst));
  EXPECT_EQ(locked, 0);
}

// the RMS of the estimate's error against the truth after 10 s [deg]
double rms_error(const LogEstimate& e, const std::vector<Truth>& truth) {
  std::size_t j = 0, n = 0;
  double sum = 0.0;
  for (const Truth& t : truth) {
    while (j + 1 < e.rows.size() && e.rows[j + 1].t <= t.t) ++j;
    if (e.rows.empty() || e.rows[j].t > t.t || t.t < 10.0) continue;
    const double dp = (e.rows[j].load.phi - t.load.phi) * kDeg;
    const double dt = (e.rows[j].load.theta - t.load.theta) * kDeg;
    sum += dp * dp + dt * dt;
    ++n;
  }
  return n ? std::sqrt(sum / static_cast<double>(2 * n)) : 0.0;
}

TEST(LogLockup, AdaptiveNoiseFollowsTheLogsOwnNoise) {
  // 20 logs with 0.3 m/s^2 of accelerometer noise (six times step_flight's accel_noise), the
  // estimator with that noise assumed, with the default (0.2), and with adaptive_noise from
  // step_flight's
  const Scenario base =
      io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_flight.yaml",
                        {"estimator.type=imu", "simulation.duration=60"});
  const SwingEstimatorParams fixed = io::estimator_params(base);
  SwingEstimatorParams adaptive = fixed, by_default = fixed;
  adaptive.adaptive_noise = true;
  by_default.accel_noise = SwingEstimatorParams{}.accel_noise;
  double e_fixed = 0.0, e_adaptive = 0.0, e_default = 0.0, sigma = 0.0;
  const int logs = 20;
  for (int i = 0; i < logs; ++i) {
    const Synthetic s = synthetic_log(base, 5000 + static_cast<std::uint64_t>(i), 0.3);
    e_fixed += rms_error(estimate_recorded_swing(s.samples, fixed), s.truth) / logs;
    e_default += rms_error(estimate_recorded_swing(s.samples, by_default), s.truth) / logs;
    const LogEstimate a = estimate_recorded_swing(s.samples, adaptive);
    e_adaptive += rms_error(a, s.truth) / logs;
    sigma += a.accel_sigma / logs;
  }
  std::printf(
      "noise 0.3: RMS error %.3f deg (accel_noise 0.05), %.3f deg (the default 0.2), %.3f deg "
      "(adaptive, ending at %.3f m/s^2)\n",
      e_fixed, e_default, e_adaptive, sigma);
  RecordProperty("rms_fixed_deg", std::to_string(e_fixed));
  RecordProperty("rms_adaptive_deg", std::to_string(e_adaptive));
  RecordProperty("rms_default_deg", std::to_string(e_default));
  RecordProperty("adapted_sigma", std::to_string(sigma));
  // the innovations hold the noise and what the model leaves out (gusts on the UAV): the
  // adapted sigma is the noise's to within 30 %, and the error is smaller
  EXPECT_NEAR(sigma, 0.3, 0.09);
  EXPECT_LT(e_adaptive, e_fixed);
  EXPECT_LT(e_default, e_fixed);  // the default is nearer a real IMU's noise than 0.05
}

}  // namespace
}  // namespace slung
