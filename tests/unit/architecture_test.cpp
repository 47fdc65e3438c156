// The architecture's contracts: resolve() is pure and re-derives auto values, parts built
// from their slice agree with the composed simulator, a controller of one's own plugs into
// the same loop, the run status, the shared rate filter, and the flight safety logic.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <thread>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/control/angle_rate_filter.hpp"
#include "slung/control/flight_controller.hpp"
#include "slung/flight/safety.hpp"
#include "slung/io/progress.hpp"
#include "slung/sim/config.hpp"
#include "slung/sim/simulator.hpp"
#include "slung/sim/validate.hpp"

namespace slung {
namespace {

Scenario damped_step() {
  Scenario s;
  s.wind_N = Vec3(1.5, -1.0, 0.0);
  s.damping.mode = *parse_damping_mode("zv+df+sigmoid");
  return s;
}

TEST(Resolve, AutoValuesFollowTheCableAndNothingWritesBack) {
  Scenario s = damped_step();
  const Config a = resolve(s);
  EXPECT_DOUBLE_EQ(a.controller.damping.tuning_length, 4.2);
  EXPECT_DOUBLE_EQ(a.controller.damping.omega_n, std::sqrt(9.81 / 4.2));
  EXPECT_DOUBLE_EQ(a.controller.damping.feedback_length, 4.2);
  EXPECT_FALSE(s.damping.tuning_length.has_value());  // still auto
  // a longer cable after loading: the next resolve() retunes what was auto
  s.system.load.length = 3.8;
  const Config b = resolve(s);
  EXPECT_DOUBLE_EQ(b.controller.damping.tuning_length, 3.8);
  EXPECT_DOUBLE_EQ(b.controller.damping.omega_n, std::sqrt(9.81 / 3.8));
  EXPECT_LT(b.controller.damping.feedback_delay, a.controller.damping.feedback_delay);
  // what was given stays given
  s.damping.tuning_length = 4.2;
  EXPECT_DOUBLE_EQ(resolve(s).controller.damping.tuning_length, 4.2);
  // the hover force follows the masses
  s.system.load.mass = 0.5;
  EXPECT_DOUBLE_EQ(resolve(s).controller.attitude.hover_force, 3.0 * 9.81);
}

TEST(Validate, AScenarioBuiltInCppIsCheckedByTheLibrary) {
  // the YAML loader refuses these field by field; a C++ user gets the same names from
  // validate() (resolve() itself does not check)
  const Scenario fresh;
  Scenario s;
  EXPECT_EQ(validate(s), "");
  s.system.load.length = 0.0;
  EXPECT_EQ(validate(s), "load.length = 0.0 is outside the allowed range (0, inf) m");
  s = fresh;
  s.attitude.thrust_min = 0.96;
  EXPECT_EQ(validate(s),
            "controller.attitude.thrust_min = 0.96 must be below "
            "controller.attitude.thrust_max = 0.95");
  s = fresh;
  s.controller_type = "nmpc";
  EXPECT_NE(validate(s).find("controller.type = nmpc"), std::string::npos);
  s = fresh;
  s.estimator.type = "imu";
  s.sensors.enabled = true;
  EXPECT_NE(validate(s).find("estimator.type = imu needs the IMU"), std::string::npos);
  s = fresh;
  s.simulation.plant_rate = 1234.5;
  EXPECT_NE(validate(s).find("simulation.plant_rate = 1234.5 must be an integer multiple"),
            std::string::npos);
  // the plant role: a registered type, and its part's fields in their ranges
  s = fresh;
  s.plant_type = "rotor_wake";
  EXPECT_EQ(validate(s), "plant.type = rotor_wake is not a registered plant");
  s = fresh;
  s.plant_type = kAttitudeLoopPlant;
  s.plant_params.get<AttitudeLoopParams>(kAttitudeLoopKey).inertia.y() = -0.03;
  EXPECT_EQ(validate(s),
            "plant.attitude.inertia[1] = -0.03 is outside the allowed range (0, inf) kg m^2");
  s.plant_params.get<AttitudeLoopParams>(kAttitudeLoopKey).inertia.y() = 0.03;
  s.plant_params.get<AttitudeLoopParams>(kAttitudeLoopKey).max_rate = -1.0;  // [rad/s]
  EXPECT_NE(validate(s).find("plant.attitude.max_rate_deg_s = -57.29"), std::string::npos)
      << validate(s);
}

TEST(Resolve, IsPure) {
  const Scenario s = damped_step();
  const Config a = resolve(s), b = resolve(s);
  EXPECT_EQ(a.controller.damping.feedback_delay, b.controller.damping.feedback_delay);
  EXPECT_EQ(a.vehicle.wind.turbulence.altitude, b.vehicle.wind.turbulence.altitude);
  EXPECT_DOUBLE_EQ(a.vehicle.wind.turbulence.altitude, 10.0);  // the initial altitude
}

TEST(FlightController, PartsFromTheirSlicesFlyAsTheSimulator) {
  // the flight controller alone, fed the true state, gives the simulator's commands
  const Config c = resolve(damped_step());
  Simulator sim(c);
  FlightController alone(c.controller);
  VehicleModel vehicle(c.vehicle);
  for (int k = 0; k < 1500; ++k) {
    const StepRecord& r = sim.step();
    Measurement m{vehicle.plant().p_N, vehicle.plant().v_N, load_angles(vehicle.plant()), true};
    const FlightCommand& cmd = alone.update(r.t, m);
    ASSERT_EQ(cmd.control.force_N, r.control.force_N) << k;  // bit for bit
    ASSERT_EQ(cmd.reference.r, r.reference.r) << k;
    vehicle.advance(cmd.control.force_N, cmd.attitude, c.vehicle.substeps);
  }
}

// a controller of one's own: PD on the position error plus gravity compensation
class PdHover final : public Controller {
 public:
  explicit PdHover(double total_mass) : m_(total_mass) {}
  void start(const ControllerInput&) override { ++starts; }
  ControlStatus step(const ControllerInput& in, double, ControllerOutput& out) override {
    const Vec3 e = in.eta.head<3>() - in.reference.r;
    const Vec3 de = in.nu.head<3>() - in.reference.dr;
    out.force_N = m_ * (in.reference.ddr - 2.0 * e - 3.0 * de - Vec3(0, 0, 9.81));
    out.position_error = e;
    out.status = ControlStatus::kOk;
    return out.status;
  }
  const char* name() const override { return "pd_hover"; }
  int starts = 0;

