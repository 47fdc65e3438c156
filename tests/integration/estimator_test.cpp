// The swing estimator (estimation/swing_estimator.hpp) against the simulated truth: the load's
// angles from the UAV's IMU and attitude alone, in the flight scenarios.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/core/math.hpp"
#include "slung/estimation/swing_estimator.hpp"
#include "slung/estimation/swing_load_estimator.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "slung/model/wind.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {
namespace {

struct Errors {
  double angle_rms_deg = 0, angle_max_deg = 0, rate_rms_degps = 0;
  double tail_bias_deg = 0;  ///< |mean angle error| over the last 10 s (the load at rest)
  std::size_t skipped = 0;
};

Errors fly(const std::string& file, const std::vector<std::string>& sets = {}) {
  const Scenario s = io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/" + file, sets);
  const Config c = resolve(s);
  Simulator sim(c);
  // the filter as the scenario resolves it (the controllers' model, the drag areas), with
  // the accelerometer noise the IMU has
  SwingEstimatorParams p = SwingLoadEstimator::resolve(
      c.controller.estimator.params.value<SwingLoadEstimatorParams>(kSwingEstimatorKey),
      c.controller.estimator.context);
  p.accel_noise = std::max(c.sensors.imu.accel_noise, 0.01);
  SwingEstimator est(p);
  Errors e;
  double sa = 0, sr = 0;
  std::size_t n = 0, tail = 0;
  Vec2 tail_sum = Vec2::Zero();
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    est.update(r.measured.specific_force_B, r.measured.attitude_rpy, c.control_period);
    const LoadAngles a = est.angles();
    EXPECT_TRUE(std::isfinite(a.phi) && std::isfinite(a.theta) && std::isfinite(a.phi_dot) &&
                std::isfinite(a.theta_dot));
    if (r.t < 5.0) continue;  // the first 5 s: converging from hanging straight
    const double ep = (a.phi - r.load.phi) * kRadToDeg, et = (a.theta - r.load.theta) * kRadToDeg;
    const double rp = (a.phi_dot - r.load.phi_dot) * kRadToDeg,
                 rt = (a.theta_dot - r.load.theta_dot) * kRadToDeg;
    sa += ep * ep + et * et;
    sr += rp * rp + rt * rt;
    e.angle_max_deg = std::max({e.angle_max_deg, std::abs(ep), std::abs(et)});
    ++n;
    if (r.t > c.simulation.duration - 10.0) {
      tail_sum += Vec2(ep, et);
      ++tail;
    }
  }
  e.tail_bias_deg = (tail_sum / static_cast<double>(tail)).norm();
  e.angle_rms_deg = std::sqrt(sa / (2.0 * static_cast<double>(n)));
  e.rate_rms_degps = std::sqrt(sr / (2.0 * static_cast<double>(n)));
  e.skipped = est.skipped();
  std::printf(
      "%s: angle RMS %.3f deg, max %.3f deg, rate RMS %.3f deg/s, mean over the last 10 s "
      "%.3f deg, skipped %zu\n",
      file.c_str(), e.angle_rms_deg, e.angle_max_deg, e.rate_rms_degps, e.tail_bias_deg, e.skipped);
  return e;
}

// Without noise or wind the filter's model is the plant's (eqs. (12)-(19), the attitude loop
// only rotating the thrust): the estimate follows the 20 deg swing of the step to within the
// model's own simplifications (the cable damping d and the attitude's half-period lag
// against the averaged specific force). Measured: 0.041 deg RMS, 0.23 deg max.
TEST(SwingEstimator, FollowsTheSwingFromTheImuAloneWithoutNoiseOrWind) {
  const Errors e =
      fly("step_flight.yaml", {"sensors.enabled=false", "wind.turbulence.w20=0",
                               "wind.load_drag_area=0", "wind.drag_area=0", "load.damping=0"});
  EXPECT_LT(e.angle_rms_deg, 0.1);
  EXPECT_LT(e.angle_max_deg, 1.0);
  EXPECT_LT(e.rate_rms_degps, 0.2);
  EXPECT_EQ(e.skipped, 0u);
}

// The flight scenario's IMU noise, bias and walk and its Dryden gusts on the UAV's drag, with
// no drag on the load: under 1 deg RMS (measured 0.88 deg, max 2.2 deg, rates 1.4 deg/s).
// The gusts' force on the UAV reads like a swing of up to 10 deg on the accelerometer; the
// pendulum's dynamics tell them apart. Bounds: the (1 deg RMS, 3 deg max, 3 deg/s).
TEST(SwingEstimator, SeparatesTheSwingFromGustsAndImuErrors) {
  const Errors e = fly("step_flight.yaml", {"wind.load_drag_area=0"});
  EXPECT_LT(e.angle_rms_deg, 1.0);
  EXPECT_LT(e.angle_max_deg, 3.0);
  EXPECT_LT(e.rate_rms_degps, 3.0);
  EXPECT_EQ(e.skipped, 0u);
}

