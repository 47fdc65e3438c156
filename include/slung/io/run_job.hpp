#pragma once
// The `slung run` job: run a scenario and write its outputs (the log, summary.json,
// scenario.yaml, resolved.yaml) into a directory.

#include <filesystem>
#include <functional>

#include "slung/analysis/metrics.hpp"
#include "slung/io/output.hpp"
#include "slung/io/summary.hpp"
#include "slung/sim/scenario.hpp"

namespace slung::io {

/// Run one scenario, writing the log (when write_log: log.csv, log.mat, log.mcap as format
/// says), DIR/summary.json and
/// DIR/scenario.yaml (the effective scenario). Returns the metrics.
/// progress, if given, is called with the simulated time every 64 control steps.
RunMetrics run_to_directory(const Scenario& scenario, const std::filesystem::path& dir,
                            bool write_log = true, LogFormat format = {},
                            const std::function<void(double t)>& progress = {});

/// Wall time [s] the run takes here, from a probe of min(duration, probe) simulated seconds.
double estimate_wall_seconds(const Scenario& scenario, double probe_duration = 2.0);

}  // namespace slung::io
