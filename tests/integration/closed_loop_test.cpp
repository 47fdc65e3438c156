// The closed loop of Theorem 1 against the paper's claims: z1 -> 0, w_hat -> w, zero
// steady-state error; rates; determinism.

#include <gtest/gtest.h>

#include <cmath>

#include "slung/analysis/metrics.hpp"

namespace slung {
namespace {

Scenario step_scenario(const Vec3& wind) {
  Scenario s;  // Table 1 vehicle, NOTES.md gains, 20 m step north at 10 m altitude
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
