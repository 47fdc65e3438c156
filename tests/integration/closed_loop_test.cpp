// The closed loop of Theorem 1 against the paper's claims: z1 -> 0, w_hat -> w, zero
// steady-state error; rates; determinism.

#include <gtest/gtest.h>

#include <cmath>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"

namespace slung {
namespace {

Scenario step_scenario(const Vec3& wind) {
  Scenario s;  // Table 1 vehicle, docs/model.md choice 8 gains, 20 m step north at 10 m altitude
  s.wind_N = wind;
  s.simulation.duration = 60.0;
  return s;
}

TEST(ClosedLoop, ExactModelNoWindTrackingErrorGoesToZero) {
  // Theorem 1 is a continuous-time result. The load keeps swinging (d is small) and the
  // controller cancels its pull once per control period, so at a finite rate z1 settles to
  // a residual that shrinks like dt (measured at 60 s: 0.59 mm at 50 Hz, 0.15 mm at 200 Hz,
  // 0.03 mm at 1 kHz).
  std::vector<double> residual;
  for (double rate : {50.0, 200.0, 1000.0}) {
    Scenario s = step_scenario(Vec3::Zero());
    s.simulation.control_rate = rate;
    double peak = 0.0, last = 0.0;
    const RunMetrics m = run_scenario(s, [&](const StepRecord& r) {
      last = r.control.position_error.norm();
      peak = std::max(peak, last);
      ASSERT_EQ(r.control.status, ControlStatus::kOk);
    });
    EXPECT_GT(peak, 2e-4);  // the step does excite an error
    EXPECT_LT(last, 1e-3);
    EXPECT_LT(m.wind_estimate_error_N, 1e-2);  // w = 0: the estimate stays near 0
    residual.push_back(last);
  }
  EXPECT_LT(residual[1], 0.5 * residual[0]);
  EXPECT_LT(residual[2], 0.5 * residual[1]);
  EXPECT_LT(residual[2], 1e-4);
}

TEST(ClosedLoop, UnknownConstantWindIsEstimatedWithinOnePercentBy40s) {
  const Vec3 w(1.5, -1.0, 0.5);
  const Scenario s = step_scenario(w);
  double err40 = -1.0;
  Vec3 z1_end = Vec3::Ones();
  run_scenario(s, [&](const StepRecord& r) {
    if (r.t >= 40.0 - 1e-9) {
      const double e = (r.control.wind_estimate_N - w).norm() / w.norm();
      err40 = std::max(err40, e);  // the worst from 40 s on
    }
    z1_end = r.control.position_error;
  });
  EXPECT_GE(err40, 0.0);
  EXPECT_LT(err40, 0.01);
  // integral action: zero steady-state position error under the constant wind
  EXPECT_LT(z1_end.norm(), 1e-3);
}

TEST(ClosedLoop, WithoutIntegralActionTheWindLeavesAnOffset) {
  // the same run with rho = 0: the offset the wind estimate removes above
  Scenario s = step_scenario(Vec3(1.5, -1.0, 0.0));
  s.gains.rho = 0.0;
  const RunMetrics m = run_scenario(s);
  EXPECT_GT(m.final_position_error_m, 0.05);
}

TEST(ClosedLoop, InitialSwingIsSurvivedAndTrackingConverges) {
  Scenario s = step_scenario(Vec3(1.0, 1.0, 0.0));
  s.initial.load = LoadAngles{0.35, -0.35, 0.2, 0.0};
  const RunMetrics m = run_scenario(s);
  EXPECT_EQ(m.controller_faults, 0u);
  EXPECT_LT(m.final_position_error_m, 0.01);
}

TEST(ClosedLoop, PaperSingleRate20HzAgreesWithTheMultiRateLoop) {
  // the paper's 20 Hz RK4 (Sec. 5) vs 50 Hz control / 1 kHz plant: same behaviour to a few %
  Scenario fast = step_scenario(Vec3(1.5, -1.0, 0.0));
  Scenario paper = fast;
  paper.simulation.control_rate = paper.simulation.plant_rate = 20.0;
  const RunMetrics a = run_scenario(fast), b = run_scenario(paper);
  EXPECT_NEAR(b.tracking_error_mean_m, a.tracking_error_mean_m, 0.05 * a.tracking_error_mean_m);
  EXPECT_NEAR(b.swing_peak_deg, a.swing_peak_deg, 0.05 * a.swing_peak_deg);
  EXPECT_LT(b.final_position_error_m, 0.01);
}

TEST(ClosedLoop, RunsAreDeterministic) {
  const Scenario s = step_scenario(Vec3(1.5, -1.0, 0.0));
  std::vector<double> a, b;
  run_scenario(s,
               [&](const StepRecord& r) { a.push_back(r.control.force_N.x() + r.plant.n_N.y()); });
  run_scenario(s,
               [&](const StepRecord& r) { b.push_back(r.control.force_N.x() + r.plant.n_N.y()); });
  ASSERT_EQ(a.size(), 3001u);
  EXPECT_EQ(a, b);
}

TEST(ClosedLoop, WaypointRouteVisitsEveryWaypoint) {
  Scenario s = step_scenario(Vec3(0.5, 0.5, 0.0));
  s.route.waypoints = {Vec3(10, 0, -10), Vec3(10, 10, -12), Vec3(0, 10, -10)};
  s.route.acceptance_radius = 0.5;
  s.simulation.duration = 80.0;
  std::size_t max_index = 0;
  const RunMetrics m = run_scenario(
      s, [&](const StepRecord& r) { max_index = std::max(max_index, r.waypoint_index); });
  EXPECT_EQ(max_index, 2u);
  EXPECT_LT(m.final_position_error_m, 0.01);
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

TEST(OpenLoop, ReplayDrivesThePlantWithTheHistory) {
  // the simulator with a force history equals the plant driven by hand with the same
  // samples held over each control period
  Scenario s;
  s.controller_type = "open_loop";
  ForceHistory& history = s.controller_params.get<ForceHistory>(kOpenLoopKey);
  s.simulation.duration = 10.0;
  for (double t = 0.0; t <= 10.0 + 1e-9; t += 0.1) {
    history.t.push_back(t);
    history.force_N.emplace_back(std::sin(t), 0.5 * std::cos(0.3 * t), -26.0 - std::sin(2 * t));
  }
  PlantState x = plant_state_from_angles(s.initial.position_N, Vec3::Zero(), LoadAngles{});
  std::size_t k = 0;
  run_scenario(s, [&](const StepRecord& r) {
    ASSERT_EQ(r.plant.p_N, x.p_N) << r.t;
    ASSERT_EQ(r.control.force_N, history.at(r.t));
    for (int i = 0; i < 20; ++i)
      plant_rk4_step(x, PlantInput{history.at(r.t), Vec3::Zero()}, s.system, 1e-3);
    ++k;
  });
  EXPECT_EQ(k, 501u);
  // linear interpolation between samples, held outside
  EXPECT_NEAR(history.at(0.05).x(), 0.5 * (std::sin(0.0) + std::sin(0.1)), 1e-15);
  EXPECT_EQ(history.at(-1.0), history.force_N.front());
  EXPECT_EQ(history.at(99.0), history.force_N.back());
}

TEST(OpenLoop, AReplayThatLeavesTheReferenceIsNotCalledDiverged) {
  // a hover force replayed for 40 s while the route steps 20 m north: the replay stays where
  // it is, 20 m from the reference. Theorem 1 beside it reports that error; with its wind
  // estimate on (rho = 1) w_hat' = rho z2 would pass the 10 (m_c + m_L) g = 270 N bound after
  // about 14 s and end a valid replay as diverged
  Scenario s;
  s.controller_type = "open_loop";
  ForceHistory& history = s.controller_params.get<ForceHistory>(kOpenLoopKey);
  s.simulation.duration = 40.0;
  history.t = {0.0, 40.0};
  const Vec3 hover(0.0, 0.0, -s.system.total_mass() * s.system.gravity);
  history.force_N = {hover, hover};
  s.route.waypoints = {s.initial.position_N + Vec3(20.0, 0.0, 0.0)};
  double max_error = 0.0;
  const RunMetrics m = run_scenario(s, [&](const StepRecord& r) {
    ASSERT_EQ(r.control.wind_estimate_N, Vec3::Zero()) << r.t;
    max_error = std::max(max_error, r.control.position_error.norm());
  });
  EXPECT_EQ(m.status, RunStatus::kCompleted) << to_string(m.status);
  EXPECT_GT(max_error, 19.0);  // the errors are still reported
}

TEST(AttitudeLoop, LimitsHoldForWhatThePlantReceives) {
  // an aggressive step (7 m/s^2, 35 deg tilt limit) through the attitude loop with gusts:
  // the set-point's tilt and thrust stay within the limits, and so does the motors' thrust
  Scenario s;
  s.plant_type = kAttitudeLoopPlant;
  s.reference = ReferenceModelParams{2.0, 1.0, 8.0, 7.0, 20.0, true};
  s.route.waypoints = {Vec3(40, 10, -15)};
  s.wind_field.velocity_N = Vec3(3.5, 0, 0);
  s.wind_field.drag_area = 0.1;
  s.wind_field.turbulence.wind_speed_20ft = 4.5;
  s.plant_params.get<AttitudeLoopParams>(kAttitudeLoopKey).motor_time_constant = 0.03;
  const AttitudeLimits limits = resolve(s).controller.attitude;
  const double k_f = thrust_coefficient(limits);
  int tilt_limited = 0;
  const RunMetrics m = run_scenario(s, [&](const StepRecord& r) {
    const double tilt = std::acos(std::cos(r.attitude.roll) * std::cos(r.attitude.pitch));
    ASSERT_LE(tilt, limits.max_tilt + 1e-12) << r.t;
    ASSERT_GE(r.attitude.thrust, limits.thrust_min - 1e-12);
    ASSERT_LE(r.attitude.thrust, limits.thrust_max + 1e-12);
    ASSERT_LE(r.applied_force_N.norm(), limits.thrust_max * k_f + 1e-9);
    if (r.attitude.tilt_limited) ++tilt_limited;
  });
  EXPECT_GT(tilt_limited, 0);  // the limits were reached, not just respected
  EXPECT_EQ(m.controller_faults, 0u);
  EXPECT_LT(m.final_position_error_m, 0.3);
}

}  // namespace
}  // namespace slung
