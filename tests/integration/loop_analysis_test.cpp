// The sampled-data loop analysis (analysis/loop_analysis.hpp) against the simulator it
// linearizes: the Simulator is the independent implementation of the same loop (its own
// delay lines, filter, delayed feedback and wiring), so the linear model must predict its
// small-swing response, and the predicted stability boundary must be where simulated runs
// start to grow.
#include "slung/analysis/loop_analysis.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/io/scenario_yaml.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {
namespace {

Config flight_config(const std::string& mode) {
  return resolve(io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_flight.yaml",
                                   {"damping.mode=" + mode}));
}

int index_of(const LoopModel& m, const std::string& name) {
  for (std::size_t i = 0; i < m.state_names.size(); ++i)
    if (m.state_names[i] == name) return static_cast<int>(i);
  return -1;
}

// adds (phi, theta) to the plant's load angles (the loop's block "load"; core/loop_state.hpp)
class PushLoad final : public StateVisitor {
 public:
  PushLoad(double phi, double theta) : phi_(phi), theta_(theta) {}
  void visit(const std::string& name, int, double* data, int size, StateKind) override {
    if (name != "load" || size != 4) return;
    data[0] += phi_;
    data[1] += theta_;
    pushed = true;
  }
  bool writes() const override { return true; }
  bool pushed = false;

 private:
  double phi_, theta_;
};

// the worst load-angle error of the linear model's prediction x* + A^k dx_0 of a 0.05 deg
// push of the load against the Simulator, over 30 s (seven swing periods)
double small_swing_error(const std::string& mode, bool with_drag,
                         const std::string& controller = "backstepping",
                         const std::string& estimator = "encoders", bool in_wind = false) {
  // the as-flown loop (attitude loop with motor lag, GNSS latency 40 ms, encoder rate
  // filter) in calm air without noise, holding its start
  Config c = flight_config(mode);
  c.controller.type = controller;
  c.controller.estimator.type = estimator;
  c.sensors.payload.position_noise = c.sensors.payload.velocity_noise = 0.0;
  c.sensors.imu.accel_noise = c.sensors.imu.gyro_noise = 0.0;
  c.sensors.imu.accel_bias = c.sensors.imu.gyro_bias = 0.0;
  c.sensors.imu.accel_bias_drift = c.sensors.imu.gyro_bias_drift = 0.0;
  if (!in_wind) {
    c.vehicle.wind.velocity_N.setZero();
    c.vehicle.wind_N.setZero();
  }
  c.vehicle.wind.turbulence.wind_speed_20ft = 0.0;
  c.sensors.gnss.position_noise = c.sensors.gnss.velocity_noise = 0.0;
  c.sensors.encoders.noise = c.sensors.encoders.resolution = 0.0;
  c.controller.route.waypoints = {c.controller.initial_position_N};
  // in calm air the drag, quadratic in airspeed, has no linear part: the model leaves out
  // its damping, which grows with the amplitude (with it: 0.8 % error without df, where
  // the swing does not decay). Without drag, what is compared is the loop's structure
  if (!with_drag) c.vehicle.wind.drag_area = c.vehicle.wind.load_drag_area = 0.0;
  const double a = 0.05 * std::numbers::pi / 180.0;
  // 120 s to the steady hover (the analysis's settle_time: the IMU estimator's covariance
  // converged alike), then 30 s
  const std::size_t settle = 6000, compared = 1500;
  c.steps = settle + compared;
  const LoopModel m = linearize_loop(c);
  EXPECT_TRUE(m.valid) << m.why;
  if (!m.valid) return 1.0;
  const int phi = index_of(m, "load[0]"), theta = index_of(m, "load[1]");
  EXPECT_GE(phi, 0);
  EXPECT_GE(theta, 0);
  if (phi < 0 || theta < 0) return 1.0;
  // the Simulator (through its route and reference model) settles in its hover, then the
  // load alone is pushed by (a, -a) at a step where the analysis's map starts (settle is a
  // multiple of m.lift: the slower samplings in the same phase)
  EXPECT_EQ(settle % static_cast<std::size_t>(m.lift), 0u);
  Simulator sim(c);
  for (std::size_t k = 0; k < settle; ++k) sim.step();
  PushLoad push(a, -a);
  sim.visit_state(push);
  EXPECT_TRUE(push.pushed);
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(m.x_star.size());
  dx(phi) = a;
  dx(theta) = -a;
  double worst = 0.0;
  for (std::size_t k = 0; !sim.done(); ++k) {
    const StepRecord& rec = sim.step();
    if (k % static_cast<std::size_t>(m.lift) != 0) continue;
    worst = std::max({worst, std::abs(rec.load.phi - (m.x_star(phi) + dx(phi))),
                      std::abs(rec.load.theta - (m.x_star(theta) + dx(theta)))});
    dx = m.A * dx;
  }
  return worst / a;
}

