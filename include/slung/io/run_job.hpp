#pragma once
// The `slung run` job: run scenarios and write their outputs (log.csv, summary.json,
// scenario.yaml) into a directory.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "slung/analysis/metrics.hpp"
#include "slung/io/atomic_file.hpp"
#include "slung/io/printable.hpp"
#include "slung/sim/scenario.hpp"
#include "slung/sim/simulator.hpp"

namespace slung::io {

/// Output files could not be written. what() is one line.
class OutputError : public std::runtime_error {
 public:
  /// what() is `what` with its control characters escaped (io/printable.hpp)
  explicit OutputError(const std::string& what) : std::runtime_error(printable(what)) {}
};

/// Log formats of `slung run --format`: any of log.csv, log.mat, log.mcap.
struct LogFormat {
  bool csv = true, mat = false, mcap = false;
  /// "csv,mcap" (a comma list of csv, mat, mcap; "both" = csv,mat), as the file names.
  std::string files() const;
};

/// Parse --format: a comma list of csv, mat and mcap, or "both" (csv and mat). Throws
/// ScenarioError naming the text and the choices; OutputError for mat without libmatio.
LogFormat parse_log_format(const std::string& text);

/// A scenario name as one safe folder name: characters other than letters, digits, '.', '_',
/// '-' and '+' become '_', and "", "." and ".." become "_" (so outputs stay under --out).
std::string safe_file_name(const std::string& name);

/// Create `dir` (and parents) and check that a file can be written there; throws OutputError.
void prepare_output_directory(const std::filesystem::path& dir);

/// Run one scenario, writing the log (when write_log: log.csv, log.mat, log.mcap as format
/// says), DIR/summary.json and
/// DIR/scenario.yaml (the effective scenario). Returns the metrics.
/// progress, if given, is called with the simulated time every 64 control steps.
RunMetrics run_to_directory(const Scenario& scenario, const std::filesystem::path& dir,
                            bool write_log = true, LogFormat format = {},
                            const std::function<void(double t)>& progress = {});

/// About how many bytes the run's log files take on disk, an upper estimate: rows x columns
/// x the bytes a value takes in each format, as measured on the shipped scenarios (csv at
/// most 16, mat 8; mcap 5.1 kB a row and the route's waypoints once a second).
double estimated_log_bytes(const Scenario& scenario, LogFormat format);

/// Check the logs of `runs` runs of the scenario against the disk before anything is
/// written: a warning (returned, "" if none) when they take over 1 GiB or half the space
/// free under dir, OutputError when one log would not fit in that space.
std::string check_log_size(const Scenario& scenario, LogFormat format,
                           const std::filesystem::path& dir, std::size_t runs = 1);

/// Wall time [s] the run takes here, from a probe of min(duration, probe) simulated seconds.
double estimate_wall_seconds(const Scenario& scenario, double probe_duration = 2.0);

/// summary.json content.
std::string summary_json(const Scenario& scenario, const RunMetrics& metrics);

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

/// The data behind the figures that do not come from a run (Figs. 4, 9, 10, 13), computed
/// with the library from a scenario's parameters, as JSON: the reference-model step with and
/// without saturation, the shapers' impulses and their effect on that step, the sigmoid.
std::string figure_data_json(const Scenario& scenario);

/// Write the log as a MATLAB v5 .mat file, one double column vector per log column
/// (names as in log.csv). Throws OutputError; false if slung was built without matio.
bool write_mat_log(const std::filesystem::path& file, const std::vector<StepRecord>& records);

/// True when slung was built with MATLAB export (libmatio).
bool mat_export_available();

/// The library version ("0.1.0").
const char* version();

}  // namespace slung::io
