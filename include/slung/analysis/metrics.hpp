#pragma once
// Run metrics of the paper's evaluation: tracking error |p - r|, final position error, load
// swing and wind-estimate error (Sec. 5.2), and the swing-damping measures of Secs. 6-7
// (residual swing, settling, reference-speed peaks of Fig. 12, arrival lag of Fig. 18);
// and a driver that runs a scenario to the end.

#include <chrono>
#include <cstddef>
#include <limits>

#include "slung/sim/simulator.hpp"

namespace slung {

struct RunMetrics {
  double tracking_error_mean_m = 0.0;   ///< mean over the log of |p - r| [m]
  double tracking_error_max_m = 0.0;    ///< [m]
  double tracking_error_rms_m = 0.0;    ///< [m]
  double final_position_error_m = 0.0;  ///< |p(T) - last waypoint| [m]
  double swing_peak_deg = 0.0;          ///< max swing angle from the vertical [deg]
  double swing_rms_deg = 0.0;           ///< RMS swing angle over the run [deg]
  double wind_estimate_error_N = 0.0;   ///< |w - w_hat| at the end [N] (w: mean wind force)
  /// RMS and max swing in the residual window (AnalysisParams); NaN if the window is empty
  double swing_residual_rms_deg = std::numeric_limits<double>::quiet_NaN();
  double swing_residual_max_deg = std::numeric_limits<double>::quiet_NaN();
  /// time after which the swing stays below settle_threshold [s]; NaN if it never does
  double swing_settle_time_s = std::numeric_limits<double>::quiet_NaN();
  double reference_speed_peak_mps = 0.0;  ///< max |dr| of the reference given to F [m/s]
  /// first time the nominal (unshaped) / the controller's reference is within
  /// arrival_tolerance of the last waypoint [s]; NaN if never; lag = difference [s]
  double arrival_time_nominal_s = std::numeric_limits<double>::quiet_NaN();
  double arrival_time_reference_s = std::numeric_limits<double>::quiet_NaN();
  double arrival_lag_s = std::numeric_limits<double>::quiet_NaN();
  std::size_t samples = 0;            ///< control steps in the log
  std::size_t controller_faults = 0;  ///< steps whose status was not ok / force_limited
  double wall_time_s = 0.0;           ///< time spent simulating [s]
  double realtime_factor = 0.0;       ///< simulated time / wall time
};

/// Accumulates metrics record by record; no allocation.
class MetricsAccumulator {
 public:
  /// The goal is the last of waypoint_count waypoints; a reference arrives there only after
  /// the nominal reference has departed and the route is on its last leg.
  MetricsAccumulator(const Vec3& final_waypoint_N, std::size_t waypoint_count,
                     const AnalysisParams& analysis);
  void add(const StepRecord& record);
  /// Metrics given the true wind force [N].
  RunMetrics finish(const Vec3& wind_N) const;

 private:
  Vec3 goal_;
  std::size_t last_index_ = 0;
  AnalysisParams analysis_;
  std::size_t n_ = 0;
  double err_sum_ = 0.0, err_sq_ = 0.0, err_max_ = 0.0;
  double swing_sq_ = 0.0, swing_max_ = 0.0;
  std::size_t residual_n_ = 0;
  double residual_sq_ = 0.0, residual_max_ = 0.0;
  double last_exceed_t_ = -1.0, last_t_ = 0.0;
  double speed_peak_ = 0.0;
  double departure_t_ = -1.0;
  double arrival_nominal_t_ = -1.0, arrival_reference_t_ = -1.0;
  std::size_t faults_ = 0;
  Vec3 last_p_ = Vec3::Zero();
  Vec3 last_w_hat_ = Vec3::Zero();
};

/// Run a scenario to its end, calling observer(const StepRecord&) at every control step.
template <typename Observer>
RunMetrics run_scenario(const Scenario& scenario, Observer&& observer) {
  const auto t0 = std::chrono::steady_clock::now();
  Simulator sim(scenario);
  MetricsAccumulator acc(sim.route().final_waypoint(), sim.route().size(), scenario.analysis);
  while (!sim.done()) {
    const StepRecord& rec = sim.step();
    acc.add(rec);
    observer(rec);
  }
  RunMetrics m = acc.finish(mean_wind_force(scenario));
  m.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m.realtime_factor = m.wall_time_s > 0.0 ? scenario.simulation.duration / m.wall_time_s : 0.0;
  return m;
}

inline RunMetrics run_scenario(const Scenario& scenario) {
  return run_scenario(scenario, [](const StepRecord&) {});
}

}  // namespace slung
