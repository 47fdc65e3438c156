#pragma once
// The swing estimator over a recorded flight: the IMU's samples on the log's own clock, each
// with the attitude it is resolved in, run through the SwingEstimator forward (causal: what it
// would have flown on). Irregular stamps are the steps' lengths; a stamp that repeats or goes
// back is skipped and counted; a gap longer than `max_step` is predicted across on the last
// sample held, in steps no longer than the log's median period, and counted (never filled with
// made-up samples); after one longer than `max_gap` the filter starts again, and a lone stamp
// that far ahead (the next comes back) is skipped as a bad stamp, each counted. With `smooth`, a
// Rauch-Tung-Striebel pass back through the filter's steps gives each sample the estimate from the
// whole log (the cable and payload smoothed only while identified; nothing smoothed across a
// restart). Not a real-time path: it allocates its output.

#include <cstddef>
#include <limits>
#include <vector>

#include "slung/core/types.hpp"
#include "slung/estimation/swing_estimator.hpp"
#include "slung/model/plant.hpp"

namespace slung {

/// One IMU sample of a log: its time [s], the specific force [m/s^2] in body axes (FRD) and
/// the attitude (roll, pitch, yaw [rad]) it is resolved in.
struct RecordedImu {
  double t = 0.0;
  Vec3 specific_force_B = Vec3::Zero();
  Vec3 attitude_rpy = Vec3::Zero();
  /// the vehicle's velocity [m/s, NED] at the sample, where the log has it (with the UAV's
  /// drag modelled, SwingEstimator::set_velocity(): a manoeuvre's change of drag)
  Vec3 v_N = Vec3::Zero();
  bool has_velocity = false;
  /// the collective thrust the autopilot was commanded, normalized [0, 1] (its throttle out),
  /// the last before the sample; NaN where the log has none
  /// (LogEstimateOptions::thrust_coefficient)
  double thrust = std::numeric_limits<double>::quiet_NaN();
};

struct LogEstimateOptions {
  /// A step longer than this [s] is a gap: predicted across, not corrected over.
  double max_step = 0.25;
  /// ... up to this long [s]; after a longer one the filter starts again, hanging still
  /// (and a single stamp this far ahead that the next comes back from is a bad stamp)
  double max_gap = 10.0;
  /// Also the fixed-interval (Rauch-Tung-Striebel) smoother over the whole log: each
  /// sample's estimate from every sample, before and after it (offline; about 1 kB a step
  /// held until the end).
  bool smooth = false;
  /// k_f [N per unit of normalized thrust] (control/force_to_attitude.hpp): with it, the
  /// samples' thrust is given to the estimator (its body z against the thrust: the payload's
  /// weight, with estimator.identify and use_thrust); 0: the thrust is not used
  double thrust_coefficient = 0.0;
};

/// The estimate after one sample.
struct LogEstimateRow {
  double t = 0.0;  ///< [s]
  LoadAngles load;
  Vec2 sigma = Vec2::Zero();                      ///< 1-sigma of phi_L, theta_L [rad]
  double length = 0.0, length_sigma = 0.0;        ///< [m]
  double load_mass = 0.0, load_mass_sigma = 0.0;  ///< [kg]
  bool after_gap = false;                         ///< the step before this sample was a gap
  bool restarted = false;  ///< the filter started again at this sample (SwingEstimator::restarts)
};

struct LogEstimate {
  std::vector<LogEstimateRow> rows;         ///< forward (causal)
  std::vector<LogEstimateRow> smoothed;     ///< with LogEstimateOptions::smooth, one a row
  std::size_t repeated_or_back = 0;         ///< samples skipped: a stamp not after the one before
  std::size_t not_finite = 0;               ///< samples skipped: a non-finite value
  std::size_t gaps = 0;                     ///< steps longer than max_step (predicted across)
  std::size_t long_gaps = 0;                ///< steps longer than max_gap (filter started again)
  std::size_t stamp_outliers = 0;           ///< samples skipped: a stamp far ahead, the next back
  double longest_gap = 0.0;                 ///< [s]
  double median_period = 0.0;               ///< of the samples' stamps [s]
  std::size_t restarts = 0, projected = 0;  ///< the estimator's recoveries (SwingEstimator)
  std::size_t quasi_static_restarts = 0;    ///< restarts from the quasi-static cable direction
  std::vector<double> restart_times;        ///< [s] the samples the filter restarted at
  double accel_sigma = 0.0;  ///< the accelerometer's 1-sigma at the end (adapted or as set)
};

/// Run the estimator over the samples (in the order given).
LogEstimate estimate_recorded_swing(const std::vector<RecordedImu>& samples,
                                    const SwingEstimatorParams& params,
                                    const LogEstimateOptions& options = {});

}  // namespace slung
