#pragma once
// The one run loop that `run`, `compare`, `sweep` and `fly` all use: a ClosedLoop stepped to
// its end with the metrics of every record, the divergence watch and the run's status.

#include <chrono>
#include <limits>
#include <type_traits>

#include "slung/analysis/metrics.hpp"
#include "slung/sim/config.hpp"
#include "slung/sim/simulator.hpp"

namespace slung {

/// Wall time since t0 and the real-time factor of `duration` simulated seconds.
inline void stamp_wall_time(RunMetrics& m, std::chrono::steady_clock::time_point t0,
                            double duration) {
  m.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m.realtime_factor = m.wall_time_s > 0.0 ? duration / m.wall_time_s : 0.0;
}

/// The run's status on its metrics: as the loop ended (completed, stopped, diverged at
/// `at`); faulted when a completed run had control steps with a fault status, else unstable
/// when its swing grew after the arrival.
inline void set_run_status(RunMetrics& m, RunStatus status, const char* reason, double at) {
  if (status == RunStatus::kCompleted && m.controller_faults > 0) {
    status = RunStatus::kFaulted;
    reason = "control steps with a fault status";
  } else if (status == RunStatus::kCompleted && m.swing_growing) {
    status = RunStatus::kUnstable;
    reason = "the swing grows after the arrival (analysis.growth_factor)";
    at = m.swing_growing_at_s;
  } else if (status == RunStatus::kCompleted && m.swing_exceeded) {
    status = RunStatus::kSwingExceeded;
    reason = "the swing went beyond analysis.swing_exceeded_deg";
    at = m.swing_exceeded_at_s;
  } else if (status == RunStatus::kCompleted && m.saturated_too_long) {
    status = RunStatus::kSaturated;
    reason = "the set-point was at its tilt or thrust limit beyond analysis.saturated_time_s";
    at = m.saturated_at_s;
  }
  m.status = status;
  m.status_reason = reason;
  m.status_time_s = at;
}

/// The bookkeeping of one run, record by record: the metrics of every record, the
/// divergence watch and the status. run_loop() drives it over a whole loop; a caller that
/// steps a loop itself (Python's Simulator) drives it the same way.
class RunTracker {
 public:
  explicit RunTracker(const AnalysisConfig& analysis)
      : limits_(analysis.divergence), acc_(analysis) {}
  /// A record's metrics.
  void add_metrics(const StepRecord& record) { acc_.add(record); }
  /// The divergence watch on a record: false (and the run ended, diverged) if it shows
  /// divergence, or if the run had already ended.
  bool watch(const StepRecord& record) {
    if (ended()) return false;
    if (const char* why = divergence_of(record, limits_)) {
      end(RunStatus::kDiverged, why, record.t);
      return false;
    }
    return true;
  }
  /// Both, in that order.
  bool add(const StepRecord& record) {
    add_metrics(record);
    return watch(record);
  }
  /// The run ends at t [s] for a reason of the caller's (status stopped); `reason` must
  /// outlive the metrics finish() returns. A run that has ended already keeps its status.
  void stop(const char* reason, double t) {
    if (!ended()) end(RunStatus::kStopped, reason, t);
  }
  bool ended() const { return status_ != RunStatus::kCompleted; }
  RunStatus status() const { return status_; }
  /// The metrics of the records so far, with the run's status (not timed).
  RunMetrics finish() const {
    RunMetrics m = acc_.finish();
    set_run_status(m, status_, reason_, at_);
    return m;
  }

 private:
  void end(RunStatus status, const char* reason, double t) {
    status_ = status;
    reason_ = reason;
    at_ = t;
  }
  DivergenceLimits limits_;
  MetricsAccumulator acc_;
  RunStatus status_ = RunStatus::kCompleted;
  const char* reason_ = "";
  double at_ = std::numeric_limits<double>::quiet_NaN();
};

/// Run a loop to its end, calling observer(const StepRecord&) at every record: metrics of
/// every record produced, the status (a diverged run stops at the first diverged record; a
/// faulted one goes on), the wall time. An observer that returns bool stops the run when it
/// returns false (status stopped, "interrupted"): a caller's cancellation.
template <typename Observer>
RunMetrics run_loop(ClosedLoop& loop, const AnalysisConfig& analysis, Observer&& observer) {
  const auto t0 = std::chrono::steady_clock::now();
  RunTracker run(analysis);
  while (!loop.done()) {
    const StepRecord& rec = loop.step();
    if (loop.stopped()) {
      run.stop("the plant side stopped", rec.t);
      break;
    }
    run.add_metrics(rec);
    if constexpr (std::is_same_v<std::invoke_result_t<Observer&, const StepRecord&>, bool>) {
      if (!observer(rec)) {
        run.stop("interrupted", rec.t);
        break;
      }
    } else {
      observer(rec);
    }
    if (!run.watch(rec)) break;
  }
  RunMetrics m = run.finish();
  stamp_wall_time(m, t0, analysis.duration);
  return m;
}

/// Simulate a configuration to its end (the wall time includes building the simulator).
template <typename Observer>
RunMetrics run(const Config& config, Observer&& observer) {
  const auto t0 = std::chrono::steady_clock::now();
  Simulator sim(config);
  RunMetrics m = run_loop(sim.loop(), config.analysis, observer);
  stamp_wall_time(m, t0, config.analysis.duration);
  return m;
}
inline RunMetrics run(const Config& config) {
  return run(config, [](const StepRecord&) {});
}

/// Resolve a scenario and simulate it to its end.
template <typename Observer>
RunMetrics run_scenario(const Scenario& scenario, Observer&& observer) {
  return run(resolve(scenario), observer);
}
inline RunMetrics run_scenario(const Scenario& scenario) { return run(resolve(scenario)); }

}  // namespace slung