// A steady force on the load (its drag in the mean wind) deflects the cable; at rest the
// UAV then feels T n + its own drag = the sum of both drags, whatever the split, so the
// accelerometer alone cannot see the deflection. The filter's drag model (the drag areas
// of controller.model.*, auto = the scenario's) reads the air's velocity from the UAV's
// own drag and puts the load's into the pendulum, which makes it observable. Without the
// model the estimate misses the deflection: 0.5 rho CdA |v|^2 = 0.077 N on the load in
// 3.54 m/s of wind deflects it atan(0.077 / (m_L g)) = 1.79 deg, and the mean error at the
// end of the step (the load at rest, no gusts) is that within 20 % (measured 1.47 deg);
// with the model it is 0.03 deg (bound 0.2 deg). The accelerometer's own bias stays
// unobservable: it tilts the effective gravity the pendulum hangs along (0.05 m/s^2:
// 0.3 deg); the last case has neither and is under 0.2 deg without the drag model.
TEST(SwingEstimator, TheLoadsDragIsObservableOnlyThroughTheDragModel) {
  const double v2 = 2.5 * 2.5 * 2;  // wind.velocity [2.5, 2.5, 0] of step_flight
  const double drag = 0.5 * 1.225 * 0.01 * v2;
  const double deflection = std::atan(drag / (0.25 * 9.81)) * kRadToDeg;
  const Errors without_model =
      fly("step_flight.yaml", {"wind.turbulence.w20=0", "controller.model.load_drag_area=0"});
  EXPECT_NEAR(without_model.tail_bias_deg, deflection, 0.2 * deflection);
  const Errors with_model = fly("step_flight.yaml", {"wind.turbulence.w20=0"});
  EXPECT_LT(with_model.tail_bias_deg, 0.2);
  const Errors neither =
      fly("step_flight.yaml", {"wind.turbulence.w20=0", "wind.load_drag_area=0",
                               "sensors.imu.accel_bias=0", "sensors.imu.accel_bias_drift=0"});
  EXPECT_LT(neither.tail_bias_deg, 0.2);
}

// The targets with encoders off, on the flight scenarios as they are (the flight
// IMU's noise, bias and walk, Dryden gusts, drag on the UAV and the load, the step's 20
// deg swing or the figure-8's continuous motion), after the first 5 s: angle RMS <= 1 deg,
// max <= 3 deg, rate RMS <= 3 deg/s. Measured: step_flight 0.45 deg, 1.31 deg, 0.75 deg/s;
// figure8_flight 0.44 deg, 1.47 deg, 0.75 deg/s. Without the drag model the figure-8 gave
// 1.62 deg RMS and 6.2 deg max (docs/estimation.md).
TEST(SwingEstimator, MeetsTheTargetsOnTheFlightScenarios) {
  for (const char* file : {"step_flight.yaml", "figure8_flight.yaml"}) {
    const Errors e = fly(file, {});
    EXPECT_LT(e.angle_rms_deg, 1.0) << file;
    EXPECT_LT(e.angle_max_deg, 3.0) << file;
    EXPECT_LT(e.rate_rms_degps, 3.0) << file;
    EXPECT_EQ(e.skipped, 0u) << file;
  }
}

TEST(SwingEstimator, BadInputIsSkippedAndTheEstimateStaysFinite) {
  SwingEstimator est(SwingEstimatorParams{});
  est.reset(LoadAngles{0.1, -0.05, 0.0, 0.0});
  const LoadAngles a0 = est.angles();
  EXPECT_NEAR(a0.phi, 0.1, 1e-12);
  EXPECT_NEAR(a0.theta, -0.05, 1e-12);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  est.update(Vec3(nan, 0, -9.81), Vec3::Zero(), 0.02);
  est.update(Vec3(0, 0, -9.81), Vec3(0, std::numeric_limits<double>::infinity(), 0), 0.02);
  est.update(Vec3(0, 0, -9.81), Vec3::Zero(), 0.0);
  est.update(Vec3(0, 0, -9.81), Vec3::Zero(), nan);
  EXPECT_EQ(est.skipped(), 4u);
  EXPECT_EQ(est.angles().phi, a0.phi);  // skipped: nothing moved
  // absurd but finite readings: the estimate stays inside the unit disc and finite
  for (int k = 0; k < 500; ++k) est.update(Vec3(1e6, -1e6, 1e6), Vec3(3, -3, 3), 0.02);
  const LoadAngles a = est.angles();
  EXPECT_TRUE(std::isfinite(a.phi) && std::isfinite(a.theta) && std::isfinite(a.phi_dot) &&
              std::isfinite(a.theta_dot));
  EXPECT_TRUE(est.covariance().allFinite());
}

