#pragma once
// Run metrics of the paper's evaluation: tracking error |p - r|, final position error, load
// swing and wind-estimate error (Sec. 5.2), and the swing-damping measures of Secs. 6-7
// (residual swing, settling, reference-speed peaks of Fig. 12, arrival lag of Fig. 18); the
// run status (analysis/run_loop.hpp has the loop that fills them).

#include <array>
#include <chrono>
#include <complex>
#include <cstddef>
#include <limits>
#include <span>
#include <type_traits>
#include <vector>

#include "slung/sim/simulator.hpp"

namespace slung {

/// How a run ended.
enum class RunStatus : unsigned char {
  kCompleted,  ///< to the end, every state finite and within the bounds
  kDiverged,   ///< a non-finite state or command, or the vehicle beyond the tracking bound
  kFaulted,    ///< the controller refused its input (ControlStatus not ok) at some step
  kStopped,    ///< the plant side stopped the loop (no measurement: a lost link, a stop)
  /// to the end, but the swing grows after the arrival (analysis.growth_factor): an unstable
  /// loop whose swing had not yet reached analysis.max_swing_deg
  kUnstable,
  /// to the end, but the swing once beyond analysis.swing_exceeded_deg: a load no flight
  /// would have carried on with (fly stops at flight.swing_limit_deg)
  kSwingExceeded,
  /// to the end, but the set-point at its tilt or thrust limit for longer than
  /// analysis.saturated_time_s: the vehicle could not do what the controller asked
  kSaturated,
};
const char* to_string(RunStatus status);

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
  // the benchmark's measures (docs/benchmarks.md): tracking against the nominal reference
  // (the same for every controller and damping mode), the load's tracking, arrival,
  // oscillation about the mean swing, control effort and saturation
  double nominal_error_mean_m = 0.0;  ///< mean of |p - r_nominal| [m]
  double nominal_error_max_m = 0.0;   ///< [m]
  double load_error_mean_m = 0.0;     ///< mean of |p_L - (r_nominal + L e3)| [m]
  double load_error_max_m = 0.0;      ///< [m]
  /// time after which the UAV stays within 0.5 m of the last waypoint [s]; NaN if not at the end
  double time_to_goal_s = std::numeric_limits<double>::quiet_NaN();
  /// RMS of the load angles about their mean in the residual window [deg]:
  /// sqrt(var(phi_L) + var(theta_L)); the steady drag deflection does not count
  double oscillation_rms_deg = std::numeric_limits<double>::quiet_NaN();
  /// The steady deflection in the residual window: the angle of the mean load angles,
  /// sqrt(mean(phi_L)^2 + mean(theta_L)^2) [deg] (what wind drag or acceleration holds)
  double swing_deflection_deg = std::numeric_limits<double>::quiet_NaN();
  /// The oscillation at the swing frequency: the peak over 0.5-2.5 sqrt(g/L) of the
  /// amplitude spectrum of the load angles about their mean in the residual window [deg]
  /// (2 |DFT| / N, of phi_L and theta_L combined as hypot: a planar swing of amplitude A
  /// reads A, a circular one sqrt(2) A), and the frequency of that peak [rad/s]; NaN if
  /// the band lies above the samples' Nyquist frequency or the window holds a non-finite
  /// angle
  double swing_band_amplitude_deg = std::numeric_limits<double>::quiet_NaN();
  double swing_band_frequency_rad_s = std::numeric_limits<double>::quiet_NaN();
  /// The slow part of oscillation_rms_deg: the RMS of the Hann-windowed DFT bins of the load
  /// angles about their mean below 0.5 sqrt(g/L) in the residual window [deg] (Parseval). At
  /// hover, the drag deflection's wander in gusts, slower than the swing: it moves with the
  /// air, and no damping removes it without moving the UAV; on a route (residual_window
  /// route) also the swing the route's own slow accelerations hold. NaN as
  /// swing_band_amplitude_deg.
  double oscillation_slow_rms_deg = std::numeric_limits<double>::quiet_NaN();
  double tilt_rms_deg = 0.0;        ///< RMS tilt of the attitude set-point from level [deg]
  double tilt_max_deg = 0.0;        ///< [deg]
  double thrust_dev_rms_pct = 0.0;  ///< RMS of (k_f f - (m_c + m_L) g) / ((m_c + m_L) g) [%]
  double saturation_time_s = 0.0;   ///< time with the set-point at its tilt or thrust limit [s]
  /// the swing estimator's load-angle error after the first 5 s (RMS over phi_L and
  /// theta_L, and the largest of either) [deg]; NaN without the estimator
  double estimate_error_rms_deg = std::numeric_limits<double>::quiet_NaN();
  double estimate_error_max_deg = std::numeric_limits<double>::quiet_NaN();
  /// The swing's growth after the nominal reference arrives at the goal: the load angles'
  /// RMS about their mean in consecutive windows of two swing periods 2 pi / sqrt(g/L); a
  /// line fitted to their logarithm from the smallest window to the first after it within
  /// 90 % of the largest after it (with fewer than three windows there: over every window).
  /// The rate of that fit [1/s] and the growth it gives over its span (e^(rate span)) [-];
  /// NaN with fewer than three windows after the arrival.
  double swing_growth_rate_1ps = std::numeric_limits<double>::quiet_NaN();
  double swing_growth_factor = std::numeric_limits<double>::quiet_NaN();
  /// the swing grew: at least six windows in that fit, a growth of at least
  /// analysis.growth_factor, R^2 >= 0.85 and the last of them at least
  /// analysis.growth_floor_deg (the run's status is then unstable)
  bool swing_growing = false;
  /// the swing peak beyond analysis.swing_exceeded_deg; the saturation time beyond
  /// analysis.saturated_time_s (set by finish(); the status then says so)
  bool swing_exceeded = false, saturated_too_long = false;
  /// [s] when the swing first went beyond the bound, and when the time at the limits did
  /// (NaN: never)
  double swing_exceeded_at_s = std::numeric_limits<double>::quiet_NaN();
  double saturated_at_s = std::numeric_limits<double>::quiet_NaN();
  double swing_growing_at_s = std::numeric_limits<double>::quiet_NaN();  ///< that window's end
  std::size_t samples = 0;             ///< control steps in the log
  std::size_t controller_faults = 0;   ///< steps whose status was not ok / force_limited
  std::size_t estimator_restarts = 0;  ///< the swing estimator's restarts (0 without it)
  double wall_time_s = 0.0;            ///< time spent simulating [s]
  double realtime_factor = 0.0;        ///< simulated time / wall time
  RunStatus status = RunStatus::kCompleted;
  const char* status_reason = "";  ///< why, when not completed (a static string)
  double status_time_s = std::numeric_limits<double>::quiet_NaN();  ///< when [s]
};

