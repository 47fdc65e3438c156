#pragma once
// The `slung run` job: run scenarios and write their outputs (log.csv, summary.json,
// scenario.yaml) into a directory.

#include <filesystem>
#include <string>
#include <vector>

#include "slung/analysis/metrics.hpp"
#include "slung/sim/scenario.hpp"

namespace slung::io {

/// Output files could not be written. what() is one line.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Create `dir` (and parents) and check that a file can be written there; throws OutputError.
void prepare_output_directory(const std::filesystem::path& dir);

/// Run one scenario, writing DIR/log.csv (when write_log), DIR/summary.json and
/// DIR/scenario.yaml (the effective scenario). Returns the metrics.
RunMetrics run_to_directory(const Scenario& scenario, const std::filesystem::path& dir,
                            bool write_log = true);

/// summary.json content.
std::string summary_json(const Scenario& scenario, const RunMetrics& metrics);

/// A fixed-width metrics table, one row per (name, metrics).
std::string metrics_table(const std::vector<std::pair<std::string, RunMetrics>>& rows);

/// The library version ("0.1.0").
const char* version();

}  // namespace slung::io