TEST(LoopAnalysis, LinearModelPredictsTheSimulatedSmallSwing) {
  // the error of a linearization grows with the square of the amplitude (measured: 1.5e-3
  // at 0.2 deg, 1.5e-5 at 0.02 deg for zv+df+sigmoid, whose derivative fit turns the push
  // into a brief commanded acceleration); at 0.05 deg the float rounding of 1500 products
  // with A is far below. Bound 1e-3. With drag the model misses the drag's
  // amplitude-dependent damping; bound 1 %
  for (const char* mode : {"zv+df+sigmoid", "zv+dfm", "zv"}) {
    const double e = small_swing_error(mode, false);
    RecordProperty(std::string("relative_error_") + mode, std::to_string(e));
    EXPECT_LT(e, 1e-3) << mode;
  }
  EXPECT_LT(small_swing_error("zv+df+sigmoid", true), 0.01);
}

TEST(LoopAnalysis, PredictedGainBoundaryIsWhereSimulatedRunsStartToGrow) {
  // step_flight as flown, with its mean wind: measured here 1.280 predicted, 1.283 simulated
  const Config c = flight_config("zv+df+sigmoid");
  const LoopAnalysis a = analyze_loop(c);
  ASSERT_TRUE(a.model.valid) << a.model.why;
  ASSERT_TRUE(a.stable);
  ASSERT_TRUE(std::isfinite(a.gain_margin));
  const double simulated =
      simulated_gain_margin(c, {}, 0.5 * a.gain_margin, 2.0 * a.gain_margin, 0.002);
  // 1 %: the bisection resolves 0.2 %, and a run 120 s long near the boundary tells growth
  // from decay once |z| differs from 1 by ~1e-4, i.e. ~0.5 % in gain
  EXPECT_NEAR(simulated, a.gain_margin, 0.01 * a.gain_margin);
  // and the delay margin (delays move in whole periods): simulated stable one period before
  // it and unstable one period after. At the margin itself |z| exceeds 1 by only 3e-5 here
  // (growth e^0.2 in 120 s, which the decay of the initial transient hides); one period
  // later by 2e-4 (measured growth 1.6)
  ASSERT_TRUE(std::isfinite(a.delay_margin));
  LoopAnalysisOptions before, after;
  before.extra_delay = a.delay_margin - c.control_period;
  after.extra_delay = a.delay_margin + c.control_period;
  EXPECT_LT(simulated_swing_growth(c, before), 1.0);
  EXPECT_GT(simulated_swing_growth(c, after), 1.0);
}

TEST(LoopAnalysis, TheIssuesUnstableGainIsUnstableAndSaysByHowMuch) {
  // G_d = 0.6 in step_flight (issue 11: 92 deg swing in simulation)
  Config c = flight_config("zv+df+sigmoid");
  c.controller.damping.feedback_gain = 0.6;
  const LoopAnalysis a = analyze_loop(c);
  ASSERT_TRUE(a.model.valid);
  EXPECT_FALSE(a.stable);
  EXPECT_GT(a.spectral_radius, 1.0);
  EXPECT_LT(a.gain_margin, 1.0);  // the gain must come down to gain_margin x 0.6
  ASSERT_FALSE(a.swing_modes.empty());
  EXPECT_LT(a.swing_modes.front().damping_ratio, 0.0);
  EXPECT_GT(simulated_swing_growth(c), 1.0);
}

