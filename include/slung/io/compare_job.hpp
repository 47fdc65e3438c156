#pragma once
// The `slung compare` job: one scenario under several damping modes and controllers, its
// runs written into folders, and its tables.

#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "slung/analysis/metrics.hpp"
#include "slung/io/output.hpp"
#include "slung/sim/scenario.hpp"

namespace slung::io {

/// One run of a comparison: its controller and mode, its label (the folder under --out,
/// and the row's name), and the scenario it runs.
struct CompareRun {
  std::string controller, mode, label;
  Scenario scenario;
};

/// The runs of `slung compare` (and Python's compare()), checked: every mode and controller
/// known, none twice (the errors name modes_arg / controllers_arg). Without controllers, the
/// scenario's own in folders named by mode; with them, controllers outer, modes inner, in
/// DIR/<controller> (one mode) or DIR/<controller>/<mode>.
std::vector<CompareRun> compare_runs(const Scenario& scenario,
                                     const std::vector<std::string>& modes,
                                     const std::vector<std::string>& controllers,
                                     const std::string& modes_arg = "--modes",
                                     const std::string& controllers_arg = "--controllers");

/// `slung compare`: the scenario once per damping mode, each into DIR/<mode>/ (log.csv when
/// write_log, summary.json, scenario.yaml), plus DIR/compare.csv and DIR/compare.json.
/// With controllers (controller.type names), once per controller and mode, into
/// DIR/<controller>/ (one mode) or DIR/<controller>/<mode>/; the row's label is that folder.
/// Returns (label, metrics) in the order given (controllers outer, modes inner).
/// progress, if given, is called with the runs done (fractional within a run).
std::vector<std::pair<std::string, RunMetrics>> run_compare(
    const Scenario& scenario, const std::vector<std::string>& modes,
    const std::filesystem::path& dir, bool write_log = true,
    const std::vector<std::string>& controllers = {},
    const std::function<void(double runs_done)>& progress = {});

/// The damping comparison table (swing peak, residual RMS/max, settling time, tracking
/// error, reference-speed peak, arrival lag, residual against `none` when present).
std::string compare_table(const std::vector<std::pair<std::string, RunMetrics>>& rows);

/// The controller benchmark's table (docs/benchmarks.md): tracking of the nominal reference
/// by the UAV and by the load, time to the goal, swing, oscillation about the mean, effort.
std::string benchmark_table(const std::vector<std::pair<std::string, RunMetrics>>& rows);

/// A fixed-width metrics table, one row per (name, metrics).
std::string metrics_table(const std::vector<std::pair<std::string, RunMetrics>>& rows);

}  // namespace slung::io