/// One metric: its key (summary.json, runs.csv, compare.json), short table heading, unit
/// and meaning, and how to read and write it. The one table behind every output.
struct MetricInfo {
  const char* name;
  const char* heading;  ///< short column heading of the printed tables
  const char* unit;
  const char* description;
  double (*get)(const RunMetrics&);
  void (*set)(RunMetrics&, double);
  bool campaign;  ///< a column of runs.csv / aggregate.json
  /// a result of the run (false: a count or a timing, shown for any run; a result of a run
  /// that did not complete is never shown)
  bool result = true;
};
/// Every metric, in output order.
std::span<const MetricInfo> metric_table();
/// The metric of that name, or nullptr.
const MetricInfo* find_metric(const char* name);

/// Accumulates metrics record by record; no allocation.
class MetricsAccumulator {
 public:
  /// The goal is the last of the route's waypoints; a reference arrives there only after
  /// the nominal reference has departed and the route is on its last leg.
  explicit MetricsAccumulator(const AnalysisConfig& analysis);
  void add(const StepRecord& record);
  RunMetrics finish() const;

 private:
  void growth(RunMetrics& m) const;  // the swing's growth after the arrival
  Vec3 goal_;
  std::size_t last_index_ = 0;
  AnalysisParams analysis_;
  Vec3 wind_N_;
  std::size_t n_ = 0;
  double err_sum_ = 0.0, err_sq_ = 0.0, err_max_ = 0.0;
  double swing_sq_ = 0.0, swing_max_ = 0.0;
  std::size_t residual_n_ = 0;
  double residual_sq_ = 0.0, residual_max_ = 0.0;
  double last_exceed_t_ = -1.0, last_t_ = 0.0;
  double speed_peak_ = 0.0;
  double departure_t_ = -1.0;
  double arrival_nominal_t_ = -1.0, arrival_reference_t_ = -1.0;
  std::size_t faults_ = 0, estimator_restarts_ = 0;
  double length_ = 4.2, hover_force_ = 1.0;
  double nom_sum_ = 0.0, nom_max_ = 0.0, load_sum_ = 0.0, load_max_ = 0.0;
  double outside_goal_t_ = 0.0;  // last time beyond 0.5 m of the goal (-1: never)
  bool ever_outside_ = false;
  double osc_phi_ = 0.0, osc_phi2_ = 0.0, osc_theta_ = 0.0, osc_theta2_ = 0.0;
  // the load angles in the residual window, for their spectrum at finish(): at most
  // kWindow samples, each the mean of `stride` records; when full, neighbours are averaged
  // in pairs and the stride doubles. A boxcar of stride records: at the band's top,
  // 2.5 sqrt(g/L) (L = 4.2 m, 50 Hz), under 4 % loss up to stride 8 (windows up to 8x
  // the buffer, 650 s), 23 % at stride 32; at sqrt(g/L) itself 4 % at stride 32
  static constexpr std::size_t kWindow = 4096;
  std::array<Vec2, kWindow> window_{};
  std::size_t window_n_ = 0, stride_ = 1, pending_n_ = 0;
  Vec2 pending_ = Vec2::Zero();
  double window_dt_ = 0.0, gravity_ = 9.81;
  double tilt_sq_ = 0.0, tilt_max_ = 0.0, thrust_sq_ = 0.0, saturated_ = 0.0;
  double swing_exceeded_t_ = -1.0, saturated_t_ = -1.0;  // first beyond the bounds [s]
  double estimate_sq_ = 0.0, estimate_max_ = 0.0;
  std::size_t estimate_n_ = 0;
  double prev_t_ = 0.0;
  // the swing's growth after the arrival: sums of the load angles in windows of two swing
  // periods; when kGrowthWindows are full, neighbours merge and the window doubles
  struct GrowthWindow {
    double t_mid = 0.0, n = 0.0, phi = 0.0, phi2 = 0.0, theta = 0.0, theta2 = 0.0;
    double rms() const;  // sqrt(var(phi) + var(theta)) [rad]
  };
  static constexpr std::size_t kGrowthWindows = 256;
  std::array<GrowthWindow, kGrowthWindows> growth_{};
  std::size_t growth_n_ = 0;
  GrowthWindow growth_open_;
  double growth_start_ = -1.0, growth_length_ = 0.0;
  Vec3 last_p_ = Vec3::Zero();
  Vec3 last_w_hat_ = Vec3::Zero();
};

/// Why a record shows divergence (a static string), or nullptr if it does not.
const char* divergence_of(const StepRecord& record, const DivergenceLimits& limits);

}  // namespace slung