// The run status agrees with the analysis on either side of the boundary (critical G_d
// 0.416 at tau_d 1.34 s on step_flight): the step flown for 200 s, in gusts (seeds 1-3)
// and in calm air. At G_d 0.43 (analysis: radius 1.0004, UNSTABLE) the swing grows about
// 1-2 %/s and every run ends `unstable` (measured: x4.8-10.8 over the growth on seeds 1-3,
// x8.9 calm); at the paper's 0.325 (gain margin 1.28) and at 0.40 (1.04) every run
// completes. Near the boundary gusts make the RMS of a window wander (fits of x1.4-4.4 from
// the smallest window in these stable runs, none steady enough to count: docs/outputs.md).
TEST(LoopAnalysis, TheRunStatusAgreesWithTheAnalysis) {
  for (const double gain : {0.325, 0.40, 0.43}) {
    for (const char* seed : {"", "1", "2", "3"}) {
      std::vector<std::string> sets = {"damping.mode=zv+df+sigmoid",
                                       "damping.feedback_gain=" + std::to_string(gain),
                                       "simulation.duration=200"};
      if (*seed) {
        sets.push_back(std::string("wind.turbulence.seed=") + seed);
        sets.push_back(std::string("sensors.seed=") + seed);
      } else {
        sets.push_back("wind.turbulence.w20=0");
      }
      const Config c = resolve(
          io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/step_flight.yaml", sets));
      const bool stable = analyze_loop(c, {}, false).stable;
      const RunMetrics m = run(c);
      std::printf("G_d %.3f, %s: analysis %s, run %s, growth %.4f 1/s, x%.2f\n", gain,
                  *seed ? seed : "calm", stable ? "stable" : "UNSTABLE", to_string(m.status),
                  m.swing_growth_rate_1ps, m.swing_growth_factor);
      EXPECT_EQ(stable, gain < 0.416) << gain;
      EXPECT_EQ(m.status, stable ? RunStatus::kCompleted : RunStatus::kUnstable)
          << gain << " " << seed;
    }
  }
}

TEST(LoopAnalysis, WithoutFeedbackTheSwingIsThePendulumHeldByTheController) {
  // no df: no margins; the position loop holds the pivot, so the swing mode is the pendulum's
  // sqrt(g/L) (measured 0.7 % below it: the pivot still moves a little), lightly damped
  const Config c = flight_config("zv");
  const LoopAnalysis a = analyze_loop(c);
  ASSERT_TRUE(a.model.valid);
  EXPECT_TRUE(a.stable);
  EXPECT_TRUE(std::isnan(a.gain_margin));
  EXPECT_TRUE(std::isnan(a.delay_margin));
  ASSERT_EQ(a.swing_modes.size(), 2u);
  const double w_p = std::sqrt(c.vehicle.system.gravity / c.vehicle.system.load.length);
  for (const SwingMode& m : a.swing_modes) {
    EXPECT_NEAR(m.frequency, w_p, 0.03 * w_p);
    EXPECT_GT(m.damping_ratio, 0.0);
    EXPECT_LT(m.damping_ratio, 0.1);
  }
  // at zero gain the feedback's history is a pure delay line (eigenvalues 0): the radius is
  // the loop's without df
  const Eigen::MatrixXd map = stability_map(flight_config("zv+df"), {0.0, 0.325}, {1.34});
  EXPECT_NEAR(map(0, 0), a.spectral_radius, 1e-6);
  EXPECT_NEAR(map(1, 0), analyze_loop(flight_config("zv+df"), {}, false).spectral_radius, 1e-8);
}

TEST(LoopAnalysis, EveryControllerAndEstimatorIsLinearized) {
  // the analysis steps the simulator's own loop, so every registered controller and
  // estimator that can be copied is linearized, and its model predicts the Simulator's
  // (through its route and reference model) small swing after a push in its settled hover
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"pid", "encoders"},       {"lqr", "encoders"},
      {"geometric", "encoders"}, {"ardupilot_slung", "encoders"},
      {"backstepping", "imu"},   {"backstepping", "imu+encoders"}};
  for (const auto& [controller, estimator] : cases) {
    Config c = flight_config("zv");
    c.controller.type = controller;
    c.controller.estimator.type = estimator;
    if (estimator != "encoders") c.sensors.imu.enabled = true;
    const LoopAnalysis a = analyze_loop(c, {}, false);
    ASSERT_TRUE(a.model.valid) << controller << "/" << estimator << ": " << a.model.why;
    EXPECT_TRUE(a.stable) << controller << "/" << estimator << " radius " << a.spectral_radius;
    ASSERT_FALSE(a.swing_modes.empty()) << controller << "/" << estimator;
    const double e = small_swing_error("zv", true, controller, estimator, true);
    // in the mean wind with drag, whose quadratic part the linear model leaves out: measured
    // 1.1e-4 (lqr) to 1.0e-3 (imu) of the 0.05 deg push; bound 5e-3
    RecordProperty("relative_error_" + controller + "_" + estimator, std::to_string(e));
    EXPECT_LT(e, 5e-3) << controller << "/" << estimator;
    if (controller == "ardupilot_slung") {
      EXPECT_GT(a.model.lift, 1);  // its 10 Hz payload samples
    }
  }
}

