// The swing-damping targets of Secs. 6-7 in simulation (Table 1 vehicle, constant wind).

#include <gtest/gtest.h>

#include <optional>
#include <sstream>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/core/math.hpp"

namespace slung {
namespace {

Scenario step(const char* mode, double true_length = 4.2,
              std::optional<double> tuned_length = std::nullopt) {  // nullopt: auto
  Scenario s;  // Sec. 5.2 / 7.1 step: 20 m north, 60 s
  s.wind_N = Vec3(1.5, -1.0, 0.0);
  s.system.load.length = true_length;
  s.damping.tuning_length = tuned_length;
  s.damping.mode = *parse_damping_mode(mode);
  return s;
}

// Sec. 7.2 (scenarios/figure8.yaml): 20 s hover, then a figure-8 route; residual window =
// the whole route
Scenario figure8() {
  Scenario s;
  s.wind_N = Vec3(1.0, 1.0, 0.0);
  s.reference = ReferenceModelParams{1.0, 1.0, 3.0, 2.0, 3.0, true};
  s.route.start_delay = 20.0;
  s.route.acceptance_radius = 2.0;
  s.route.waypoints.clear();
  for (int k = 1; k <= 16; ++k) {
    const double t = 2 * M_PI * k / 16;
    s.route.waypoints.emplace_back(15 * std::sin(t), 15 * std::sin(t) * std::cos(t), -10);
  }
  s.simulation.duration = 120.0;
  s.analysis.residual_window = ResidualWindow::kRoute;
  return s;
}

void record(const std::string& key, double value) {
  std::ostringstream text;
  text << value;
  ::testing::Test::RecordProperty(key, text.str());
}

TEST(SwingDamping, StepTargetsOfSection71) {
  const RunMetrics none = run_scenario(step("none"));
  const RunMetrics full = run_scenario(step("zv+df+sigmoid"));
  const RunMetrics df = run_scenario(step("df"));
  record("none_residual_rms_deg", none.swing_residual_rms_deg);
  record("full_residual_rms_deg", full.swing_residual_rms_deg);
  // measured: 0.011 deg against 9.44 deg (0.12 %); peak 9.62 against 21.38 deg (45 %)
  EXPECT_LE(full.swing_residual_rms_deg, 0.05 * none.swing_residual_rms_deg);
  EXPECT_LE(full.swing_peak_deg, 0.60 * none.swing_peak_deg);
  // the schedule keeps the reference speed within 10 % of v_max (df alone overshoots it)
  EXPECT_LE(full.reference_speed_peak_mps, 1.1 * 4.0);
  EXPECT_GT(df.reference_speed_peak_mps, full.reference_speed_peak_mps);
  // the shaper delays arrival (Fig. 18): about half a swing period for ZV
  EXPECT_GT(full.arrival_lag_s, 0.5);
  EXPECT_LT(full.arrival_lag_s, 2.5);
  // tracking unchanged in order of magnitude
  EXPECT_LT(full.tracking_error_mean_m, 2.0 * none.tracking_error_mean_m);
}

TEST(SwingDamping, MistunedCableStillCutsTheResidualSwing) {
  // generator tuned for 4.2 m; the true cable is 3.4 m or 5.0 m
  for (double L : {3.4, 5.0}) {
    const RunMetrics none = run_scenario(step("none", L, 4.2));
    const RunMetrics full = run_scenario(step("zv+df+sigmoid", L, 4.2));
    std::ostringstream tag_text;
    tag_text << "L" << static_cast<int>(L * 10);
    const std::string tag = tag_text.str();
    record(tag + "_none", none.swing_residual_rms_deg);
    record(tag + "_full", full.swing_residual_rms_deg);
    for (const char* shaper : {"zv", "zvd", "ei"})
      record(tag + std::string("_") + shaper,
             run_scenario(step(shaper, L, 4.2)).swing_residual_rms_deg);
    // measured: 3.4 m: 0.64 vs 7.76 deg (-92 %); 5.0 m: 0.069 vs 10.9 deg (-99 %)
    EXPECT_LE(full.swing_residual_rms_deg, 0.2 * none.swing_residual_rms_deg) << L;
  }
}

TEST(SwingDamping, Figure8ReducesTheSwingOverTheRoute) {
  // Sec. 7.2: 20 s hover, then a figure-8 route; residual window = the whole route
  Scenario s = figure8();
  Scenario damped = s;
  damped.damping.mode = *parse_damping_mode("zv+df+sigmoid");
  std::size_t max_wp = 0;
  const RunMetrics none =
      run_scenario(s, [&](const StepRecord& r) { max_wp = std::max(max_wp, r.waypoint_index); });
  const RunMetrics full = run_scenario(damped);
  record("figure8_none_rms_deg", none.swing_residual_rms_deg);
  record("figure8_full_rms_deg", full.swing_residual_rms_deg);
  EXPECT_EQ(max_wp, 15u);
  // measured: 15.8 deg -> 1.9 deg RMS over the route
  EXPECT_LT(full.swing_residual_rms_deg, 0.5 * none.swing_residual_rms_deg);
  // tracking error of the same order (Fig. 20)
  EXPECT_LT(full.tracking_error_mean_m, 2.0 * none.tracking_error_mean_m);
  EXPECT_GT(full.tracking_error_mean_m, 0.5 * none.tracking_error_mean_m);
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

// the sensor set of scenarios/*_flight.yaml: INS at 50 Hz with 40 ms latency, 2 cm and 2 cm/s
// noise; 12-bit encoders with 0.1 deg noise
SensorParams flight_sensors(std::uint64_t seed) {
  SensorParams p;
  p.enabled = true;
  p.seed = seed;
  p.gnss = GnssInsParams{0.02, 0.02, 50.0, 0.04};
  p.encoders.noise = 0.1 * kDegToRad;
  p.encoders.resolution = 2 * M_PI / 4096;
  p.encoders.rate = 50.0;
  return p;
}

TEST(FlightRealism, StepTargetsHoldWithSensorNoiseAndTheAttitudeLoop) {
  // measured: residual 0.222 vs 11.71 deg (1.9 %), peak 10.2 vs 24.1 deg (42 %)
  Scenario none = step("none");
  none.plant_type = kAttitudeLoopPlant;
  none.plant_params.get<AttitudeLoopParams>(kAttitudeLoopKey).motor_time_constant = 0.03;
  none.sensors = flight_sensors(5);
  Scenario full = none;
  full.damping.mode = *parse_damping_mode("zv+df+sigmoid");
  const RunMetrics a = run_scenario(none), b = run_scenario(full);
  record("noisy_none_residual", a.swing_residual_rms_deg);
  record("noisy_full_residual", b.swing_residual_rms_deg);
  EXPECT_LE(b.swing_residual_rms_deg, 0.05 * a.swing_residual_rms_deg);
  EXPECT_LE(b.swing_peak_deg, 0.60 * a.swing_peak_deg);
  EXPECT_LE(b.reference_speed_peak_mps, 1.1 * 4.0);
  EXPECT_EQ(b.controller_faults, 0u);
}

TEST(FlightRealism, Figure8ReducesTheSwingWithSensorNoiseAndTheAttitudeLoop) {
  Scenario s = figure8();
  s.plant_type = kAttitudeLoopPlant;
  s.sensors = flight_sensors(6);
  Scenario damped = s;
  damped.damping.mode = *parse_damping_mode("zv+df+sigmoid");
  const RunMetrics a = run_scenario(s), b = run_scenario(damped);
  // measured: 18.5 -> 2.0 deg RMS over the route
  EXPECT_LT(b.swing_residual_rms_deg, 0.5 * a.swing_residual_rms_deg);
  EXPECT_LT(b.tracking_error_mean_m, 2.0 * a.tracking_error_mean_m);
}

TEST(FlightRealism, StableUnderGustsOverTwentySeeds) {
  // scenarios/step_flight.yaml with swing damping, gust seeds 1..20: every run stays within
  // the envelope below (measured, worst of the 20: tracking error max 0.21 m, final error
  // 0.21 m (the gusts keep pushing at the end), swing peak 12.1 deg, no controller faults)
  double worst_err = 0.0, worst_final = 0.0, worst_swing = 0.0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Scenario s = step("zv+df+sigmoid");
    s.wind_N.setZero();
    s.plant_type = kAttitudeLoopPlant;
    s.plant_params.get<AttitudeLoopParams>(kAttitudeLoopKey).motor_time_constant = 0.03;
    s.sensors = flight_sensors(100 + seed);
    s.wind_field.velocity_N = Vec3(2.5, 2.5, 0.0);
    s.wind_field.drag_area = 0.1;
    s.wind_field.load_drag_area = 0.01;
    s.wind_field.turbulence.wind_speed_20ft = 5.0;
    s.wind_field.turbulence.seed = seed;
    const RunMetrics m = run_scenario(s);
    EXPECT_EQ(m.controller_faults, 0u) << seed;
    worst_err = std::max(worst_err, m.tracking_error_max_m);
    worst_final = std::max(worst_final, m.final_position_error_m);
    worst_swing = std::max(worst_swing, m.swing_peak_deg);
  }
  record("gusts_worst_tracking_error_max_m", worst_err);
  record("gusts_worst_final_error_m", worst_final);
  record("gusts_worst_swing_peak_deg", worst_swing);
  EXPECT_LT(worst_err, 0.4);
  EXPECT_LT(worst_final, 0.4);
  EXPECT_LT(worst_swing, 20.0);
}

}  // namespace
}  // namespace slung