// A restart starts from the quasi-static cable direction, not hanging straight: under a
// steady 1 m/s^2 pull north (the effective gravity s = g e_z - a leaning 5.8 deg back), a
// reading that loses the step's numbers restarts the filter, and right after it the cable
// lies along the mean of s (theta_L = asin(-1 / |s|) = -5.82 deg), where a start hanging
// straight would put it at 0 and leave it to swing back over a period.
TEST(SwingEstimator, ARestartStartsFromTheQuasiStaticDirection) {
  SwingEstimator est(SwingEstimatorParams{});
  est.reset();
  const Vec3 f_B(1.0, 0.0, -9.81);  // level, accelerating north at 1 m/s^2
  for (int k = 0; k < 2000; ++k) est.update(f_B, Vec3::Zero(), 0.02);
  EXPECT_EQ(est.restarts(), 0u);
  est.update(Vec3(1e200, 0.0, -9.81), Vec3::Zero(), 0.02);  // finite, but the step overflows
  ASSERT_EQ(est.restarts(), 1u);
  EXPECT_EQ(est.quasi_static_restarts(), 1u);
  const double theta = std::asin(-1.0 / std::hypot(1.0, 9.81));
  EXPECT_NEAR(est.angles().theta, theta, 1e-3);  // the mean of s over 40 s of the same s
  EXPECT_NEAR(est.angles().phi, 0.0, 1e-6);
  EXPECT_NEAR(est.angles().theta_dot, 0.0, 1e-12);
  // a fresh start (reset) forgets the mean: the first restart after it hangs straight
  est.reset();
  est.update(Vec3(1e200, 0.0, -9.81), Vec3::Zero(), 0.02);
  EXPECT_EQ(est.restarts(), 1u);
  EXPECT_EQ(est.quasi_static_restarts(), 0u);
  EXPECT_NEAR(est.angles().theta, 0.0, 1e-12);
}

// A glitch that throws the estimate to the edge of the unit disc (the accelerometer reading
// 3 g sideways for half a second, as a mis-timed log or a hard landing would) must not
// freeze it there: once the readings are a still hover again (the load hanging, body x
// and y reading 0), the estimate comes back to hanging within 10 s and the filter takes its
// samples again. This froze for good when a step that would leave the disc was dropped
// whole: every later step started from the same edge and was dropped too.
TEST(SwingEstimator, AGlitchToTheEdgeOfTheDiscDoesNotFreezeIt) {
  for (const bool identify : {false, true}) {
    SwingEstimatorParams p;
    p.identify = identify;
    SwingEstimator est(p);
    est.reset();
    const Vec3 hover(0.0, 0.0, -9.81);
    for (int k = 0; k < 250; ++k) est.update(hover, Vec3::Zero(), 0.02);
    for (int k = 0; k < 25; ++k) est.update(Vec3(30.0, -30.0, -9.81), Vec3::Zero(), 0.02);
    const std::size_t skipped_at_glitch = est.skipped();
    for (int k = 0; k < 500; ++k) est.update(hover, Vec3::Zero(), 0.02);
    const LoadAngles a = est.angles();
    // hanging again: within 2 deg (the filter's own spread at hover is a fraction of that)
    EXPECT_LT(std::abs(a.phi), 2.0 * kDegToRad) << "identify " << identify;
    EXPECT_LT(std::abs(a.theta), 2.0 * kDegToRad) << "identify " << identify;
    // and it takes its samples again: at most a second of the 10 s dropped
    EXPECT_LE(est.skipped() - skipped_at_glitch, 50u) << "identify " << identify;
    // an identified cable stays inside its stated range, and can still move
    EXPECT_GE(est.length(), p.min_fraction * p.load_length);
    EXPECT_LE(est.length(), p.max_fraction * p.load_length);
    EXPECT_TRUE(est.covariance().allFinite());
  }
}

