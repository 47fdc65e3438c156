// The real-time path never touches the heap: count operator new during control and plant
// steps, and during whole Simulator::step() calls.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "slung/analysis/metrics.hpp"
#include "slung/analysis/run_loop.hpp"
#include "slung/control/backstepping.hpp"
#include "slung/control/force_to_attitude.hpp"
#include "slung/estimation/swing_estimator.hpp"
#include "slung/estimation/swing_load_estimator.hpp"
#include "slung/model/plant.hpp"
#include "slung/sim/simulator.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace slung {
namespace {

TEST(NoAllocation, ControllerPlantAndSimulatorSteps) {
  Scenario s;
  s.wind_N = Vec3(1.5, -1, 0);
  Simulator sim(s);
  BacksteppingController ctrl(s.system, s.gains);
  PlantState plant;
  ControllerInput in;
  ControllerOutput out;
  sim.step();  // warm

  const long before = g_allocations.load();
  for (int i = 0; i < 500; ++i) {
    sim.step();
    ctrl.update(in, 0.02, out);
    plant_rk4_step(plant, PlantInput{out.force_N, Vec3::Zero()}, s.system, 1e-3);
    const AttitudeSetpoint sp =
        force_to_attitude(out.force_N, 0.0, sim.config().controller.attitude);
    ASSERT_TRUE(std::isfinite(sp.thrust));
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  // the counter itself works
  int* volatile probe = new int(3);
  EXPECT_EQ(g_allocations.load() - before, 1);
  delete probe;
}

TEST(NoAllocation, AWholeRunAfterSetUp) {
  // everything on: attitude loop, sensors, gusts and drag, full damping; after the
  // simulator is built, the whole 60 s time loop allocates nothing
  Scenario s;
  s.plant_type = kAttitudeLoopPlant;
  s.plant_params.get<AttitudeLoopParams>(kAttitudeLoopKey).motor_time_constant = 0.03;
  s.sensors.enabled = true;
  s.sensors.gnss = GnssInsParams{0.02, 0.02, 10.0, 0.04};
  s.sensors.encoders.noise = 0.002;
  s.sensors.encoders.dropout_start = 30.0;
  s.sensors.encoders.dropout_end = 35.0;
  s.wind_field.velocity_N = Vec3(2.5, 2.5, 0.0);
  s.wind_field.drag_area = 0.1;
  s.wind_field.load_drag_area = 0.01;
  s.wind_field.turbulence.wind_speed_20ft = 5.0;
  s.damping.mode = *parse_damping_mode("zv+df+sigmoid");
  Simulator sim(s);
  const long before = g_allocations.load();
  std::size_t steps = 0;
  // the library's run loop itself: metrics, divergence watch and the observer
  const RunMetrics m =
      run_loop(sim.loop(), sim.config().analysis, [&](const StepRecord&) { ++steps; });
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_EQ(steps, 3001u);
  EXPECT_EQ(m.status, RunStatus::kCompleted);
}

TEST(NoAllocation, EveryBaselineControllersRun) {
  // the baselines too: after set-up (the LQR designs its gain there), a whole as-flown run
  // with the payload GNSS on allocates nothing
  for (const char* type : {"pid", "ardupilot_slung", "geometric", "lqr"}) {
    Scenario s;
    s.controller_type = type;
    s.plant_type = kAttitudeLoopPlant;
    s.sensors.enabled = true;
    s.sensors.gnss = GnssInsParams{0.02, 0.02, 10.0, 0.04};
    s.sensors.payload = PayloadGnssParams{true, 0.1, 0.05, 10.0, 0.1};
    s.wind_field.velocity_N = Vec3(2.5, 2.5, 0.0);
    s.wind_field.drag_area = 0.1;
    s.wind_field.turbulence.wind_speed_20ft = 5.0;
    Simulator sim(s);
    const long before = g_allocations.load();
    const RunMetrics m = run_loop(sim.loop(), sim.config().analysis, [](const StepRecord&) {});
    EXPECT_EQ(g_allocations.load() - before, 0) << type;
    // to its end (ardupilot_slung's law swings beyond 60 deg in this gusty case: its status
    // says so, swing_exceeded, which is not what this test is about)
    EXPECT_NE(m.status, RunStatus::kDiverged) << type;
    EXPECT_NE(m.status, RunStatus::kStopped) << type;
    EXPECT_EQ(m.samples, sim.config().steps + 1) << type;
  }
}

}  // namespace
}  // namespace slung

namespace slung {
namespace {

TEST(NoAllocation, TheSwingEstimatorsStep) {
  SwingEstimator est(SwingEstimatorParams{});
  est.reset(LoadAngles{0.1, -0.05, 0.0, 0.0});
  const long before = g_allocations.load();
  for (int k = 0; k < 1000; ++k) {
    const double t = 0.02 * k;
    est.update(Vec3(0.3 * std::sin(1.5 * t), -0.2 * std::cos(1.5 * t), -9.81),
               Vec3(0.01, -0.02, 0.3), 0.02);
  }
  EXPECT_TRUE(std::isfinite(est.angles().phi));
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(NoAllocation, AFlightOnTheEstimateWithIdentificationAndRetunes) {
  // the paper's step with the cable believed 20 % long and the payload 20 % heavy: the
  // identifier's cable is trusted, the loop's filter and the damping retune (cross-fades,
  // new delays) inside the loop
  Scenario s;
  s.model.load_length = 5.04;
  s.model.load_mass = 0.3;
  s.estimator.type = "imu";
  s.estimator.params.get<SwingLoadEstimatorParams>(kSwingEstimatorKey).filter.identify =
      true;  // (the generator runs every part in any mode)
  Simulator sim(s);
  const long before = g_allocations.load();
  std::size_t retunes = 0;
  const RunMetrics m = run_loop(sim.loop(), sim.config().analysis,
                                [&](const StepRecord& r) { retunes = r.estimate.retunes; });
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GE(retunes, 1u);  // the retune path ran
  EXPECT_EQ(m.status, RunStatus::kCompleted);
}

}  // namespace
}  // namespace slung