 private:
  double m_;
};

TEST(Controller, OneOfOnesOwnFliesThroughTheSameLoop) {
  Scenario s;
  s.simulation.duration = 40.0;
  const Config c = resolve(s);
  auto pd = std::make_unique<PdHover>(s.system.total_mass());
  const PdHover* probe = pd.get();
  Simulator sim(c, std::move(pd));
  EXPECT_STREQ(sim.controller().controller().name(), "pd_hover");
  const RunMetrics m = run_loop(sim.loop(), c.analysis, [](const StepRecord&) {});
  EXPECT_EQ(probe->starts, 1);
  EXPECT_EQ(m.status, RunStatus::kCompleted);
  // it reaches the 20 m step (no wind); the load swings, as it would with any plain PD
  EXPECT_LT(m.final_position_error_m, 0.05);
  EXPECT_GT(m.swing_peak_deg, 5.0);
}

TEST(RunLoop, StatusOfADivergingRun) {
  // gains far beyond what the discretization carries: the run diverges and says so
  Scenario s;
  s.gains.K2 = (Vec5() << 1e6, 1e6, 1e6, 1e6, 1e6).finished().asDiagonal();
  const RunMetrics m = run_scenario(s);
  EXPECT_EQ(m.status, RunStatus::kDiverged);
  EXPECT_STRNE(m.status_reason, "");
  EXPECT_TRUE(std::isfinite(m.status_time_s));
  EXPECT_LT(m.samples, 3001u);  // it stopped at the first diverged record
  EXPECT_STREQ(to_string(RunStatus::kDiverged), "diverged");
  // the paper's step completes
  EXPECT_EQ(run_scenario(damped_step()).status, RunStatus::kCompleted);
}

TEST(Metrics, OneTableBehindEveryOutput) {
  RunMetrics m;
  for (const MetricInfo& info : metric_table()) {
    ASSERT_NE(find_metric(info.name), nullptr) << info.name;
    info.set(m, 7.0);
    EXPECT_EQ(info.get(m), 7.0) << info.name;  // each entry reads what it writes
  }
  for (std::size_t i = 0; i < metric_table().size(); ++i)
    for (std::size_t j = i + 1; j < metric_table().size(); ++j)
      EXPECT_STRNE(metric_table()[i].name, metric_table()[j].name);
  EXPECT_EQ(m.tracking_error_mean_m, 7.0);
  EXPECT_EQ(m.controller_faults, 7u);
}

// The metrics of load angles l(t) over `records` control steps of 0.02 s, the reference
// moving (the route window open from t = 0), on the 4.2 m cable
template <class Angles>
RunMetrics route_metrics(int records, Angles&& angles) {
  AnalysisConfig a;
  a.params.residual_window = ResidualWindow::kRoute;
  a.cable_length = 4.2;
  a.gravity = 9.81;
  a.control_period = 0.02;
  MetricsAccumulator acc(a);
  for (int k = 0; k < records; ++k) {
    StepRecord r;
    r.k = static_cast<std::size_t>(k);
    r.t = 0.02 * k;
    r.nominal.dr = Vec3(1.0, 0.0, 0.0);
    const LoadAngles l = angles(r.t);
    r.plant = plant_state_from_angles(Vec3(0, 0, -10), Vec3::Zero(), l);
    r.load = l;
    acc.add(r);
  }
  return acc.finish();
}

TEST(Metrics, SwingAboutItsMeanIsToldFromTheSteadyDeflection) {
  // a load hanging at a steady (3, -4) deg (5 deg from vertical) with a 2 deg oscillation
  // in phi_L at 2.2 rad/s: the deflection is 5 deg, the oscillation RMS 2 / sqrt(2) deg, and
  // the spectral peak 2 deg at 2.2 rad/s. The peak is searched at its own frequency, so what
  // is left is the leakage of the mean's and the negative frequency's sidelobes over a
  // window of 21 periods: below 1 % in amplitude and 0.5 % in frequency. The 400 s run
  // (20001 records) is 4.9 buffers long: its samples are means of 8 records (0.16 s), a
  // boxcar that keeps 99.5 % at 2.2 rad/s (sin(x)/x at x = 2.2 x 0.16 / 2)
  for (int records : {3001, 20001}) {
    const double d = std::numbers::pi / 180.0;
    const RunMetrics m = route_metrics(records, [&](double t) {
      return LoadAngles{3.0 * d + 2.0 * d * std::sin(2.2 * t), -4.0 * d,
                        2.0 * d * 2.2 * std::cos(2.2 * t), 0.0};
    });
    EXPECT_NEAR(m.swing_deflection_deg, 5.0, 1e-3) << records;
    EXPECT_NEAR(m.oscillation_rms_deg, 2.0 / std::sqrt(2.0), 2e-3) << records;
    EXPECT_NEAR(m.swing_band_frequency_rad_s, 2.2, 0.005 * 2.2) << records;
    EXPECT_NEAR(m.swing_band_amplitude_deg, 2.0, 0.01 * 2.0) << records;
  }
}

// The load angles under a Hann window: a slow wander is read at its own RMS, and a swing
// half a bin off the DFT's grid (the worst case for leakage) stays out of the slow bins.
// slow_part(records, swing rad/s, wander bins): the swing 2 deg in phi_L, the wander 1 deg
// in theta_L at that many bins of the window (0: none)
RunMetrics slow_part(int records, double swing, double wander_bins) {
  const double d = std::numbers::pi / 180.0;
  const double slow = wander_bins * 2.0 * std::numbers::pi / (records * 0.02);
  return route_metrics(records, [&](double t) {
    return LoadAngles{2.0 * d * std::sin(swing * t), 1.0 * d * std::sin(slow * t), 0.0, 0.0};
  });
}

TEST(Metrics, TheDeflectionsSlowWanderIsToldFromTheSwing) {
  // 60.02 s: the wander at three bins (0.314 rad/s, below 0.5 sqrt(g/L) = 0.764) reads its
  // RMS 1 / sqrt(2) deg, to 1 % (Hann's window spreads a bin's power over its neighbours,
  // 5 % of it into bin 0 for a wander at bin 1, none here); the swing 21.5 bins off
  const double off_grid = 21.5 * 2.0 * std::numbers::pi / (3001 * 0.02);
  const RunMetrics m = slow_part(3001, off_grid, 3.0);
  EXPECT_NEAR(m.oscillation_slow_rms_deg, 1.0 / std::sqrt(2.0), 0.01 / std::sqrt(2.0));
  EXPECT_NEAR(m.oscillation_rms_deg, std::sqrt(2.0 + 0.5), 0.01);
  // the step's residual window, 20.02 s: the bin is 0.314 rad/s, the swing at sqrt(g/L) =
  // 1.528 rad/s is 4.87 bins from zero and the slow part is bins 1 and 2 only. Hann's
  // sidelobes there are 30 dB down: the swing alone reads under 3 % of its RMS (sqrt(2)
  // deg) as slow; with no window its leakage was 7.5 % (an independent review's estimate)
  const RunMetrics swing = slow_part(1001, std::sqrt(9.81 / 4.2), 0.0);
  EXPECT_LT(swing.oscillation_slow_rms_deg, 0.03 * std::sqrt(2.0));
  std::printf("the swing alone, 20 s: slow part %.4f deg of %.4f\n", swing.oscillation_slow_rms_deg,
              swing.oscillation_rms_deg);
}

// The run status of a loop that is unstable but slow: the swing grows after the arrival
// without reaching analysis.max_swing_deg. A swing A0 e^(s t) sin(w t) at w = sqrt(g/L) (the
// windows are two of its periods, 8.2 s at 4.2 m): the fitted rate is s (to 2 %: the fit
// reads the windows' RMS, exactly proportional to e^(s t) but for the growth within a
// window), and the run is unstable exactly when it grows by analysis.growth_factor over six
// windows or more with their RMS at least analysis.growth_floor_deg; also when it grows into
// a limit cycle. A decaying swing and a steady one are not.
RunMetrics swing_run(double amplitude_deg, double rate, double duration, double factor = 2.0,
                     double cap_deg = std::numeric_limits<double>::infinity()) {
  AnalysisConfig a;
  a.cable_length = 4.2;
  a.gravity = 9.81;
  a.control_period = 0.02;
  a.goal_N = Vec3(1, 0, -10);
  a.params.growth_factor = factor;
  MetricsAccumulator acc(a);
  const double d = std::numbers::pi / 180.0, w = std::sqrt(9.81 / 4.2);
  const int records = static_cast<int>(duration / 0.02) + 1;
  for (int k = 0; k < records; ++k) {
    StepRecord r;
    r.k = static_cast<std::size_t>(k);
    r.t = 0.02 * k;
    const bool moving = r.t < 1.0;  // departs at once, arrives at 1 s
    r.nominal.dr = Vec3(moving ? 1.0 : 0.0, 0.0, 0.0);
    r.nominal.r = Vec3(moving ? r.t : 1.0, 0.0, -10.0);
    r.reference = r.nominal;
    const double amp = std::min(amplitude_deg * std::exp(rate * r.t), cap_deg) * d;
    const LoadAngles l{amp * std::sin(w * r.t), 0.5 * amp * std::cos(w * r.t), 0.0, 0.0};
    r.plant = plant_state_from_angles(r.nominal.r, Vec3::Zero(), l);
    r.load = l;
    acc.add(r);
  }
  RunMetrics m = acc.finish();
  set_run_status(m, RunStatus::kCompleted, "", std::numeric_limits<double>::quiet_NaN());
  return m;
}

TEST(Metrics, ASwingGrowingAfterTheArrivalMakesTheRunUnstable) {
  const double tripled = std::log(3.0) / 100.0;  // x3 in 100 s
  const RunMetrics grows = swing_run(1.0, tripled, 120.0);
  EXPECT_EQ(grows.status, RunStatus::kUnstable);
  EXPECT_STREQ(to_string(grows.status), "unstable");
  EXPECT_NEAR(grows.swing_growth_rate_1ps, tripled, 0.02 * tripled);
  EXPECT_GT(grows.swing_growth_factor, 2.0);
  EXPECT_GT(grows.status_time_s, 100.0);  // the first window within 90 % of the largest
  EXPECT_LE(grows.status_time_s, 120.0 + 1e-9);
  // growing into a limit cycle (the subcritical Hopf of delayed feedback): read over its growth
  const double fast = std::log(3.0) / 30.0;
  const RunMetrics cycle = swing_run(1.0, fast, 150.0, 2.0, 20.0);
  EXPECT_EQ(cycle.status, RunStatus::kUnstable);
  EXPECT_NEAR(cycle.swing_growth_rate_1ps, fast, 0.05 * fast);
  EXPECT_LT(cycle.status_time_s, 90.0);  // 20 deg is reached at 82 s
  // the same growth, too small to be more than noise
  EXPECT_EQ(swing_run(0.01, tripled, 120.0).status, RunStatus::kCompleted);
  // growing by less than the factor over the run (x3 over 100 s is x1.55 over 40 s)
  const RunMetrics short_run = swing_run(1.0, tripled, 50.0);
  EXPECT_EQ(short_run.status, RunStatus::kCompleted);
  EXPECT_NEAR(short_run.swing_growth_rate_1ps, tripled, 0.02 * tripled);
  // the check switched off
  EXPECT_EQ(swing_run(1.0, tripled, 120.0, std::numeric_limits<double>::infinity()).status,
            RunStatus::kCompleted);
  // decaying and steady swings
  const RunMetrics decays = swing_run(5.0, -0.02, 120.0);
  EXPECT_EQ(decays.status, RunStatus::kCompleted);
  EXPECT_NEAR(decays.swing_growth_rate_1ps, -0.02, 0.02 * 0.02);
  const RunMetrics steady = swing_run(2.0, 0.0, 120.0);
  EXPECT_EQ(steady.status, RunStatus::kCompleted);
  EXPECT_NEAR(steady.swing_growth_factor, 1.0, 0.01);
  // a run of 3000 s has 365 windows: past 256 they merge in pairs, and the rate holds
  const double slow = std::log(3.0) / 3000.0;
  const RunMetrics long_run = swing_run(1.0, slow, 3000.0);
  EXPECT_EQ(long_run.status, RunStatus::kUnstable);
  EXPECT_NEAR(long_run.swing_growth_rate_1ps, slow, 0.02 * slow);
  // the windows keep one length after the merge, so the status time is a window's end: the
  // first within 90 % of the largest, after 3000 + ln(0.9) / rate = 2712 s
  EXPECT_GT(long_run.status_time_s, 2712.0 - 16.5);
  EXPECT_LE(long_run.status_time_s, 3000.0 + 1e-9);
  // before three windows after the arrival: not measured
  EXPECT_TRUE(std::isnan(swing_run(1.0, tripled, 20.0).swing_growth_rate_1ps));
}

TEST(AngleRateFilter, DifferentiatesAndNeverHoldsANaN) {
  // a ramp of 0.5 rad/s: the filtered backward difference converges to 0.5 exactly
  AngleRateFilter f(3.0, 0.02);
  f.reset(Vec2::Zero());
  for (int k = 1; k <= 200; ++k) ASSERT_TRUE(f.update(Vec2(0.01 * k, -0.01 * k)));
  EXPECT_NEAR(f.rates()(0), 0.5, 1e-9);
  EXPECT_NEAR(f.rates()(1), -0.5, 1e-9);
  const Vec2 before = f.rates();
  EXPECT_FALSE(f.update(Vec2(std::nan(""), 0.0)));
  EXPECT_FALSE(f.update(Vec2(0.0, INFINITY)));
  EXPECT_EQ(f.rates(), before);
  EXPECT_TRUE(f.update(Vec2(2.01, -2.01)));
  EXPECT_TRUE(f.rates().allFinite());
}

TEST(AngleRateFilter, IrregularSamplesGiveTheSlopeAndTheRegularFilterAtItsPeriod) {
  // a ramp of 0.5 rad/s sampled at irregular intervals: every difference over its own
  // interval is the slope, so the filtered rate converges to it whatever the intervals
  AngleRateFilter f(3.0, 0.02);
  f.reset(Vec2::Zero());
  double t = 0.0;
  for (int k = 1; k <= 300; ++k) {
    const double dt = (k % 3 == 0) ? 0.04 : (k % 3 == 1 ? 0.005 : 0.02);
    t += dt;
    ASSERT_TRUE(f.update(Vec2(0.5 * t, -0.5 * t), dt));
  }
  EXPECT_NEAR(f.rates()(0), 0.5, 1e-9);
  EXPECT_NEAR(f.rates()(1), -0.5, 1e-9);
  // at the filter's own period the two updates are the same arithmetic
  AngleRateFilter a(3.0, 0.02), b(3.0, 0.02);
  a.reset(Vec2(0.1, 0.2));
  b.reset(Vec2(0.1, 0.2));
  for (int k = 1; k <= 50; ++k) {
    const Vec2 x(std::sin(0.3 * k), std::cos(0.2 * k));
    a.update(x);
    b.update(x, 0.02);
    ASSERT_EQ(a.rates(), b.rates());
  }
  // no interval, a negative or non-finite one: refused, nothing changes
  const Vec2 before = b.rates();
  EXPECT_FALSE(b.update(Vec2(1.0, 1.0), 0.0));
  EXPECT_FALSE(b.update(Vec2(1.0, 1.0), -0.02));
  EXPECT_FALSE(b.update(Vec2(1.0, 1.0), std::nan("")));
  EXPECT_FALSE(b.update(Vec2(std::nan(""), 1.0), 0.02));
  EXPECT_EQ(b.rates(), before);
}

TEST(FlightSafety, StopReasonsAsPureFunctions) {
  using namespace flight;
  const SafetyLimits lim{0.5, 45.0};
  LinkTimes fresh{9.9, 9.9, 9.9};
  EXPECT_EQ(check_flight(10.0, fresh, 10.0, false, lim), StopReason::kNone);
  EXPECT_EQ(check_flight(10.0, fresh, 10.0, true, lim), StopReason::kInterrupted);
  EXPECT_EQ(check_flight(10.0, LinkTimes{9.0, 9.9, 9.9}, 10.0, false, lim),
            StopReason::kStateTimeout);
  EXPECT_EQ(check_flight(10.0, LinkTimes{9.9, 9.0, 9.9}, 10.0, false, lim),
            StopReason::kStateTimeout);
  EXPECT_EQ(check_flight(10.0, LinkTimes{9.9, 9.9, 9.0}, 10.0, false, lim),
            StopReason::kLoadTimeout);
  EXPECT_EQ(check_flight(10.0, fresh, 46.0, false, lim), StopReason::kSwingLimit);
  EXPECT_EQ(check_flight(10.0, fresh, std::nan(""), false, lim), StopReason::kSwingLimit);
  EXPECT_EQ(check_flight(std::nan(""), fresh, 1.0, false, lim), StopReason::kStateTimeout);
  EXPECT_STREQ(to_string(StopReason::kStateTimeout), "link lost (no state)");
  EXPECT_EQ(exit_code(StopReason::kCompleted), 0);
  EXPECT_EQ(exit_code(StopReason::kRefusedMode), 3);
  EXPECT_EQ(exit_code(StopReason::kSwingLimit), 4);
  EXPECT_EQ(exit_code(StopReason::kDiverged), 4);
  // the start: fresh data only (issue 33): the latest within the link timeout and at least
  // start_min_rate samples over the last second, for every stream the flight needs
  const StreamCounts rate{50, 50, 50, 50, 0};
  EXPECT_EQ(check_start(10.0, false, true, fresh, rate, lim), StopReason::kRefusedNoHeartbeat);
  EXPECT_EQ(check_start(10.0, true, false, fresh, rate, lim), StopReason::kRefusedMode);
  EXPECT_EQ(check_start(10.0, true, true, LinkTimes{}, rate, lim), StopReason::kRefusedNoData);
  EXPECT_EQ(check_start(10.0, true, true, fresh, rate, lim), StopReason::kNone);
  // a load sample accepted once, long ago (42 during a climb, then every fix refused)
  const char* stream = nullptr;
  EXPECT_EQ(check_start(10.0, true, true, LinkTimes{9.9, 9.9, 2.0}, rate, lim, &stream),
            StopReason::kRefusedStaleData);
  EXPECT_STREQ(stream, "load angles");
  // arriving, but at 2 a second where 5 are asked for
  StreamCounts slow = rate;
  slow.load = 2;
  EXPECT_EQ(check_start(10.0, true, true, fresh, slow, lim, &stream),
            StopReason::kRefusedStaleData);
  EXPECT_EQ(exit_code(StopReason::kRefusedStaleData), 3);
  // before arming the load angles count as they arrive (a grounded payload is refused as
  // slack, but its fixes arrive); the state must be accepted
  LinkTimes grounded = fresh;
  grounded.load = -1e9;
  grounded.load_arrived = 9.95;
  StreamCounts arriving = rate;
  arriving.load = 0;
  EXPECT_EQ(check_before_arming(10.0, true, grounded, arriving, lim), StopReason::kNone);
  EXPECT_EQ(check_start(10.0, true, true, grounded, arriving, lim), StopReason::kRefusedNoData);
  grounded.load_arrived = 8.0;  // the payload's fixes stopped before arming
  EXPECT_EQ(check_before_arming(10.0, true, grounded, arriving, lim, &stream),
            StopReason::kRefusedStaleData);
  EXPECT_EQ(check_before_arming(std::nan(""), true, fresh, rate, lim),
            StopReason::kRefusedStaleData);
}

TEST(FlightSafety, SampleClockAgesSamplesByTheVehiclesStamps) {
  using flight::SampleClock;
  using V = SampleClock::Verdict;
  SampleClock c;
  double lag = -1.0;
  // delivered at once: the stamps 20 ms apart, arriving 20 ms apart, 5 ms after stamping
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(c.take(0.005 + 0.02 * k, 0.02 * k, lag), V::kNew);
    EXPECT_NEAR(lag, 0.0, 1e-9 + SampleClock::kDriftRate * 0.02 * k);
  }
  // a backlog: samples stamped 1 s ago arrive now
  ASSERT_EQ(c.take(2.0, 1.0, lag), V::kNew);
  EXPECT_NEAR(lag, 0.995, 2e-3);
  // the same stamp again is a repeat; one before it is out of order
  EXPECT_EQ(c.take(2.01, 1.0, lag), V::kRepeat);
  EXPECT_EQ(c.take(2.02, 0.5, lag), V::kBackwards);
  EXPECT_EQ(c.take(std::nan(""), 3.0, lag), V::kBackwards);
  // two clocks 500 ppm apart for an hour add up to no lag (the least offset forgets at
  // kDriftRate, 1000 ppm)
  SampleClock drift;
  for (int k = 0; k < 3600; ++k) {
    ASSERT_EQ(drift.take(1.0 * k * (1.0 + 5e-4), 1.0 * k, lag), V::kNew);
    EXPECT_LT(lag, 0.01) << k;
  }
  // a new flight clock (shift) keeps the lag of a backlog
  SampleClock s;
  s.take(10.0, 10.0, lag);
  s.shift(10.0);
  ASSERT_EQ(s.take(1.0, 10.5, lag), V::kNew);  // stamped 0.5 s after, arriving 1 s after
  EXPECT_NEAR(lag, 0.5, 2e-3);                 // less the 1 ms forgotten over the 1 s between
}

TEST(FlightSafety, RecentArrivalsCountsTheLastSecond) {
  using flight::RecentArrivals;
  RecentArrivals w;
  EXPECT_EQ(w.count(0.0), 0u);
  for (int k = 0; k < 100; ++k) w.add(0.02 * k);  // 50 Hz from 0 to 1.98 s
  EXPECT_EQ(w.count(1.99), 50u);                  // (0.99, 1.99]: 1.00 .. 1.98
  EXPECT_EQ(w.count(3.5), 0u);
  EXPECT_EQ(w.count(1.01), 50u);   // (0.01, 1.01]: 0.02 .. 1.00
  EXPECT_EQ(w.count(0.505), 26u);  // samples later than t are not counted: 0 .. 0.50
  w.shift(1.0);                    // a clock that reads 0 at 1.0
  EXPECT_EQ(w.count(0.99), 50u);
  // beyond its capacity the count saturates, never wraps
  RecentArrivals fast;
  for (int k = 0; k < 1000; ++k) fast.add(0.001 * k);
  EXPECT_EQ(fast.count(0.999), RecentArrivals::kCapacity);
}

}  // namespace
}  // namespace slung

