#pragma once
// Run metrics of the paper's evaluation (Sec. 5.2): tracking error |p - r|, final position
// error, load swing, wind-estimate error; and a driver that runs a scenario to the end.

#include <chrono>
#include <cstddef>

#include "slung/sim/simulator.hpp"

namespace slung {

struct RunMetrics {
  double tracking_error_mean_m = 0.0;   ///< mean over the log of |p - r| [m]
  double tracking_error_max_m = 0.0;    ///< [m]
  double tracking_error_rms_m = 0.0;    ///< [m]
  double final_position_error_m = 0.0;  ///< |p(T) - last waypoint| [m]
  double swing_peak_deg = 0.0;          ///< max swing angle from the vertical [deg]
  double swing_rms_deg = 0.0;           ///< RMS swing angle [deg]
  double wind_estimate_error_N = 0.0;   ///< |w - w_hat| at the end [N]
  std::size_t samples = 0;              ///< control steps in the log
  std::size_t controller_faults = 0;    ///< steps whose status was not ok / force_limited
  double wall_time_s = 0.0;             ///< time spent simulating [s]
  double realtime_factor = 0.0;         ///< simulated time / wall time
};

/// Accumulates metrics record by record; no allocation.
class MetricsAccumulator {
 public:
  void reset();
  void add(const StepRecord& record);
  /// Metrics given the final waypoint [m] and the true wind force [N].
  RunMetrics finish(const Vec3& final_waypoint_N, const Vec3& wind_N) const;

 private:
  std::size_t n_ = 0;
  double err_sum_ = 0.0, err_sq_ = 0.0, err_max_ = 0.0;
  double swing_sq_ = 0.0, swing_max_ = 0.0;
  std::size_t faults_ = 0;
  Vec3 last_p_ = Vec3::Zero();
  Vec3 last_w_hat_ = Vec3::Zero();
};

/// Run a scenario to its end, calling observer(const StepRecord&) at every control step.
template <typename Observer>
RunMetrics run_scenario(const Scenario& scenario, Observer&& observer) {
  const auto t0 = std::chrono::steady_clock::now();
  Simulator sim(scenario);
  MetricsAccumulator acc;
  while (!sim.done()) {
    const StepRecord& rec = sim.step();
    acc.add(rec);
    observer(rec);
  }
  RunMetrics m = acc.finish(sim.route().final_waypoint(), scenario.wind_N);
  m.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m.realtime_factor = m.wall_time_s > 0.0 ? scenario.simulation.duration / m.wall_time_s : 0.0;
  return m;
}

inline RunMetrics run_scenario(const Scenario& scenario) {
  return run_scenario(scenario, [](const StepRecord&) {});
}

}  // namespace slung
