#pragma once
// `slung estimate`: the swing estimator over a recorded flight (io/flight_log.hpp), with the
// settings the scenario gives it (its cable, masses, drag and estimator.* noise; with
// estimator.identify the cable and the payload are identified), compared with the load's
// truth where the log has it. Writes DIR/estimate.csv (one row per IMU sample) and
// DIR/estimate.json (the counts, the identified cable and payload, the error against the
// truth), forward (causal, as it would have flown) and smoothed (the whole log).

#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "slung/estimation/log_estimate.hpp"
#include "slung/estimation/swing_modes.hpp"
#include "slung/io/flight_log.hpp"
#include "slung/sim/scenario.hpp"

namespace slung::io {

struct EstimateOptions {
  LogEstimateOptions log = {.max_step = 0.25, .smooth = true};
  /// the error against the truth is taken from this long after the first sample [s] (the
  /// estimator starts hanging still, not where the load is)
  double settle = 5.0;
};

/// The error of the estimate against the log's truth.
struct EstimateError {
  std::size_t samples = 0;  ///< estimate rows with a truth around them
  double phi_rms_deg = 0.0, theta_rms_deg = 0.0;
  double phi_max_deg = 0.0, theta_max_deg = 0.0;
  /// the cable in the truth (mean |payload - vehicle|; NaN where the truth is angles only)
  double truth_length_m = 0.0;
};

struct EstimateResult {
  LogEstimate estimate;
  SwingEstimatorParams params;                  ///< what the filter ran with
  std::optional<EstimateError> error;           ///< of the forward (causal) estimate
  std::optional<EstimateError> smoothed_error;  ///< of the smoothed one
  /// the swing's frequency and damping window by window (estimation/swing_modes.hpp): of the
  /// smoothed estimate where smoothed, else the forward one; and of the log's truth
  std::vector<SwingSegment> segments, truth_segments;
  /// the thrust map the estimator read the log's thrust through, k_f [N per unit], and the
  /// median of the log's normalized thrust (NaN without one): in a flight that is mostly
  /// hover, its hover throttle, which controller.attitude.hover_thrust should match for the
  /// payload's mass to come out right
  double thrust_coefficient = 0.0;
  double thrust_median = std::numeric_limits<double>::quiet_NaN();
  double hover_thrust = 0.0;  ///< the scenario's controller.attitude.hover_thrust
};

/// The estimator's settings for a scenario (the resolved estimator.* over controller.model).
SwingEstimatorParams estimator_params(const Scenario& scenario);

EstimateResult estimate_log(const FlightLog& log, const Scenario& scenario,
                            const EstimateOptions& options = {});

/// Writes DIR/estimate.csv and DIR/estimate.json (atomically); throws WriteError.
void write_estimate(const std::string& dir, const FlightLog& log, const EstimateResult& result);

/// estimate.csv's columns, one value a row (NaN where there is none: no smoother, no truth):
/// what the CSV writes and Python returns.
using EstimateColumns = std::vector<std::pair<std::string, std::vector<double>>>;
EstimateColumns estimate_columns(const FlightLog& log, const EstimateResult& result);

/// estimate.json's text.
std::string estimate_json(const FlightLog& log, const EstimateResult& result);

}  // namespace slung::io