// ---- progress on a terminal (slung/io/progress.hpp) ------------------------------------------

TEST(Progress, DurationsReadAsClockTimes) {
  EXPECT_EQ(slung::io::format_duration(0.0), "0:00");
  EXPECT_EQ(slung::io::format_duration(59.2), "1:00");  // rounded up: never promises too little
  EXPECT_EQ(slung::io::format_duration(61.0), "1:01");
  EXPECT_EQ(slung::io::format_duration(3600.0), "1:00:00");
  EXPECT_EQ(slung::io::format_duration(3 * 3600.0 + 125.0), "3:02:05");
  EXPECT_EQ(slung::io::format_duration(-1.0), "?");
  EXPECT_EQ(slung::io::format_duration(std::numeric_limits<double>::infinity()), "?");
}

TEST(Progress, TheLineSaysWhatIsDoneAndWhatIsLeft) {
  // not enabled: nothing is drawn, but the line is there to read
  slung::io::Progress p("sweep", "runs", 40, false, [](double a, double b) {
    return "a=" + std::to_string(static_cast<int>(a)) + " b=" + std::to_string(static_cast<int>(b));
  });
  EXPECT_FALSE(p.enabled());
  EXPECT_EQ(p.line().rfind("sweep: 0/40 runs (0 %)", 0), 0u) << p.line();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  p.update(10, 3, 4);
  const std::string line = p.line();
  EXPECT_NE(line.find("sweep: 10/40 runs (25 %), "), std::string::npos) << line;
  EXPECT_NE(line.find(" runs/s, "), std::string::npos) << line;
  EXPECT_NE(line.find(" left, a=3 b=4"), std::string::npos) << line;
  slung::io::Progress t("run", "s", 100.0, false);
  t.update(25.0);
  EXPECT_NE(t.line().find("run: 25.0/100.0 s (25 %)"), std::string::npos) << t.line();
  EXPECT_NE(t.line().find("x real time"), std::string::npos) << t.line();
}