TEST(LoopAnalysis, AControllerThatCannotBeCopiedIsRefusedSayingWhy) {
  // open_loop is copyable; a part without clone() is refused (the registration test's toy
  // controller has one, tests/unit/registration_test.cpp)
  Config c = flight_config("zv+df");
  c.controller.type = "no_such_controller";
  const LoopModel m = linearize_loop(c);
  EXPECT_FALSE(m.valid);
  EXPECT_NE(m.why.find("no_such_controller"), std::string::npos) << m.why;
  EXPECT_TRUE(std::isnan(loop_spectral_radius(c)));
}

TEST(LoopAnalysis, ALongerCableSwingsSlower) {
  const Config c = flight_config("zv");
  const std::vector<CablePoint> pts = cable_map(c, {3.4, 4.2, 5.0});
  ASSERT_EQ(pts.size(), 3u);
  for (const CablePoint& p : pts) {
    EXPECT_LT(p.spectral_radius, 1.0);
    const double w_p = std::sqrt(c.vehicle.system.gravity / p.length);
    EXPECT_NEAR(p.swing.frequency, w_p, 0.03 * w_p);
  }
  EXPECT_GT(pts[0].swing.frequency, pts[2].swing.frequency);
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

// the tuned loop, simulated as flown (nonlinear, every part), from a 2 deg swing
bool simulated_stable(const Config& c, double gain_scale = 1.0, double extra_delay = 0.0) {
  LoopAnalysisOptions o;
  o.gain_scale = gain_scale;
  o.extra_delay = extra_delay;
  return simulated_swing_growth(c, o) < 1.0;
}

Config with_tuning(Config c, const TuneResult& t) {
  c.controller.damping.feedback_gain = t.feedback_gain;
  c.controller.damping.feedback_delay = t.feedback_delay;
  return c;
}

TEST(Tune, TheTunedDampingKeepsItsMarginsInSimulation) {
  // issue 11: the tuned damping stays stable at 2x its gain, 1.5x its delay and on cables
  // +-20 %, checked on the simulator (not only on the linear model that chose it)
  const Config c = flight_config("zv+df+sigmoid");
  const TuneResult t = tune_damping(c);
  ASSERT_TRUE(t.found) << t.why;
  ASSERT_FALSE(t.after.swing_modes.empty());
  ASSERT_FALSE(t.before.swing_modes.empty());
  // more damped than the paper's setting on this vehicle (measured 0.183 against 0.066)
  EXPECT_GT(t.after.swing_modes.front().damping_ratio, t.before.swing_modes.front().damping_ratio);
  EXPECT_GE(t.after.gain_margin, 2.0);
  EXPECT_GE(t.after.delay_margin, 0.5 * t.feedback_delay);
  const Config tuned = with_tuning(c, t);
  EXPECT_TRUE(simulated_stable(tuned));
  EXPECT_TRUE(simulated_stable(tuned, 2.0));
  EXPECT_TRUE(simulated_stable(tuned, 1.0, 0.5 * t.feedback_delay));
  for (double f : {0.8, 1.2}) {
    Config cable = tuned;
    cable.vehicle.system.load.length *= f;
    EXPECT_TRUE(simulated_stable(cable)) << f;
  }
  // with the sigmoid the shaper meets the loop without feedback: its swing mode
  EXPECT_FALSE(t.shaper_from_feedback_loop);
  EXPECT_DOUBLE_EQ(t.shaper_frequency, t.plain_swing.frequency);
}

TEST(Tune, TheTunedMotionFeedbackKeepsItsMarginsInSimulation) {
  // dfm (the delayed feedback on the oscillating part, on in motion), tuned by the same
  // rule on a coarse grid, on both vehicles: stable on the simulator at 2x its gain, 1.5x
  // its delay and on cables +-20 % (docs/damping.md: these were enforced by the linear
  // model only)
  TuneOptions o;
  o.gains = {0.1, 0.2, 0.3};
  o.delay_fractions = {0.2, 0.3, 0.4};
  for (const char* file : {"step_flight.yaml", "small_quad_flight.yaml"}) {
    const Config c = resolve(io::load_scenario(std::string(SLUNG_SOURCE_DIR) + "/scenarios/" + file,
                                               {"damping.mode=zvd+dfm"}));
    const TuneResult t = tune_damping(c, o);
    ASSERT_TRUE(t.found) << file << ": " << t.why;
    std::printf(
        "%s zvd+dfm tuned: G_d %.3f, tau_d %.3f s, gain margin %.2f, delay margin %+.2f s\n", file,
        t.feedback_gain, t.feedback_delay, t.after.gain_margin, t.after.delay_margin);
    const Config tuned = with_tuning(c, t);
    EXPECT_TRUE(simulated_stable(tuned)) << file;
    EXPECT_TRUE(simulated_stable(tuned, 2.0)) << file;
    EXPECT_TRUE(simulated_stable(tuned, 1.0, 0.5 * t.feedback_delay)) << file;
    for (double f : {0.8, 1.2}) {
      Config cable = tuned;
      cable.vehicle.system.load.length *= f;
      EXPECT_TRUE(simulated_stable(cable)) << file << " " << f;
    }
  }
}

TEST(Tune, ASecondVehicleAndAModeWithoutTheSchedule) {
  // the 1.2 kg quadrotor with 0.3 kg on 1.5 m, zv+df (df on in motion: the shaper takes the
  // swing mode with the feedback), on a coarse grid to keep the test short
  const Config c = resolve(io::load_scenario(
      std::string(SLUNG_SOURCE_DIR) + "/scenarios/small_quad_flight.yaml", {"damping.mode=zv+df"}));
  TuneOptions o;
  o.gains = {0.1, 0.2, 0.3};
  o.delay_fractions = {0.2, 0.3, 0.4};
  const TuneResult t = tune_damping(c, o);
  ASSERT_TRUE(t.found) << t.why;
  EXPECT_TRUE(t.shaper_from_feedback_loop);
  ASSERT_FALSE(t.after.swing_modes.empty());
  EXPECT_DOUBLE_EQ(t.shaper_frequency, t.after.swing_modes.front().frequency);
  const Config tuned = with_tuning(c, t);
  EXPECT_TRUE(simulated_stable(tuned, 2.0));
  EXPECT_TRUE(simulated_stable(tuned, 1.0, 0.5 * t.feedback_delay));
  // a mode without df: only the shaper is tuned
  const TuneResult s = tune_damping(flight_config("zvd"));
  ASSERT_TRUE(s.found);
  EXPECT_DOUBLE_EQ(s.shaper_frequency, s.plain_swing.frequency);
}

}  // namespace
}  // namespace slung
