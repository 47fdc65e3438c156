#pragma once
// The `slung analyze` job: the scenario's closed loop linearized as a sampled-data system
// (analysis/loop_analysis.hpp), written as DIR/analysis.json and a printed report.

#include <filesystem>
#include <functional>
#include <string>

#include "slung/sim/scenario.hpp"

namespace slung::io {

struct AnalyzeRequest {
  double speed = 0.0;   ///< a constant-velocity leg along the first leg [m/s]; 0: hover
  bool map = false;     ///< stability maps over (G_d, tau_d) and over the cable length
  int map_points = 13;  ///< grid points per axis of the maps, in [kMinMapPoints, kMaxMapPoints]
  bool check = false;   ///< the boundary found by simulation next to the predicted one
  /// called once, before the analysis proper, with its estimated wall time [s] (one
  /// linearization timed, times the number the request needs), so that a caller can warn
  std::function<void(double seconds, std::size_t linearizations)> on_estimate;
};
inline constexpr int kMinMapPoints = 3, kMaxMapPoints = 201;
inline constexpr double kMaxAnalyzeSpeed = 100.0;  ///< |--speed| [m/s]

/// The request's options checked before anything runs or is written: ScenarioError naming the
/// option, the value and the allowed range.
void check_analyze_request(const AnalyzeRequest& request);

struct AnalyzeOutcome {
  bool valid = false;   ///< false: the loop could not be analyzed (why in the report)
  bool stable = false;  ///< the linearized loop is stable
  std::string report;   ///< what `slung analyze` prints
};

/// Analyze, writing DIR/analysis.json (and scenario.yaml). Throws OutputError for a request
/// that cannot be met (e.g. a leg of zero length).
AnalyzeOutcome analyze_to_directory(const Scenario& scenario, const AnalyzeRequest& request,
                                    const std::filesystem::path& dir);

/// `slung tune`: the damping tuned for the scenario's vehicle (tune_damping()), written as
/// DIR/tuned.yaml (the scenario with damping.frequency, zeta, feedback_gain and
/// feedback_delay set), DIR/tune.json (what was chosen and why) and the printed report.
struct TuneRequest {
  double gain_factor = 2.0;      ///< in [1, kMaxTuneFactor]
  double delay_factor = 1.5;     ///< in [1, kMaxTuneFactor]
  double cable_tolerance = 0.2;  ///< in [0, 0.9)
};
inline constexpr double kMaxTuneFactor = 10.0;
/// ScenarioError for options out of range, before anything runs or is written.
void check_tune_request(const TuneRequest& request);
AnalyzeOutcome tune_to_directory(const Scenario& scenario, const TuneRequest& request,
                                 const std::filesystem::path& dir);

}  // namespace slung::io