// set_velocity: the UAV's change of velocity moves its drag through the quadratic law, as a
// steady wind would (analytic): still air (b = 0), then the UAV at 1 m/s north: the air at
// -1 m/s relative, b = -k_U / m_c; at 2 m/s, b = -4 k_U / m_c (k_U = rho CdA / 2). The
// prediction alone (no correction), hanging straight and level. A NaN velocity forgets the
// last one: the next velocity is a new start, not a jump.
TEST(SwingEstimator, TheUavsVelocityMovesItsDragQuadratically) {
  SwingEstimatorParams p;
  p.drag_area = 0.1;
  p.load_drag_area = 0.01;
  SwingEstimator est(p);
  const double k = 0.5 * p.air_density * p.drag_area / p.vehicle_mass;
  const Vec3 hang(0.0, 0.0, -p.gravity);
  est.set_velocity(Vec3::Zero());
  est.predict(hang, Vec3::Zero(), 0.02);
  EXPECT_EQ(est.state()(4), 0.0);
  est.set_velocity(Vec3(1.0, 0.0, 0.0));
  est.predict(hang, Vec3::Zero(), 0.02);
  // within 1e-3: the air is read from b with |F_U| smoothed near 0 (by 1e-6 N^2), which
  // reads 0.06 N of drag 7e-5 slow (measured)
  EXPECT_NEAR(est.state()(4), -k, 1e-3 * k);
  EXPECT_NEAR(est.state()(5), 0.0, 1e-12);
  est.set_velocity(Vec3(2.0, 0.0, 0.0));
  est.predict(hang, Vec3::Zero(), 0.02);
  EXPECT_NEAR(est.state()(4), -4.0 * k, 4e-3 * k);
  est.set_velocity(Vec3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0));
  est.set_velocity(Vec3(5.0, 0.0, 0.0));
  est.predict(hang, Vec3::Zero(), 0.02);
  EXPECT_NEAR(est.state()(4), -4.0 * k, 4e-3 * k);
  // a skipped step (no finite sample) keeps the change for the next: 5 -> 6 -> 7 m/s is the
  // air from -2 to -4 m/s, b = -16 k_U / m_c
  est.set_velocity(Vec3(6.0, 0.0, 0.0));
  est.predict(Vec3(std::numeric_limits<double>::quiet_NaN(), 0.0, -p.gravity), Vec3::Zero(), 0.02);
  est.set_velocity(Vec3(7.0, 0.0, 0.0));
  est.predict(hang, Vec3::Zero(), 0.02);
  EXPECT_NEAR(est.state()(4), -16.0 * k, 16e-3 * k);
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

