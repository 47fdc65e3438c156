// A real flight log in: the ArduCopter SITL log of tests/data (20 m step with SITL's slung
// payload, 1 kg on 5 m, no damping; docs/estimation.md has the command that recorded it),
// read by the DataFlash reader, and the swing estimator over it against the payload's truth.
#include "slung/io/flight_log.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "slung/io/estimate_job.hpp"
#include "slung/io/scenario_yaml.hpp"

namespace slung::io {
namespace {

const std::string kLog = std::string(SLUNG_SOURCE_DIR) + "/tests/data/arducopter_payload_step.bin";

TEST(FlightLog, TheArduCopterLogIsReadWithItsTruth) {
  const FlightLog f = read_flight_log(kLog);
  EXPECT_EQ(f.format, "ArduPilot DataFlash");
  // two IMUs logged at 25 Hz: the first one's samples, each with its attitude
  EXPECT_GT(f.imu.size(), 2000u);
  EXPECT_LE(f.imu_without_attitude, 1u);  // the last IMU sample after the last ATT
  EXPECT_NEAR(f.imu[1].t - f.imu[0].t, 0.04, 0.002);
  EXPECT_EQ(f.parameters.at("SIM_SLUP_LINELEN"), 5.0);
  ASSERT_GT(f.payload.size(), 700u);
  // the truth: the payload 5 m below the vehicle at rest
  EXPECT_NEAR(f.payload.front().relative_N.norm(), 5.0, 1e-3);
}

TEST(FlightLog, TheSwingEstimatorFollowsTheRealFlightsPayload) {
  const FlightLog f = read_flight_log(kLog);
  const Scenario s = load_scenario(
      std::string(SLUNG_SOURCE_DIR) + "/scenarios/sitl_payload_step.yaml", {"estimator.type=imu"});
  const EstimateResult r = estimate_log(f, s);
  ASSERT_TRUE(r.error.has_value());
  RecordProperty("phi_rms_deg", std::to_string(r.error->phi_rms_deg));
  RecordProperty("theta_rms_deg", std::to_string(r.error->theta_rms_deg));
  std::printf("phi %.3f theta %.3f deg RMS over %zu; max %.2f %.2f; restarts %zu projected %zu\n",
              r.error->phi_rms_deg, r.error->theta_rms_deg, r.error->samples, r.error->phi_max_deg,
              r.error->theta_max_deg, r.estimate.restarts, r.estimate.projected);
  EXPECT_EQ(r.estimate.restarts, 0u);
  EXPECT_EQ(r.estimate.repeated_or_back, 0u);
}

}  // namespace
}  // namespace slung::io