RunMetrics run_file(const std::string& file, const std::vector<std::string>& sets) {
  return run_scenario(
      io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/" + file, sets));
}

// estimator.type imu: the controller and the damping fly on the estimate, no encoder read.
// The issue asks that damping on the estimate keep 80 % of the cut of the oscillation about
// the mean that it gets with encoders (against `none` on encoders, same seeds). Measured
// (none / damped on encoders / damped on the estimate, deg): step_flight zv+df+sigmoid
// 2.385 / 0.656 / 0.747 (95 %), zvd+dfm 2.385 / 0.630 / 0.734 (94 %); figure8_flight
// zv+df+sigmoid 7.471 / 2.538 / 2.520 (100 %), zvd+dfm 7.471 / 1.884 / 1.986 (98 %).
TEST(SwingEstimator, TheDampingFliesOnTheEstimate) {
  for (const char* file : {"step_flight.yaml", "figure8_flight.yaml"}) {
    const double none = run_file(file, {"damping.mode=none"}).oscillation_rms_deg;
    for (const char* mode : {"zv+df+sigmoid", "zvd+dfm"}) {
      const std::string m = std::string("damping.mode=") + mode;
      const double enc = run_file(file, {m}).oscillation_rms_deg;
      const RunMetrics imu = run_file(file, {m, "estimator.type=imu"});
      EXPECT_EQ(imu.status, RunStatus::kCompleted) << file << " " << mode;
      const double kept = (none - imu.oscillation_rms_deg) / (none - enc);
      std::printf("%s %s: oscillation none %.3f, encoders %.3f, estimate %.3f deg: %.0f %%\n", file,
                  mode, none, enc, imu.oscillation_rms_deg, 100 * kept);
      EXPECT_GT(kept, 0.8) << file << " " << mode;
    }
  }
}

TEST(SwingEstimator, TheScenarioSaysWhatTheEstimatorNeeds) {
  try {
    (void)io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_flight.yaml",
                            {"estimator.type=imu", "sensors.imu.enabled=false"});
    FAIL() << "accepted an estimator without an IMU";
  } catch (const io::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("estimator.type = imu needs the IMU"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

struct Identified {
  double start = -1.0;                   ///< first step the identifier corrected L and m_L [s]
  double length = 0.0, load_mass = 0.0;  ///< after 20 s of identification (of swing)
  double at = -1.0;                      ///< when that was [s]
  double final_length = 0.0, final_mass = 0.0;
  std::size_t retunes = 0;
  double final_tuning = 0.0;
  RunStatus status = RunStatus::kCompleted;
};

Identified identify(const std::string& file, const std::vector<std::string>& sets) {
  std::vector<std::string> all = {"estimator.type=imu", "estimator.identify=true"};
  all.insert(all.end(), sets.begin(), sets.end());
  const Scenario s = io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/" + file, all);
  Simulator sim(resolve(s));
  Identified id;
  while (!sim.done()) {
    const StepRecord& r = sim.step();
    if (id.start < 0.0 && r.estimate.identifying) id.start = r.t;
    if (id.at < 0.0 && r.estimate.identify_time >= 20.0) {
      id.length = r.estimate.length;
      id.load_mass = r.estimate.load_mass;
      id.at = r.t;
    }
    id.final_length = r.estimate.length;
    id.final_mass = r.estimate.load_mass;
    id.retunes = r.estimate.retunes;
    id.final_tuning = r.estimate.tuning_length;
  }
  std::printf("%s:", file.c_str());
  for (const auto& x : sets) std::printf(" %s", x.c_str());
  std::printf(
      ": identifying from %.2f s; after 20 s of it (at %.2f s) L %.3f m, m_L %.4f kg; at the "
      "end L %.3f m, m_L %.4f kg, damping tuned for %.3f m after %zu retunes\n",
      id.start, id.at, id.length, id.load_mass, id.final_length, id.final_mass, id.final_tuning,
      id.retunes);
  return id;
}

// The identification target, where the filter's model holds: the paper's step
// (true specific force, no gusts; the cable's own damping d is the one thing the filter
// does not model), the controller, the damping's tuning and the estimator all believing a
// cable and a payload 20 % off (4.2 m and 0.25 kg in truth). After 20 s of swing (of
// identification, est_identify_s) the cable is within 5 % and the payload within 10 %
// (measured: L 4.13-4.20 m, m_L 0.250 kg), and the damping retuned to it.
TEST(SwingEstimator, IdentifiesTheCableAndThePayloadFromA20PercentWrongGuess) {
  for (const char* length : {"3.36", "5.04"}) {
    for (const char* mass : {"0.2", "0.3"}) {
      const Identified id = identify(
          "step.yaml", {std::string("controller.model.load_length=") + length,
                        std::string("controller.model.load_mass=") + mass, "damping.mode=none"});
      ASSERT_GE(id.at, 0.0) << length << " " << mass;
      EXPECT_NEAR(id.length, 4.2, 0.05 * 4.2) << length << " " << mass;
      EXPECT_NEAR(id.load_mass, 0.25, 0.1 * 0.25) << length << " " << mass;
      EXPECT_GE(id.retunes, 1u) << length << " " << mass;
      EXPECT_NEAR(id.final_tuning, 4.2, 0.05 * 4.2) << length << " " << mass;
    }
  }
}

// In flight (the IMU's noise, bias and walk, gusts on the UAV and the load), from the same
// four 20 % wrong guesses, on both flight scenarios: with their own seeds, the issue's
// targets (after 20 s of swing the cable within 5 % and the payload within 10 %); with
// four other gust and sensor seeds each (so that the tuning is not one seed's), the cable
// within 6 % 20 s on. At the end the cable within 5 % on every seed. Measured
// (docs/estimation.md): 20 s on, the cable within 2.0 % on step_flight and 3.6 % on
// figure8_flight with their own seeds; over all 40 runs within 5 % but one (-5.5 %,
// figure8_flight seed 4 from 3.36 m and 0.2 kg), within 3.3 % at the end; the payload
// within 6 %.
TEST(SwingEstimator, InGustsTheCableIsFoundFromEachGuessOnEachSeed) {
  for (const char* file : {"step_flight.yaml", "figure8_flight.yaml"}) {
    for (const char* seed : {"", "1", "2", "3", "4"}) {
      const double bound = *seed ? 0.06 : 0.05;
      for (const char* length : {"3.36", "5.04"}) {
        for (const char* mass : {"0.2", "0.3"}) {
          std::vector<std::string> sets = {std::string("controller.model.load_length=") + length,
                                           std::string("controller.model.load_mass=") + mass,
                                           "damping.mode=none"};
          if (*seed) {
            sets.push_back(std::string("wind.turbulence.seed=") + seed);
            sets.push_back(std::string("sensors.seed=") + seed);
          }
          const Identified id = identify(file, sets);
          ASSERT_GE(id.at, 0.0) << file << " " << seed << " " << length << " " << mass;
          EXPECT_NEAR(id.length, 4.2, bound * 4.2) << file << " " << seed << " " << length << mass;
          EXPECT_NEAR(id.final_length, 4.2, 0.05 * 4.2) << file << " " << seed << " " << length;
          EXPECT_NEAR(id.load_mass, 0.25, 0.1 * 0.25) << file << " " << seed << " " << length;
        }
      }
    }
  }
}

// With the damping on the estimate the swing is small, and the cable is not found in 20 s
// (docs/estimation.md: the limits). The filter's spread of L then stays above the 3 % that
// retunes, and the mass's (the thrust map's error and the z bias included) above a third of
// the difference, so the loop keeps the configured cable and payload (no retune) and flies
// exactly as without identification (measured: the same oscillation to the last digit).
TEST(SwingEstimator, InGustsTheLoopIsLeftAlone) {
  for (const char* length : {"3.36", "5.04"}) {
    for (const char* mass : {"0.2", "0.3"}) {
      const std::vector<std::string> sets = {std::string("controller.model.load_length=") + length,
                                             std::string("controller.model.load_mass=") + mass};
      std::vector<std::string> damped = sets;
      damped.push_back("damping.mode=zv+df+sigmoid");
      damped.push_back("estimator.type=imu");
      const RunMetrics without = run_scenario(
          io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_flight.yaml", damped));
      const Identified id = identify("step_flight.yaml", damped);
      EXPECT_EQ(id.retunes, 0u) << length << " " << mass;
      damped.push_back("estimator.identify=true");
      const RunMetrics with = run_scenario(
          io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_flight.yaml", damped));
      EXPECT_EQ(with.status, RunStatus::kCompleted);
      std::printf(
          "  zv+df+sigmoid on the estimate: oscillation %.3f deg without identification, "
          "%.3f with; estimate error %.2f / %.2f deg RMS\n",
          without.oscillation_rms_deg, with.oscillation_rms_deg, without.estimate_error_rms_deg,
          with.estimate_error_rms_deg);
      EXPECT_LE(with.oscillation_rms_deg, 1.05 * without.oscillation_rms_deg) << length << mass;
      EXPECT_LE(with.estimate_error_rms_deg, 1.05 * without.estimate_error_rms_deg)
          << length << mass;
    }
  }
}

// estimator.identify_first (scenarios/identify_flight.yaml): the first leg of step_flight
// there and back is flown with the damping held off, so that its swing carries the cable's
// frequency; after 20 s of identification the damping retunes to the identified cable and
// blends in for the leg back. From the four 20 % wrong guesses:
// - the hold ends once 20 s are identified (measured at 20.0-22.0 s), with one retune, to a
//   cable within 5 % (measured 4.12-4.32 m) and the payload within 10 % (0.250-0.258 kg);
// - in calm air with the true specific force (the filter's model holds), the leg back's
//   oscillation about the mean is within 1.2x of the damping tuned for the true cable, and
//   below that of the damping left on the wrong cable (measured 0.030-0.039 deg against
//   0.039 true and 0.060-0.324 wrong);
// - in gusts the leg back's oscillation is within 1.2x of the true cable's (measured
//   0.637-0.718 deg against 0.651; left on the wrong cable 0.611-0.732: in gusts the 20 %
//   error itself costs nothing measurable, docs/estimation.md).
struct Handed {
  RunMetrics metrics;
  double held_until = -1.0;  ///< the last step the damping was held [s]
  std::size_t retunes = 0;
  double tuning = 0.0;               ///< the cable the damping is tuned for at the end [m]
  double mass_at_hand_over = 0.0;    ///< the payload the estimator holds as the hold ends [kg]
  double identified_20s_at = -1.0;   ///< the first step with 20 s of identification [s]
  std::size_t held_off_nominal = 0;  ///< held steps whose reference was not the nominal one
  /// the largest swing from vertical on the leg there and on the leg back [deg]
  double peak_there_deg = 0.0, peak_back_deg = 0.0;
};

Handed hand_over(const std::vector<std::string>& sets) {
  const Scenario s =
      io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/identify_flight.yaml", sets);
  Handed h;
  h.metrics = run(resolve(s), [&](const StepRecord& r) {
    if (r.estimate.damping_held) {
      h.held_until = r.t;
      h.mass_at_hand_over = r.estimate.load_mass;
      // held: mode none, the controller flies the nominal reference itself
      if (!(r.reference.r == r.nominal.r && r.reference.dr == r.nominal.dr)) ++h.held_off_nominal;
    }
    if (h.identified_20s_at < 0.0 && r.estimate.identify_time >= 20.0) h.identified_20s_at = r.t;
    h.retunes = r.estimate.retunes;
    h.tuning = r.estimate.tuning_length;
    const double swing = std::acos(std::cos(r.load.phi) * std::cos(r.load.theta)) * kRadToDeg;
    double& peak = r.waypoint_index == 0 ? h.peak_there_deg : h.peak_back_deg;
    peak = std::max(peak, swing);
  });
  return h;
}

TEST(SwingEstimator, IdentifyFirstHoldsTheDampingThenFliesItRetuned) {
  for (const bool calm : {true, false}) {
    std::vector<std::string> base;
    if (calm) base = {"wind.turbulence.w20=0", "sensors.enabled=false"};
    std::vector<std::string> truth = base;
    truth.insert(truth.end(), {"estimator.identify_first=0", "controller.model.load_length=4.2",
                               "controller.model.load_mass=0.25"});
    const Handed tuned = hand_over(truth);
    EXPECT_LT(tuned.held_until, 0.0);  // identify_first 0: never held
    for (const char* length : {"3.36", "5.04"}) {
      for (const char* mass : {"0.2", "0.3"}) {
        std::vector<std::string> sets = base;
        sets.push_back(std::string("controller.model.load_length=") + length);
        sets.push_back(std::string("controller.model.load_mass=") + mass);
        const Handed h = hand_over(sets);
        sets.push_back("estimator.identify_first=0");
        const Handed wrong = hand_over(sets);
        std::printf(
            "%s, believed %s m, %s kg: held until %.2f s (m_L %.4f kg), %zu retunes, to %.3f m; "
            "the leg back's "
            "oscillation %.3f deg (the true cable's damping %.3f, the wrong one's %.3f); peak "
            "swing there %.2f deg, back %.2f deg (the wrong one's %.2f, %.2f); estimate error "
            "%.2f deg RMS (the wrong one's %.2f)\n",
            calm ? "calm" : "gusts", length, mass, h.held_until, h.mass_at_hand_over, h.retunes,
            h.tuning, h.metrics.oscillation_rms_deg, tuned.metrics.oscillation_rms_deg,
            wrong.metrics.oscillation_rms_deg, h.peak_there_deg, h.peak_back_deg,
            wrong.peak_there_deg, wrong.peak_back_deg, h.metrics.estimate_error_rms_deg,
            wrong.metrics.estimate_error_rms_deg);
        EXPECT_EQ(h.metrics.status, RunStatus::kCompleted) << length << " " << mass;
        // the hold ends in the step the identification reaches 20 s, and not before
        EXPECT_NEAR(h.held_until + 0.02, h.identified_20s_at, 1e-9) << length << " " << mass;
        EXPECT_LT(h.held_until, 25.0) << length << " " << mass;
        EXPECT_EQ(h.held_off_nominal, 0u) << length << " " << mass;
        EXPECT_EQ(h.retunes, 1u) << length << " " << mass;
        EXPECT_NEAR(h.tuning, 4.2, 0.05 * 4.2) << length << " " << mass;
        EXPECT_NEAR(h.mass_at_hand_over, 0.25, 0.1 * 0.25) << length << " " << mass;
        EXPECT_LE(h.metrics.oscillation_rms_deg, 1.2 * tuned.metrics.oscillation_rms_deg)
            << length << " " << mass;
        if (calm) {
          EXPECT_LT(h.metrics.oscillation_rms_deg, wrong.metrics.oscillation_rms_deg)
              << length << " " << mass;
        }
      }
    }
  }
}

// A swing that never reaches the identifier's gate (a hover in still air) holds the damping
// no longer than estimator.identify_first_max, and then hands over on the configured tuning
// (the identified cable is not known to identify_first_sigma).
TEST(SwingEstimator, IdentifyFirstHandsOverAtItsTimeLimit) {
  const Handed h =
      hand_over({"wind.turbulence.w20=0", "sensors.enabled=false", "mission.waypoints=[[0,0,-10]]",
                 "simulation.duration=30", "estimator.identify_first_max=8"});
  EXPECT_NEAR(h.held_until, 8.0, 0.05);
  EXPECT_EQ(h.retunes, 0u);
  EXPECT_DOUBLE_EQ(h.tuning, 3.36);
}

// A mode asked for during the hold is the one handed over to (the hold itself stays), and
// reset() starts the hold again: the run after a reset is the same run.
TEST(SwingEstimator, IdentifyFirstHandsOverToTheModeAskedForAndStartsAgainOnReset) {
  const Scenario s = io::load_scenario(
      std::string(SLUNG_SOURCE_DIR) + "/scenarios/identify_flight.yaml",
      {"wind.turbulence.w20=0", "sensors.enabled=false", "simulation.duration=40"});
  Simulator sim(s);
  auto fly_once = [&] {
    std::vector<double> theta;
    bool asked = false, zvd_after = false;
    while (!sim.done()) {
      const StepRecord& r = sim.step();
      theta.push_back(r.plant.n_N.x());
      if (!asked && r.t >= 5.0) {
        sim.set_damping_mode(*parse_damping_mode("zvd+dfm"));
        asked = true;
      }
      if (r.t < 19.0) {
        EXPECT_TRUE(r.estimate.damping_held) << r.t;
      }
      if (!r.estimate.damping_held && r.t > 30.0)
        zvd_after = sim.damping().mode() == *parse_damping_mode("zvd+dfm");
    }
    EXPECT_TRUE(zvd_after);
    return theta;
  };
  const std::vector<double> first = fly_once();
  sim.reset();
  const std::vector<double> second = fly_once();
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t i = 0; i < first.size(); ++i) ASSERT_EQ(first[i], second[i]) << i;
}

TEST(SwingEstimator, IdentifyFirstNeedsTheIdentifier) {
  try {
    (void)io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/identify_flight.yaml",
                            {"estimator.identify=false"});
    FAIL() << "accepted estimator.identify_first without estimator.identify";
  } catch (const io::ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("estimator.identify_first = 20.0 holds the damping"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

// imu+encoders: the encoders' angles fused into the filter. On step_flight damped, with a
// 10 s encoder dropout (20-30 s) that the IMU bridges: the error after 5 s is 0.077 deg RMS
// and 0.46 deg max against 0.44 and 1.30 with the IMU alone (measured); the fused estimate
// must beat the IMU's by 2x and stay under 0.3 deg RMS (4x the measured).
TEST(SwingEstimator, FusesTheEncodersWhenTheyDeliver) {
  const std::vector<std::string> sets = {"damping.mode=zv+df+sigmoid",
                                         "sensors.encoders.dropout_start=20",
                                         "sensors.encoders.dropout_end=30"};
  auto with = [&](const char* type) {
    std::vector<std::string> all = sets;
    all.push_back(std::string("estimator.type=") + type);
    return run_scenario(
        io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_flight.yaml", all));
  };
  const RunMetrics imu = with("imu"), fused = with("imu+encoders");
  std::printf("imu: %.3f / %.3f deg; imu+encoders: %.3f / %.3f deg\n", imu.estimate_error_rms_deg,
              imu.estimate_error_max_deg, fused.estimate_error_rms_deg,
              fused.estimate_error_max_deg);
  EXPECT_EQ(fused.status, RunStatus::kCompleted);
  EXPECT_LT(fused.estimate_error_rms_deg, 0.5 * imu.estimate_error_rms_deg);
  EXPECT_LT(fused.estimate_error_rms_deg, 0.3);
  EXPECT_LT(fused.estimate_error_max_deg, imu.estimate_error_max_deg);
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

// A run that retuned the damping in flight, reset and run again, is the same run: reset()
// restores the configured tuning exactly (and the estimators start over).
TEST(SwingEstimator, AResetRunRepeatsARunThatRetuned) {
  const Scenario s = io::load_scenario(
      std::string(SLUNG_SOURCE_DIR) + "/scenarios/step.yaml",
      {"estimator.type=imu", "estimator.identify=true", "controller.model.load_length=5.04",
       "controller.model.load_mass=0.3", "damping.mode=none"});
  Simulator sim(s);
  auto fly_once = [&] {
    std::vector<double> theta;
    std::size_t retunes = 0;
    while (!sim.done()) {
      const StepRecord& r = sim.step();
      theta.push_back(r.plant.n_N.x());
      retunes = r.estimate.retunes;
    }
    return std::make_pair(theta, retunes);
  };
  const auto first = fly_once();
  EXPECT_GE(first.second, 1u);  // it did retune
  sim.reset();
  EXPECT_DOUBLE_EQ(sim.damping().params().tuning_length, 5.04);
  const auto second = fly_once();
  EXPECT_EQ(first.first, second.first);
  EXPECT_EQ(first.second, second.second);
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

// The vertical channel against an analytic case: at rest (v_z = 0, measured with 0.02 m/s
// of noise) an accelerometer reading f_N,z = -g + 0.13 carries a bias of 0.13 m/s^2; after
// 20 s the estimate holds it within 3 sigma, and its sigma is below 0.01 m/s^2 (a fit of a
// slope over 20 s of 0.02 m/s noise at 50 Hz: about 0.02 sqrt(12 / (1000 * 20^2)) = 0.0035).
// Non-finite input is skipped.
TEST(VerticalBias, FindsAConstantBiasFromTheVelocity) {
  VerticalBiasEstimator v(0.02, 0.002, 0.1);
  NormalRandom rng(3);
  for (int k = 0; k < 1000; ++k) v.update(-9.81 + 0.13, 0.02 * rng.normal(), 9.81, 0.02);
  std::printf("vertical bias: %.4f +- %.4f m/s^2 (truth 0.13)\n", v.bias(), v.bias_sigma());
  EXPECT_NEAR(v.bias(), 0.13, 3.0 * v.bias_sigma());
  EXPECT_LT(v.bias_sigma(), 0.01);
  const double before = v.bias();
  v.update(std::nan(""), 0.0, 9.81, 0.02);
  v.update(-9.81, std::numeric_limits<double>::infinity(), 9.81, 0.02);
  EXPECT_EQ(v.bias(), before);
}

}  // namespace
}  // namespace slung
